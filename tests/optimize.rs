//! The chassis design problem and `evroute optimize`.

mod common;

use common::temp_dir;
use std::path::Path;

use evroute::config::{Config, Formulation};
use evroute::opt::chassis::{ChassisProblem, aux};
use evroute::opt::problem::Problem;
use evroute::sim::stage::{J_PER_KWH, load_table};
use evroute::track::Track;

fn problem(sets: &[&str]) -> evroute::Result<ChassisProblem> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let c = Config::from_toml_str("", "t".as_ref(), &sets)?;
    let table = load_table(
        &c,
        Some(concat!(env!("CARGO_MANIFEST_DIR"), "/data/appendix_a.csv").as_ref()),
    )?;
    ChassisProblem::new(&c, Track::from_table(&table.table, &c.track))
}

#[test]
fn paper_objectives_are_eq_1_3_and_59() {
    let p = problem(&[]).unwrap();
    assert_eq!(p.keys(), ["battery.mass_kg", "powertrain.gear_ratio"]);
    let x = [35.12, 4.011];
    let e = p.evaluate(&x);
    let out = p.simulate(&x).unwrap();
    let e_c = out.e_c_j / J_PER_KWH;
    let e_b = 35.12 * 128.0 / 1000.0;
    assert_eq!(e.objectives.len(), 3);
    assert!((e.objectives[0] - (168.5 - out.t_final_s).abs()).abs() < 1e-12);
    assert!((e.objectives[1] - (e_c - e_b).abs()).abs() < 1e-12);
    assert!((e.objectives[2] - e_c).abs() < 1e-12);
    assert_eq!(e.violation, 0.0);
    assert_eq!(e.aux[aux::T_FINAL_S], out.t_final_s);
}

#[test]
fn constrained_violation_measures_time_and_energy_shortfall() {
    let p = problem(&[
        "optimization.formulation=\"constrained\"",
        "track.mu_x=1.5",
        "track.mu_y=1.5",
    ])
    .unwrap();
    assert_eq!(p.n_objectives(), 2);
    // At μ = 1.5 no design reaches 168.5 s: violated by (t − t_ref)/t_ref.
    let e = p.evaluate(&[35.12, 4.011]);
    let t = e.aux[aux::T_FINAL_S];
    assert!(t > 168.5);
    let usable = e.aux[aux::USABLE_KWH];
    let expected = (t - 168.5) / 168.5 + (e.aux[aux::E_C_KWH] - usable).max(0.0) / usable;
    assert!((e.violation - expected).abs() < 1e-12);
    assert_eq!(e.objectives[1], 35.12);
    // A small battery also misses the energy budget.
    let small = p.evaluate(&[5.0, 4.011]);
    assert!(small.aux[aux::E_C_KWH] > small.aux[aux::USABLE_KWH]);
    assert!(small.violation > (small.aux[aux::T_FINAL_S] - 168.5) / 168.5);
}

#[test]
fn undrivable_designs_are_infeasible_not_errors() {
    let p =
        problem(&["optimization.variables={\"powertrain.max_torque_nm\" = [1.0, 400.0]}"]).unwrap();
    let e = p.evaluate(&[1.0]);
    assert!(e.violation > 0.0 && e.aux[aux::FAILED] == 1.0);
    let ok = p.evaluate(&[350.0]);
    assert!(ok.violation == 0.0 && ok.aux[aux::FAILED] == 0.0);
}

#[test]
fn bad_design_variables_name_the_key() {
    let err = problem(&["optimization.variables={\"vehicle.drive\" = [0.0, 1.0]}"])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("vehicle.drive") && err.contains("battery.mass_kg"),
        "{err}"
    );
    let err = problem(&["optimization.variables={\"powertrain.gear_ratio\" = [0.0, 5.0]}"])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("powertrain.gear_ratio") && err.contains("bound 0"),
        "{err}"
    );
    let err = problem(&["optimization.variables={}"])
        .unwrap_err()
        .to_string();
    assert!(err.contains("no design variables"), "{err}");
}

#[test]
fn formulation_parses() {
    let c = Config::from_toml_str(
        "",
        "t".as_ref(),
        &["optimization.formulation=constrained".into()],
    )
    .unwrap();
    assert_eq!(c.optimization.formulation, Formulation::Constrained);
}

fn evroute(dir: &Path, args: &[&str], threads: &str) -> std::process::Output {
    common::evroute(dir, args, Some(threads))
}

const SHORT: &[&str] = &[
    "--set",
    "optimization.max_generations=25",
    "--set",
    "track.mu_x=1.891",
    "--set",
    "track.mu_y=1.891",
];

#[test]
fn optimize_json_files_and_reproducibility() {
    let dir = temp_dir("opt-json");
    let mut args = vec!["optimize", "--json"];
    args.extend_from_slice(SHORT);
    let out = evroute(&dir, &args, "1");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "battery_mass_kg",
            "cost",
            "de_c_dt_ref_wh_per_s",
            "e_c_kwh",
            "evaluations",
            "feasible",
            "gear_ratio",
            "generations",
            "headline",
            "pareto_size",
            "reach",
            "refine",
            "refine_evaluations",
            "refine_note",
            "refined",
            "reused_evaluations",
            "sections",
            "sensitivity",
            "stop_reason",
            "t_final_s",
            "unrefined_battery_mass_kg",
            "unrefined_e_c_kwh",
            "unrefined_gear_ratio",
            "unrefined_t_final_s"
        ]
    );
    assert_eq!(obj["generations"], 25);
    // Every design of every generation is either simulated or a repeat.
    let simulated = obj["evaluations"].as_u64().unwrap();
    let reused = obj["reused_evaluations"].as_u64().unwrap();
    assert_eq!(simulated + reused, 25 * 30);
    assert!(reused < 25 * 30 / 10, "{reused} repeats");
    assert_eq!(obj["stop_reason"], "max_generations");
    let m_b = obj["battery_mass_kg"].as_f64().unwrap();
    assert!((5.0..=100.0).contains(&m_b));

    // design.toml is a usable config that reproduces the chosen design.
    let design = dir.join("design.toml");
    let sim = evroute(
        &dir,
        &["--config", design.to_str().unwrap(), "simulate", "--json"],
        "1",
    );
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let s: serde_json::Value = serde_json::from_slice(&sim.stdout).unwrap();
    assert_eq!(s["t_final_s"].as_f64(), obj["t_final_s"].as_f64());

    // pareto.csv: header + pareto_size rows.
    let pareto = std::fs::read_to_string(dir.join("pareto.csv")).unwrap();
    let header = pareto.lines().next().unwrap();
    assert!(
        header.starts_with(
            "battery.mass_kg,powertrain.gear_ratio,eps_t_s,eps_e_kwh,e_c_kwh,t_final_s"
        )
    );
    assert_eq!(
        pareto.lines().count() - 1,
        obj["pareto_size"].as_u64().unwrap() as usize
    );
    assert!(dir.join("design_trace.csv").exists() && dir.join("generations.csv").exists());

    // Same seed, other thread count: the same bytes.
    let dir2 = temp_dir("opt-json2");
    let out2 = evroute(&dir2, &args, "2");
    assert_eq!(out.stdout, out2.stdout);
    for f in ["pareto.csv", "design_trace.csv", "generations.csv"] {
        assert_eq!(
            std::fs::read(dir.join(f)).unwrap(),
            std::fs::read(dir2.join(f)).unwrap(),
            "{f}"
        );
    }
    // design.toml differs only in project.out_dir.
    let strip = |d: &Path| {
        std::fs::read_to_string(d.join("design.toml"))
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with("out_dir = \"/tmp"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(strip(&dir), strip(&dir2));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&dir2);
}

#[test]
fn infeasible_runs_are_reported_with_the_closest_design() {
    let dir = temp_dir("opt-infeasible");
    // At μ = 1.5 no design reaches t_ref = 168.5 s.
    let out = evroute(
        &dir,
        &[
            "optimize",
            "--json",
            "--set",
            "optimization.max_generations=10",
            "--set",
            "track.mu_x=1.5",
            "--set",
            "track.mu_y=1.5",
        ],
        "2",
    );
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["feasible"], false);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("NO DESIGN MEETS t_ref = 168.5 s: the fastest reachable is")
            && err.contains("Reachable with grip track.mu_x = "),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
