//! The corridor around the centerline, the ground filter for unclassified
//! clouds, and the drape: a robust local plane fit at every station.

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::{Matrix3, Vector3};

use super::centerline::Centerline;

/// Points within `half_width` of the centerline, found with a k-d tree over
/// the centerline densified to `step` (then the exact distance to the two
/// segments beside the nearest vertex).
pub struct Corridor {
    tree: ImmutableKdTree<f64, 2>,
    /// Densified vertices and the index of the original segment they lie on.
    dense: Vec<([f64; 2], usize)>,
    vertices: Vec<(f64, f64)>,
    half_width: f64,
    /// (min x, min y, max x, max y) grown by the half width.
    pub bbox: [f64; 4],
}

impl Corridor {
    /// Builds the corridor index.
    pub fn new(line: &Centerline, half_width: f64) -> Corridor {
        let step = (half_width / 2.0).clamp(0.5, 10.0);
        let mut dense = Vec::new();
        for (i, w) in line.vertices.windows(2).enumerate() {
            let len = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
            let n = (len / step).ceil().max(1.0) as usize;
            for k in 0..n {
                let t = k as f64 / n as f64;
                dense.push((
                    [
                        w[0].0 + t * (w[1].0 - w[0].0),
                        w[0].1 + t * (w[1].1 - w[0].1),
                    ],
                    i,
                ));
            }
        }
        let last = *line.vertices.last().expect("two vertices");
        dense.push(([last.0, last.1], line.vertices.len() - 2));
        let pts: Vec<[f64; 2]> = dense.iter().map(|d| d.0).collect();
        let tree = ImmutableKdTree::new_from_slice(&pts).expect("non-empty centerline");
        let mut bbox = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for v in &line.vertices {
            bbox = [
                bbox[0].min(v.0),
                bbox[1].min(v.1),
                bbox[2].max(v.0),
                bbox[3].max(v.1),
            ];
        }
        let g = half_width;
        Corridor {
            tree,
            dense,
            vertices: line.vertices.clone(),
            half_width,
            bbox: [bbox[0] - g, bbox[1] - g, bbox[2] + g, bbox[3] + g],
        }
    }

    /// Does the box (min x, min y, max x, max y) meet the corridor's box?
    pub fn meets_box(&self, b: [f64; 4]) -> bool {
        b[0] <= self.bbox[2] && b[2] >= self.bbox[0] && b[1] <= self.bbox[3] && b[3] >= self.bbox[1]
    }

    /// Is (x, y) within the half width of the centerline?
    pub fn contains(&self, x: f64, y: f64) -> bool {
        if x < self.bbox[0] || x > self.bbox[2] || y < self.bbox[1] || y > self.bbox[3] {
            return false;
        }
        let nn = self
            .tree
            .query(&[x, y])
            .nearest_one::<SquaredEuclidean<f64>>()
            .execute();
        let r = self.half_width;
        // The nearest densified vertex is within step/2 of the true nearest point.
        let step_slack = (r / 2.0).clamp(0.5, 10.0);
        if nn.distance > (r + step_slack) * (r + step_slack) {
            return false;
        }
        if nn.distance <= r * r {
            return true;
        }
        let seg = self.dense[nn.item as usize].1;
        let lo = seg.saturating_sub(1);
        let hi = (seg + 1).min(self.vertices.len() - 2);
        (lo..=hi)
            .any(|s| segment_distance2((x, y), self.vertices[s], self.vertices[s + 1]) <= r * r)
    }
}

/// Squared distance to segment a–b: [`crate::geom::closest_on_segment`]
/// without its square root, for the per-point corridor test.
fn segment_distance2(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (_, (qx, qy)) = crate::geom::foot_on_segment(p, a, b);
    (p.0 - qx).powi(2) + (p.1 - qy).powi(2)
}

/// Ground for a cloud without a ground class: the lowest point of each
/// `cell` × `cell` square, kept when it is not more than `max_slope` × cell +
/// 0.5 m above the lowest of its eight neighbours (roofs and canopy have no
/// ground under them in their own cell but do in a neighbour's), plus the
/// points within 0.3 m above their cell's accepted minimum.
pub fn lowest_in_cell(points: &[(f64, f64, f64)], cell: f64, max_slope: f64) -> Vec<bool> {
    use std::collections::HashMap;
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

/// One draped station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Station {
    /// Chainage (m).
    pub s_m: f64,
    /// Planar position (m, working CRS).
    pub x: f64,
    /// Planar position (m, working CRS).
    pub y: f64,
    /// Ground elevation (m).
    pub z_m: f64,
    /// Standard error of z (m); NaN where filled.
    pub z_std_m: f64,
    /// Ground points used.
    pub n_points: usize,
    /// True where interpolated along the profile for lack of points.
    pub filled: bool,
}

/// Settings of the drape.
#[derive(Debug, Clone, Copy)]
pub struct DrapeSettings {
    /// First search radius (m); doubled up to twice while too few points.
    pub radius_m: f64,
    /// Fewest points for a plane fit.
    pub min_points: usize,
}

/// Drapes the stations on the ground points. Each station's elevation is the
/// intercept of a plane z = a + b dx + c dy fitted by least squares to the
/// ground points around it, refitted twice without residuals beyond 3 robust
/// σ (1.4826 × median absolute residual); its standard error is σ √((AᵀA)⁻¹)₀₀.
/// Stations with too few points are filled linearly along s and flagged.
pub fn drape(
    stations: &[(f64, f64, f64)],
    ground: &[(f64, f64, f64)],
    settings: DrapeSettings,
) -> Vec<Station> {
    drape_with_progress(stations, ground, settings, &mut |_, _| {})
}

/// [`drape`], calling `progress(done, total)` every 256 stations.
pub fn drape_with_progress(
    stations: &[(f64, f64, f64)],
    ground: &[(f64, f64, f64)],
    settings: DrapeSettings,
    progress: &mut dyn FnMut(usize, usize),
) -> Vec<Station> {
    let total = stations.len();
    let pts: Vec<[f64; 2]> = ground.iter().map(|g| [g.0, g.1]).collect();
    let tree = (!pts.is_empty()).then(|| ImmutableKdTree::new_from_slice(&pts).expect("points"));
    let mut out: Vec<Station> = stations
        .iter()
        .enumerate()
        .map(|(k_st, &(s, x, y))| {
            if k_st % 256 == 0 {
                progress(k_st, total);
            }
            let mut st = Station {
                s_m: s,
                x,
                y,
                z_m: f64::NAN,
                z_std_m: f64::NAN,
                n_points: 0,
                filled: true,
            };
            let Some(tree) = &tree else { return st };
            for k in 0..3 {
                let r = settings.radius_m * f64::from(1 << k);
                let near = tree
                    .query(&[x, y])
                    .within::<SquaredEuclidean<f64>>(r * r)
                    .unsorted()
                    .execute();
                if near.len() < settings.min_points {
                    continue;
                }
                let local: Vec<(f64, f64, f64)> = near
                    .iter()
                    .map(|n| {
                        let g = ground[n.item as usize];
                        (g.0 - x, g.1 - y, g.2)
                    })
                    .collect();
                if let Some((z, se, n)) = robust_plane(&local, settings.min_points) {
                    st.z_m = z;
                    st.z_std_m = se;
                    st.n_points = n;
                    st.filled = false;
                }
                break;
            }
            st
        })
        .collect();
    fill_gaps(&mut out);
    out
}

/// Least-squares plane through (dx, dy, z) with two rounds of 3σ rejection;
/// returns (intercept, its standard error, points kept).
fn robust_plane(p: &[(f64, f64, f64)], min_points: usize) -> Option<(f64, f64, usize)> {
    let mut keep: Vec<bool> = vec![true; p.len()];
    let mut result = None;
    for _round in 0..3 {
        let mut ata = Matrix3::<f64>::zeros();
        let mut atb = Vector3::<f64>::zeros();
        let mut n = 0;
        for (q, &k) in p.iter().zip(&keep) {
            if k {
                let a = Vector3::new(1.0, q.0, q.1);
                ata += a * a.transpose();
                atb += a * q.2;
                n += 1;
            }
        }
        if n < min_points.max(3) {
            return result;
        }
        let inv = ata.try_inverse()?;
        let coef = inv * atb;
        let res: Vec<f64> = p
            .iter()
            .map(|q| q.2 - (coef[0] + coef[1] * q.0 + coef[2] * q.1))
            .collect();
        let mut abs: Vec<f64> = res
            .iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(r, _)| r.abs())
            .collect();
        abs.sort_by(f64::total_cmp);
        let sigma = (1.4826 * abs[abs.len() / 2]).max(1e-6);
        let ss: f64 = res
            .iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(r, _)| r * r)
            .sum();
        let s2 = ss / (n as f64 - 3.0).max(1.0);
        result = Some((coef[0], (s2 * inv[(0, 0)]).max(0.0).sqrt(), n));
        let next: Vec<bool> = res.iter().map(|r| r.abs() <= 3.0 * sigma).collect();
        if next == keep {
            break;
        }
        keep = next;
    }
    result
}

/// Linear interpolation along s over stations without a fit; the ends take
/// the nearest fitted value.
fn fill_gaps(st: &mut [Station]) {
    let known: Vec<usize> = (0..st.len()).filter(|&i| !st[i].filled).collect();
    if known.is_empty() {
        return;
    }
    for i in 0..st.len() {
        if !st[i].filled {
            continue;
        }
        let after = known.partition_point(|&k| k < i);
        let z = match (after.checked_sub(1).map(|a| known[a]), known.get(after)) {
            (Some(a), Some(&b)) => {
                let t = (st[i].s_m - st[a].s_m) / (st[b].s_m - st[a].s_m);
                st[a].z_m + t * (st[b].z_m - st[a].z_m)
            }
            (Some(a), None) => st[a].z_m,
            (None, Some(&b)) => st[b].z_m,
            (None, None) => f64::NAN,
        };
        st[i].z_m = z;
    }
}

/// The chainage ranges of runs of filled stations: (from, to) in metres.
pub fn uncovered_ranges(st: &[Station]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    for (i, s) in st.iter().enumerate() {
        match (s.filled, start) {
            (true, None) => start = Some(s.s_m),
            (false, Some(a)) => {
                out.push((a, st[i - 1].s_m));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(a), Some(last)) = (start, st.last()) {
        out.push((a, last.s_m));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn corridor_contains_points_near_the_line() {
        let line = Centerline::new(
            vec![(0.0, 0.0), (100.0, 0.0), (100.0, 100.0)],
            Path::new("t"),
        )
        .unwrap();
        let c = Corridor::new(&line, 10.0);
        assert!(c.contains(50.0, 9.9));
        assert!(!c.contains(50.0, 10.1));
        assert!(c.contains(109.9, 50.0));
        assert!(!c.contains(111.0, 50.0));
        assert!(c.contains(107.0, -7.0)); // near the corner, within 10 m of (100, 0)
        assert!(!c.contains(108.0, -8.0));
        assert!(!c.contains(-500.0, 0.0));
    }

    #[test]
    fn plane_fit_recovers_a_tilted_plane_and_rejects_outliers() {
        let mut p = Vec::new();
        for i in -5..=5 {
            for j in -5..=5 {
                let (x, y) = (i as f64 * 0.5, j as f64 * 0.5);
                p.push((x, y, 100.0 + 0.05 * x - 0.02 * y));
            }
        }
        p.push((0.1, 0.1, 140.0)); // a tree top
        let (z, se, n) = robust_plane(&p, 6).unwrap();
        assert!((z - 100.0).abs() < 1e-9, "{z}");
        assert!(se < 1e-6);
        assert_eq!(n, 121);
    }

    #[test]
    fn gaps_are_filled_and_reported() {
        let mut st: Vec<Station> = (0..5)
            .map(|i| Station {
                s_m: i as f64 * 10.0,
                x: 0.0,
                y: 0.0,
                z_m: i as f64,
                z_std_m: 0.0,
                n_points: 10,
                filled: false,
            })
            .collect();
        st[1].filled = true;
        st[2].filled = true;
        st[1].z_m = f64::NAN;
        fill_gaps(&mut st);
        assert!((st[1].z_m - 1.0).abs() < 1e-12 && (st[2].z_m - 2.0).abs() < 1e-12);
        assert_eq!(uncovered_ranges(&st), vec![(10.0, 20.0)]);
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
