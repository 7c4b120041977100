//! Invariants of the simulator on Appendix A and on random section tables.

mod common;

use common::{appendix_a, rel, run, run_logged, table};
use evroute::config::{BrakingRule, Config, Integrator};
use evroute::sim::forces::speed_limit;
use evroute::sim::trace;
use evroute::track::{SectionTable, Track};
use evroute::vehicle::{G, Vehicle};
use proptest::prelude::*;

/// Checks every invariant of one run; returns t_final and e_c.
fn check_invariants(c: &Config, t: &SectionTable) -> (f64, f64) {
    let (out, log) = run_logged(c, t);
    let track = Track::from_table(t, &c.track);
    let vehicle = Vehicle::from_config(c);
    assert!(out.t_final_s.is_finite() && out.t_final_s > 0.0);
    assert!(out.e_c_j.is_finite() && out.e_c_j >= 0.0);
    let v_max: Vec<f64> = track
        .sections
        .iter()
        .map(|s| speed_limit(&vehicle, s))
        .collect();
    // v ≤ v_max everywhere (segment ends bound the monotone segments).
    for (i, _, _, seg) in &log.segments {
        for v in [seg.v0, seg.v1] {
            assert!(v.is_finite() && v >= 0.0);
            assert!(
                v <= v_max[*i] * (1.0 + 1e-9),
                "section {i}: {v} > {}",
                v_max[*i]
            );
        }
    }
    // Every boundary speed ≤ the next section's v_max (eq. 51).
    let mut last_v = vec![0.0; track.sections.len()];
    for (i, _, _, seg) in &log.segments {
        last_v[*i] = seg.v1;
    }
    for i in 0..track.sections.len() - 1 {
        if log.segments.iter().any(|s| s.0 == i) {
            assert!(
                last_v[i] <= v_max[i + 1] * (1.0 + 1e-9),
                "boundary {i}: {} > {}",
                last_v[i],
                v_max[i + 1]
            );
        }
    }
    assert!(out.violations.is_empty());
    // e_c ≥ (grade + rolling work)/η: brakes and drag only add to the bill.
    let m = vehicle.mass_kg;
    let lower: f64 = track
        .sections
        .iter()
        .map(|s| {
            let (sin, _) = s.grade_sin_cos();
            m * G * (sin + vehicle.rolling_resistance) * s.length_m
        })
        .sum::<f64>()
        / vehicle.drive_efficiency;
    assert!(
        out.e_c_j >= lower - 1e-6 * lower.abs(),
        "{} < {lower}",
        out.e_c_j
    );
    // Segment times add up to t_final; trace rows are finite and ordered.
    let t_sum: f64 = log.segments.iter().map(|s| s.3.int.t).sum();
    assert!(rel(t_sum, out.t_final_s) < 1e-12);
    let rows = trace::sample(&log, &track, &vehicle, 5.0, 1e-13, 4);
    let tol = 1e-9 * track.length_m();
    for w in rows.windows(2) {
        assert!(w[1].s_m >= w[0].s_m - tol && w[1].t_s >= w[0].t_s - 1e-9);
    }
    // Segments fill each section exactly.
    common::assert_sections_filled(&log, &track, 1e-9);
    let last = rows.last().unwrap();
    assert!(rel(last.t_s, out.t_final_s) < 1e-9);
    assert!(rel(last.energy_j.max(1e-9), out.e_c_j.max(1e-9)) < 1e-9);
    (out.t_final_s, out.e_c_j)
}

#[test]
fn appendix_a_invariants() {
    let c = Config::default();
    check_invariants(&c, &appendix_a(&c));
}

#[test]
fn appendix_a_invariants_for_every_drive_and_option() {
    for drive in ["rear", "front", "all"] {
        for extra in [
            "simulation.curve_resistance=\"tyre\"",
            "driving.max_long_accel_ms2=4.0",
            "battery.mass_kg=90.0",
        ] {
            let text = format!("[vehicle]\ndrive = \"{drive}\"\n");
            let c = Config::from_toml_str(&text, "t".as_ref(), &[extra.to_string()]).unwrap();
            check_invariants(&c, &appendix_a(&c));
        }
    }
}

#[test]
fn heavier_car_is_never_faster_on_appendix_a() {
    let mut c = Config::default();
    let t = appendix_a(&c);
    let mut last = 0.0;
    for k in 0..40 {
        c.battery.mass_kg = 5.0 + 2.5 * k as f64;
        let out = run(&c, &t).unwrap();
        assert!(
            out.t_final_s >= last - 1e-9,
            "m_b {}: {} < {last}",
            c.battery.mass_kg,
            out.t_final_s
        );
        last = out.t_final_s;
    }
}

/// t_final and e_c are smooth in every parameter: no time-step quantization.
/// A simulator with a 1 ms step would jump by ~1e-3 s between these samples.
#[test]
fn outputs_are_continuous_in_the_design_variables() {
    let base = Config::default();
    let t = appendix_a(&base);
    for (key, x0, h) in [
        ("battery.mass_kg", 35.12, 1e-4),
        ("powertrain.gear_ratio", 4.011, 1e-6),
    ] {
        let eval = |x: f64| {
            let c = Config::from_toml_str("", "t".as_ref(), &[format!("{key}={x}")]).unwrap();
            let o = run(&c, &t).unwrap();
            (o.t_final_s, o.e_c_j)
        };
        // Global slope from a wide difference, then a Lipschitz bound on a fine grid.
        let (ta, ea) = eval(x0 - 200.0 * h);
        let (tb, eb) = eval(x0 + 200.0 * h);
        let slope_t = ((tb - ta) / (400.0 * h)).abs();
        let slope_e = ((eb - ea) / (400.0 * h)).abs();
        let mut prev = eval(x0);
        for k in 1..=40 {
            let cur = eval(x0 + k as f64 * h);
            let dt = (cur.0 - prev.0).abs() / h;
            let de = (cur.1 - prev.1).abs() / h;
            assert!(dt <= 3.0 * slope_t + 1e-6, "{key}: dt/dx {dt} vs {slope_t}");
            assert!(de <= 3.0 * slope_e + 1e-3, "{key}: de/dx {de} vs {slope_e}");
            prev = cur;
        }
    }
}

/// Refining the numerical resolution 4× changes nothing measurable (< 1e-5
/// relative; in fact ~1e-13): closed forms vs quadrature at 1, 4 and 16 panels,
/// and root tolerances 1e-9 vs 1e-13, at the Table 3 design.
#[test]
fn converged_under_refinement() {
    let t = appendix_a(&Config::default());
    let at = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let c = Config::from_toml_str("", "t".as_ref(), &sets).unwrap();
        let o = run(&c, &t).unwrap();
        (o.t_final_s, o.e_c_j)
    };
    let exact = at(&[]);
    let q1 = at(&[
        "simulation.integrator=\"quadrature\"",
        "simulation.quadrature_panels=1",
    ]);
    let q4 = at(&[
        "simulation.integrator=\"quadrature\"",
        "simulation.quadrature_panels=4",
    ]);
    let q16 = at(&[
        "simulation.integrator=\"quadrature\"",
        "simulation.quadrature_panels=16",
    ]);
    let loose = at(&["simulation.root_tolerance=1e-9"]);
    for (a, b) in [(q1, q4), (q4, q16), (exact, q16), (exact, loose)] {
        assert!(
            rel(a.0, b.0) < 1e-5 && rel(a.1, b.1) < 1e-5,
            "{a:?} vs {b:?}"
        );
    }
    // The tyre model has no closed form: its quadrature must converge too.
    let tyre = "simulation.curve_resistance=\"tyre\"";
    let p1 = at(&[tyre, "simulation.quadrature_panels=1"]);
    let p4 = at(&[tyre, "simulation.quadrature_panels=4"]);
    assert!(
        rel(p1.0, p4.0) < 1e-5 && rel(p1.1, p4.1) < 1e-5,
        "{p1:?} vs {p4:?}"
    );
}

/// Three short sections into a hairpin: the paper's next-section rule enters
/// the hairpin too fast and says so; look-ahead braking does not.
#[test]
fn paper_rule_reports_late_braking_lookahead_does_not() {
    let t = table(&[
        (400.0, 0.0, None),
        (3.0, 0.0, Some(200.0)),
        (3.0, 0.0, Some(150.0)),
        (40.0, 0.0, Some(12.0)),
    ]);
    let mut c = Config::default();
    let look = run(&c, &t).unwrap();
    assert!(look.violations.is_empty());
    check_invariants(&c, &t);
    c.simulation.braking_rule = BrakingRule::Paper;
    let paper = run(&c, &t).unwrap();
    assert!(
        !paper.violations.is_empty(),
        "paper rule enters the hairpin too fast"
    );
    let v = &paper.violations[0];
    assert!(v.speed_ms > v.limit_ms);
    assert!(paper.t_final_s < look.t_final_s, "braking late is faster");
}

#[test]
fn a_grade_beyond_grip_is_an_error_naming_the_section() {
    // μ = 1.5 (the default grip until 2026-12-18): at the calibrated 1.891
    // the car carries its speed through the second ramp.
    let mut c = Config::default();
    c.track.mu_x = 1.5;
    c.track.mu_y = 1.5;
    // 200 % grade from a standing start.
    let err = run(&c, &table(&[(100.0, 2.0, None)]))
        .unwrap_err()
        .to_string();
    assert!(err.contains("section 1") && err.contains("stalls"), "{err}");
    // Enters a steep ramp at speed and runs out of momentum inside it.
    let err = run(&c, &table(&[(300.0, 0.0, None), (400.0, 2.0, None)]))
        .unwrap_err()
        .to_string();
    assert!(err.contains("section 2") && err.contains("stalls"), "{err}");
    // A weak motor on a 25 % grade.
    let mut weak = c.clone();
    weak.powertrain.max_torque_nm = 20.0;
    let err = run(&weak, &table(&[(100.0, 0.25, None)]))
        .unwrap_err()
        .to_string();
    assert!(err.contains("section 1"), "{err}");
}

#[test]
fn initial_speed_above_the_first_limit_is_an_error() {
    let mut c = Config::default();
    c.driving.initial_speed_kmh = 150.0;
    let err = run(&c, &table(&[(30.0, 0.0, Some(20.0))]))
        .unwrap_err()
        .to_string();
    assert!(err.contains("initial speed"), "{err}");
}

fn arb_table() -> impl Strategy<Value = SectionTable> {
    arb_table_with_slopes(-0.12, 0.12)
}

fn arb_table_with_slopes(lo: f64, hi: f64) -> impl Strategy<Value = SectionTable> {
    let part = (
        1.0f64..300.0,
        lo..hi,
        prop_oneof![
            Just(None),
            (10.0f64..1000.0, any::<bool>()).prop_map(|(r, left)| Some(if left { r } else { -r }))
        ],
    );
    prop::collection::vec(part, 1..30).prop_map(|parts| table(&parts))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_tables_keep_the_invariants(t in arb_table(), m_b in 5.0f64..100.0, i_t in 2.5f64..10.0) {
        let mut c = Config::default();
        c.battery.mass_kg = m_b;
        c.powertrain.gear_ratio = i_t;
        // Switching points to rounding, so that what is compared below is the
        // integrators alone (the default 1e-9 would dominate the 1e-9 bound).
        c.simulation.root_tolerance = 1e-13;
        let (t1, e1) = check_invariants(&c, &t);
        // Quadrature agrees with the closed forms.
        c.simulation.integrator = Integrator::Quadrature;
        let q = run(&c, &t).unwrap();
        prop_assert!(rel(q.t_final_s, t1) < 1e-9, "{} vs {}", q.t_final_s, t1);
        prop_assert!(rel(q.e_c_j.max(1.0), e1.max(1.0)) < 1e-8, "{} vs {}", q.e_c_j, e1);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Heavier is never faster where the motor limits traction on a road that
    /// never descends. (Two physical exceptions are excluded, not bugs: on a
    /// descent above the flat terminal speed, and under a grip limit, drag per
    /// kilogram falls with mass, so extra mass can help by a hair. Grip here
    /// never binds: all-wheel drive with μ_x = 3; braking is at the 13 m/s² cap.)
    #[test]
    fn heavier_is_never_faster_uphill(t in arb_table_with_slopes(0.0, 0.12), m_b in 5.0f64..100.0, i_t in 2.5f64..10.0) {
        let mut c = Config::default();
        c.vehicle.drive = evroute::config::Drive::All;
        c.track.mu_x = 3.0;
        c.battery.mass_kg = m_b;
        c.powertrain.gear_ratio = i_t;
        let light = run(&c, &t).unwrap();
        c.battery.mass_kg = m_b + 10.0;
        let heavy = run(&c, &t).unwrap();
        prop_assert!(heavy.t_final_s >= light.t_final_s * (1.0 - 1e-12), "{} < {}", heavy.t_final_s, light.t_final_s);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Under the paper's rule the run still fills every section exactly, stays
    /// finite, and only ever reports boundaries that really were too fast.
    #[test]
    fn paper_rule_on_random_tables(t in arb_table(), m_b in 5.0f64..100.0) {
        let mut c = Config::default();
        c.battery.mass_kg = m_b;
        c.simulation.braking_rule = BrakingRule::Paper;
        let (out, log) = run_logged(&c, &t);
        prop_assert!(out.t_final_s.is_finite() && out.e_c_j.is_finite());
        for (i, sec) in t.sections.iter().enumerate() {
            let s = common::driven_m(&log, i);
            prop_assert!((s - sec.length_m()).abs() <= 1e-9 * sec.length_m().max(1.0));
        }
        for v in &out.violations {
            prop_assert!(v.speed_ms > v.limit_ms);
        }
        c.simulation.braking_rule = BrakingRule::Lookahead;
        let look = run(&c, &t).unwrap();
        prop_assert!(out.t_final_s <= look.t_final_s * (1.0 + 1e-9), "late braking is never slower");
    }
}
