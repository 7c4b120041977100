//! The fine fit: both carriageway edges as linear splines of chainage
//! (knots every `road.knot_spacing_m`), fitted by Gauss–Newton to every
//! point near them at once, with a second-difference penalty, fused with the
//! digitized vertices by their noise.
//!
//! Each point near an edge is a residual of the cross-section model around
//! the candidate edge e(s): its normalized intensity against a soft step
//! from the carriageway's mean to the sides' (logistic of width τ, tightened
//! over the iterations), a bright return against the edge line's position,
//! and each slab's platform breakline (a hinge fit of its z profile) against
//! the edge plus the shoulder. The information matrix of the last step gives
//! the axis's lateral standard deviation.

use super::Cues;
use super::Settings;
use super::coarse::SlabFit;
use super::slabs::Obs;
use crate::track::band::BandMatrix;

/// Logistic widths of the intensity step, one per Gauss–Newton iteration (m).
const TAUS_M: [f64; 7] = [0.5, 0.35, 0.25, 0.18, 0.15, 0.12, 0.12];
/// Lateral reach of the intensity and paint residuals around an edge (m).
const REACH_M: f64 = 2.0;
/// σ of a painted-line hit about the line's centre: a 0.15 m line's
/// uniform spread (0.15/√12) and the laser footprint (m).
const PAINT_SD_M: f64 = 0.06;
/// Half-bandwidth of the interleaved (left, right) normal equations.
const BAND: usize = 5;
/// A return this many pooled σ above the sides' mean is paint, however it
/// compares with the bright threshold (see `is_paint`).
const PAINT_ABOVE_SIDES_SD: f64 = 3.0;

/// The fitted edges at the knots.
pub(super) struct EdgeFit {
    /// Knot spacing (m); knot k sits at k·h.
    pub h_m: f64,
    /// Left edge offset from the reference at each knot (m).
    pub left_m: Vec<f64>,
    /// Right edge offset (m, negative to the right).
    pub right_m: Vec<f64>,
    /// Lateral standard deviation of the axis at each knot (m).
    pub axis_sd_m: Vec<f64>,
    /// The cues that contributed in each slab.
    pub slab_cues: Vec<Cues>,
}

/// Hat-function weights of chainage `s`: (knot, weight) twice.
fn hat(s: f64, h: f64, n_knots: usize) -> [(usize, f64); 2] {
    let u = (s / h).clamp(0.0, (n_knots - 1) as f64);
    let k = (u.floor() as usize).min(n_knots - 2);
    let f = u - k as f64;
    [(k, 1.0 - f), (k + 1, f)]
}

/// The normal equations being accumulated.
struct Normal {
    h: BandMatrix,
    g: Vec<f64>,
}

impl Normal {
    /// One residual r ≈ Σ j_i δ_i with weight w.
    fn add(&mut self, j: &[(usize, f64)], r: f64, w: f64) {
        for &(a, ja) in j {
            self.g[a] += w * ja * r;
            for &(b, jb) in j {
                if b <= a {
                    self.h.add(a, b, w * ja * jb);
                }
            }
        }
    }
}

/// The fitted edges.
pub(super) fn fit(
    obs: &[Obs],
    slabs: &[std::ops::Range<usize>],
    coarse: &[SlabFit],
    vertices: &[(f64, f64)],
    vertex_noise_m: f64,
    length_m: f64,
    settings: &Settings,
) -> EdgeFit {
    let h_m = settings.knot_spacing_m;
    let n_knots = ((length_m / h_m).ceil() as usize + 1).max(2);
    let slab_m = settings.slab_length_m;
    let coarse_at = |s: f64| {
        let u = (s / slab_m - 0.5).clamp(0.0, (coarse.len() - 1) as f64);
        let k = (u.floor() as usize).min(coarse.len().saturating_sub(2));
        let f = if coarse.len() > 1 { u - k as f64 } else { 0.0 };
        let (a, b) = (coarse[k], coarse[(k + 1).min(coarse.len() - 1)]);
        (a.c_m + f * (b.c_m - a.c_m), a.w_m + f * (b.w_m - a.w_m))
    };
    let mut x = vec![0.0; 2 * n_knots];
    for k in 0..n_knots {
        let (c, w) = coarse_at(k as f64 * h_m);
        x[2 * k] = c + 0.5 * w;
        x[2 * k + 1] = c - 0.5 * w;
    }
    let mut widths: Vec<f64> = coarse.iter().filter(|c| c.seen).map(|c| c.w_m).collect();
    widths.push(0.5 * (settings.min_width_m + settings.max_width_m));
    let w0 = crate::stats::median(widths);
    let mut cues = vec![Cues::default(); slabs.len()];
    let mut geometry = Vec::new();
    let mut factor = None;
    for (it, &tau) in TAUS_M.iter().enumerate() {
        let edge = |x: &[f64], s: f64, side: usize| {
            hat(s, h_m, n_knots)
                .iter()
                .map(|&(k, w)| w * x[2 * k + side])
                .sum::<f64>()
        };
        if it == 0 || it == 3 {
            geometry = breaklines(obs, slabs, coarse, &|s, side| edge(&x, s, side), settings);
        }
        let mut normal = Normal {
            h: BandMatrix::zeros(2 * n_knots, BAND),
            g: vec![0.0; 2 * n_knots],
        };
        let seen = |s: f64| coarse[((s / slab_m) as usize).min(coarse.len() - 1)].seen;
        let (mu_in, mu_out, sd) = intensity_classes(obs, &|s, side| edge(&x, s, side), &seen);
        for (k, range) in slabs.iter().enumerate() {
            if !coarse[k].seen {
                continue;
            }
            for o in &obs[range.clone()] {
                let side = if o.d > 0.5 * (edge(&x, o.s, 0) + edge(&x, o.s, 1)) {
                    0
                } else {
                    1
                };
                let e = edge(&x, o.s, side);
                // v: distance beyond the edge, positive outward.
                let out_sign = if side == 0 { 1.0 } else { -1.0 };
                let v = out_sign * (o.d - e);
                if v.abs() > REACH_M {
                    continue;
                }
                let j: Vec<(usize, f64)> = hat(o.s, h_m, n_knots)
                    .iter()
                    .map(|&(kn, w)| (2 * kn + side, w))
                    .collect();
                if is_paint(o, mu_out, sd) {
                    let r = v + settings.edge_line_inset_m;
                    if r.abs() < 0.6 {
                        // Cauchy weights: a stray bright return (a car) barely counts.
                        let w = 1.0 / (PAINT_SD_M * PAINT_SD_M * (1.0 + (r / 0.2).powi(2)));
                        let jj: Vec<(usize, f64)> =
                            j.iter().map(|&(a, wa)| (a, wa * out_sign)).collect();
                        normal.add(&jj, r, w);
                        cues[k].0 |= Cues::PAINT;
                    }
                } else if o.t.is_finite() && mu_out - mu_in > 0.2 {
                    // Soft step m(v) = μ_in + (μ_out − μ_in)·σ(v/τ); ∂v/∂e = −out_sign.
                    let q = 1.0 / (1.0 + (-v / tau).exp());
                    let r = o.t - (mu_in + (mu_out - mu_in) * q);
                    let dm_de = -(mu_out - mu_in) * q * (1.0 - q) / tau * out_sign;
                    let jj: Vec<(usize, f64)> = j.iter().map(|&(a, wa)| (a, wa * dm_de)).collect();
                    normal.add(&jj, r, 1.0 / (sd * sd));
                    cues[k].0 |= Cues::INTENSITY;
                }
            }
        }
        // Breaklines only without intensity: they sit 0.6-1 m outside the
        // platform edge on these clouds (the changepoint is biased outward
        // by the gentle start of fill slopes and ditches).
        let use_geometry = mu_out - mu_in <= 0.2;
        for g in geometry.iter().filter(|_| use_geometry) {
            let j: Vec<(usize, f64)> = hat(g.s, h_m, n_knots)
                .iter()
                .map(|&(kn, w)| (2 * kn + g.side, w))
                .collect();
            let r = g.edge_m - edge(&x, g.s, g.side);
            if r.abs() < 3.0 * g.sd_m + 0.3 {
                normal.add(&j, r, 1.0 / (g.sd_m * g.sd_m));
                cues[g.slab].0 |= Cues::GEOMETRY;
            }
        }
        add_priors(
            &mut normal,
            &x,
            vertices,
            vertex_noise_m,
            w0,
            h_m,
            n_knots,
            settings,
        );
        let Some(l) = normal.h.factor() else { break };
        let step = l.solve(&normal.g);
        for (xi, d) in x.iter_mut().zip(&step) {
            *xi += d.clamp(-0.5, 0.5);
        }
        factor = Some(l);
    }
    let axis_sd_m = (0..n_knots)
        .map(|k| {
            factor.as_ref().map_or(vertex_noise_m, |l| {
                let mut a = vec![0.0; 2 * n_knots];
                a[2 * k] = 0.5;
                a[2 * k + 1] = 0.5;
                let z = l.solve(&a);
                (0.5 * (z[2 * k] + z[2 * k + 1])).max(0.0).sqrt()
            })
        })
        .collect();
    EdgeFit {
        h_m,
        left_m: (0..n_knots).map(|k| x[2 * k]).collect(),
        right_m: (0..n_knots).map(|k| x[2 * k + 1]).collect(),
        axis_sd_m,
        slab_cues: cues,
    }
}

/// Whether a return is a painted-line hit: bright, or improbable under both
/// classes of the intensity step. Paint draws spread wide (110 ± 20 against
/// a flight line's median of about 45), so a third of its hits fall below the
/// bright threshold; as step residuals they sat ~4σ above the sides' mean,
/// right where the line is (0.03–0.18 m inside the edge), and pulled each
/// edge inward past them: on the default survey the edges came out 0.22 m
/// inside the truth and the axis RMSE 0.19 m; as paint, 0.01 m and 0.10 m.
fn is_paint(o: &Obs, mu_out: f64, sd: f64) -> bool {
    o.bright() || (o.t.is_finite() && o.t > mu_out + PAINT_ABOVE_SIDES_SD * sd)
}

/// Means of the normalized intensity inside the carriageway (away from the
/// lines) and just outside it, and their pooled σ.
fn intensity_classes(
    obs: &[Obs],
    edge: &dyn Fn(f64, usize) -> f64,
    seen: &dyn Fn(f64) -> bool,
) -> (f64, f64, f64) {
    let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
    for o in obs
        .iter()
        .filter(|o| o.t.is_finite() && !o.bright() && seen(o.s))
    {
        let (l, r) = (edge(o.s, 0), edge(o.s, 1));
        let v = (o.d - l).max(r - o.d);
        let acc = if v < -0.4 {
            &mut a
        } else if v > 0.3 && v < 1.8 {
            &mut b
        } else {
            continue;
        };
        acc[0] += 1.0;
        acc[1] += o.t;
        acc[2] += o.t * o.t;
    }
    if a[0] < 3.0 || b[0] < 3.0 {
        return (0.0, 0.0, 1.0);
    }
    let (ma, mb) = (a[1] / a[0], b[1] / b[0]);
    let ss = a[2] - a[0] * ma * ma + b[2] - b[0] * mb * mb;
    (ma, mb, (ss / (a[0] + b[0] - 2.0)).sqrt().max(0.05))
}

/// The second-difference penalties of both edges and of the width, a weak
/// pull of the width toward the road's median, and the vertices' offsets.
#[allow(clippy::too_many_arguments)]
fn add_priors(
    normal: &mut Normal,
    x: &[f64],
    vertices: &[(f64, f64)],
    vertex_noise_m: f64,
    w0: f64,
    h_m: f64,
    n_knots: usize,
    settings: &Settings,
) {
    let lambda = settings.smoothing_per_m2;
    for k in 1..n_knots.saturating_sub(1) {
        for side in 0..2 {
            let j: Vec<(usize, f64)> = [(k - 1, 1.0), (k, -2.0), (k + 1, 1.0)]
                .iter()
                .map(|&(kn, c)| (2 * kn + side, c))
                .collect();
            let r = -j.iter().map(|&(i, c)| c * x[i]).sum::<f64>();
            normal.add(&j, r, lambda);
        }
        // The width changes more slowly than the axis wanders.
        let j: Vec<(usize, f64)> = [(k - 1, 1.0), (k, -2.0), (k + 1, 1.0)]
            .iter()
            .flat_map(|&(kn, c)| [(2 * kn, c), (2 * kn + 1, -c)])
            .collect();
        let r = -j.iter().map(|&(i, c)| c * x[i]).sum::<f64>();
        normal.add(&j, r, 10.0 * lambda);
    }
    for k in 0..n_knots {
        // σ = 2 m: keeps the width defined where no cue reaches.
        let r = w0 - (x[2 * k] - x[2 * k + 1]);
        normal.add(&[(2 * k, 1.0), (2 * k + 1, -1.0)], r, 0.25);
    }
    let w_v = 1.0 / (vertex_noise_m * vertex_noise_m).max(1e-6);
    for &(s, d) in vertices {
        let j: Vec<(usize, f64)> = hat(s, h_m, n_knots)
            .iter()
            .flat_map(|&(kn, w)| [(2 * kn, 0.5 * w), (2 * kn + 1, 0.5 * w)])
            .collect();
        let r = d - j.iter().map(|&(i, c)| c * x[i]).sum::<f64>();
        normal.add(&j, r, w_v);
    }
}

/// A slab's platform breakline on one side, as an observation of the edge.
struct Breakline {
    slab: usize,
    side: usize,
    s: f64,
    /// The carriageway edge it implies (breakline minus the shoulder, m).
    edge_m: f64,
    sd_m: f64,
}

/// Each seen slab's breaklines from a hinge fit of its z profile.
fn breaklines(
    obs: &[Obs],
    slabs: &[std::ops::Range<usize>],
    coarse: &[SlabFit],
    edge: &dyn Fn(f64, usize) -> f64,
    settings: &Settings,
) -> Vec<Breakline> {
    let sigma2 = settings.z_noise_m * settings.z_noise_m;
    let mut out = Vec::new();
    for (k, range) in slabs.iter().enumerate().filter(|(k, _)| coarse[*k].seen) {
        let s_c = (k as f64 + 0.5) * settings.slab_length_m;
        for side in 0..2 {
            let sign = if side == 0 { 1.0 } else { -1.0 };
            let e0 = edge(s_c, side) + sign * settings.shoulder_width_m;
            let pts: Vec<(f64, f64, f64)> = obs[range.clone()]
                .iter()
                .map(|o| (o.s - s_c, sign * (o.d - e0), o.z))
                .filter(|p| p.1 > -3.5 && p.1 < 2.5)
                .collect();
            if let Some((e, sd)) = hinge(&pts, sigma2) {
                out.push(Breakline {
                    slab: k,
                    side,
                    s: s_c,
                    edge_m: e0 + sign * (e - settings.shoulder_width_m),
                    sd_m: sd,
                });
            }
        }
    }
    out
}

/// The breakline position (in the points' outward coordinate u) of a
/// changepoint model, and its σ from the profile likelihood's curvature;
/// `None` without a clear break. Inside (u < e) the points lie on a plane
/// z = a + b·s + g·u with noise σ; beyond, they leave its extension in
/// either direction (ditch, cut, fill) with a spread growing with distance:
/// r ~ N(0, σ² + SPREAD·(u − e)²). D(e) = −2 log L is profiled over the
/// plane.
fn hinge(pts: &[(f64, f64, f64)], sigma2: f64) -> Option<(f64, f64)> {
    const SPREAD: f64 = 0.5;
    const DE: f64 = 0.05;
    if pts.len() < 8 {
        return None;
    }
    let deviance = |e: f64| -> Option<f64> {
        let mut m = nalgebra::Matrix3::<f64>::zeros();
        let mut r = nalgebra::Vector3::<f64>::zeros();
        let mut n_in = 0;
        for &(s, u, z) in pts.iter().filter(|p| p.1 < e) {
            let v = nalgebra::Vector3::new(1.0, s, u);
            m += v * v.transpose();
            r += v * z;
            n_in += 1;
        }
        if n_in < 6 || pts.len() - n_in < 3 {
            return None;
        }
        let q = m.cholesky()?.solve(&r);
        Some(
            pts.iter()
                .map(|&(s, u, z)| {
                    let res2 = (z - q[0] - q[1] * s - q[2] * u).powi(2);
                    if u < e {
                        res2 / sigma2
                    } else {
                        let v = sigma2 + SPREAD * (u - e).powi(2);
                        res2 / v + (v / sigma2).ln()
                    }
                })
                .sum(),
        )
    };
    let grid: Vec<(f64, Option<f64>)> = (-20..=20)
        .map(|i| (i as f64 * DE, deviance(i as f64 * DE)))
        .collect();
    let (best, &(e, d_best)) = grid
        .iter()
        .enumerate()
        .filter_map(|(i, (e, d))| d.map(|d| (i, (e, d))))
        .map(|(i, (e, d))| (i, (*e, d)))
        .collect::<Vec<_>>()
        .iter()
        .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .map(|(i, v)| (*i, v))?;
    // Curvature over ±0.25 m: D is rough on a finer scale at these densities.
    let (lo, hi) = (grid.get(best.checked_sub(5)?)?.1?, grid.get(best + 5)?.1?);
    let worst = grid
        .iter()
        .filter_map(|g| g.1)
        .fold(f64::NEG_INFINITY, f64::max);
    let c2 = (lo - 2.0 * d_best + hi) / (5.0 * DE).powi(2);
    // A clear break: the best split beats the worst by 3σ.
    (c2 > 0.0 && worst - d_best > 9.0).then(|| (e, (2.0 / c2).sqrt().max(0.1)))
}
