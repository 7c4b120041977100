//! The hybrid finish (`optimization.refine`): the refined design is the
//! constrained optimum whatever the seed, and its multiplier is the
//! derivative of the optimal energy in t_ref.

mod common;

use common::temp_dir;

use evroute::config::Config;
use evroute::opt::chassis::ChassisProblem;
use evroute::opt::hybrid::refine;
use evroute::opt::stage::run;
use evroute::sim::stage::load_table;
use evroute::track::Track;

/// The grip and efficiencies at which Table 3's design reaches t_ref
/// (issue 16), with the given extra overrides.
fn config(extra: &[&str]) -> Config {
    common::issue16_config(extra)
}

#[test]
fn short_runs_from_three_seeds_agree_on_the_constrained_optimum() {
    let mut designs = Vec::new();
    for seed in [1, 2, 3] {
        let dir = temp_dir(&format!("refine_seed_{seed}"));
        let seed_set = format!("optimization.seed={seed}");
        let mut c = config(&[
            "optimization.formulation=\"constrained\"",
            "optimization.profile=\"nsga2\"",
            "optimization.population=20",
            "optimization.max_generations=30",
            &seed_set,
        ]);
        c.project.out_dir = dir.clone();
        let out = run(&c, None, |_, _| {}).unwrap();
        let s = &out.summary;
        assert!(s.refined, "{}", s.refine_note);
        assert!(s.feasible && s.t_final_s <= 168.5 * (1.0 + 1e-6), "{s:?}");
        designs.push((s.e_c_kwh, s.battery_mass_kg, s.gear_ratio));
    }
    let best = designs.iter().map(|d| d.0).fold(f64::INFINITY, f64::min);
    for d in &designs {
        assert!(d.0 <= best * 1.001, "{designs:?}");
        assert!((d.1 / designs[0].1 - 1.0).abs() < 0.005, "{designs:?}");
        assert!((d.2 / designs[0].2 - 1.0).abs() < 0.005, "{designs:?}");
    }
}

#[test]
fn time_multiplier_matches_finite_differences_of_the_optimum() {
    let optimum = |t_ref: f64| {
        let set = format!("driving.reference_time_s={t_ref}");
        let c = config(&["optimization.formulation=\"constrained\"", &set]);
        let table = load_table(&c, None).unwrap();
        let p = ChassisProblem::new(&c, Track::from_table(&table.table, &c.track)).unwrap();
        refine(&p, &[24.5, 6.6], &[]).unwrap()
    };
    let at = optimum(168.5);
    assert!(at.search.converged, "{:?}", at.search);
    let h = 0.1;
    let (up, down) = (optimum(168.5 + h), optimum(168.5 - h));
    let fd = (up.figures.e_c_kwh - down.figures.e_c_kwh) / (2.0 * h);
    let lagrange = at.de_c_dt_ref_kwh_per_s;
    assert!(lagrange < 0.0, "{lagrange}");
    // e_c*(t_ref) is markedly curved (its one-sided slopes at 0.1 s either
    // side differ by 9 %: -0.117 and -0.108 kWh/s); the central difference
    // matched the multiplier to 0.1 %; 5 % allows for the curvature.
    assert!(
        (fd / lagrange - 1.0).abs() < 0.05,
        "finite differences {fd} kWh/s, multiplier {lagrange} kWh/s"
    );
}

#[test]
fn refine_none_keeps_the_nsga2_pick() {
    let dir = temp_dir("refine_none");
    let mut c = config(&[
        "optimization.formulation=\"constrained\"",
        "optimization.profile=\"nsga2\"",
        "optimization.population=12",
        "optimization.max_generations=5",
        "optimization.refine=\"none\"",
    ]);
    c.project.out_dir = dir;
    let out = run(&c, None, |_, _| {}).unwrap();
    let s = &out.summary;
    assert!(!s.refined);
    assert_eq!(s.refine_evaluations, 0);
    assert_eq!(s.battery_mass_kg, s.unrefined_battery_mass_kg);
    assert_eq!(s.gear_ratio, s.unrefined_gear_ratio);
}
