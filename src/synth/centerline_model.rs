//! The given centerline's grades beside the digitized one
//! (`synth.centerline_model`, docs/VALIDATION.md "Relocating the road"):
//! a phone's GPS track and an OpenStreetMap way, drawn from the truth axis.
//! The road tests use the same generators.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::road::cross_section::AxisSample;

/// Driving speed of the GPS track (m/s): 60 km/h.
const GPS_SPEED_MPS: f64 = 60.0 / 3.6;
/// White noise of each fix, per coordinate (m).
const GPS_WHITE_M: f64 = 0.5;
/// Wandering bias, per coordinate (m), and its correlation length (m).
const GPS_BIAS_M: f64 = 1.4;
const GPS_BIAS_LENGTH_M: f64 = 200.0;
/// An OSM way gets a vertex every this turn of heading (rad) on a curve.
const OSM_TURN_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;
/// A change of curvature between samples above this (1/m) is a corner of
/// the way (a straight meeting an arc of R < 1 km).
const CURVATURE_JUMP_PER_M: f64 = 1e-3;

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * rng.random::<f64>()).cos()
}

/// The sample of `ax` (chainage ascending) nearest chainage `s`.
fn point_at(ax: &[AxisSample], s: f64) -> AxisSample {
    let i = ax.partition_point(|a| a.s_m < s).min(ax.len() - 1);
    if i > 0 && (s - ax[i - 1].s_m) < (ax[i].s_m - s) {
        ax[i - 1]
    } else {
        ax[i]
    }
}

fn along_normal(a: AxisSample, d: f64) -> (f64, f64) {
    (a.x - d * a.heading_rad.sin(), a.y + d * a.heading_rad.cos())
}

/// A GPS track: a fix every second at 60 km/h, white noise (σ 0.5 m) plus
/// a bias wandering as an AR(1) of 200 m correlation length (σ 1.4 m), in
/// x and y: about 1.5 m in all.
pub fn gps(ax: &[AxisSample], seed: u64) -> Vec<(f64, f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let end = ax.last().map_or(0.0, |a| a.s_m);
    let rho = (-GPS_SPEED_MPS / GPS_BIAS_LENGTH_M).exp();
    let mut bias = (GPS_BIAS_M * gauss(&mut rng), GPS_BIAS_M * gauss(&mut rng));
    let mut out = Vec::new();
    let mut s = 0.0;
    while s <= end {
        let a = point_at(ax, s);
        out.push((
            a.x + bias.0 + GPS_WHITE_M * gauss(&mut rng),
            a.y + bias.1 + GPS_WHITE_M * gauss(&mut rng),
        ));
        // The AR(1) step keeps the bias's σ stationary.
        let k = GPS_BIAS_M * (1.0 - rho * rho).sqrt();
        bias = (
            rho * bias.0 + k * gauss(&mut rng),
            rho * bias.1 + k * gauss(&mut rng),
        );
        s += GPS_SPEED_MPS;
    }
    out
}

/// An OpenStreetMap way: vertices only where the direction changes (at a
/// change of curvature, and every 10° of a curve), all drifting laterally
/// by two seeded waves (2.2 m over 900 m, 0.8 m over 350 m: up to 3 m).
pub fn osm(ax: &[AxisSample], seed: u64) -> Vec<(f64, f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (p1, p2) = (
        std::f64::consts::TAU * rng.random::<f64>(),
        std::f64::consts::TAU * rng.random::<f64>(),
    );
    let drift = |s: f64| {
        2.2 * (std::f64::consts::TAU * s / 900.0 + p1).sin()
            + 0.8 * (std::f64::consts::TAU * s / 350.0 + p2).sin()
    };
    let Some(first) = ax.first() else {
        return Vec::new();
    };
    let mut out = vec![along_normal(*first, drift(0.0))];
    let mut last_h = first.heading_rad;
    for w in ax.windows(2) {
        let (a, b) = (w[0], w[1]);
        // A jump of curvature (a clothoid's steady change is not one).
        let corner = (b.curvature_per_m - a.curvature_per_m).abs() > CURVATURE_JUMP_PER_M;
        if corner || (b.heading_rad - last_h).abs() >= OSM_TURN_RAD {
            out.push(along_normal(b, drift(b.s_m)));
            last_h = b.heading_rad;
        }
    }
    let l = *ax.last().expect("non-empty");
    out.push(along_normal(l, drift(l.s_m)));
    out
}
