//! The binary: `evroute simulate` output contract and error behaviour.

mod common;

use common::temp_dir;
use std::path::Path;

fn evroute(dir: &Path, args: &[&str]) -> std::process::Output {
    common::evroute(dir, args, None)
}

#[test]
fn simulate_json_has_exactly_the_contract_keys() {
    let dir = temp_dir("cli-json");
    let out = evroute(&dir, &["simulate", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "e_b_kwh",
            "e_c_kwh",
            "energy_error_kwh",
            "t_final_s",
            "time_error_s",
            "v_max_reached_kmh"
        ]
    );
    let t = obj["t_final_s"].as_f64().unwrap();
    let t_err = obj["time_error_s"].as_f64().unwrap();
    assert!((t_err - (168.5 - t).abs()).abs() < 1e-9);
    let e_b = obj["e_b_kwh"].as_f64().unwrap();
    assert!((e_b - 35.12 * 128.0 / 1000.0).abs() < 1e-12);

    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    assert_eq!(
        lines.next().unwrap(),
        "s_m,t_s,v_ms,a_ms2,regime,traction_force_n,battery_power_w,energy_j,section_id,limit"
    );
    let last: Vec<&str> = trace.lines().last().unwrap().split(',').collect();
    let t_last: f64 = last[1].parse().unwrap();
    assert!((t_last - t).abs() < 1e-4, "{t_last} vs {t}");
    let regimes: std::collections::BTreeSet<&str> = trace
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap())
        .collect();
    assert!(regimes.contains("1") && regimes.contains("2") && regimes.contains("4"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["t_final_s"].as_f64().unwrap(), t);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn human_output_and_set_overrides() {
    let dir = temp_dir("cli-human");
    let out = evroute(&dir, &["simulate", "--set", "battery.mass_kg=60"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("t_final_s") && text.contains("wrote"),
        "{text}"
    );
    assert!(text.contains("e_b_kwh           7.680000"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn failed_run_leaves_previous_outputs_intact() {
    let dir = temp_dir("cli-intact");
    assert!(evroute(&dir, &["simulate"]).status.success());
    let before = std::fs::read(dir.join("trace.csv")).unwrap();
    // A bad table and a car that stalls both fail without touching out/.
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "id,x_ini_m,radius_m,z_m\n1,0,0,0\n").unwrap();
    let out = evroute(&dir, &["simulate", "--sections", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.csv") && err.contains("radius_m"), "{err}");
    let out = evroute(&dir, &["simulate", "--set", "powertrain.max_torque_nm=5"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("stalls"));
    assert_eq!(std::fs::read(dir.join("trace.csv")).unwrap(), before);
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn missing_config_and_table_files_are_named() {
    let dir = temp_dir("cli-missing");
    let out = evroute(&dir, &["--config", "nope.toml", "simulate"]);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("nope.toml") && e.contains("--config PATH"),
        "{e}"
    );
    let out = evroute(&dir, &["simulate", "--sections", "nope.csv"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.csv"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `evroute run` on a config with no survey and no table to synthesize one
/// from (a design on section tables alone) names `synth.sections` and says
/// what to run instead.
#[test]
fn run_without_a_survey_says_what_to_run() {
    let dir = temp_dir("cli-no-survey");
    let cfg = dir.join("tables.toml");
    std::fs::write(&cfg, "[project]\nname = \"tables only\"\n").unwrap();
    let out = evroute(&dir, &["--config", cfg.to_str().unwrap(), "run"]);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("synth.sections") && e.contains("evroute optimize --config"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
