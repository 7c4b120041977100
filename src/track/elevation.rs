//! Step 4 of the segmentation: z(s) as a continuous piecewise-linear
//! least-squares fit with knots at the section boundaries, and splits at
//! grade breaks.

use super::band::BandMatrix;
use super::breakpoints::stations;
use super::segment::{Piece, ProfilePoint, SegmentSettings};

/// Fits z(s) as a continuous piecewise-linear function with knots at the
/// piece boundaries; splits at grade breaks.
pub(super) fn elevation(p: &[ProfilePoint], pieces: &mut Vec<Piece>, settings: &SegmentSettings) {
    for _ in 0..64 {
        let knots: Vec<f64> = std::iter::once(pieces[0].start_m)
            .chain(pieces.iter().map(|c| c.end_m))
            .collect();
        let z = linear_spline(p, &knots);
        for (k, c) in pieces.iter_mut().enumerate() {
            c.z_start_m = z[k];
            c.z_end_m = z[k + 1];
        }
        if settings.grade_break_tolerance_m <= 0.0 {
            return;
        }
        // The worst misfit over the whole profile, where a split is allowed.
        // A grade break leaves a run of stations off the chord on one side;
        // a single station off it is a bad drape (few points, a hole), not a
        // break: the misfit counted is the smaller of the station's and its
        // nearer-fitting neighbour's, when both are on the same side.
        let mut worst: Option<(usize, f64, f64)> = None;
        for (k, c) in pieces.iter().enumerate() {
            let range = stations(p, c.start_m, c.end_m);
            let resid = |q: &ProfilePoint| {
                let t = (q.s - c.start_m) / (c.end_m - c.start_m);
                q.z - (c.z_start_m + t * (c.z_end_m - c.z_start_m))
            };
            let r: Vec<f64> = p[range.clone()].iter().map(resid).collect();
            for (i, q) in p[range].iter().enumerate() {
                let neighbour = [i.checked_sub(1), Some(i + 1)]
                    .into_iter()
                    .flatten()
                    .filter_map(|j| r.get(j))
                    .filter(|v| v.signum() == r[i].signum())
                    .map(|v| v.abs())
                    .fold(0.0f64, f64::max);
                let dev = r[i].abs().min(neighbour);
                let room = q.s - c.start_m >= settings.min_length_m
                    && c.end_m - q.s >= settings.min_length_m;
                if dev > settings.grade_break_tolerance_m && room && worst.is_none_or(|w| dev > w.2)
                {
                    worst = Some((k, q.s, dev));
                }
            }
        }
        let Some((k, s, _)) = worst else { return };
        let mut second = pieces[k];
        pieces[k].end_m = s;
        second.start_m = s;
        pieces.insert(k + 1, second);
    }
}

/// Least-squares knot values of a continuous piecewise-linear z(s) with
/// the given knots (increasing), with a tiny second-difference penalty so
/// that knots with no station between them stay determined.
pub fn linear_spline(p: &[ProfilePoint], knots: &[f64]) -> Vec<f64> {
    let m = knots.len();
    if m < 2 || p.is_empty() {
        return vec![p.first().map_or(0.0, |q| q.z); m];
    }
    let mut a = BandMatrix::zeros(m, 2);
    let mut rhs = vec![0.0f64; m];
    let mut k = 0;
    for q in p {
        while k + 2 < m && q.s > knots[k + 1] {
            k += 1;
        }
        let h = knots[k + 1] - knots[k];
        let t = if h > 0.0 {
            ((q.s - knots[k]) / h).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (w0, w1) = (1.0 - t, t);
        a.add(k, k, w0 * w0);
        a.add(k, k + 1, w0 * w1);
        a.add(k + 1, k + 1, w1 * w1);
        rhs[k] += w0 * q.z;
        rhs[k + 1] += w1 * q.z;
    }
    // λ Σ (z_{k−1} − 2 z_k + z_{k+1})², and every knot pinned as weakly to
    // its nearest station: the system stays definite with empty sections.
    let lambda = 1e-9;
    let w = [1.0, -2.0, 1.0];
    for k in 1..m - 1 {
        for i in 0..3 {
            for j in i..3 {
                a.add(k - 1 + i, k - 1 + j, lambda * w[i] * w[j]);
            }
        }
    }
    for (k, &s) in knots.iter().enumerate() {
        let i = p.partition_point(|q| q.s < s).min(p.len() - 1);
        a.add(k, k, lambda);
        rhs[k] += lambda * p[i].z;
    }
    a.solve(&rhs).unwrap_or_else(|| {
        knots
            .iter()
            .map(|&s| p[p.partition_point(|q| q.s < s).min(p.len() - 1)].z)
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_spline_reproduces_a_broken_line() {
        let p: Vec<ProfilePoint> = (0..=50)
            .map(|k| {
                let s = 2.0 * k as f64;
                ProfilePoint {
                    s,
                    x: s,
                    y: 0.0,
                    z: if s < 40.0 {
                        0.1 * s
                    } else {
                        4.0 - 0.05 * (s - 40.0)
                    },
                    chord_sag_m2: 0.0,
                }
            })
            .collect();
        let z = linear_spline(&p, &[0.0, 40.0, 100.0]);
        assert!(
            (z[0] - 0.0).abs() < 1e-6 && (z[1] - 4.0).abs() < 1e-6 && (z[2] - 1.0).abs() < 1e-6,
            "{z:?}"
        );
        // A knot pair with no station between them stays determined.
        let z = linear_spline(&p, &[0.0, 40.0, 40.5, 100.0]);
        assert!(z.iter().all(|v| v.is_finite()), "{z:?}");
    }
}
