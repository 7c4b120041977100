//! The coarse search: in each cross-section slab, every candidate
//! carriageway (axis offset c and width w on a 0.25 m grid) is scored by how
//! well the points around it fit the cross-section model, and a Viterbi path
//! through the slabs picks one candidate per slab with a bounded change
//! between slabs (so the axis cannot jump to another road).

use super::Settings;
use super::slabs::Obs;

/// Lateral grid step of the candidates and bins (m).
const STEP_M: f64 = 0.25;
/// Width of the flanks beyond the platform where the breaklines show (m).
const FLANK_M: f64 = 1.5;
/// σ of a normalized intensity within one surface (robust σ of the whole
/// flight line ≈ 1; a surface spreads about half of that).
const T_SD: f64 = 0.6;
/// Log-likelihood gain of one bright return where an edge line should be.
const PAINT_GAIN: f64 = 2.5;
/// A slab sees the road when its best candidate scores this much (about a
/// 3.5σ detection).
const SEEN_SCORE: f64 = 6.0;

/// The coarse result of one slab.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SlabFit {
    /// Axis offset from the reference (m, left positive).
    pub c_m: f64,
    /// Carriageway width (m).
    pub w_m: f64,
    /// The slab's points told the road apart.
    pub seen: bool,
}

/// Prefix sums of one slab window's lateral bins.
struct Bins {
    /// Per prefix: n, Σd, Σd², Σz, Σdz, Σz² (geometry), n_t, Σt, bright.
    p: Vec<[f64; 9]>,
    half_m: f64,
    /// (d, detrended z) of every point, sorted by d.
    dz: Vec<(f64, f64)>,
}

impl Bins {
    fn new(points: &[Obs], half_m: f64, s_c: f64) -> Bins {
        let n_bins = (2.0 * half_m / STEP_M).ceil() as usize + 1;
        let grade = grade_along(points, s_c);
        let mut b = vec![[0.0; 9]; n_bins];
        let mut dz: Vec<(f64, f64)> = points
            .iter()
            .map(|o| (o.d, o.z - grade * (o.s - s_c)))
            .collect();
        dz.sort_by(|a, b| a.0.total_cmp(&b.0));
        for o in points {
            let k = (((o.d + half_m) / STEP_M).floor().max(0.0) as usize).min(n_bins - 1);
            let z = o.z - grade * (o.s - s_c);
            let e = &mut b[k];
            e[0] += 1.0;
            e[1] += o.d;
            e[2] += o.d * o.d;
            e[3] += z;
            e[4] += o.d * z;
            e[5] += z * z;
            if o.bright() {
                e[8] += 1.0;
            } else if o.t.is_finite() {
                e[6] += 1.0;
                e[7] += o.t;
            }
        }
        let mut p = vec![[0.0; 9]; n_bins + 1];
        for k in 0..n_bins {
            for j in 0..9 {
                p[k + 1][j] = p[k][j] + b[k][j];
            }
        }
        Bins { p, half_m, dz }
    }

    /// Σ over the points in [lo, hi) of the capped χ² excess of their
    /// residual from z = a + g·d: min(r²/σ², 9) − 1. Capped, so that a high
    /// cut slope counts as one clear departure, not as a hundred.
    fn departure(&self, lo: f64, hi: f64, a: f64, g: f64, sigma2: f64) -> f64 {
        let i = self.dz.partition_point(|p| p.0 < lo);
        self.dz[i..]
            .iter()
            .take_while(|p| p.0 < hi)
            .map(|&(d, z)| ((z - a - g * d).powi(2) / sigma2).min(9.0) - 1.0)
            .sum()
    }

    /// Sums over the lateral interval [lo, hi) (m).
    fn sum(&self, lo: f64, hi: f64) -> [f64; 9] {
        let idx =
            |v: f64| (((v + self.half_m) / STEP_M).round().max(0.0) as usize).min(self.p.len() - 1);
        let (a, b) = (idx(lo), idx(hi).max(idx(lo)));
        std::array::from_fn(|j| self.p[b][j] - self.p[a][j])
    }
}

/// Width of the lateral bins of the grade estimate (m).
const GRADE_BIN_M: f64 = 1.0;

/// Grade dz/ds of a slab window. Each 1 m lateral bin gives its own least
/// squares slope b_k of z along s; they are combined by their inverse
/// variances, Sxx_k / v_k (v_k the bin's residual variance). A bin on a cut
/// or fill slope, or where the sides swap from cut to fill inside the
/// window, fits badly and barely counts; the flat platform's bins decide.
/// (One plane through every point let such a swap tilt the grade and hide
/// the road in that slab.)
fn grade_along(points: &[Obs], s_c: f64) -> f64 {
    // Per bin: n, Σu, Σu², Σz, Σuz, Σz² with u = s − s_c.
    let mut bins: std::collections::BTreeMap<i64, [f64; 6]> = Default::default();
    for o in points {
        let e = bins.entry((o.d / GRADE_BIN_M).floor() as i64).or_default();
        let u = o.s - s_c;
        for (j, v) in [1.0, u, u * u, o.z, u * o.z, o.z * o.z]
            .into_iter()
            .enumerate()
        {
            e[j] += v;
        }
    }
    let (mut num, mut den) = (0.0, 0.0);
    for e in bins.values().filter(|e| e[0] >= 5.0) {
        let (n, su, suu, sz, suz, szz) = (e[0], e[1], e[2], e[3], e[4], e[5]);
        let sxx = suu - su * su / n;
        if sxx <= 1e-9 {
            continue;
        }
        let b = (suz - su * sz / n) / sxx;
        let syy = szz - sz * sz / n;
        // Residual variance, floored so that a perfect bin cannot dominate.
        let v = ((syy - b * b * sxx) / (n - 2.0)).max(1e-4);
        num += b * sxx / v;
        den += sxx / v;
    }
    if den > 0.0 { num / den } else { 0.0 }
}

/// The score of carriageway [c − w/2, c + w/2] in one window.
fn score(bins: &Bins, c: f64, w: f64, settings: &Settings, sigma2: f64, intensity: bool) -> f64 {
    let (lo, hi) = (c - 0.5 * w, c + 0.5 * w);
    let (plo, phi) = (
        lo - settings.shoulder_width_m,
        hi + settings.shoulder_width_m,
    );
    // Geometry: the platform is the line fitted to it; the flanks depart
    // from that line's extension (−log-likelihood of noise-only residuals).
    let inside = bins.sum(plo, phi);
    let mut g = 0.0;
    if inside[0] >= 4.0 {
        let (n, su, suu, sz, suz) = (inside[0], inside[1], inside[2], inside[3], inside[4]);
        let det = n * suu - su * su;
        if det > 1e-9 {
            let slope = (n * suz - su * sz) / det;
            let a = (sz - slope * su) / n;
            let q = &inside;
            let rss = q[5] - 2.0 * a * q[3] - 2.0 * slope * q[4]
                + a * a * q[0]
                + 2.0 * a * slope * q[1]
                + slope * slope * q[2];
            let flanks = bins.departure(plo - FLANK_M, plo, a, slope, sigma2)
                + bins.departure(phi, phi + FLANK_M, a, slope, sigma2);
            // The flanks' reward pulls the edges outward onto the slopes
            // (measured: 0.6-1 m); with intensity only the platform's
            // flatness counts, which keeps slopes out of the carriageway.
            let reward = if intensity { 0.0 } else { 0.5 * flanks };
            g = reward - 0.5 * (rss / sigma2 - n);
        }
    }
    // Intensity: the carriageway is darker than the strip beyond its edges.
    let core = bins.sum(lo + 0.3, hi - 0.3);
    let (fl, fr) = (bins.sum(lo - 1.6, lo - 0.1), bins.sum(hi + 0.1, hi + 1.6));
    let (n_in, n_fl) = (core[6], fl[6] + fr[6]);
    let mut i = 0.0;
    if n_in >= 2.0 && n_fl >= 2.0 {
        let contrast = (fl[7] + fr[7]) / n_fl - core[7] / n_in;
        i = 0.5 * n_in * n_fl / (n_in + n_fl) * contrast * contrast.abs() / (T_SD * T_SD);
    }
    // Paint: bright returns where the edge lines would be.
    let inset = settings.edge_line_inset_m;
    let paint = bins.sum(lo + inset - 0.2, lo + inset + 0.2)[8]
        + bins.sum(hi - inset - 0.2, hi - inset + 0.2)[8];
    g + i + PAINT_GAIN * paint
}

/// Best width and score of every candidate offset in one slab window.
fn slab_scores(bins: &Bins, settings: &Settings, intensity: bool) -> Vec<(f64, f64)> {
    let n_c = (settings.search_half_width_m / STEP_M).round() as i64;
    let n_w = ((settings.max_width_m - settings.min_width_m) / STEP_M).round() as i64;
    let sigma2 = settings.z_noise_m * settings.z_noise_m;
    (-n_c..=n_c)
        .map(|kc| {
            let c = kc as f64 * STEP_M;
            (0..=n_w)
                .map(|kw| {
                    let w = settings.min_width_m + kw as f64 * STEP_M;
                    (score(bins, c, w, settings, sigma2, intensity), w)
                })
                .fold((f64::NEG_INFINITY, settings.min_width_m), |a, b| {
                    if b.0 > a.0 { b } else { a }
                })
        })
        .collect()
}

/// One [`SlabFit`] per slab from the points of each (`slabs[k]` indexes
/// `obs`): scores over a three-slab window, then the Viterbi path.
pub(super) fn search(
    intensity: bool,
    obs: &[Obs],
    slabs: &[std::ops::Range<usize>],
    settings: &Settings,
) -> Vec<SlabFit> {
    let half_m = settings.search_half_width_m
        + 0.5 * settings.max_width_m
        + settings.shoulder_width_m
        + FLANK_M;
    let n = slabs.len();
    let scored: Vec<(Vec<(f64, f64)>, bool)> = (0..n)
        .map(|k| {
            let (a, b) = (
                slabs[k.saturating_sub(1)].start,
                slabs[(k + 1).min(n - 1)].end,
            );
            let window = &obs[a..b];
            let s_c = (k as f64 + 0.5) * settings.slab_length_m;
            let enough = slabs[k].len() >= settings.min_points_per_slab;
            let scores = if enough {
                slab_scores(&Bins::new(window, half_m, s_c), settings, intensity)
            } else {
                Vec::new()
            };
            let seen = enough && scores.iter().any(|s| s.0 > SEEN_SCORE);
            (scores, seen)
        })
        .collect();
    viterbi(&scored, settings)
}

/// The path of offsets maximizing Σ score − prior − transition costs.
fn viterbi(scored: &[(Vec<(f64, f64)>, bool)], settings: &Settings) -> Vec<SlabFit> {
    let n_c = (settings.search_half_width_m / STEP_M).round() as i64;
    let offsets: Vec<f64> = (-n_c..=n_c).map(|k| k as f64 * STEP_M).collect();
    let m = offsets.len();
    // A weak prior toward the given centerline: it breaks ties between two
    // roads in the window, never outweighs a road that is seen.
    let prior_sd = settings.search_half_width_m / 3.0;
    let max_dk = (settings.max_step_m / STEP_M).floor().max(1.0) as usize;
    let gain = |k: usize, j: usize| {
        let c = offsets[j];
        let data = scored[k]
            .0
            .get(j)
            .map_or(0.0, |s| if scored[k].1 { s.0 } else { 0.0 });
        data - 0.5 * (c / prior_sd).powi(2)
    };
    let mut value: Vec<f64> = (0..m).map(|j| gain(0, j)).collect();
    let mut back = vec![vec![0usize; m]];
    for k in 1..scored.len() {
        let mut row = vec![0usize; m];
        let next: Vec<f64> = (0..m)
            .map(|j| {
                let (lo, hi) = (j.saturating_sub(max_dk), (j + max_dk).min(m - 1));
                let (best_i, best_v) = (lo..=hi)
                    .map(|i| (i, value[i] - ((offsets[j] - offsets[i]) / 0.5).powi(2)))
                    .fold((j, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
                row[j] = best_i;
                best_v + gain(k, j)
            })
            .collect();
        back.push(row);
        value = next;
    }
    let mut j = (0..m).fold(0, |a, b| if value[b] > value[a] { b } else { a });
    let mut path = vec![0usize; scored.len()];
    for k in (0..scored.len()).rev() {
        path[k] = j;
        j = back[k][j];
    }
    path.iter()
        .enumerate()
        .map(|(k, &j)| {
            let (ref scores, seen) = scored[k];
            let w_m = scores
                .get(j)
                .map_or(0.5 * (settings.min_width_m + settings.max_width_m), |s| s.1);
            SlabFit {
                c_m: offsets[j],
                w_m,
                seen,
            }
        })
        .collect()
}
