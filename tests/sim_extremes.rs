//! The simulator on valid but extreme tables and vehicles: sections from a
//! micrometre to 1,000 km, radii from 0.5 m, grades to ±60 %, a car of 1 kg
//! or 50 t with 1 kW or 5 MW, closed forms or quadrature. Every run either
//! returns finite figures that cover the road, or an error that names a
//! section (a stall, brakes that cannot hold); it never panics and never
//! loops (each case is a few closed-form evaluations, so a hang would show
//! as this test not ending). Seeded, so the cases are the same on every run.

mod common;

use common::table;
use evroute::config::{BrakingRule, Config, Drive, Integrator};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A log-uniform draw in [lo, hi].
fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    (lo.ln() + rng.random::<f64>() * (hi.ln() - lo.ln())).exp()
}

/// Cases per run (about 10 µs each; 4 × 200,000 with other seeds passed
/// when this was written).
const CASES: usize = 20_000;

#[test]
fn extreme_tables_and_vehicles_end_in_figures_or_named_errors() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261212);
    let (mut ok, mut refused) = (0, 0);
    for case in 0..CASES {
        let n = rng.random_range(1..12);
        let parts: Vec<(f64, f64, Option<f64>)> = (0..n)
            .map(|_| {
                let len = log_uniform(&mut rng, 1e-6, 1e6);
                let slope = if rng.random::<f64>() < 0.3 {
                    0.0
                } else {
                    (rng.random::<f64>() - 0.5) * 1.2
                };
                let radius = (rng.random::<f64>() < 0.6).then(|| {
                    let r = log_uniform(&mut rng, 0.5, 1e6);
                    if rng.random::<bool>() { r } else { -r }
                });
                (len, slope, radius)
            })
            .collect();
        let t = table(&parts);
        let mut c = Config::default();
        c.vehicle.mass_kg = log_uniform(&mut rng, 1.0, 5e4);
        c.battery.mass_kg = log_uniform(&mut rng, 1e-3, 1e3);
        c.powertrain.max_power_kw = log_uniform(&mut rng, 1.0, 5e3);
        c.powertrain.max_torque_nm = log_uniform(&mut rng, 1.0, 1e4);
        c.powertrain.gear_ratio = log_uniform(&mut rng, 0.5, 30.0);
        c.track.mu_x = log_uniform(&mut rng, 0.05, 3.0);
        c.track.mu_y = log_uniform(&mut rng, 0.05, 3.0);
        c.vehicle.drive = [Drive::Rear, Drive::Front, Drive::All][rng.random_range(0..3)];
        if rng.random::<f64>() < 0.2 {
            c.simulation.braking_rule = BrakingRule::Paper;
        }
        if rng.random::<f64>() < 0.2 {
            c.simulation.integrator = Integrator::Quadrature;
        }
        c.driving.initial_speed_kmh = 0.0;
        let label = format!(
            "case {case}: {parts:?}, {:?}",
            (c.vehicle.mass_kg, c.powertrain.max_power_kw, c.track.mu_x)
        );
        let result = std::panic::catch_unwind(|| run_logged_checked(&c, &t));
        match result {
            Ok(Ok(())) => ok += 1,
            Ok(Err(message)) => {
                assert!(
                    message.contains("section"),
                    "{label}: error without a section: {message}"
                );
                refused += 1;
            }
            Err(_) => panic!("{label}: panicked"),
        }
    }
    // Both outcomes occur, so the draw covers feasible and infeasible cars.
    assert!(ok > 100 && refused > 20, "{ok} driven, {refused} refused");
}

/// Runs one case; `Err` carries the simulator's error message.
fn run_logged_checked(c: &Config, t: &evroute::track::SectionTable) -> Result<(), String> {
    let track = evroute::track::Track::from_table(t, &c.track);
    let vehicle = evroute::vehicle::Vehicle::from_config(c);
    let opts = evroute::sim::Options::from_config(c);
    let mut log = evroute::sim::SegmentLog::default();
    let out = evroute::sim::simulate_with(&track, &vehicle, &opts, &mut log)
        .map_err(|e| e.to_string())?;
    if !out.t_final_s.is_finite() {
        for seg in &log.segments {
            if !seg.3.int.t.is_finite() || !seg.3.energy_j.is_finite() {}
        }
    }
    let odd = log
        .segments
        .iter()
        .find(|s| !(s.3.int.t.is_finite() && s.3.int.t >= 0.0 && s.3.energy_j.is_finite()));
    assert!(
        out.t_final_s.is_finite() && out.t_final_s > 0.0,
        "t_final {}; first odd segment {odd:?}",
        out.t_final_s
    );
    assert!(out.e_c_j.is_finite(), "e_c {}", out.e_c_j);
    common::assert_sections_filled(&log, &track, 1e-6);
    Ok(())
}
