//! The lower-envelope refinement of a ground mask: robust interpolation
//! with asymmetric weights (Kraus & Pfeifer 1998), seeded by SMRF.
//!
//! Why: SMRF's elevation threshold (0.5 m + 1.25 × slope, Pingel et al.
//! 2013) is measured from a surface of 2 m cell minima interpolated between
//! cell centres, and it keeps understory and low vegetation 0.1–1 m above the
//! ground; on the real forest and relief files that is three to six times the
//! points of their ground class, all above it, and the drape on them comes
//! out 0.2–0.3 m high (docs/SURVEY.md). Here each cell gets a plane fitted to
//! the candidate points around it by iteratively reweighted least squares,
//! each point weighted by its residual v (m) above the plane:
//! w = 1 for v ≤ 0, w = 1 / (1 + (v / band)⁴) above, so the plane sinks to
//! the lower envelope of the candidates while the ground's own noise (σ well
//! under the band) keeps almost full weight; a point is ground when its last
//! residual is at most `band_m`.

use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};

/// Weighted moments of a cell's points, in coordinates relative to the
/// cell's centre (so that neighbours' sums shift exactly, without the
/// cancellation of absolute coordinates).
#[derive(Debug, Clone, Copy, Default)]
struct Moments {
    n: usize,
    w: f64,
    x: f64,
    y: f64,
    z: f64,
    xx: f64,
    xy: f64,
    yy: f64,
    xz: f64,
    yz: f64,
}

impl Moments {
    fn add(&mut self, w: f64, x: f64, y: f64, z: f64) {
        self.n += 1;
        self.w += w;
        self.x += w * x;
        self.y += w * y;
        self.z += w * z;
        self.xx += w * x * x;
        self.xy += w * x * y;
        self.yy += w * y * y;
        self.xz += w * x * z;
        self.yz += w * y * z;
    }

    /// Adds `o`'s moments taken about a centre offset by (ox, oy) from this
    /// one: Σw(x+o) = Σwx + oΣw, Σw(x+o)² = Σwx² + 2oΣwx + o²Σw, …
    fn add_shifted(&mut self, o: &Moments, ox: f64, oy: f64) {
        self.n += o.n;
        self.w += o.w;
        self.x += o.x + ox * o.w;
        self.y += o.y + oy * o.w;
        self.z += o.z;
        self.xx += o.xx + 2.0 * ox * o.x + ox * ox * o.w;
        self.yy += o.yy + 2.0 * oy * o.y + oy * oy * o.w;
        self.xy += o.xy + ox * o.y + oy * o.x + ox * oy * o.w;
        self.xz += o.xz + ox * o.z;
        self.yz += o.yz + oy * o.z;
    }

    /// The weighted least-squares plane z = a + b x + c y about the centre,
    /// or the weighted mean (level) where the points do not fix a slope.
    fn plane(&self) -> Option<[f64; 3]> {
        if !(self.w > 0.0) {
            return None;
        }
        // A ridge of a micro-square-metre per unit weight keeps collinear or
        // stacked points solvable (their slope then tends to 0) and moves a
        // real plane by nothing measurable.
        let ridge = 1e-6 * self.w;
        let m = Matrix3::new(
            self.w,
            self.x,
            self.y,
            self.x,
            self.xx + ridge,
            self.xy,
            self.y,
            self.xy,
            self.yy + ridge,
        );
        let rhs = Vector3::new(self.z, self.xz, self.yz);
        let level = [self.z / self.w, 0.0, 0.0];
        if self.n < 3 {
            return Some(level);
        }
        match m.cholesky() {
            Some(c) => {
                let s = c.solve(&rhs);
                let ok = s.iter().all(|v| v.is_finite());
                Some(if ok { [s[0], s[1], s[2]] } else { level })
            }
            None => Some(level),
        }
    }
}

/// Settings of [`envelope_refine`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvelopeSettings {
    /// Cell of the planes (m): each cell's plane is fitted to the candidates
    /// of the cell, or of the 3 × 3 or 5 × 5 cells around it while fewer
    /// than `min_points`.
    pub cell_m: f64,
    /// The band (m) above the plane: the weight's half point and the
    /// largest residual of a ground point.
    pub band_m: f64,
    /// Reweighting rounds.
    pub iterations: usize,
    /// Fewest candidates a plane is fitted to before its neighbourhood grows.
    pub min_points: usize,
}

/// Cell key of (x, y) on a grid of `cell_m` anchored at (ox, oy).
fn key_of(x: f64, y: f64, ox: f64, oy: f64, cell_m: f64) -> (i64, i64) {
    (
        ((x - ox) / cell_m).floor() as i64,
        ((y - oy) / cell_m).floor() as i64,
    )
}

/// The weight of a residual v (m) above the plane: 1 at and below it,
/// falling as 1 / (1 + (v / band)⁴) above (a quarter at 1.3 band, 6 % at 2 band).
fn weight(v: f64, band_m: f64) -> f64 {
    if v <= 0.0 {
        1.0
    } else {
        1.0 / (1.0 + (v / band_m).powi(4))
    }
}

/// The ground mask `mask` narrowed to the lower envelope of its points:
/// a point stays ground when at most `band_m` above its cell's robust
/// plane (see the module doc). Points outside `mask` never become ground;
/// non-finite points are dropped.
pub fn envelope_refine(
    points: &[(f64, f64, f64)],
    mask: &[bool],
    s: &EnvelopeSettings,
) -> Vec<bool> {
    let cand: Vec<usize> = (0..points.len())
        .filter(|&i| mask[i])
        .filter(|&i| points[i].0.is_finite() && points[i].1.is_finite() && points[i].2.is_finite())
        .collect();
    let mut out = vec![false; points.len()];
    if cand.is_empty() || !(s.cell_m > 0.0) || !(s.band_m > 0.0) {
        return out;
    }
    let ox = cand
        .iter()
        .map(|&i| points[i].0)
        .fold(f64::INFINITY, f64::min);
    let oy = cand
        .iter()
        .map(|&i| points[i].1)
        .fold(f64::INFINITY, f64::min);
    let key = |i: usize| key_of(points[i].0, points[i].1, ox, oy, s.cell_m);
    let keys: Vec<(i64, i64)> = cand.iter().map(|&i| key(i)).collect();
    // Offsets from each point's cell centre, and its elevation.
    let local: Vec<(f64, f64, f64)> = cand
        .iter()
        .zip(&keys)
        .map(|(&i, &(a, b))| {
            let cx = ox + (a as f64 + 0.5) * s.cell_m;
            let cy = oy + (b as f64 + 0.5) * s.cell_m;
            (points[i].0 - cx, points[i].1 - cy, points[i].2)
        })
        .collect();
    let mut w = vec![1.0; cand.len()];
    let mut resid = vec![0.0; cand.len()];
    for _round in 0..s.iterations.max(1) {
        let planes = cell_planes(&keys, &local, &w, s);
        for k in 0..cand.len() {
            let (x, y, z) = local[k];
            resid[k] = planes
                .get(&keys[k])
                .map_or(0.0, |p| z - (p[0] + p[1] * x + p[2] * y));
            w[k] = weight(resid[k], s.band_m);
        }
    }
    for (k, &i) in cand.iter().enumerate() {
        out[i] = resid[k] <= s.band_m;
    }
    out
}

/// Each occupied cell's weighted plane (about its centre): from its own
/// candidates, or those of the rings around it while fewer than
/// `min_points` (up to two rings).
fn cell_planes(
    keys: &[(i64, i64)],
    local: &[(f64, f64, f64)],
    w: &[f64],
    s: &EnvelopeSettings,
) -> HashMap<(i64, i64), [f64; 3]> {
    let mut cells: HashMap<(i64, i64), Moments> = HashMap::new();
    for (k, &(x, y, z)) in local.iter().enumerate() {
        cells.entry(keys[k]).or_default().add(w[k], x, y, z);
    }
    cells
        .iter()
        .filter_map(|(&(a, b), own)| {
            let mut sum = *own;
            for ring in 1..=2i64 {
                if sum.n >= s.min_points {
                    break;
                }
                for da in -ring..=ring {
                    for db in -ring..=ring {
                        if da.abs().max(db.abs()) != ring {
                            continue;
                        }
                        if let Some(o) = cells.get(&(a + da, b + db)) {
                            let (fx, fy) = (da as f64 * s.cell_m, db as f64 * s.cell_m);
                            sum.add_shifted(o, fx, fy);
                        }
                    }
                }
            }
            sum.plane().map(|p| ((a, b), p))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> EnvelopeSettings {
        EnvelopeSettings {
            cell_m: 2.0,
            band_m: 0.15,
            iterations: 6,
            min_points: 8,
        }
    }

    #[test]
    fn shifted_moments_equal_moments_about_the_new_centre() {
        let pts = [(0.3, -0.7, 2.0), (-0.9, 0.4, 1.0), (0.5, 0.5, -3.0)];
        let (ox, oy) = (2.0, -4.0);
        let mut direct = Moments::default();
        let mut own = Moments::default();
        for &(x, y, z) in &pts {
            own.add(0.5, x, y, z);
            direct.add(0.5, x + ox, y + oy, z);
        }
        let mut shifted = Moments::default();
        shifted.add_shifted(&own, ox, oy);
        for (a, b) in [
            (shifted.x, direct.x),
            (shifted.xx, direct.xx),
            (shifted.xy, direct.xy),
            (shifted.yy, direct.yy),
            (shifted.xz, direct.xz),
            (shifted.yz, direct.yz),
        ] {
            assert!((a - b).abs() < 1e-12, "{a} {b}");
        }
    }

    /// A tilted plane with noise σ = 3 cm and, on half of it, understory
    /// 0.3–1 m above: the ground stays, the understory goes.
    #[test]
    fn understory_above_a_slope_is_dropped_and_the_ground_kept() {
        let f = |x: f64, y: f64| 50.0 + 0.3 * x - 0.1 * y;
        let mut pts = Vec::new();
        let mut is_ground = Vec::new();
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..6000 {
            let (x, y) = (40.0 * next(), 40.0 * next());
            let noise = 0.03 * (next() + next() + next() - 1.5) * 2.0;
            pts.push((x, y, f(x, y) + noise));
            is_ground.push(true);
            if x > 20.0 {
                pts.push((x, y, f(x, y) + 0.3 + 0.7 * next()));
                is_ground.push(false);
            }
        }
        let out = envelope_refine(&pts, &vec![true; pts.len()], &settings());
        let kept = |g: bool| {
            (0..pts.len())
                .filter(|&i| is_ground[i] == g && out[i])
                .count()
        };
        let total = |g: bool| is_ground.iter().filter(|&&k| k == g).count();
        assert!(
            kept(true) as f64 > 0.98 * total(true) as f64,
            "{}",
            kept(true)
        );
        assert!(
            kept(false) as f64 <= 0.01 * total(false) as f64,
            "{}",
            kept(false)
        );
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        let s = settings();
        assert!(envelope_refine(&[], &[], &s).is_empty());
        assert_eq!(envelope_refine(&[(1.0, 2.0, 3.0)], &[true], &s), vec![true]);
        let same = vec![(1.0, 1.0, 5.0); 20];
        assert!(envelope_refine(&same, &[true; 20], &s).iter().all(|&g| g));
        let nan = [(f64::NAN, 0.0, 1.0), (0.0, 0.0, f64::NAN), (0.5, 0.5, 1.0)];
        assert_eq!(
            envelope_refine(&nan, &[true; 3], &s),
            vec![false, false, true]
        );
        // Outside the mask never becomes ground.
        assert_eq!(
            envelope_refine(&[(0.0, 0.0, 0.0)], &[false], &s),
            vec![false]
        );
    }
}
