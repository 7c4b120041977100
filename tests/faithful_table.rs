//! The faithful section table (issue 20, items 2 and 8): its t_final and
//! e_c against the alignment's own simulation, its piece count against a
//! uniform cut, the reference's convergence, Table A1's round trip, and
//! the errors it gives instead of looping.

mod common;
#[path = "faithful_table/roads.rs"]
mod roads;

use evroute::Error;
use evroute::alignment::faithful::{
    FINEST_SHARE, Faithful, Limits, REFERENCE_SHARE, faithful_table, faithful_table_with,
    reference, run_table, uniform_table,
};
use evroute::alignment::{Alignment, StartPose};
use evroute::config::Config;
use evroute::sim::{Options, simulate};
use evroute::track::{SectionTable, Track};
use evroute::vehicle::Vehicle;

struct Car {
    config: Config,
    vehicle: Vehicle,
    options: Options,
}

/// The paper's car on the default `[track]`.
fn car() -> Car {
    let config = Config::default();
    Car {
        vehicle: Vehicle::from_config(&config),
        options: Options::from_config(&config),
        config,
    }
}

fn tol() -> f64 {
    Config::default().sections.fidelity_tol
}

fn faithful(car: &Car, alignment: &Alignment) -> Faithful {
    faithful_table(
        alignment,
        &car.config.track,
        &car.vehicle,
        &car.options,
        tol(),
    )
    .expect("a faithful table")
}

/// (t_final, e_c) of a table.
fn simulated(car: &Car, table: &SectionTable) -> (f64, f64) {
    let run = run_table(table, &car.config.track, &car.vehicle, &car.options).expect("simulates");
    (run.outcome.t_final_s, run.outcome.e_c_j)
}

/// The coarsest uniform cut (piece lengths 16 m · 0.8^k) whose t_final
/// and e_c are both within `tol` of (t, e): its piece count.
fn uniform_pieces_within(car: &Car, alignment: &Alignment, t: f64, e: f64, tol: f64) -> usize {
    let mut piece_m = 16.0;
    loop {
        let table = uniform_table(alignment, piece_m).expect("uniform");
        let (tu, eu) = simulated(car, &table);
        if ((tu - t) / t).abs() <= tol && ((eu - e) / e).abs() <= tol {
            return table.sections.len();
        }
        piece_m *= 0.8;
        assert!(piece_m > 0.01, "no uniform cut reaches {tol}");
    }
}

fn check_road(name: &str, alignment: &Alignment) {
    let car = car();
    let f = faithful(&car, alignment);
    let (t, e) = simulated(&car, &f.table);
    // The table as returned simulates to the errors it reports.
    assert_eq!((t, e), (f.table_t_final_s, f.table_e_c_j));
    assert!(
        f.t_final_rel_error.abs() <= tol() && f.e_c_rel_error.abs() <= tol(),
        "{name}: t {:+.2e}, e_c {:+.2e} beyond {}",
        f.t_final_rel_error,
        f.e_c_rel_error,
        tol()
    );
    // Contiguous, from 0 to the road's end, z from the alignment.
    let s = &f.table.sections;
    assert_eq!(s[0].x_ini_m, 0.0);
    assert!((s[s.len() - 1].x_final_m - alignment.length_m()).abs() < 1e-9);
    for sec in s {
        assert_eq!(sec.z_ini_m, alignment.z_at(sec.x_ini_m));
    }
    let uniform = uniform_pieces_within(
        &car,
        alignment,
        f.reference_t_final_s,
        f.reference_e_c_j,
        tol(),
    );
    eprintln!(
        "{name}: faithful {} pieces (t {:+.2e}, e_c {:+.2e}, {} refinements; reference {:.3} s ± {:.1e}, {:.1} kJ ± {:.1e}); uniform within the same tolerance: {} pieces",
        f.pieces,
        f.t_final_rel_error,
        f.e_c_rel_error,
        f.refinements,
        f.reference_t_final_s,
        f.reference_t_bound_s,
        f.reference_e_c_j / 1e3,
        f.reference_e_c_bound_j / 1e3,
        uniform
    );
    // Markedly fewer: at most 60 % of the uniform cut's pieces (measured:
    // 268 against 767 on the hairpins, 3146 against 5715 on the sine road).
    assert!(
        10 * f.pieces <= 6 * uniform,
        "{name}: {} against {uniform}",
        f.pieces
    );
}

#[test]
fn hairpin_road_table_keeps_time_and_energy_with_fewer_pieces() {
    check_road("hairpins", &roads::hairpins());
}

#[test]
fn smooth_curvature_road_table_keeps_time_and_energy_with_fewer_pieces() {
    check_road("sine", &roads::sine_road());
}

/// The reference's cuts converge at first order (successive differences
/// halve), and its estimate agrees with a much finer uniform cut,
/// extrapolated the same way, within the reference's tolerance.
fn check_reference(name: &str, alignment: &Alignment) {
    let car = car();
    let ref_tol = tol() * REFERENCE_SHARE;
    let r = reference(
        alignment,
        &car.config.track,
        &car.vehicle,
        &car.options,
        (ref_tol, tol() * FINEST_SHARE),
        &Limits::default(),
    )
    .expect("reference");
    let l = &r.levels;
    for w in l.windows(3) {
        let ratio_t = (w[0].t_final_s - w[1].t_final_s) / (w[1].t_final_s - w[2].t_final_s);
        let ratio_e = (w[0].e_c_j - w[1].e_c_j) / (w[1].e_c_j - w[2].e_c_j);
        eprintln!(
            "{name}: pieces {:.3} m: difference ratios t {ratio_t:.2}, e_c {ratio_e:.2}",
            w[1].piece_m
        );
    }
    let last = l[l.len() - 1];
    // Much finer: four more halvings than the reference's finest cut.
    let h = last.piece_m / 16.0;
    let fine = simulated(&car, &uniform_table(alignment, h).expect("uniform"));
    let finer = simulated(&car, &uniform_table(alignment, h / 2.0).expect("uniform"));
    let extrapolated = (2.0 * finer.0 - fine.0, 2.0 * finer.1 - fine.1);
    let dt = (extrapolated.0 - r.t_final_s) / r.t_final_s;
    let de = (extrapolated.1 - r.e_c_j) / r.e_c_j;
    eprintln!(
        "{name}: reference t {:.4} s, e_c {:.2} kJ from {} levels (finest {:.3} m, {} pieces); \
         uniform {:.4} m: t {:+.2e}, e_c {:+.2e}; extrapolated: t {dt:+.2e}, e_c {de:+.2e}",
        r.t_final_s,
        r.e_c_j / 1e3,
        l.len(),
        last.piece_m,
        last.pieces,
        h / 2.0,
        (finer.0 - r.t_final_s) / r.t_final_s,
        (finer.1 - r.e_c_j) / r.e_c_j,
    );
    assert!(r.t_bound_s <= ref_tol * r.t_final_s && r.e_c_bound_j <= ref_tol * r.e_c_j.abs());
    assert!(
        dt.abs() <= ref_tol && de.abs() <= ref_tol,
        "{name}: {dt:e} {de:e}"
    );
}

#[test]
fn reference_converges_on_the_hairpin_road() {
    check_reference("hairpins", &roads::hairpins());
}

#[test]
fn reference_converges_on_the_smooth_curvature_road() {
    check_reference("sine", &roads::sine_road());
}

#[test]
fn table_a1_round_trip_is_unchanged() {
    let car = car();
    let a1 = common::appendix_a(&car.config);
    let start = StartPose {
        x_m: 0.0,
        y_m: 0.0,
        heading_rad: 0.0,
    };
    let alignment = Alignment::from_table(&a1, start).expect("Table A1 as an alignment");
    let f = faithful(&car, &alignment);
    assert_eq!(f.pieces, 107);
    assert_eq!(f.table.sections.len(), a1.sections.len());
    assert_eq!(f.refinements, 0);
    assert_eq!((f.reference_t_bound_s, f.reference_e_c_bound_j), (0.0, 0.0));
    let original = simulate(
        &Track::from_table(&a1, &car.config.track),
        &car.vehicle,
        &car.options,
    )
    .expect("Table A1 simulates");
    let back = simulate(
        &Track::from_table(&f.table, &car.config.track),
        &car.vehicle,
        &car.options,
    )
    .expect("the round trip simulates");
    assert_eq!(original, back, "the same simulation to the last digit");
    assert_eq!((f.t_final_rel_error, f.e_c_rel_error), (0.0, 0.0));
    for (a, b) in a1.sections.iter().zip(&f.table.sections) {
        assert_eq!(a.id, b.id);
        assert_eq!(a.radius_m, b.radius_m, "section {}", a.id);
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * (1.0 + x.abs());
        assert!(close(a.x_ini_m, b.x_ini_m) && close(a.x_final_m, b.x_final_m));
        assert!(close(a.z_ini_m, b.z_ini_m) && close(a.z_final_m, b.z_final_m));
    }
}

#[test]
fn a_tolerance_out_of_reach_is_an_error_not_a_hang() {
    let car = car();
    let alignment = roads::hairpins();
    let few = Limits {
        max_refinements: 1,
        ..Limits::default()
    };
    let started = std::time::Instant::now();
    let e = faithful_table_with(
        &alignment,
        &car.config.track,
        &car.vehicle,
        &car.options,
        1e-5,
        &few,
    )
    .expect_err("one refinement cannot reach 1e-5");
    let message = e.to_string();
    assert!(message.contains("sections.fidelity_tol"), "{message}");
    // So tight that the reference itself cannot settle in its levels.
    let e = faithful_table(
        &alignment,
        &car.config.track,
        &car.vehicle,
        &car.options,
        1e-12,
    )
    .expect_err("no reference to 5e-14");
    assert!(e.to_string().contains("sections.fidelity_tol"), "{e}");
    assert!(started.elapsed().as_secs() < 60);
    // And an out-of-range tolerance names the key.
    let e = faithful_table(
        &alignment,
        &car.config.track,
        &car.vehicle,
        &car.options,
        0.0,
    );
    assert!(matches!(e, Err(Error::ConfigValue { ref key, .. }) if key == "sections.fidelity_tol"));
}

#[test]
fn infeasible_physics_passes_through_as_the_simulators_error() {
    let car = car();
    let mut plan = roads::Plan::default();
    plan.push(100.0, 0.0, 0.0)
        .bend(20.0, 20.0, 3.0)
        .push(100.0, 0.0, 0.0);
    // A vertical curve down to −300 %: steeper than the brakes can hold.
    let mut profile = roads::Profile::new(500.0, 0.0);
    profile.constant(100.0).curve(60.0, -3.0).constant(500.0);
    let alignment = roads::alignment(&plan, &profile);
    let e = faithful_table(
        &alignment,
        &car.config.track,
        &car.vehicle,
        &car.options,
        tol(),
    )
    .expect_err("infeasible");
    assert!(matches!(e, Error::Infeasible { .. }), "{e}");
}

#[test]
fn the_tolerance_key_is_range_checked() {
    for bad in [0.0, -0.001, 0.5, f64::NAN] {
        let mut config = Config::default();
        config.sections.fidelity_tol = bad;
        let e = config.validate().expect_err("out of range");
        assert!(e.to_string().contains("sections.fidelity_tol"), "{e}");
    }
    let mut config = Config::default();
    config.sections.fidelity_tol = 0.01;
    config.validate().expect("in range");
}
