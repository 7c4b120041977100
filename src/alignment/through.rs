//! A plan through dense samples of a smooth curve: a chain of clothoids,
//! one between each two samples, whose curvature is linear between them.
//!
//! Each sample's tangent heading is the mean of its two chords' headings;
//! a piece's mean curvature is its turn over its length, and the curvature
//! at a sample the mean of its two pieces'. The chained headings so stay
//! within a quarter piece's turn of the samples': the chain does not drift
//! from them however long it is. Used for the axis through a real road's
//! nodes (`synth::polyline`) and for the smoothed axis of the stations
//! (`track::smooth_plan`).

use super::{PlanElement, StartPose};

/// Tangent heading at every sample: the mean of the neighbouring chords'
/// (unwrapped), extrapolated at the ends. Needs at least 3 samples.
pub fn tangent_headings(samples: &[[f64; 2]]) -> Vec<f64> {
    let mut chord: Vec<f64> = samples
        .windows(2)
        .map(|w| (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]))
        .collect();
    for k in 1..chord.len() {
        let turn = (chord[k] - chord[k - 1] + std::f64::consts::PI)
            .rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        chord[k] = chord[k - 1] + turn;
    }
    let m = chord.len();
    let mut out = Vec::with_capacity(m + 1);
    out.push(chord[0] - 0.5 * (chord[1] - chord[0]));
    for k in 1..m {
        out.push(0.5 * (chord[k - 1] + chord[k]));
    }
    out.push(chord[m - 1] + 0.5 * (chord[m - 1] - chord[m - 2]));
    out
}

/// Clothoids between consecutive samples of headings `theta`, piece `k`
/// of length `lengths_m[k]` (`theta.len() == lengths_m.len() + 1`).
pub fn clothoid_chain(theta: &[f64], lengths_m: &[f64]) -> Vec<PlanElement> {
    let mean: Vec<f64> = theta
        .windows(2)
        .zip(lengths_m)
        .map(|(w, h)| (w[1] - w[0]) / h)
        .collect();
    let m = mean.len();
    let kappa_at = |k: usize| -> f64 {
        if k == 0 {
            mean[0]
        } else if k == m {
            mean[m - 1]
        } else {
            0.5 * (mean[k - 1] + mean[k])
        }
    };
    let mut s = 0.0;
    (0..m)
        .map(|k| {
            let e = PlanElement {
                s_ini_m: s,
                length_m: lengths_m[k],
                curvature_ini_per_m: kappa_at(k),
                curvature_final_per_m: kappa_at(k + 1),
            };
            s += lengths_m[k];
            e
        })
        .collect()
}

/// The clothoid chain through `samples` (at least 3, consecutive ones
/// distinct): the start pose and one element per chord, each as long as
/// the circular arc through its chord with the chord's turn (c·(δ/2)/sin(δ/2)
/// for a turn δ between the end tangents).
pub fn chain_through(samples: &[[f64; 2]]) -> (StartPose, Vec<PlanElement>) {
    let theta = tangent_headings(samples);
    let lengths: Vec<f64> = samples
        .windows(2)
        .zip(theta.windows(2))
        .map(|(p, t)| {
            let chord = (p[1][0] - p[0][0]).hypot(p[1][1] - p[0][1]);
            let half = 0.5 * (t[1] - t[0]);
            // sin(x)/x → 1 as x → 0: the arc is the chord.
            if half.abs() < 1e-8 {
                chord
            } else {
                chord * half / half.sin()
            }
        })
        .collect();
    let start = StartPose {
        x_m: samples[0][0],
        y_m: samples[0][1],
        heading_rad: theta[0],
    };
    (start, clothoid_chain(&theta, &lengths))
}

#[cfg(test)]
mod tests {
    use super::super::{Alignment, VerticalElement};
    use super::*;

    #[test]
    fn samples_of_a_circle_give_its_curvature_and_points() {
        // Samples every 10° (R = 30 m: chord 5.23 m) of a circle.
        let r = 30.0;
        let samples: Vec<[f64; 2]> = (0..=18)
            .map(|i| {
                let t = f64::from(i) * 10f64.to_radians();
                [r * t.sin(), r * (1.0 - t.cos())]
            })
            .collect();
        let (start, plan) = chain_through(&samples);
        let len: f64 = plan.iter().map(|e| e.length_m).sum();
        // Exact arc lengths: π R for the half circle.
        assert!((len - std::f64::consts::PI * r).abs() < 1e-9, "{len}");
        for e in &plan {
            assert!((e.curvature_ini_per_m * r - 1.0).abs() < 1e-9);
            assert!((e.curvature_final_per_m * r - 1.0).abs() < 1e-9);
        }
        let profile = vec![VerticalElement {
            s_ini_m: 0.0,
            length_m: len,
            z_ini_m: 0.0,
            grade_ini: 0.0,
            grade_final: 0.0,
        }];
        let a = Alignment::new(start, plan, profile).unwrap();
        let end = a.pose_at(len);
        assert!((end.0 - 0.0).abs() < 1e-9 && (end.1 - 2.0 * r).abs() < 1e-9);
    }

    #[test]
    fn a_straight_is_lines() {
        let samples: Vec<[f64; 2]> = (0..5).map(|i| [f64::from(i) * 2.0, 1.0]).collect();
        let (start, plan) = chain_through(&samples);
        assert_eq!(start.heading_rad, 0.0);
        assert!(plan.iter().all(|e| e.curvature_ini_per_m == 0.0
            && e.curvature_final_per_m == 0.0
            && (e.length_m - 2.0).abs() < 1e-12));
    }
}
