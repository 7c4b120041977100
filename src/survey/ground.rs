//! Ground filters for clouds without a ground class: SMRF (Pingel, Clarke &
//! McBride 2013, a simple morphological filter), SMRF narrowed to the lower
//! envelope of its ground ([`super::ground_envelope`], Kraus & Pfeifer 1998)
//! and the older lowest-in-cell filter.
//!
//! No maintained pure-Rust SMRF or CSF crate was found (crates.io could not
//! be searched from here; docs.rs and GitHub searches found none), so SMRF is
//! written here: grid-based, each opening O(cells) (van Herk / Gil–Werman),
//! the cloud cut into blocks that rayon filters in parallel.

use std::collections::HashMap;

use rayon::prelude::*;

use super::ground_envelope::{EnvelopeSettings, envelope_refine};
use super::morph::{Grid, inpaint, progressive_objects, slope_grid};

/// Which filter takes the ground of an unclassified cloud.
pub use crate::config::GroundFilter;

/// Parameters of [`smrf`] (Pingel et al. 2013, Section 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmrfSettings {
    /// Cell of the minimum surface (m).
    pub cell_m: f64,
    /// Slope threshold s: a cell is an object where an opening of radius w
    /// lowers it by more than s·w (dimensionless, dz/dx).
    pub slope: f64,
    /// Largest opening radius (m): the widest object (building) removed.
    pub window_m: f64,
    /// Elevation threshold t (m): ground within t + k·slope of the surface.
    pub threshold_m: f64,
    /// Scaling k of the local slope in the elevation threshold (m per unit slope).
    pub scaling: f64,
    /// A cell minimum this far (m) below the fourth-lowest of the cells
    /// within three of it is a low outlier (a multipath return, a bird under the
    /// scanner's noise class): its points never become ground.
    pub low_outlier_m: f64,
    /// `smrf_envelope`: the band (m) above the robust lower-envelope plane
    /// within which SMRF's ground stays ground.
    pub band_m: f64,
    /// `smrf_envelope`: rounds of reweighting of the envelope's planes.
    pub envelope_iterations: usize,
}

impl Default for SmrfSettings {
    /// The defaults of `[survey]`.
    fn default() -> Self {
        SmrfSettings {
            cell_m: 2.0,
            slope: 0.3,
            window_m: 18.0,
            threshold_m: 0.5,
            scaling: 1.25,
            low_outlier_m: 1.0,
            band_m: 0.2,
            envelope_iterations: 6,
        }
    }
}

impl SmrfSettings {
    /// The `survey.ground_filter_*` keys.
    pub fn from_config(sv: &crate::config::SurveyConfig) -> SmrfSettings {
        SmrfSettings {
            cell_m: sv.ground_filter_cell_m,
            slope: sv.ground_filter_slope,
            window_m: sv.ground_filter_window_m,
            threshold_m: sv.ground_filter_threshold_m,
            scaling: sv.ground_filter_scaling,
            low_outlier_m: sv.ground_filter_low_outlier_m,
            band_m: sv.ground_filter_band_m,
            envelope_iterations: sv.ground_filter_envelope_iterations,
        }
    }
}

/// Ground mask of the points by SMRF. The steps (Pingel et al. 2013):
/// 1. the minimum surface: the lowest point of each cell, after low outliers
///    are removed (a cell far below the fourth-lowest of the cells within
///    three of it);
///    empty cells filled from their neighbours (so a roof cut by the edge
///    of the data extends past it and can survive the openings; skipping
///    empty cells instead made the sparse Norway strip 0.46 m RMS off);
/// 2. progressive opening with radii of 1, 2, … cells up to `window_m`; a
///    cell is an object where the opening of radius w lowers it by more than
///    `slope` × w;
/// 3. the provisional ground surface: the minimum surface without objects,
///    filled again, and its slope;
/// 4. a point is ground when within `threshold_m` + `scaling` × slope of that
///    surface (above or below).
pub fn smrf(points: &[(f64, f64, f64)], s: &SmrfSettings) -> Vec<bool> {
    let mut mask = vec![false; points.len()];
    if points.is_empty() {
        return mask;
    }
    let margin = (s.window_m / s.cell_m).ceil() as usize + 2;
    let block_cells = 256.max(4 * margin);
    let block_m = block_cells as f64 * s.cell_m;
    let ox = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let oy = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    if !(ox.is_finite() && oy.is_finite()) {
        return mask;
    }
    let key = |x: f64, y: f64| {
        (
            ((x - ox) / block_m).floor() as i64,
            ((y - oy) / block_m).floor() as i64,
        )
    };
    let mut blocks: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    // A non-finite point has no cell: it is never ground (and never shapes a surface).
    let finite = |p: &(f64, f64, f64)| p.0.is_finite() && p.1.is_finite() && p.2.is_finite();
    for (i, p) in points.iter().enumerate().filter(|(_, p)| finite(p)) {
        blocks.entry(key(p.0, p.1)).or_default().push(i);
    }
    let keys: Vec<(i64, i64)> = blocks.keys().copied().collect();
    let results: Vec<Vec<(usize, bool)>> = keys
        .par_iter()
        .map(|&(bi, bj)| {
            let core_x0 = ox + bi as f64 * block_m;
            let core_y0 = oy + bj as f64 * block_m;
            let grid = Grid {
                nx: block_cells + 2 * margin,
                ny: block_cells + 2 * margin,
                x0: core_x0 - margin as f64 * s.cell_m,
                y0: core_y0 - margin as f64 * s.cell_m,
                cell_m: s.cell_m,
            };
            // The block's own points first, then its neighbours' within the margin.
            let core = &blocks[&(bi, bj)];
            let mut local: Vec<usize> = core.clone();
            local.extend(
                (-1..=1)
                    .flat_map(|di| (-1..=1).map(move |dj| (bi + di, bj + dj)))
                    .filter(|&k| k != (bi, bj))
                    .filter_map(|k| blocks.get(&k))
                    .flatten()
                    .copied()
                    .filter(|&i| grid.cell_of(points[i].0, points[i].1).is_some()),
            );
            smrf_block(points, &local, core.len(), &grid, s)
        })
        .collect();
    for (i, g) in results.into_iter().flatten() {
        mask[i] = g;
    }
    mask
}

/// SMRF on one block's grid: the mask of the first `n_core` of `local` (the
/// block's own points), the rest (its margin) shaping the surfaces too.
fn smrf_block(
    points: &[(f64, f64, f64)],
    local: &[usize],
    n_core: usize,
    grid: &Grid,
    s: &SmrfSettings,
) -> Vec<(usize, bool)> {
    let cell: Vec<usize> = local
        .iter()
        .map(|&i| {
            grid.cell_of(points[i].0, points[i].1)
                .expect("local points are on the grid")
        })
        .collect();
    let z = |k: usize| points[local[k]].2;
    // Step 1: the minimum surface without low outliers (a removed outlier
    // can uncover another one below its neighbours: up to three rounds).
    let mut outlier = vec![false; local.len()];
    let mut zmin = vec![f64::NAN; grid.nx * grid.ny];
    for _round in 0..3 {
        zmin.fill(f64::NAN);
        for k in (0..local.len()).filter(|&k| !outlier[k]) {
            zmin[cell[k]] = zmin[cell[k]].min(z(k));
        }
        let limits = low_outlier_limits(&zmin, grid, s.low_outlier_m);
        let mut changed = false;
        for k in 0..local.len() {
            if !outlier[k] && z(k) < limits[cell[k]] {
                outlier[k] = true;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    // Step 2: objects by progressive opening.
    let surface = inpaint(&zmin, grid);
    let objects = progressive_objects(&surface, grid, s.slope, s.window_m);
    // Step 3: the provisional ground surface and its slope.
    let ground_min: Vec<f64> = zmin
        .iter()
        .zip(&objects)
        .map(|(&z, &o)| if o { f64::NAN } else { z })
        .collect();
    let dem = inpaint(&ground_min, grid);
    let slope = slope_grid(&dem, grid);
    // Step 4: the elevation threshold, scaled by the slope.
    (0..n_core)
        .map(|k| {
            let (x, y, zk) = points[local[k]];
            let limit = s.threshold_m + s.scaling * slope[cell[k]];
            let near = (zk - grid.bilinear(&dem, x, y)).abs() <= limit;
            (local[k], near && !outlier[k])
        })
        .collect()
}

/// How far (cells) [`low_outlier_limits`] looks for a cell's low neighbours.
/// Why not the eight around it: under a closed canopy a real ground return
/// is often the only one for several cells, its neighbours' minima are the
/// canopy, and it was taken for a low outlier (on lasR's Megaplot that left
/// canopy as ground, up to 15 m high). Three cells (6 m at 2 m) hold other
/// ground returns even at 0.1 ground points/m²; a stray return has none.
const OUTLIER_REACH_CELLS: i64 = 3;

/// How many of those cells must lie within the depth of a cell's minimum
/// for it to be ground: 4, so that two or three stray returns near each
/// other (likely within 48 cells where strays are 0.2 % of the points) do
/// not vouch for each other, while a canopy gap, a ditch or a cliff's foot
/// has many more.
const OUTLIER_RANK: usize = 4;

/// For each cell, the elevation below which its points are low outliers:
/// `depth_m` under the [`OUTLIER_RANK`]-th lowest minimum of the cells
/// within [`OUTLIER_REACH_CELLS`]. Infinite depth (−∞) where fewer of them
/// are filled.
fn low_outlier_limits(zmin: &[f64], grid: &Grid, depth_m: f64) -> Vec<f64> {
    let r = OUTLIER_REACH_CELLS;
    (0..zmin.len())
        .map(|c| {
            if zmin[c].is_nan() {
                return f64::NEG_INFINITY;
            }
            let (i, j) = ((c % grid.nx) as i64, (c / grid.nx) as i64);
            // The OUTLIER_RANK lowest, ascending (NaN, empty, never enters).
            let mut low = [f64::INFINITY; OUTLIER_RANK];
            for b in (j - r).max(0)..=(j + r).min(grid.ny as i64 - 1) {
                for a in (i - r).max(0)..=(i + r).min(grid.nx as i64 - 1) {
                    let z = zmin[b as usize * grid.nx + a as usize];
                    if (a, b) == (i, j) || !(z < low[OUTLIER_RANK - 1]) {
                        continue;
                    }
                    let at = low.partition_point(|&l| l <= z);
                    low.copy_within(at..OUTLIER_RANK - 1, at + 1);
                    low[at] = z;
                }
            }
            let kth = low[OUTLIER_RANK - 1];
            if kth.is_finite() {
                kth - depth_m
            } else {
                f64::NEG_INFINITY
            }
        })
        .collect()
}

/// Ground for a cloud without a ground class: the lowest point of each
/// `cell` × `cell` square, kept when it is not more than `max_slope` × cell +
/// 0.5 m above the lowest of its eight neighbours (roofs and canopy have no
/// ground under them in their own cell but do in a neighbour's), plus the
/// points within 0.3 m above their cell's accepted minimum.
pub fn lowest_in_cell(points: &[(f64, f64, f64)], cell: f64, max_slope: f64) -> Vec<bool> {
    let key = |x: f64, y: f64| ((x / cell).floor() as i64, (y / cell).floor() as i64);
    let mut min: HashMap<(i64, i64), f64> = HashMap::new();
    for &(x, y, z) in points {
        let e = min.entry(key(x, y)).or_insert(f64::INFINITY);
        *e = e.min(z);
    }
    let accepted: HashMap<(i64, i64), f64> = min
        .iter()
        .filter(|&(&(i, j), &z)| {
            let lowest_nb = (-1..=1)
                .flat_map(|di| (-1..=1).map(move |dj| (i + di, j + dj)))
                .filter_map(|k| min.get(&k))
                .fold(f64::INFINITY, |a, &b| a.min(b));
            z <= lowest_nb + max_slope * cell + 0.5
        })
        .map(|(&k, &z)| (k, z))
        .collect();
    points
        .iter()
        .map(|&(x, y, z)| accepted.get(&key(x, y)).is_some_and(|&m| z <= m + 0.3))
        .collect()
}

/// SMRF's ground narrowed to its lower envelope: the points at most
/// `s.band_m` above the robust plane of their `s.cell_m` cell
/// ([`envelope_refine`]).
pub fn smrf_envelope(points: &[(f64, f64, f64)], s: &SmrfSettings) -> Vec<bool> {
    let seed = smrf(points, s);
    let e = EnvelopeSettings {
        cell_m: s.cell_m,
        band_m: s.band_m,
        iterations: s.envelope_iterations,
        min_points: 8,
    };
    envelope_refine(points, &seed, &e)
}

/// The ground mask by the chosen filter: SMRF with `s` (alone or narrowed
/// to its envelope), or lowest-in-cell with `s.cell_m` and `lowest_max_slope`.
pub fn ground_mask(
    points: &[(f64, f64, f64)],
    filter: GroundFilter,
    s: &SmrfSettings,
    lowest_max_slope: f64,
) -> Vec<bool> {
    match filter {
        GroundFilter::Smrf => smrf(points, s),
        GroundFilter::SmrfEnvelope => smrf_envelope(points, s),
        GroundFilter::Lowest => lowest_in_cell(points, s.cell_m, lowest_max_slope),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed canopy 20 m up at 2 points/m² over ground seen only every 5 m
    /// (0.04 points/m²): each ground return is alone among canopy cells, yet
    /// ground (the eight-neighbour rule took them all for low outliers), and
    /// no canopy point 8 m or more inside the data is.
    #[test]
    fn lone_ground_returns_under_closed_canopy_are_not_outliers() {
        let mut pts = Vec::new();
        let mut state = 2013u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..(80 * 80 * 2) {
            pts.push((80.0 * next(), 80.0 * next(), 20.0 + 3.0 * next()));
        }
        let n_canopy = pts.len();
        for i in 0..16 {
            for j in 0..16 {
                pts.push((2.5 + 5.0 * i as f64, 2.5 + 5.0 * j as f64, 0.02 * i as f64));
            }
        }
        let g = smrf(&pts, &SmrfSettings::default());
        let interior =
            |p: &(f64, f64, f64)| (8.0..72.0).contains(&p.0) && (8.0..72.0).contains(&p.1);
        let lost = (n_canopy..pts.len())
            .filter(|&i| interior(&pts[i]) && !g[i])
            .count();
        assert_eq!(lost, 0, "interior ground returns lost");
        // Canopy at the data's edge survives: empty cells beyond it are
        // filled from it before the openings (docs/SURVEY.md, Limits), and a
        // corner's ground return has only three others within three cells,
        // too few to vouch for it.
        let canopy = (0..n_canopy).filter(|&i| interior(&pts[i]) && g[i]).count();
        assert_eq!(canopy, 0, "canopy points taken as ground");
    }

    #[test]
    fn lowest_in_cell_drops_roofs() {
        let mut pts = Vec::new();
        for i in 0..20 {
            for j in 0..20 {
                pts.push((i as f64, j as f64, 0.0));
            }
        }
        // A 4 m × 4 m roof at 8 m with no ground beneath.
        for i in 0..8 {
            for j in 0..8 {
                pts.push((8.0 + i as f64 * 0.5, 8.0 + j as f64 * 0.5, 8.0));
            }
        }
        let g = lowest_in_cell(&pts, 2.0, 1.0);
        let roof_kept = g[400..].iter().filter(|k| **k).count();
        let ground_kept = g[..400].iter().filter(|k| **k).count();
        assert_eq!(ground_kept, 400);
        assert_eq!(roof_kept, 0);
    }
}
