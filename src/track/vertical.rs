//! The vertical alignment: grades joined by parabolic vertical curves,
//! fitted to the stations' (chainage, z) by penalized least squares.
//!
//! 1. **Pieces by dynamic programming.** Over all cuts of the stations,
//!    minimize Σ (RSS/σ² + section_penalty [+ curve_penalty for a parabola]),
//!    each piece its own best line or parabola (a free fit, so the pieces
//!    need not join). σ² comes from the stations' second differences.
//! 2. **The continuous chain.** The pieces become tangents (constant
//!    grade) and vertical curves (grade linear in chainage), z continuous
//!    everywhere and the grade continuous across a curve's ends; two
//!    tangents may meet at a corner (a zero-length curve). All grades and
//!    elevations are one least-squares problem (a banded system: each
//!    element carries its start z and end grades, joined by heavily
//!    weighted continuity rows).
//! 3. **Junctions and selection.** Each junction moves to the position of
//!    least residual (golden section between its neighbours' ends), and a
//!    curve is replaced by a corner, or a corner by a curve, when that
//!    lowers the penalized cost.

use super::band::BandMatrix;

/// Weight of the continuity rows relative to a station's.
const JOIN_WEIGHT: f64 = 1e4;
/// Golden-section steps per junction move.
const GOLDEN_STEPS: usize = 24;
/// Rounds of junction moves and curve edits.
const ROUNDS: usize = 3;
/// Stations a piece must hold: a line, a parabola.
const MIN_LINE: usize = 3;
const MIN_CURVE: usize = 5;

/// One fitted vertical element: a tangent or a vertical curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vertical {
    /// Chainage of the start (m).
    pub start_m: f64,
    /// Chainage of the end (m).
    pub end_m: f64,
    /// Elevation at the start (m).
    pub z_start_m: f64,
    /// Grade at the start and end (dz/ds).
    pub grade_start: f64,
    /// Grade at the end (equal to the start's on a tangent).
    pub grade_end: f64,
    /// True for a vertical curve.
    pub curve: bool,
    /// Standard deviations of the start and end grades (least squares, from
    /// the stations' z scatter).
    pub grade_sd: (f64, f64),
}

/// Penalties of the vertical selection (units of σ², as in the plan).
#[derive(Debug, Clone, Copy)]
pub struct VerticalSettings {
    /// Cost of one more element.
    pub section_penalty: f64,
    /// Extra cost of a vertical curve.
    pub curve_penalty: f64,
    /// Longest piece the breakpoint search considers (m).
    pub max_length_m: f64,
}

/// Fits grades and vertical curves to stations (s increasing, z). Returns
/// the elements end to end from the first station to the last, and σ_z.
pub fn fit_vertical(s: &[f64], z: &[f64], settings: &VerticalSettings) -> (Vec<Vertical>, f64) {
    let n = s.len().min(z.len());
    if n < 2 || s[n - 1] <= s[0] {
        let z0 = z.first().copied().unwrap_or(0.0);
        let one = Vertical {
            start_m: s.first().copied().unwrap_or(0.0),
            end_m: s.last().copied().unwrap_or(0.0),
            z_start_m: z0,
            grade_start: 0.0,
            grade_end: 0.0,
            curve: false,
            grade_sd: (0.0, 0.0),
        };
        return (vec![one], 0.0);
    }
    let (s, z) = (&s[..n], &z[..n]);
    let sigma2 = noise_variance(z);
    let mut shape = pieces(s, z, sigma2, settings);
    let cost = |sh: &[(f64, bool)]| penalized(s, z, sh, sigma2, settings);
    for _ in 0..ROUNDS {
        move_junctions(s, z, &mut shape);
        edit_curves(&mut shape, s[0], &cost);
    }
    move_junctions(s, z, &mut shape);
    let mut out = solve(s, z, &shape, sigma2, true).0;
    chain_exactly(&mut out);
    (out, sigma2.sqrt())
}

/// Makes the continuity the weighted rows hold to ~1e-8 exact: each
/// element starts at the previous end's z, a tangent has one grade, and a
/// curve's grades meet its neighbours'.
fn chain_exactly(out: &mut [Vertical]) {
    for k in 0..out.len() {
        if !out[k].curve {
            out[k].grade_end = out[k].grade_start;
        }
        if k > 0 {
            let p = out[k - 1];
            let len = p.end_m - p.start_m;
            out[k].z_start_m = p.z_start_m + 0.5 * (p.grade_start + p.grade_end) * len;
            if p.curve || out[k].curve {
                out[k].grade_start = p.grade_end;
                if !out[k].curve {
                    out[k].grade_end = p.grade_end;
                }
            }
        }
    }
}

/// σ² of z from second differences (each the sum of three noises, variance
/// 6σ²), robust: the median absolute value over 0.6745.
fn noise_variance(z: &[f64]) -> f64 {
    let mut d: Vec<f64> = z
        .windows(3)
        .map(|w| (w[0] - 2.0 * w[1] + w[2]).abs())
        .collect();
    if d.is_empty() {
        return 1e-4;
    }
    d.sort_by(f64::total_cmp);
    let mad = d[d.len() / 2] / 0.6745;
    (mad * mad / 6.0).max(1e-8)
}

/// Step 1: the DP. A shape is each element's (end chainage, is a curve).
fn pieces(s: &[f64], z: &[f64], sigma2: f64, st: &VerticalSettings) -> Vec<(f64, bool)> {
    let n = s.len();
    let mut best = vec![f64::INFINITY; n + 1];
    let mut from = vec![(0usize, false); n + 1];
    best[0] = 0.0;
    for j in 1..=n {
        // Moments of stations i..j about s[j − 1], grown backwards.
        let mut m = [0.0f64; 8]; // Σ1, Σt, Σt², Σt³, Σt⁴, Σz, Σzt, Σzt²
        let mut zz = 0.0;
        for i in (0..j).rev() {
            let t = s[i] - s[j - 1];
            if -t > st.max_length_m {
                break;
            }
            let (t2, zi) = (t * t, z[i]);
            for (acc, v) in m
                .iter_mut()
                .zip([1.0, t, t2, t2 * t, t2 * t2, zi, zi * t, zi * t2])
            {
                *acc += v;
            }
            zz += zi * zi;
            let count = j - i;
            if count >= MIN_LINE && best[i].is_finite() {
                let c = best[i] + line_rss(&m, zz) / sigma2 + st.section_penalty;
                if c < best[j] {
                    best[j] = c;
                    from[j] = (i, false);
                }
            }
            if count >= MIN_CURVE && best[i].is_finite() {
                let c =
                    best[i] + parabola_rss(&m, zz) / sigma2 + st.section_penalty + st.curve_penalty;
                if c < best[j] {
                    best[j] = c;
                    from[j] = (i, true);
                }
            }
        }
    }
    let mut cuts = Vec::new();
    let mut j = n;
    while j > 0 {
        let (i, curve) = from[j];
        if best[j].is_infinite() || i >= j {
            // Too few stations for any piece: one tangent over them all.
            return vec![(s[n - 1], false)];
        }
        let end = if j == n {
            s[n - 1]
        } else {
            0.5 * (s[j - 1] + s[j])
        };
        cuts.push((end, curve));
        j = i;
    }
    cuts.reverse();
    cuts
}

/// RSS of the best line from moments.
fn line_rss(m: &[f64; 8], zz: f64) -> f64 {
    let det = m[0] * m[2] - m[1] * m[1];
    if det.abs() < 1e-12 {
        return (zz - m[5] * m[5] / m[0].max(1.0)).max(0.0);
    }
    let b = (m[0] * m[6] - m[1] * m[5]) / det;
    let a = (m[5] - b * m[1]) / m[0];
    (zz - a * m[5] - b * m[6]).max(0.0)
}

/// RSS of the best parabola from moments (3×3 normal equations).
fn parabola_rss(m: &[f64; 8], zz: f64) -> f64 {
    let a = nalgebra::Matrix3::new(m[0], m[1], m[2], m[1], m[2], m[3], m[2], m[3], m[4]);
    let r = nalgebra::Vector3::new(m[5], m[6], m[7]);
    match a.lu().solve(&r) {
        Some(c) => (zz - c.dot(&r)).max(0.0),
        None => line_rss(m, zz),
    }
}

/// J = RSS/σ² + penalties of a shape.
fn penalized(
    s: &[f64],
    z: &[f64],
    shape: &[(f64, bool)],
    sigma2: f64,
    st: &VerticalSettings,
) -> f64 {
    let rss = solve(s, z, shape, sigma2, false).1;
    let curves = shape.iter().filter(|e| e.1).count() as f64;
    rss / sigma2 + st.section_penalty * shape.len() as f64 + st.curve_penalty * curves
}

/// Step 2: the continuous chain of a shape by least squares; the elements
/// (with grade sds when `with_sd`) and the RSS.
fn solve(
    s: &[f64],
    z: &[f64],
    shape: &[(f64, bool)],
    sigma2: f64,
    with_sd: bool,
) -> (Vec<Vertical>, f64) {
    let e = shape.len();
    // Parameters per element: z at its start, grade at its start and end.
    let m = 3 * e;
    let mut a = BandMatrix::zeros(m, 5);
    let mut g = vec![0.0; m];
    let start = |k: usize| if k == 0 { s[0] } else { shape[k - 1].0 };
    let add_row = |a: &mut BandMatrix, g: &mut [f64], row: &[(usize, f64)], rhs: f64, w: f64| {
        for (x, &(i, vi)) in row.iter().enumerate() {
            g[i] += w * vi * rhs;
            for &(j, vj) in &row[x..] {
                a.add(i, j, w * vi * vj);
            }
        }
    };
    let mut k = 0;
    for (&si, &zi) in s.iter().zip(z) {
        while k + 1 < e && si > shape[k].0 {
            k += 1;
        }
        add_row(
            &mut a,
            &mut g,
            &station_row(k, si - start(k), shape[k].0 - start(k)),
            zi,
            1.0,
        );
    }
    for k in 0..e {
        let len = shape[k].0 - start(k);
        if !shape[k].1 {
            // A tangent: one grade.
            add_row(
                &mut a,
                &mut g,
                &[(3 * k + 1, 1.0), (3 * k + 2, -1.0)],
                0.0,
                JOIN_WEIGHT,
            );
        }
        if k + 1 < e {
            let mut row = station_row(k, len, len).to_vec();
            row.push((3 * k + 3, -1.0));
            add_row(&mut a, &mut g, &row, 0.0, JOIN_WEIGHT);
            if shape[k].1 || shape[k + 1].1 {
                add_row(
                    &mut a,
                    &mut g,
                    &[(3 * k + 2, 1.0), (3 * k + 4, -1.0)],
                    0.0,
                    JOIN_WEIGHT,
                );
            }
        }
    }
    for i in 0..m {
        a.add(i, i, 1e-12);
    }
    let x = a.solve(&g).unwrap_or_else(|| vec![0.0; m]);
    let mut rss = 0.0;
    let mut k = 0;
    for (&si, &zi) in s.iter().zip(z) {
        while k + 1 < e && si > shape[k].0 {
            k += 1;
        }
        let r: f64 = station_row(k, si - start(k), shape[k].0 - start(k))
            .iter()
            .map(|&(i, v)| v * x[i])
            .sum::<f64>()
            - zi;
        rss += r * r;
    }
    let variance = |i: usize| {
        if !with_sd {
            return 0.0;
        }
        let mut unit = vec![0.0; m];
        unit[i] = 1.0;
        a.solve(&unit)
            .map_or(f64::NAN, |c| (c[i] * sigma2).max(0.0).sqrt())
    };
    let out = (0..e)
        .map(|k| Vertical {
            start_m: start(k),
            end_m: shape[k].0,
            z_start_m: x[3 * k],
            grade_start: x[3 * k + 1],
            grade_end: x[3 * k + 2],
            curve: shape[k].1,
            grade_sd: (variance(3 * k + 1), variance(3 * k + 2)),
        })
        .collect();
    (out, rss)
}

/// z at `u` along element `k` of length `len` as (parameter, coefficient)
/// pairs: z₀ + g₀u + (g₁ − g₀)u²/(2L), the parabola of linear grade.
fn station_row(k: usize, u: f64, len: f64) -> [(usize, f64); 3] {
    let q = if len > 0.0 { u * u / (2.0 * len) } else { 0.0 };
    [(3 * k, 1.0), (3 * k + 1, u - q), (3 * k + 2, q)]
}

/// Moves each junction to where the RSS is least, between its neighbours.
fn move_junctions(s: &[f64], z: &[f64], shape: &mut [(f64, bool)]) {
    let rss = |sh: &[(f64, bool)]| solve(s, z, sh, 1.0, false).1;
    for k in 0..shape.len().saturating_sub(1) {
        let lo = if k == 0 { s[0] } else { shape[k - 1].0 } + 1.0;
        let hi = shape[k + 1].0 - 1.0;
        if hi <= lo {
            continue;
        }
        let mut trial = shape.to_vec();
        let mut f = |x: f64| {
            trial[k].0 = x;
            rss(&trial)
        };
        let best = golden(&mut f, lo, hi, shape[k].0);
        shape[k].0 = best;
    }
}

/// Golden-section minimum of `f` on [lo, hi]; `keep` wins ties.
fn golden(f: &mut impl FnMut(f64) -> f64, mut lo: f64, mut hi: f64, keep: f64) -> f64 {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..GOLDEN_STEPS {
        if f1 < f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - r * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + r * (hi - lo);
            f2 = f(x2);
        }
    }
    let (x, fx) = if f1 < f2 { (x1, f1) } else { (x2, f2) };
    if fx < f(keep) { x } else { keep }
}

/// Replaces a curve by a corner, or a tangent–tangent corner by a curve,
/// where that lowers J (one pass, best first).
fn edit_curves(shape: &mut Vec<(f64, bool)>, s0: f64, cost: &impl Fn(&[(f64, bool)]) -> f64) {
    let mut k = 0;
    while k < shape.len() {
        let now = cost(shape);
        let start = if k == 0 { s0 } else { shape[k - 1].0 };
        let mut best: Option<(f64, Vec<(f64, bool)>)> = None;
        if shape[k].1 && k > 0 && k + 1 < shape.len() {
            // The curve's neighbours meet at its middle.
            let mut t = shape.clone();
            t[k - 1].0 = 0.5 * (start + shape[k].0);
            t.remove(k);
            let c = cost(&t);
            best = Some((c, t));
        }
        if !shape[k].1 && k + 1 < shape.len() && !shape[k + 1].1 {
            // A curve over the corner, a quarter of the shorter tangent each side.
            let half = 0.25 * (shape[k].0 - start).min(shape[k + 1].0 - shape[k].0);
            let mut t = shape.clone();
            t[k].0 -= half;
            t.insert(k + 1, (shape[k].0 + half, true));
            let c = cost(&t);
            if best.as_ref().is_none_or(|b| c < b.0) {
                best = Some((c, t));
            }
        }
        if let Some((c, t)) = best
            && c < now - 1e-9
        {
            *shape = t;
        }
        k += 1;
    }
}
