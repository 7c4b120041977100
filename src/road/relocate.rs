//! Relocating the road: from a given centerline and the ground points
//! around it to the carriageway's axis, width and edges, with the axis's
//! lateral standard deviation and the cues that fixed it (docs/ROAD.md).
//!
//! 1. The centerline is resampled and smoothed into a reference curve; every
//!    ground point becomes (chainage, offset, z, intensity normalized per
//!    flight line).
//! 2. A coarse search in cross-section slabs scores every candidate axis
//!    offset and width against the cross-section model and picks a
//!    continuous path through the slabs ([`super::coarse`]); a slab whose
//!    points do not tell a road apart (canopy, a gap) is not *seen*.
//! 3. Both edges are fitted as penalized splines of chainage to every point
//!    at once by Gauss–Newton, fused with the vertices ([`super::fine`]).
//!    Where the cloud does not see the road only the vertices and the
//!    smoothness remain: the axis falls back to the centerline there.

use super::slabs::{Reference, observe, slab_ranges};
use super::{Cues, RoadPoint, Settings, coarse, fine};
use crate::config::PlanSource;
use crate::error::{Error, Result};

/// One output station of the relocated road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadStation {
    /// Chainage along the reference (the smoothed centerline, m).
    pub s_m: f64,
    /// Easting of the relocated axis (m).
    pub x: f64,
    /// Northing of the relocated axis (m).
    pub y: f64,
    /// Elevation of the carriageway at the axis (m); `None` where no ground
    /// point of the carriageway is near.
    pub z_m: Option<f64>,
    /// Carriageway width (m).
    pub width_m: f64,
    /// Offset of the axis from the reference, left positive (m).
    pub offset_m: f64,
    /// Offset of the left edge from the reference (m).
    pub left_edge_m: f64,
    /// Offset of the right edge from the reference (m).
    pub right_edge_m: f64,
    /// Lateral standard deviation of the axis (m), from the fit's information.
    pub lateral_sd_m: f64,
    /// The cues used.
    pub cues: Cues,
    /// The cloud saw the road here (false: the centerline was kept).
    pub seen: bool,
}

/// The relocated road.
#[derive(Debug, Clone, PartialEq)]
pub struct Relocation {
    /// Stations every `centerline.station_spacing_m`.
    pub stations: Vec<RoadStation>,
    /// Some flight line carries intensities.
    pub intensity_available: bool,
    /// Ground points used.
    pub points_used: usize,
}

impl Relocation {
    /// Share of stations where the cloud saw the road.
    pub fn seen_fraction(&self) -> f64 {
        self.stations.iter().filter(|s| s.seen).count() as f64 / self.stations.len().max(1) as f64
    }

    /// The chainage ranges where the cloud did not see the road.
    pub fn unseen_ranges(&self) -> Vec<(f64, f64)> {
        let mut out: Vec<(f64, f64)> = Vec::new();
        for st in self.stations.iter().filter(|s| !s.seen) {
            match out.last_mut() {
                Some(r) if st.s_m - r.1 <= 1.5 * self.spacing_m() => r.1 = st.s_m,
                _ => out.push((st.s_m, st.s_m)),
            }
        }
        out
    }

    fn spacing_m(&self) -> f64 {
        match self.stations.as_slice() {
            [a, b, ..] => b.s_m - a.s_m,
            _ => 1.0,
        }
    }
}

/// Relocates the road described by `centerline` (its digitized vertices,
/// in order, each with lateral noise σ = `vertex_noise_m`) in `points`.
///
/// Bad inputs (fewer than two vertices, non-finite values, a negative noise)
/// are errors; a cloud that never sees the road is not, unless
/// `plan_source = "cloud"`.
pub fn relocate(
    points: &[RoadPoint],
    centerline: &[(f64, f64)],
    vertex_noise_m: f64,
    settings: &Settings,
) -> Result<Relocation> {
    let first = relocate_on(
        points,
        centerline,
        None,
        centerline,
        vertex_noise_m,
        settings,
    )?;
    if settings.plan_source == PlanSource::Vertices || first.seen_fraction() == 0.0 {
        return Ok(first);
    }
    // A second pass on the first's axis, smoothed only lightly: the 5 m
    // smoothing of a given centerline cuts tight and reversing curves (κσ²/2:
    // 0.5 m on R = 25 m), and the edge splines' penalty then keeps part of
    // that cut. The first axis is already smooth and on the road.
    let axis: Vec<(f64, f64)> = super::stage::plan_vertices(&first);
    relocate_on(
        points,
        &axis,
        Some(SECOND_PASS_SIGMA_M),
        centerline,
        vertex_noise_m,
        settings,
    )
}

/// σ of the smoothing of the second pass's reference (m).
const SECOND_PASS_SIGMA_M: f64 = 1.0;

/// One relocation pass: the reference from `reference_line` (smoothed by
/// `smoothing_m`, else the default 5 m), the digitized `centerline`
/// vertices fused with noise σ `vertex_noise_m`.
fn relocate_on(
    points: &[RoadPoint],
    reference_line: &[(f64, f64)],
    smoothing_m: Option<f64>,
    centerline: &[(f64, f64)],
    vertex_noise_m: f64,
    settings: &Settings,
) -> Result<Relocation> {
    if !(vertex_noise_m > 0.0) || !vertex_noise_m.is_finite() {
        return Err(Error::Argument {
            what: "relocate vertex_noise_m",
            message: format!(
                "expected a finite σ > 0 m (the centerline's lateral noise), got {vertex_noise_m}"
            ),
        });
    }
    let reference = match smoothing_m {
        Some(sigma) => Reference::smoothed(reference_line, sigma)?,
        None => Reference::from_vertices(reference_line)?,
    };
    let length_m = reference.length_m();
    let reach_m =
        settings.search_half_width_m + 0.5 * settings.max_width_m + settings.shoulder_width_m + 2.0;
    let (obs, intensity_available) = if settings.plan_source == PlanSource::Vertices {
        (Vec::new(), false)
    } else {
        observe(points, &reference, settings, reach_m)
    };
    let n_slabs = ((length_m / settings.slab_length_m).ceil() as usize).max(1);
    let slabs = slab_ranges(&obs, settings.slab_length_m, n_slabs);
    let coarse = coarse::search(intensity_available, &obs, &slabs, settings);
    let vertices: Vec<(f64, f64)> = centerline
        .iter()
        .filter_map(|&(x, y)| reference.project(x, y))
        .collect();
    let edges = fine::fit(
        &obs,
        &slabs,
        &coarse,
        &vertices,
        vertex_noise_m,
        length_m,
        settings,
    );
    let stations = stations(&reference, &edges, &coarse, &obs, &slabs, settings);
    if settings.plan_source == PlanSource::Cloud
        && let Some(st) = stations.iter().find(|s| !s.seen)
    {
        return Err(Error::Argument {
            what: "relocate (road.plan_source = \"cloud\")",
            message: format!(
                "the cloud does not show the road at chainage {:.1} m (no ground points or no carriageway within road.search_half_width_m = {} m); set road.plan_source = \"auto\" to keep the centerline there",
                st.s_m, settings.search_half_width_m
            ),
        });
    }
    Ok(Relocation {
        stations,
        intensity_available,
        points_used: obs.len(),
    })
}

/// The output stations: the fitted edges interpolated every station
/// spacing, the axis placed on the reference's normal.
fn stations(
    reference: &Reference,
    edges: &fine::EdgeFit,
    coarse: &[coarse::SlabFit],
    obs: &[super::slabs::Obs],
    slabs: &[std::ops::Range<usize>],
    settings: &Settings,
) -> Vec<RoadStation> {
    let length_m = reference.length_m();
    let n = ((length_m / settings.station_spacing_m).ceil() as usize).max(1);
    let planes: Vec<Option<[f64; 4]>> = (0..slabs.len())
        .map(|k| {
            carriageway_plane(
                &obs[slabs[k].clone()],
                (k as f64 + 0.5) * settings.slab_length_m,
                edges,
                coarse[k].seen,
            )
        })
        .collect();
    (0..=n)
        .map(|i| {
            let s = length_m * i as f64 / n as f64;
            let at = |v: &[f64]| {
                let u = (s / edges.h_m).clamp(0.0, (v.len() - 1) as f64);
                let k = (u.floor() as usize).min(v.len() - 2);
                v[k] + (u - k as f64) * (v[k + 1] - v[k])
            };
            let (l, r) = (at(&edges.left_m), at(&edges.right_m));
            let c = 0.5 * (l + r);
            let (p, nrm) = reference.at(s);
            let k = ((s / settings.slab_length_m) as usize).min(slabs.len() - 1);
            let z_m = planes[k]
                .map(|q| q[0] + q[1] * (s - (k as f64 + 0.5) * settings.slab_length_m) + q[2] * c);
            RoadStation {
                s_m: s,
                x: p[0] + c * nrm[0],
                y: p[1] + c * nrm[1],
                z_m,
                width_m: l - r,
                offset_m: c,
                left_edge_m: l,
                right_edge_m: r,
                lateral_sd_m: at(&edges.axis_sd_m),
                cues: if coarse[k].seen {
                    edges.slab_cues[k]
                } else {
                    Cues::default()
                },
                seen: coarse[k].seen,
            }
        })
        .collect()
}

/// Least squares z = a + b·(s − s_c) + g·d + k·|d − c| over a seen slab's
/// carriageway points (the crown's kink at the axis in k): [a, b, g, k].
fn carriageway_plane(
    points: &[super::slabs::Obs],
    s_c: f64,
    edges: &fine::EdgeFit,
    seen: bool,
) -> Option<[f64; 4]> {
    if !seen {
        return None;
    }
    let at = |v: &[f64]| v[((s_c / edges.h_m).round() as usize).min(v.len() - 1)];
    let (l, r) = (at(&edges.left_m), at(&edges.right_m));
    let c = 0.5 * (l + r);
    let mut m = nalgebra::Matrix4::<f64>::zeros();
    let mut rhs = nalgebra::Vector4::<f64>::zeros();
    let mut n = 0;
    for o in points.iter().filter(|o| o.d < l - 0.3 && o.d > r + 0.3) {
        let v = nalgebra::Vector4::new(1.0, o.s - s_c, o.d, (o.d - c).abs());
        m += v * v.transpose();
        rhs += v * o.z;
        n += 1;
    }
    if n < 6 {
        return None;
    }
    let q = m.cholesky()?.solve(&rhs);
    // Evaluated at d = c the kink term vanishes: z = a + b·Δs + g·c.
    Some([q[0], q[1], q[2], q[3]])
}
