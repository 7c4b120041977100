//! Design under uncertainty (`[uncertainty]`, issue 18 item 3): the robust
//! constrained problem over seeded scenarios.

mod common;

use common::temp_dir;

use evroute::config::{Config, ScenarioValues};
use evroute::opt::chassis::ChassisProblem;
use evroute::opt::robust::{Scenarios, draw, order_statistic};
use evroute::opt::robust_stage::RobustSummary;
use evroute::opt::stage::{OptimizeOutput, run};
use evroute::sim::stage::load_table;
use evroute::track::Track;

const APPENDIX_A: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/appendix_a.csv");

/// A small constrained optimization on Appendix A (t_ref 172 s leaves the
/// design room; the nominal design's fastest is 167.55 s), plus `sets`
/// (which may set another t_ref).
fn config(name: &str, sets: &[&str]) -> Config {
    let dir = temp_dir(name);
    let mut all: Vec<String> = vec![
        "optimization.formulation=\"constrained\"".into(),
        "optimization.profile=\"nsga2\"".into(),
        "optimization.population=16".into(),
        "optimization.max_generations=20".into(),
        "driving.reference_time_s=172.0".into(),
        format!("project.out_dir=\"{}\"", dir.display()),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    Config::from_toml_str("", "t".as_ref(), &all).unwrap()
}

fn optimize(c: &Config) -> OptimizeOutput {
    run(c, Some(APPENDIX_A.as_ref()), |_, _| {}).unwrap()
}

fn design_of(out: &OptimizeOutput) -> (f64, f64) {
    (out.chosen.battery.mass_kg, out.chosen.powertrain.gear_ratio)
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn zero_variance_reproduces_the_nominal_optimum() {
    // The default distributions are fixed at the nominal values.
    let c = config(
        "robust-zero",
        &["uncertainty.enabled=true", "uncertainty.scenarios=8"],
    );
    let out = optimize(&c);
    let r: &RobustSummary = out.summary.robust.as_ref().expect("robust block");
    let (m_r, i_r) = (r.robust.battery_mass_kg, r.robust.design[1].1);
    let (m_n, i_n) = (r.nominal.battery_mass_kg, r.nominal.design[1].1);
    eprintln!("zero variance: robust m_b {m_r} i_t {i_r}; nominal m_b {m_n} i_t {i_n}");
    // The refinement agrees with itself to 1e-5 in e_c (finish.rs AGREE);
    // the design to 1e-3.
    assert!(rel(m_r, m_n) < 1e-3 && rel(i_r, i_n) < 1e-3);
    assert!(rel(r.robust.nominal_e_c_kwh, r.nominal.nominal_e_c_kwh) < 1e-5);
    let t = r.robust.t_final_s.unwrap();
    assert_eq!(t.sd, 0.0);
    assert!(r.price_battery_kg.abs() < 1e-3 * m_n);
}

#[test]
fn one_harsh_scenario_at_probability_one_gives_its_own_design() {
    let harsh = ScenarioValues {
        grip_rel: 0.9,
        wind_ms: 2.0,
        payload_kg: 60.0,
        driver_rel: 1.0,
    };
    // t_ref 180 s: within reach of the harsh scenario.
    let mut c = config(
        "robust-harsh",
        &[
            "uncertainty.enabled=true",
            "uncertainty.probability=1.0",
            "driving.reference_time_s=180.0",
        ],
    );
    c.uncertainty.scenario = vec![ScenarioValues::default(), harsh];
    let out = optimize(&c);
    let r = out.summary.robust.as_ref().unwrap();
    assert_eq!(r.order_statistic, 2);
    // The harsh scenario alone, as a nominal problem.
    let mut alone = config("robust-harsh-alone", &["driving.reference_time_s=180.0"]);
    alone.track.mu_x *= 0.9;
    alone.track.mu_y *= 0.9;
    alone.track.head_wind_ms = 2.0;
    alone.vehicle.mass_kg += 60.0;
    let a = optimize(&alone);
    assert!(out.summary.feasible, "{}", out.summary.headline);
    assert!(a.summary.feasible, "{}", a.summary.headline);
    let (m_r, i_r) = design_of(&out);
    let (m_a, i_a) = design_of(&a);
    eprintln!("harsh: robust m_b {m_r} i_t {i_r}; harsh alone m_b {m_a} i_t {i_a}");
    // Both constraints bind in the harsh scenario, which fixes the design
    // whatever the objective (mean vs harsh e_c): the same within 1e-3.
    assert!(
        rel(m_r, m_a) < 1e-3 && rel(i_r, i_a) < 1e-3,
        "{m_r} {i_r} vs {m_a} {i_a}"
    );
    assert!(r.price_battery_kg > 0.0, "harsher needs a larger battery");
}

#[test]
fn quantile_constraint_holds_in_and_out_of_sample() {
    let sets = [
        "uncertainty.enabled=true",
        "uncertainty.scenarios=32",
        "uncertainty.probability=0.9",
        "uncertainty.seed=11",
        "uncertainty.grip={ normal = { mean_rel = 1.0, sd_rel = 0.03 } }",
        "uncertainty.wind={ normal = { mean = 0.0, sd = 1.5 } }",
        "uncertainty.payload={ uniform = { lo = 0.0, hi = 80.0 } }",
        "uncertainty.driver={ uniform = { lo = 0.95, hi = 1.0 } }",
        // The 29th of 32 scenarios' fastest design takes 172.07 s.
        "driving.reference_time_s=176.0",
    ];
    let c = config("robust-quantile", &sets);
    let out = optimize(&c);
    let r = out.summary.robust.as_ref().unwrap();
    let t_ref = c.driving.reference_time_s;
    let k = order_statistic(0.9, 32);
    assert_eq!((r.order_statistic, k), (29, 29));
    assert!(out.summary.feasible, "{}", out.summary.headline);
    // In sample: the k-th smallest t_final meets t_ref (to the refinement's
    // feasibility tolerance 1e-6), i.e. at least k of N scenarios do.
    assert!(r.robust.quantile_t_final_s <= t_ref * (1.0 + 1e-6));
    assert!(r.robust.share_meeting_t_ref >= 29.0 / 32.0);
    // Out of sample: 256 fresh scenarios from another seed.
    let mut fresh_u = c.uncertainty.clone();
    fresh_u.seed = 9_999;
    fresh_u.scenarios = 256;
    let fresh = draw(&fresh_u);
    let table = load_table(&c, Some(APPENDIX_A.as_ref())).unwrap();
    let track = Track::from_table(&table.table, &c.track);
    let sc = Scenarios::from_values(&c, &track, fresh, 0.9, false).unwrap();
    let problem = ChassisProblem::robust_with(&c, track, sc.clone()).unwrap();
    let x: Vec<f64> = r.robust.design.iter().map(|d| d.1).collect();
    let sample = sc.run(&problem.config_for(&x), problem.options());
    let met = sample
        .t_final_s()
        .iter()
        .filter(|t| **t <= t_ref * (1.0 + 1e-6))
        .count() as f64
        / 256.0;
    // The coverage of the k-th of N order statistic is Beta(k, N + 1 − k):
    // mean k/(N+1) = 0.879, sd 0.056; the fresh sample's binomial sd is
    // 0.02. Three combined sd below the mean: 0.70.
    eprintln!(
        "out-of-sample share meeting t_ref: {met} (in sample {})",
        r.robust.share_meeting_t_ref
    );
    assert!(met >= 0.70, "out-of-sample share {met}");
    // The nominal optimum meets t_ref in fewer scenarios than the robust one.
    assert!(r.nominal.share_meeting_t_ref < r.robust.share_meeting_t_ref);
}

#[test]
fn common_random_numbers_same_seed_same_bytes_any_thread_count() {
    let mut u = Config::default().uncertainty;
    u.scenarios = 16;
    u.wind = evroute::config::Distribution::Normal { mean: 0.0, sd: 2.0 };
    u.payload = evroute::config::Distribution::Uniform { lo: 0.0, hi: 50.0 };
    let a = draw(&u);
    assert_eq!(a, draw(&u));
    // Changing one distribution leaves the others' draws as they were.
    let mut v = u.clone();
    v.wind = evroute::config::Distribution::Normal { mean: 1.0, sd: 3.0 };
    let b = draw(&v);
    assert!(a.iter().zip(&b).all(|(x, y)| x.payload_kg == y.payload_kg));
    assert!(a.iter().zip(&b).all(|(x, y)| x.wind_ms != y.wind_ms));
    v.seed += 1;
    assert_ne!(draw(&v)[0].payload_kg, a[0].payload_kg);

    // The whole stage: thread counts 1 and 2 write the same optimize.json.
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let dir = temp_dir(&format!("robust-threads-{threads}"));
        let o = common::evroute(
            &dir,
            &[
                "optimize",
                "-q",
                "--set",
                "optimization.formulation=\"constrained\"",
                "--set",
                "optimization.profile=\"nsga2\"",
                "--set",
                "optimization.population=12",
                "--set",
                "optimization.max_generations=10",
                "--set",
                "driving.reference_time_s=172.0",
                "--set",
                "uncertainty.enabled=true",
                "--set",
                "uncertainty.scenarios=8",
                "--set",
                "uncertainty.wind={ normal = { mean = 0.0, sd = 1.0 } }",
            ],
            Some(threads),
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outputs.push(std::fs::read(dir.join("optimize.json")).unwrap());
    }
    assert!(!outputs[0].is_empty());
    assert_eq!(outputs[0], outputs[1]);
}

#[test]
fn bad_uncertainty_config_names_the_key() {
    let err = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Config::from_toml_str("", "t".as_ref(), &sets)
            .unwrap_err()
            .to_string()
    };
    let e = err(&["uncertainty.grip={ gauss = { mean = 1.0 } }"]);
    assert!(
        e.contains("uncertainty.grip") && e.contains("normal"),
        "{e}"
    );
    let e = err(&[
        "uncertainty.enabled=true",
        "optimization.formulation=\"constrained\"",
        "uncertainty.probability=1.5",
    ]);
    assert!(e.contains("uncertainty.probability"), "{e}");
    let e = err(&["uncertainty.enabled=true"]);
    assert!(
        e.contains("uncertainty.enabled") && e.contains("constrained"),
        "{e}"
    );
    let e = err(&[
        "uncertainty.enabled=true",
        "optimization.formulation=\"constrained\"",
        "uncertainty.wind={ uniform = { lo = 3.0, hi = 1.0 } }",
    ]);
    assert!(
        e.contains("uncertainty.wind") && e.contains("lo ≤ hi"),
        "{e}"
    );
    let e = err(&["uncertainty.seeds=3"]);
    assert!(e.contains("uncertainty.seeds"), "{e}");
    // A grip draw at or below zero is refused with its scenario.
    let c = Config::from_toml_str(
        "",
        "t".as_ref(),
        &[
            "uncertainty.enabled=true".into(),
            "optimization.formulation=\"constrained\"".into(),
            "uncertainty.grip={ uniform = { lo = -0.5, hi = 1.0 } }".into(),
        ],
    )
    .unwrap();
    let table = load_table(&c, Some(APPENDIX_A.as_ref())).unwrap();
    let track = Track::from_table(&table.table, &c.track);
    let e = ChassisProblem::robust(&c, track).unwrap_err().to_string();
    assert!(
        e.contains("uncertainty.grip") && e.contains("scenario"),
        "{e}"
    );
}
