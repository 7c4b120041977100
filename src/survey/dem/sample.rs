//! Bilinear interpolation on a mosaic of DTM files, with the error bound of
//! the interpolation for the local curvature.
//!
//! The grid's nodes are the sample positions (pixel centres for
//! PixelIsArea, the points themselves for PixelIsPoint). A station takes the
//! first file whose footprint covers it; the four nodes around it come from
//! that file, or, across a seam between files on the same grid, from the
//! neighbour that holds them. A node that is nodata, or that no file holds,
//! leaves the station uncovered: nothing is extrapolated.

use super::geotiff::DemFile;
use crate::error::Result;

/// How one file's coordinates relate to the mosaic's CRS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// File units per CRS native unit (1 unless the file declares a unit
    /// other than its EPSG CRS's).
    pub file_per_native: f64,
    /// Metres per unit of the samples.
    pub z_m: f64,
    /// The step of the stored values in metres: one unit for integer
    /// samples, 0 for floating point.
    pub quantum_m: f64,
}

/// The DTM at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemSample {
    /// Bilinear elevation (m).
    pub z_m: f64,
    /// The interpolation error bound at the point for the local curvature (m).
    pub bound_m: f64,
    /// Index of the file that covered the point.
    pub file: usize,
}

/// Samples the mosaic at a point given in the CRS's native units.
///
/// z is the bilinear interpolant of the four nodes around the point:
/// z = (1−u)(1−v) z₀₀ + u(1−v) z₁₀ + (1−u) v z₀₁ + u v z₁₁, with (u, v) the
/// point's fractional position in its cell. Its error for a smooth surface
/// f is, to second order, e = −½[x(hx−x) f_xx + y(hy−y) f_yy] (x = u·hx,
/// y = v·hy; bilinear interpolation reproduces the f_xy term exactly, being
/// the tensor product of two linear ones, each with the classical error
/// −½ x(h−x) f''). The bound is that with |f_xx|, |f_yy| the largest second
/// differences of the 4 × 4 nodes around the cell: exact for a quadratic
/// surface, 0 on a node, hx²|f_xx|/8 + hy²|f_yy|/8 at a cell's centre.
pub fn sample(files: &mut [DemFile], scales: &[Scale], p: (f64, f64)) -> Result<Option<DemSample>> {
    for k in 0..files.len() {
        let (fx, fy) = (
            p.0 * scales[k].file_per_native,
            p.1 * scales[k].file_per_native,
        );
        let (ci, ri) = files[k].georef.to_index(fx, fy);
        let (w, h) = (f64::from(files[k].width), f64::from(files[k].height));
        // The footprint: half a cell beyond the outer nodes.
        if !(ci >= -0.5 && ci <= w - 0.5 && ri >= -0.5 && ri <= h - 0.5) {
            continue;
        }
        if let Some(s) = sample_in(files, scales, k, (ci, ri))? {
            return Ok(Some(s));
        }
    }
    Ok(None)
}

/// The cell's lower node index and fraction along one axis; a point on the
/// last node takes the cell before it.
fn cell(i: f64, n: u32) -> (i64, f64) {
    let i0 = i.floor();
    if i0 == f64::from(n) - 1.0 && i == i0 && n >= 2 {
        return (i0 as i64 - 1, 1.0);
    }
    (i0 as i64, i - i0)
}

/// Bilinear in file `k`'s index space with the bound; None where a node is missing.
fn sample_in(
    files: &mut [DemFile],
    scales: &[Scale],
    k: usize,
    (ci, ri): (f64, f64),
) -> Result<Option<DemSample>> {
    let (c0, u) = cell(ci, files[k].width);
    let (r0, v) = cell(ri, files[k].height);
    // The 4 × 4 nodes around the cell (index 1..=2 are the cell's corners).
    let mut z = [[None; 4]; 4];
    for (a, row) in z.iter_mut().enumerate() {
        for (b, slot) in row.iter_mut().enumerate() {
            let (c, r) = (c0 - 1 + b as i64, r0 - 1 + a as i64);
            let corner = (1..=2).contains(&a) && (1..=2).contains(&b);
            *slot = node(files, scales, k, c, r)?.map(|v| v * scales[k].z_m);
            if corner && slot.is_none() {
                return Ok(None);
            }
        }
    }
    let q = |a: usize, b: usize| z[a][b].expect("corner present");
    let z_m = (1.0 - u) * (1.0 - v) * q(1, 1)
        + u * (1.0 - v) * q(1, 2)
        + (1.0 - u) * v * q(2, 1)
        + u * v * q(2, 2);
    // Largest second differences along rows (x) and columns (y), in m.
    let second = |g: [Option<f64>; 3]| match g {
        [Some(a), Some(b), Some(c)] => Some((a - 2.0 * b + c).abs()),
        _ => None,
    };
    let mut dxx: f64 = 0.0;
    let mut dyy: f64 = 0.0;
    for a in 1..=2 {
        for b in 1..=2 {
            if let Some(d) = second([z[a][b - 1], z[a][b], z[a][b + 1]]) {
                dxx = dxx.max(d);
            }
            if let Some(d) = second([z[a - 1][b], z[a][b], z[a + 1][b]]) {
                dyy = dyy.max(d);
            }
        }
    }
    // A second difference is hx² |f_xx|, so ½ x(hx−x)|f_xx| = ½ u(1−u) dxx:
    // the cell size enters through the differences themselves.
    let bound_m = 0.5 * (u * (1.0 - u) * dxx + v * (1.0 - v) * dyy);
    Ok(Some(DemSample {
        z_m,
        bound_m,
        file: k,
    }))
}

/// Node (c, r) of file `k` in file units, from `k` or, outside it, from the
/// file that holds a node at the same position (a seam between tiles of one
/// grid); None where nodata or held by none.
fn node(files: &mut [DemFile], scales: &[Scale], k: usize, c: i64, r: i64) -> Result<Option<f64>> {
    let (w, h) = (i64::from(files[k].width), i64::from(files[k].height));
    if (0..w).contains(&c) && (0..h).contains(&r) {
        return files[k].value(c, r);
    }
    let (fx, fy) = files[k].georef.at(c as f64, r as f64);
    let native = (
        fx / scales[k].file_per_native,
        fy / scales[k].file_per_native,
    );
    for m in 0..files.len() {
        if m == k {
            continue;
        }
        let (mx, my) = (
            native.0 * scales[m].file_per_native,
            native.1 * scales[m].file_per_native,
        );
        let (ci, ri) = files[m].georef.to_index(mx, my);
        let (cr, rr) = (ci.round(), ri.round());
        // The same node only: within a thousandth of a cell of one of m's.
        if (ci - cr).abs() > 1e-3 || (ri - rr).abs() > 1e-3 {
            continue;
        }
        let (cm, rm) = (cr as i64, rr as i64);
        if (0..i64::from(files[m].width)).contains(&cm)
            && (0..i64::from(files[m].height)).contains(&rm)
        {
            // Convert m's value to k's units, as the caller scales by k's.
            let v = files[m].value(cm, rm)?;
            return Ok(v.map(|v| v * scales[m].z_m / scales[k].z_m));
        }
    }
    Ok(None)
}
