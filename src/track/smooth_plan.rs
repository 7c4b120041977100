//! A plan whose curvature varies all along: the axis as a smoothing spline
//! of the centerline, chained as clothoids (`sections.plan = "smooth"`).
//!
//! Lines and arcs hold one curvature per element, so on an old mountain
//! road, whose curvature varies through every bend, a chain of them holds
//! one speed through a whole bend and misses the braking to the apex and
//! the acceleration out (issue 20: −16 % of e_c from the exact axis). Here
//! the axis is instead the curve f(t) = (x, y) that minimizes
//!
//!   Σᵢ |pᵢ − f(tᵢ)|² + λ ∫ |f'''(t)|² dt,
//!
//! over the points pᵢ at their cumulative chord length tᵢ: a penalty on
//! the change of curvature (for |f'| = 1, f''' is κ' across and −κ² along),
//! so an arc costs nothing and the smoothing pulls toward clothoids, never
//! toward a line. f is discretized on a grid every `step_m` (linear between
//! nodes; third differences for f'''), a band system of half width 3; λ is
//! chosen by generalized cross-validation, GCV(λ) = (RSS/n)/(1 − tr H/n)²,
//! GCV_GAMMA below; the hat matrix's trace from the band of the inverse (exact, no sampling).
//! The grid nodes are then chained as clothoids ([`chain_through`]).

use super::band::BandMatrix;
use crate::alignment::through::chain_through;
use crate::alignment::{PlanElement, StartPose};
use crate::error::{Error, Result};

/// Grid spacing of the smoothed axis (m). The clothoid chain through the
/// grid nodes ([`chain_through`]) reads each node's curvature from the
/// chords either side, a filter some 1.5 steps wide: on CS-340's hairpins
/// (curvature peaks a few metres wide) a 1 m grid flattened the peaks by
/// ~4 %, and the exact axis's table came out 0.96 % fast (0.5 m: 0.42 %;
/// 0.25 m: 0.26 %, within issue 20's 0.3 %).
pub const GRID_STEP_M: f64 = 0.25;
/// λ is searched over this many decades either side of the data spacing's
/// natural scale, in quarter decades.
const LAMBDA_DECADES: (i32, i32) = (-6, 8);

/// Below this many points GCV inflates the degrees of freedom,
/// (1 − γ tr H / n)² with γ = [`GCV_GAMMA_SMALL_N`]: plain GCV (γ = 1)
/// interpolates a few noisy points (on 19 points at σ 0.3 m its minimum lay
/// at RSS → 0); γ = 1.4 is the usual remedy (Kim & Gu 2004). On many points
/// plain GCV is kept: on the real mountain road of tests/data/real_road it
/// keeps the hairpins' curvature better (e_c −5.9 % against −8.7 % from the
/// digitized centerline, −0.8 % against −1.8 % from the exact axis).
const GCV_SMALL_N: usize = 100;
/// γ for fewer than [`GCV_SMALL_N`] points.
const GCV_GAMMA_SMALL_N: f64 = 1.4;

/// The smoothed axis.
#[derive(Debug, Clone)]
pub struct SmoothPlan {
    /// Where the chain starts (the smoothed first point).
    pub start: StartPose,
    /// One clothoid per grid step.
    pub plan: Vec<PlanElement>,
    /// The grid nodes the chain passes through (the smoothed axis).
    pub nodes: Vec<[f64; 2]>,
    /// Each node's chainage along the chain (m).
    pub node_chainage_m: Vec<f64>,
    /// The points' lateral scatter about the axis, √(RSS / (n − tr H)) (m):
    /// the noise the fit found in them.
    pub sigma_m: f64,
    /// Effective degrees of freedom per coordinate (tr H).
    pub effective_dof: f64,
    /// The λ GCV chose (m³, on ∫|f'''|² dt).
    pub lambda: f64,
    /// How many points were fitted (consecutive duplicates dropped).
    pub points: usize,
}

/// Smooths `points` (in road order, a projected frame in metres) into a
/// clothoid chain; needs four distinct points.
pub fn smooth_plan(points: &[(f64, f64)], step_m: f64) -> Result<SmoothPlan> {
    let bad = |message: String| Error::Argument {
        what: "track::smooth_plan",
        message,
    };
    if !(step_m.is_finite() && step_m > 0.0) {
        return Err(bad(format!("the grid step must be > 0 m, got {step_m}")));
    }
    if points.iter().any(|p| !(p.0.is_finite() && p.1.is_finite())) {
        return Err(bad("a point is not finite".into()));
    }
    let pts = dedupe(points);
    if pts.len() < 4 {
        return Err(bad(format!("needs 4 distinct points, got {}", pts.len())));
    }
    let t = chord_lengths(&pts);
    let total = *t.last().expect("points");
    let cells = ((total / step_m).ceil() as usize).max(4);
    let h = total / cells as f64;
    let design = Design::new(&pts, &t, h, cells + 1);
    let spacing = total / (pts.len() - 1) as f64;
    // λ's natural scale: the smoothing kernel's width ~ (λ)^(1/5) ~ spacing.
    let scale = spacing.powi(5);
    let mut best: Option<Trial> = None;
    for q in 4 * LAMBDA_DECADES.0..=4 * LAMBDA_DECADES.1 {
        let lambda = scale * 10f64.powf(f64::from(q) / 4.0);
        if let Some(trial) = design.trial(lambda)
            && best.as_ref().is_none_or(|b| trial.gcv < b.gcv)
        {
            best = Some(trial);
        }
    }
    let best = best.ok_or_else(|| bad("no smoothing weight gave a solvable system".into()))?;
    let nodes: Vec<[f64; 2]> = best
        .fx
        .iter()
        .zip(&best.fy)
        .map(|(x, y)| [*x, *y])
        .collect();
    let (start, plan) = chain_through(&nodes);
    let mut node_chainage_m: Vec<f64> = plan.iter().map(|e| e.s_ini_m).collect();
    node_chainage_m.push(plan.last().map_or(0.0, PlanElement::s_final_m));
    let n = pts.len() as f64;
    Ok(SmoothPlan {
        start,
        plan,
        nodes,
        node_chainage_m,
        sigma_m: (best.rss / (n - best.trace).max(1.0)).sqrt(),
        effective_dof: best.trace,
        lambda: best.lambda,
        points: pts.len(),
    })
}

impl SmoothPlan {
    /// The chainage on the axis of each of `stations` (in road order): the
    /// foot of the perpendicular on the node polyline, searched forward
    /// from the previous station's foot so that a bend passing near
    /// another leg of the road never captures a station.
    pub fn chainages_of(&self, stations: &[(f64, f64)]) -> Vec<f64> {
        let segs = self.nodes.len() - 1;
        let mut k = 0usize;
        let mut out = Vec::with_capacity(stations.len());
        for (i, &q) in stations.iter().enumerate() {
            // The first station anywhere near the start; later ones within a
            // window ahead (and a little behind) of the previous foot.
            let (lo, hi) = if i == 0 {
                (0, segs.min(64))
            } else {
                (k.saturating_sub(8), segs.min(k + 64))
            };
            let mut best = (f64::INFINITY, k, 0.0);
            for j in lo..hi {
                let (d2, u) = foot(self.nodes[j], self.nodes[j + 1], q);
                if d2 < best.0 {
                    best = (d2, j, u);
                }
            }
            k = best.1;
            let (a, b) = (self.node_chainage_m[k], self.node_chainage_m[k + 1]);
            out.push(a + best.2 * (b - a));
        }
        out
    }
}

/// Squared distance from `q` to the segment a–b and the foot's fraction
/// along it (clamped to the segment).
fn foot(a: [f64; 2], b: [f64; 2], q: (f64, f64)) -> (f64, f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let u = if len2 > 0.0 {
        (((q.0 - a[0]) * dx + (q.1 - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (fx, fy) = (a[0] + u * dx - q.0, a[1] + u * dy - q.1);
    (fx * fx + fy * fy, u)
}

fn dedupe(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(points.len());
    for &p in points {
        if out
            .last()
            .is_none_or(|q| (p.0 - q.0).hypot(p.1 - q.1) > 1e-3)
        {
            out.push(p);
        }
    }
    out
}

fn chord_lengths(pts: &[(f64, f64)]) -> Vec<f64> {
    let mut t = Vec::with_capacity(pts.len());
    let mut acc = 0.0;
    t.push(0.0);
    for w in pts.windows(2) {
        acc += (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        t.push(acc);
    }
    t
}

/// The least-squares system's parts that do not depend on λ.
struct Design {
    /// Per point: the grid node left of it and its weight toward the right one.
    at: Vec<(usize, f64)>,
    x: Vec<f64>,
    y: Vec<f64>,
    /// Bᵀ B (half width 1), Bᵀx, Bᵀy.
    normal: BandMatrix,
    btx: Vec<f64>,
    bty: Vec<f64>,
    /// The third-difference penalty as ∫|f'''|² dt (half width 3).
    penalty: BandMatrix,
}

/// One λ's solution.
struct Trial {
    lambda: f64,
    fx: Vec<f64>,
    fy: Vec<f64>,
    rss: f64,
    trace: f64,
    gcv: f64,
}

impl Design {
    fn new(pts: &[(f64, f64)], t: &[f64], h: f64, nodes: usize) -> Self {
        let mut normal = BandMatrix::zeros(nodes, 3);
        let (mut btx, mut bty) = (vec![0.0; nodes], vec![0.0; nodes]);
        let mut at = Vec::with_capacity(pts.len());
        for (p, &ti) in pts.iter().zip(t) {
            let j = ((ti / h).floor() as usize).min(nodes - 2);
            let w = (ti / h - j as f64).clamp(0.0, 1.0);
            normal.add(j, j, (1.0 - w) * (1.0 - w));
            normal.add(j, j + 1, (1.0 - w) * w);
            normal.add(j + 1, j + 1, w * w);
            btx[j] += (1.0 - w) * p.0;
            btx[j + 1] += w * p.0;
            bty[j] += (1.0 - w) * p.1;
            bty[j + 1] += w * p.1;
            at.push((j, w));
        }
        // f''' ≈ Δ³f / h³ over each window of four nodes, times h for the
        // integral: (Δ³f)² / h⁵.
        let mut penalty = BandMatrix::zeros(nodes, 3);
        let c = [-1.0, 3.0, -3.0, 1.0];
        let w = h.powi(-5);
        for j in 0..nodes - 3 {
            for a in 0..4 {
                for b in a..4 {
                    penalty.add(j + a, j + b, w * c[a] * c[b]);
                }
            }
        }
        Design {
            at,
            x: pts.iter().map(|p| p.0).collect(),
            y: pts.iter().map(|p| p.1).collect(),
            normal,
            btx,
            bty,
            penalty,
        }
    }

    fn trial(&self, lambda: f64) -> Option<Trial> {
        let n = self.btx.len();
        let mut a = BandMatrix::zeros(n, 3);
        for i in 0..n {
            for j in i..n.min(i + 4) {
                a.add(
                    i,
                    j,
                    self.normal.get(i, j) + lambda * self.penalty.get(i, j),
                );
            }
        }
        let l = a.factor()?;
        let (fx, fy) = (l.solve(&self.btx), l.solve(&self.bty));
        let rss: f64 = self
            .at
            .iter()
            .zip(self.x.iter().zip(&self.y))
            .map(|(&(j, w), (x, y))| {
                let ex = x - ((1.0 - w) * fx[j] + w * fx[j + 1]);
                let ey = y - ((1.0 - w) * fy[j] + w * fy[j + 1]);
                ex * ex + ey * ey
            })
            .sum();
        // tr H = tr(B A⁻¹ Bᵀ) = tr(A⁻¹ BᵀB), BᵀB of half width 1.
        let z = l.inverse_band();
        let trace: f64 = (0..n)
            .map(|i| {
                let diag = z[i * 4] * self.normal.get(i, i);
                let off = if i + 1 < n {
                    2.0 * z[i * 4 + 1] * self.normal.get(i, i + 1)
                } else {
                    0.0
                };
                diag + off
            })
            .sum();
        let m = self.x.len() as f64;
        let gamma = if self.x.len() < GCV_SMALL_N {
            GCV_GAMMA_SMALL_N
        } else {
            1.0
        };
        let free = 1.0 - gamma * trace / m;
        if !(free > 0.0 && rss.is_finite()) {
            return None;
        }
        Some(Trial {
            lambda,
            fx,
            fy,
            rss,
            trace,
            gcv: (rss / (2.0 * m)) / (free * free),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn gauss(rng: &mut ChaCha8Rng) -> f64 {
        use rand::RngExt;
        let u1 = rng.random::<f64>().max(f64::MIN_POSITIVE);
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * rng.random::<f64>()).cos()
    }

    /// A circle of radius `r` sampled every `ds` m over `turn` rad, with
    /// lateral noise σ.
    fn circle(r: f64, ds: f64, turn: f64, sigma: f64, seed: u64) -> Vec<(f64, f64)> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = (r * turn / ds).round() as usize;
        (0..=n)
            .map(|i| {
                let a = i as f64 * ds / r;
                let rr = r + sigma * gauss(&mut rng);
                (rr * a.sin(), r - rr * a.cos())
            })
            .collect()
    }

    #[test]
    fn exact_samples_of_an_arc_give_its_curvature() {
        let r = 25.0;
        let sp = smooth_plan(&circle(r, 2.0, 3.0, 0.0, 1), GRID_STEP_M).unwrap();
        // Away from the ends (free boundary), curvature within 0.5 %.
        let len = sp.node_chainage_m.last().copied().unwrap();
        for e in sp
            .plan
            .iter()
            .filter(|e| e.s_ini_m > 6.0 && e.s_final_m() < len - 6.0)
        {
            assert!((e.curvature_ini_per_m * r - 1.0).abs() < 5e-3, "{e:?}");
        }
        assert!((len - 76.0).abs() < 0.05, "{len}");
        assert!(sp.sigma_m < 1e-3, "{}", sp.sigma_m);
    }

    #[test]
    fn noisy_vertices_of_an_arc_give_its_curvature_and_noise() {
        // σ 0.3 m every 8 m on R = 60 m over 2.5 rad (150 m, 19 points ×
        // 4 seeds): the mean curvature over the middle within 3 %, the
        // noise found within 35 % of 0.3 m.
        let r = 60.0;
        for seed in 1..=4 {
            let pts = circle(r, 8.0, 2.5, 0.3, seed);
            let sp = smooth_plan(&pts, GRID_STEP_M).unwrap();
            let mid: Vec<&PlanElement> = sp
                .plan
                .iter()
                .filter(|e| e.s_ini_m > 30.0 && e.s_final_m() < 120.0)
                .collect();
            let k = mid.iter().map(|e| e.curvature_ini_per_m).sum::<f64>() / mid.len() as f64;
            assert!((k * r - 1.0).abs() < 0.03, "seed {seed}: κR {}", k * r);
            assert!(
                (sp.sigma_m / 0.3 - 1.0).abs() < 0.35,
                "seed {seed}: σ {}",
                sp.sigma_m
            );
        }
    }

    #[test]
    fn many_noisy_points_give_the_curvature_and_noise() {
        // σ 0.3 m every 4 m on R = 150 m over 3 rad (113 points, plain
        // GCV): mean curvature over the middle within 2 %, σ within 20 %.
        let r = 150.0;
        for seed in 1..=4 {
            let sp = smooth_plan(&circle(r, 4.0, 3.0, 0.3, seed), GRID_STEP_M).unwrap();
            let mid: Vec<&PlanElement> = sp
                .plan
                .iter()
                .filter(|e| e.s_ini_m > 50.0 && e.s_final_m() < 400.0)
                .collect();
            let k = mid.iter().map(|e| e.curvature_ini_per_m).sum::<f64>() / mid.len() as f64;
            assert!((k * r - 1.0).abs() < 0.02, "seed {seed}: κR {}", k * r);
            assert!(
                (sp.sigma_m / 0.3 - 1.0).abs() < 0.2,
                "seed {seed}: σ {}",
                sp.sigma_m
            );
        }
    }

    #[test]
    fn stations_project_in_order_and_bad_input_is_an_error() {
        let pts = circle(30.0, 2.0, 2.0, 0.0, 1);
        let sp = smooth_plan(&pts, GRID_STEP_M).unwrap();
        let s = sp.chainages_of(&pts);
        assert!(s.windows(2).all(|w| w[1] > w[0]));
        assert!(
            s[0].abs() < 0.01 && (s[s.len() - 1] - 60.0).abs() < 0.05,
            "{} {}",
            s[0],
            s[s.len() - 1]
        );
        assert!(smooth_plan(&pts[..3], 1.0).is_err());
        assert!(smooth_plan(&[(0.0, 0.0); 10], 1.0).is_err());
        assert!(smooth_plan(&[(0.0, f64::NAN), (1.0, 0.0), (2.0, 0.0), (3.0, 1.0)], 1.0).is_err());
        assert!(smooth_plan(&pts, 0.0).is_err());
    }
}
