//! Calibration from telemetry: traces the simulator makes with known
//! parameters plus seeded noise are fitted back.
//!
//! Tolerance: every fitted key within 3 of its standard errors of the
//! truth (a 0.3 % chance per key and seed if the errors are right), and the
//! standard errors themselves no larger than stated fractions of the value
//! (so "within 3 sd" cannot pass by a huge sd).

mod common;

use std::fmt::Write as _;

use evroute::calibrate::fit::Status;
use evroute::calibrate::synthetic::{distance_log, time_log};
use evroute::calibrate::telemetry::Sample;
use evroute::calibrate::{self, CalibrateOutput};
use evroute::config::Config;
use evroute::track::SectionTable;

/// 2.1 km: a climb, a hairpin, a long straight into a tight corner, a
/// second climb and a fast bend: grip-limited launch and braking, corners
/// at μ_y, power and drag on the straights.
fn road() -> SectionTable {
    common::table(&[
        (300.0, 0.02, None),
        (120.0, 0.0, Some(45.0)),
        (600.0, -0.01, None),
        (100.0, 0.01, Some(-35.0)),
        (450.0, 0.03, None),
        (120.0, 0.0, Some(90.0)),
        (400.0, 0.0, None),
    ])
}

/// The "true" car: the paper's, on a surface with less grip (so grip binds
/// in traction and in braking, below the driver's 13 m/s² cap).
fn truth() -> Config {
    let mut c = Config::default();
    c.track.mu_x = 1.1;
    c.track.mu_y = 1.3;
    c.vehicle.drag_coefficient = 0.30;
    c.vehicle.rolling_resistance = 0.015;
    c
}

/// Where the fit starts: every key 10–30 % off.
fn start(out_dir: &std::path::Path) -> Config {
    let mut c = truth();
    c.track.mu_x = 1.3;
    c.track.mu_y = 1.5;
    c.vehicle.drag_coefficient = 0.36;
    c.vehicle.rolling_resistance = 0.02;
    c.project.out_dir = out_dir.to_path_buf();
    c.calibrate.station_step_m = 4.0;
    c
}

const FOUR: [&str; 4] = [
    "track.mu_x",
    "track.mu_y",
    "vehicle.drag_coefficient",
    "vehicle.rolling_resistance",
];

fn write(dir: &std::path::Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write log");
    p
}

fn table_file(dir: &std::path::Path) -> std::path::PathBuf {
    let mut text = String::from("id,x_ini_m,x_final_m,z_ini_m,z_final_m,radius_m\n");
    for s in road().sections {
        let r = s.radius_m.map_or(String::new(), |r| r.to_string());
        let _ = writeln!(
            text,
            "{},{},{},{},{},{r}",
            s.id, s.x_ini_m, s.x_final_m, s.z_ini_m, s.z_final_m
        );
    }
    write(dir, "road.csv", &text)
}

/// A distance log as CSV with the speed in `unit` (factor from m/s).
fn distance_csv(samples: &[Sample], unit: &str, factor: f64) -> String {
    let mut text = format!("Distance (m),Speed ({unit})\n");
    for s in samples {
        let _ = writeln!(text, "{:.4},{:.9}", s.s_m, s.v_ms * factor);
    }
    text
}

fn run(dir: &std::path::Path, log: &std::path::Path, keys: &[&str]) -> CalibrateOutput {
    let keys: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
    calibrate::calibrate(&start(dir), log, Some(&table_file(dir)), Some(&keys)).expect("calibrates")
}

fn assert_recovers(out: &CalibrateOutput, what: &str) {
    let truth = truth();
    // Largest admissible sd as a fraction of the value, by key.
    let sd_limits = [0.05, 0.02, 0.10, 0.5];
    for (e, limit) in out.fit.estimates.iter().zip(sd_limits) {
        let p = evroute::calibrate::params::Param::by_key(e.key).unwrap();
        let true_value = p.get(&truth);
        assert_eq!(e.status, Status::Fitted, "{what}: {} {:?}", e.key, e.status);
        let sd = e.sd.expect("a fitted key has an sd");
        assert!(
            sd > 0.0 && sd < limit * true_value,
            "{what}: {} sd {sd} vs value {true_value}",
            e.key
        );
        assert!(
            (e.value - true_value).abs() < 3.0 * sd,
            "{what}: {} = {} ± {sd}, truth {true_value}",
            e.key,
            e.value
        );
    }
}

#[test]
fn a_noisy_distance_trace_gives_back_its_parameters_within_three_sd() {
    let dir = common::temp_dir("calib-distance");
    for seed in [1, 2] {
        let samples = distance_log(&truth(), &road(), 1.0, 0.15, seed).unwrap();
        let log = write(&dir, "log.csv", &distance_csv(&samples, "m/s", 1.0));
        let out = run(&dir, &log, &FOUR);
        assert_recovers(&out, &format!("seed {seed}"));
        // The residual sd estimates the noise: 0.15 m/s, within 15 %.
        assert!(
            (out.fit.residual_sd_ms / 0.15 - 1.0).abs() < 0.15,
            "s = {}",
            out.fit.residual_sd_ms
        );
        assert!(out.fit.rms_start_ms > 3.0 * out.fit.residual_sd_ms);
    }
}

#[test]
fn a_trace_in_time_is_integrated_to_distance_and_fitted() {
    let dir = common::temp_dir("calib-time");
    let samples = time_log(&truth(), &road(), 0.1, 0.1, 7).unwrap();
    let mut text = String::from("Time (s),Speed (km/h)\n");
    for s in &samples {
        let _ = writeln!(text, "{:.3},{:.6}", s.t_s.unwrap(), s.v_ms * 3.6);
    }
    let log = write(&dir, "time.csv", &text);
    let out = run(&dir, &log, &FOUR);
    assert_eq!(
        out.telemetry.axis,
        evroute::calibrate::telemetry::Axis::Time
    );
    // The integrated distance ends within 3 m of the road's 2,090 m.
    let end = out.telemetry.samples.last().unwrap().s_m;
    assert!((end - 2090.0).abs() < 3.0, "integrated distance {end}");
    assert_recovers(&out, "time trace");
}

#[test]
fn km_h_and_mph_headers_give_the_same_fit_as_m_s() {
    let dir = common::temp_dir("calib-units");
    let samples = distance_log(&truth(), &road(), 1.0, 0.15, 3).unwrap();
    let fits: Vec<Vec<f64>> = [("m/s", 1.0), ("km/h", 3.6), ("mph", 1.0 / 0.447_04)]
        .iter()
        .map(|&(unit, factor)| {
            let log = write(&dir, "units.csv", &distance_csv(&samples, unit, factor));
            let out = run(&dir, &log, &FOUR[1..3]);
            out.fit.estimates.iter().map(|e| e.value).collect()
        })
        .collect();
    for f in &fits[1..] {
        for (a, b) in f.iter().zip(&fits[0]) {
            assert!(((a - b) / b).abs() < 1e-6, "{f:?} vs {:?}", fits[0]);
        }
    }
}

#[test]
fn keys_the_speed_trace_cannot_see_are_reported_not_fitted() {
    let dir = common::temp_dir("calib-unidentifiable");
    let samples = distance_log(&truth(), &road(), 1.0, 0.15, 4).unwrap();
    let log = write(&dir, "log.csv", &distance_csv(&samples, "m/s", 1.0));
    // η_m scales battery power only; C_x and A_f enter only as C_x A_f.
    let out = run(
        &dir,
        &log,
        &[
            "track.mu_y",
            "powertrain.motor_efficiency",
            "vehicle.drag_coefficient",
            "vehicle.frontal_area_m2",
        ],
    );
    let by_key = |k: &str| out.fit.estimates.iter().find(|e| e.key == k).unwrap();
    let eta = by_key("powertrain.motor_efficiency");
    assert!(matches!(eta.status, Status::NotIdentifiable(_)), "{eta:?}");
    assert_eq!(eta.sd, None);
    assert_eq!(eta.value, 0.92, "held at the configured value");
    let (cx, af) = (
        by_key("vehicle.drag_coefficient"),
        by_key("vehicle.frontal_area_m2"),
    );
    let held: Vec<_> = [cx, af]
        .into_iter()
        .filter(|e| matches!(e.status, Status::NotIdentifiable(_)))
        .collect();
    assert_eq!(
        held.len(),
        1,
        "exactly one of C_x, A_f is held: {cx:?} {af:?}"
    );
    // The other carries the drag area: C_x A_f within 3 sd of 0.3 × 1.21.
    let fitted = if held[0].key == cx.key { af } else { cx };
    let other = if held[0].key == cx.key { 0.36 } else { 1.21 };
    let sd = fitted.sd.unwrap();
    assert!(
        (fitted.value * other - 0.363).abs() < 3.0 * sd * other,
        "{fitted:?}"
    );
    assert!(
        out.warnings
            .iter()
            .any(|w| w.contains("motor_efficiency is not identifiable")),
        "{:?}",
        out.warnings
    );
}

#[test]
fn the_default_keys_on_the_default_car_hold_mu_x_and_fit_the_brakes() {
    // The paper's car at μ_x = 1.891 is torque-limited in traction and brakes
    // at the driver's 13 m/s² cap: μ_x leaves no mark on its speed trace.
    let dir = common::temp_dir("calib-default");
    let mut t = Config::default();
    t.driving.max_braking_decel_ms2 = 11.0;
    let samples = distance_log(&t, &road(), 1.0, 0.15, 5).unwrap();
    let log = write(&dir, "log.csv", &distance_csv(&samples, "m/s", 1.0));
    let mut c = Config::default();
    c.project.out_dir = dir.clone();
    let out = calibrate::calibrate(&c, &log, Some(&table_file(&dir)), None).unwrap();
    let by_key = |k: &str| out.fit.estimates.iter().find(|e| e.key == k).unwrap();
    assert!(matches!(
        by_key("track.mu_x").status,
        Status::NotIdentifiable(_)
    ));
    let brake = by_key("driving.max_braking_decel_ms2");
    let sd = brake.sd.unwrap();
    assert!(
        (brake.value - 11.0).abs() < 3.0 * sd && sd < 0.5,
        "{brake:?}"
    );
}

#[test]
fn the_command_writes_its_files_and_json() {
    let dir = common::temp_dir("calib-cli");
    let samples = distance_log(&truth(), &road(), 1.0, 0.15, 6).unwrap();
    let log = write(&dir, "log.csv", &distance_csv(&samples, "km/h", 3.6));
    let table = table_file(&dir);
    let out = common::evroute(
        &dir,
        &[
            "calibrate",
            "--telemetry",
            log.to_str().unwrap(),
            "--sections",
            table.to_str().unwrap(),
            "--fit",
            "track.mu_y,vehicle.drag_coefficient",
            "--set",
            "track.mu_x=1.1",
            "--json",
        ],
        None,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let mu_y = &v["fitted"]["track.mu_y"];
    assert!((mu_y["value"].as_f64().unwrap() - 1.3).abs() < 3.0 * mu_y["sd"].as_f64().unwrap());
    for f in [
        "calibration.json",
        "calibrated.toml",
        "calibration.csv",
        "calibration.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    // The snippet is TOML whose values reload into a config.
    let snippet = std::fs::read_to_string(dir.join("calibrated.toml")).unwrap();
    let parsed: toml::Table = toml::from_str(&snippet).expect("calibrated.toml parses");
    let fitted = parsed["track"]["mu_y"].as_float().unwrap();
    assert_eq!(fitted, mu_y["value"].as_f64().unwrap());
    // An unknown key is an error naming it and the accepted ones.
    let bad = common::evroute(
        &dir,
        &[
            "calibrate",
            "--telemetry",
            log.to_str().unwrap(),
            "--sections",
            table.to_str().unwrap(),
            "--fit",
            "vehicle.colour",
        ],
        None,
    );
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("vehicle.colour") && err.contains("track.mu_y"),
        "{err}"
    );
}

#[test]
fn the_ideal_time_stepped_driver_reproduces_the_exact_simulation() {
    // The driver model behind docs/VALIDATION.md's human-driver logs: with
    // all the grip, no lift and no shifts it must drive the model's run
    // (1 ms steps: t_final within 0.2 %, speeds within 0.3 m/s RMS).
    use evroute::calibrate::driver::{Driver, drive};
    let c = truth();
    let samples = drive(&c, &road(), &Driver::ideal(1), 0.1, 0.0).unwrap();
    let t_end = samples.last().unwrap().t_s.unwrap();
    let exact = common::run(&c, &road()).unwrap().t_final_s;
    assert!(((t_end - exact) / exact).abs() < 2e-3, "{t_end} vs {exact}");
    let stations: Vec<f64> = samples.iter().map(|s| s.s_m.min(2090.0)).collect();
    let v = evroute::calibrate::model::speeds_at(&c, &road(), &stations).unwrap();
    let rms = (samples
        .iter()
        .zip(&v)
        .map(|(s, v)| (s.v_ms - v).powi(2))
        .sum::<f64>()
        / v.len() as f64)
        .sqrt();
    assert!(rms < 0.3, "RMS {rms}");
}
