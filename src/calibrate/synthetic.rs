//! Logs the simulator makes with known parameters and seeded noise: the
//! calibration's test traces and the example log in `data/`.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::model::speeds_at;
use super::telemetry::Sample;
use crate::config::Config;
use crate::error::Result;
use crate::sim::{Options, SegmentLog, simulate_with, trace};
use crate::track::{SectionTable, Track};
use crate::vehicle::Vehicle;

/// A standard normal draw (Box–Muller).
pub fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The simulated speed every `step_m` from the start to the end of the
/// road, plus Gaussian noise of `noise_ms` (m/s) drawn from `seed`; speeds
/// below zero are clipped as a logger's would be.
pub fn distance_log(
    config: &Config,
    table: &SectionTable,
    step_m: f64,
    noise_ms: f64,
    seed: u64,
) -> Result<Vec<Sample>> {
    let n = (table.length_m() / step_m).floor() as usize;
    let stations: Vec<f64> = (0..=n).map(|i| i as f64 * step_m).collect();
    let v = speeds_at(config, table, &stations)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    Ok(stations
        .iter()
        .zip(v)
        .map(|(&s_m, v)| Sample {
            s_m,
            t_s: None,
            v_ms: (v + noise_ms * gauss(&mut rng)).max(0.0),
            lat_accel_ms2: None,
            z_m: None,
        })
        .collect())
}

/// The simulated run sampled every `dt_s` seconds (distance and speed
/// interpolated in time from a 0.5 m trace), speed noise as [`distance_log`].
pub fn time_log(
    config: &Config,
    table: &SectionTable,
    dt_s: f64,
    noise_ms: f64,
    seed: u64,
) -> Result<Vec<Sample>> {
    let track = Track::from_table(table, &config.track);
    let vehicle = Vehicle::from_config(config);
    let opts = Options::from_config(config);
    let mut log = SegmentLog::default();
    simulate_with(&track, &vehicle, &opts, &mut log)?;
    let rows = trace::sample(&log, &track, &vehicle, 0.5, opts.tol, opts.panels);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    let mut k = 0;
    let t_end = rows.last().map_or(0.0, |r| r.t_s);
    let mut i = 0;
    while i as f64 * dt_s <= t_end {
        let t = i as f64 * dt_s;
        i += 1;
        while k + 2 < rows.len() && rows[k + 1].t_s <= t {
            k += 1;
        }
        let (a, b) = (&rows[k], &rows[(k + 1).min(rows.len() - 1)]);
        let w = if b.t_s > a.t_s {
            ((t - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let v = a.v_ms + w * (b.v_ms - a.v_ms);
        out.push(Sample {
            s_m: a.s_m + w * (b.s_m - a.s_m),
            t_s: Some(t),
            v_ms: (v + noise_ms * gauss(&mut rng)).max(0.0),
            lat_accel_ms2: None,
            z_m: None,
        });
    }
    Ok(out)
}
