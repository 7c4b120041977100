//! A human driver, for testing the calibration on a log the plain model
//! cannot reproduce: he uses a varying share of the grip along the road,
//! lifts off early before braking, and pauses traction at gear shifts.
//!
//! Time-stepped (not exact: the simulator's closed forms assume the
//! model's ideal driver). His ceiling is the exact simulator's speed
//! profile on the road with each section's μ_x and μ_y scaled by his grip
//! use there; below it he drives with that section's traction envelope
//! (`SectionModel::traction_accel`), coasts (resistance only) for
//! `lift_s` seconds of speed before the ceiling falls below his speed, and
//! coasts for `shift_pause_s` each time his speed crosses a shift speed in
//! traction. On the ceiling he follows it (braking or cornering at it).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::model::speeds_at;
use super::synthetic::gauss;
use super::telemetry::Sample;
use crate::config::Config;
use crate::error::{Error, Result};
use crate::sim::Options;
use crate::sim::forces::{Braking, SectionModel, resistance};
use crate::track::{SectionTable, Track};
use crate::vehicle::Vehicle;

/// How the driver departs from the model's ideal driver.
#[derive(Debug, Clone, PartialEq)]
pub struct Driver {
    /// Lowest and highest share of μ_x, μ_y he uses; each section draws
    /// its share uniformly between them.
    pub grip_use: (f64, f64),
    /// How long before the ceiling falls below his speed he lifts off (s).
    pub lift_s: f64,
    /// Speeds at which he shifts, in traction (m/s).
    pub shift_speeds_ms: Vec<f64>,
    /// Traction pause of each shift (s).
    pub shift_pause_s: f64,
    /// Seed of the grip-use draws and of the speed noise.
    pub seed: u64,
}

impl Driver {
    /// The model's ideal driver (all grip, no lift, no shifts).
    pub fn ideal(seed: u64) -> Driver {
        Driver {
            grip_use: (1.0, 1.0),
            lift_s: 0.0,
            shift_speeds_ms: Vec::new(),
            shift_pause_s: 0.0,
            seed,
        }
    }
}

/// Integration step (s).
const DT_S: f64 = 0.001;
/// Resolution of the ceiling profile (m).
const CEILING_STEP_M: f64 = 0.25;

/// The driver's run, logged every `log_dt_s` with speed noise `noise_ms`:
/// distance, time, speed, lateral acceleration v²/r and elevation.
pub fn drive(
    config: &Config,
    table: &SectionTable,
    driver: &Driver,
    log_dt_s: f64,
    noise_ms: f64,
) -> Result<Vec<Sample>> {
    let mut rng = ChaCha8Rng::seed_from_u64(driver.seed);
    let (lo, hi) = driver.grip_use;
    let mut own = table.clone();
    for s in &mut own.sections {
        let f = lo + (hi - lo) * rng.random::<f64>();
        s.mu_x = Some(f * s.mu_x.unwrap_or(config.track.mu_x));
        s.mu_y = Some(f * s.mu_y.unwrap_or(config.track.mu_y));
    }
    let length_m = own.length_m();
    let n = (length_m / CEILING_STEP_M).ceil() as usize;
    let grid: Vec<f64> = (0..=n)
        .map(|i| (i as f64 * CEILING_STEP_M).min(length_m))
        .collect();
    // Interpolated in v², which is linear in s under a constant force (a
    // launch from rest follows √s, which a chord in v would cut short).
    let ceiling_u: Vec<f64> = speeds_at(config, &own, &grid)?
        .iter()
        .map(|v| v * v)
        .collect();
    let ceiling_at = |s: f64| {
        let x = (s / CEILING_STEP_M).clamp(0.0, n as f64);
        let i = (x.floor() as usize).min(n.saturating_sub(1));
        let w = x - i as f64;
        (ceiling_u[i] + w * (ceiling_u[(i + 1).min(n)] - ceiling_u[i])).sqrt()
    };
    let track = Track::from_table(&own, &config.track);
    let vehicle = Vehicle::from_config(config);
    let method = Options::from_config(config).method;
    let brakes: Vec<Braking> = track
        .sections
        .iter()
        .map(|sec| Braking::of_section(&vehicle, sec, method))
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| Error::Numerical {
            what: "calibrate driver",
            message: "a section cannot be braked on".into(),
        })?;
    let models: Vec<SectionModel> = track
        .sections
        .iter()
        .zip(&brakes)
        .map(|(sec, b)| SectionModel::with_braking(&vehicle, sec, method, b))
        .collect();
    let m_eff = vehicle.effective_mass_kg();
    let (mut s, mut v, mut t) = (0.0f64, vehicle.initial_speed_ms, 0.0f64);
    let (mut pause_left, mut next_log, mut i) = (0.0f64, 0.0f64, 0usize);
    let mut armed = vec![true; driver.shift_speeds_ms.len()];
    let mut out = Vec::new();
    let steps_max = 10_000_000usize;
    for _ in 0..steps_max {
        while i + 1 < track.sections.len()
            && s >= track.sections[i].x_ini_m - track.sections[0].x_ini_m
                + track.sections[i].length_m
        {
            i += 1;
        }
        let sec = &track.sections[i];
        if t >= next_log - 1e-12 {
            let lat = sec.radius_m.map_or(0.0, |r| v * v / r.abs());
            let z = own.sections[i].z_ini_m
                + (s - (sec.x_ini_m - track.sections[0].x_ini_m)).max(0.0) * sec.slope;
            out.push(Sample {
                s_m: s,
                t_s: Some(t),
                v_ms: (v + noise_ms * gauss(&mut rng)).max(0.0),
                lat_accel_ms2: Some(lat),
                z_m: Some(z),
            });
            next_log += log_dt_s;
        }
        if s >= length_m {
            return Ok(out);
        }
        let lifting = driver.lift_s > 0.0 && ceiling_at(s + v * driver.lift_s) < v - 1e-3;
        let coast = lifting || pause_left > 0.0;
        let a = if coast {
            -resistance(&vehicle, sec).at(v) / m_eff
        } else {
            models[i].traction_accel(v)
        };
        let mut v_new = (v + a * DT_S).max(0.0);
        let s_new = s + 0.5 * (v + v_new) * DT_S;
        v_new = v_new.min(ceiling_at(s_new));
        // A shift once per crossing: re-armed after slowing 3 m/s below it
        // (the downshift under braking).
        for (x, armed) in driver.shift_speeds_ms.iter().zip(armed.iter_mut()) {
            if !coast && *armed && v < *x && v_new >= *x {
                pause_left = driver.shift_pause_s;
                *armed = false;
            } else if v_new < x - 3.0 {
                *armed = true;
            }
        }
        pause_left -= DT_S;
        if v_new <= 0.0 && a <= 0.0 {
            return Err(Error::Numerical {
                what: "calibrate driver",
                message: format!("the driver stalls at s = {s:.1} m"),
            });
        }
        s = s_new;
        v = v_new;
        t += DT_S;
    }
    Err(Error::Numerical {
        what: "calibrate driver",
        message: "the run did not end within the step budget".into(),
    })
}
