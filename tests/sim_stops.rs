//! Stops (`track.stops`) and the final speed (`driving.final_speed_kmh`)
//! against hand-solved cases, the same road split at the stop, quadrature,
//! and the simulator as it was before stops existed.

mod common;

use common::{appendix_a, rel, run, run_logged, table};
use evroute::config::{BrakingRule, Config, Drive, Integrator, Stop};
use evroute::error::Error;
use evroute::sim::forces::Limit;
use evroute::track::{Section, SectionTable};
use evroute::vehicle::G;

/// A car with constant limits on a flat straight: no drag, all-wheel drive
/// with ample grip, motor power and speed far above anything reached, so
/// traction is torque-limited at a = (F_T − m g f_r)/(m γ) throughout and
/// braking is held at the 13 m/s² limit (grip braking with μ_x = 3 is about
/// 28 m/s²).
fn constant_car() -> Config {
    let mut c = Config::default();
    c.vehicle.frontal_area_m2 = 0.0;
    c.vehicle.drive = Drive::All;
    c.track.mu_x = 3.0;
    c.track.mu_y = 3.0;
    c.powertrain.max_power_kw = 1e6;
    c.powertrain.max_speed_rpm = 1e6;
    c
}

/// (F_T, traction acceleration a, braking deceleration d, η) of [`constant_car`].
fn constants(c: &Config) -> (f64, f64, f64, f64) {
    let m = c.vehicle.mass_kg + c.battery.mass_kg;
    let f_t = c.powertrain.max_torque_nm * c.powertrain.gear_ratio / c.vehicle.wheel_radius_m;
    let a = (f_t - m * G * c.vehicle.rolling_resistance) / (m * c.vehicle.mass_factor);
    let eta = c.powertrain.motor_efficiency * c.battery.discharge_efficiency;
    (f_t, a, c.driving.max_braking_decel_ms2, eta)
}

/// Rest to rest over `len` metres at constant a and d. Accelerating to v*
/// takes v*²/(2a) metres, braking v*²/(2d), together `len`:
/// v*² = 2 a d len/(a + d); the time is v*/a + v*/d, and the traction work
/// F_T times the accelerating distance d·len/(a + d).
fn rest_to_rest(len: f64, a: f64, d: f64, f_t: f64) -> (f64, f64, f64) {
    let v_star = (2.0 * a * d * len / (a + d)).sqrt();
    (v_star, v_star / a + v_star / d, f_t * d * len / (a + d))
}

fn stop(at_m: f64, dwell_s: f64) -> Stop {
    Stop { at_m, dwell_s }
}

/// A stop in mid-straight: rest → stop (rest to rest over 400 m), the dwell,
/// then rest → finish over 600 m under full traction: t = √(2·600/a),
/// work F_T·600. No energy while braking or standing.
#[test]
fn stop_in_mid_straight() {
    let mut c = constant_car();
    let (f_t, a, d, eta) = constants(&c);
    c.track.stops = vec![stop(400.0, 20.0)];
    let (out, log) = run_logged(&c, &table(&[(1000.0, 0.0, None)]));

    let (v_star, t1, w1) = rest_to_rest(400.0, a, d, f_t);
    let t2 = (2.0 * 600.0 / a).sqrt();
    let t = t1 + 20.0 + t2;
    let e = (w1 + f_t * 600.0) / eta;
    assert!(rel(out.t_final_s, t) < 1e-12, "{} vs {t}", out.t_final_s);
    assert!(rel(out.e_c_j, e) < 1e-12, "{} vs {e}", out.e_c_j);
    // The peak of the run is the finish speed √(2·a·600) > v*.
    assert!(rel(out.v_peak_ms, (2.0 * a * 600.0).sqrt()) < 1e-12);
    assert!(out.violations.is_empty());
    // The braking segment ends exactly at rest at the stop.
    let braking = log
        .segments
        .iter()
        .find(|s| s.3.limit.regime() == 4)
        .expect("brakes into the stop");
    assert_eq!(braking.3.limit, Limit::BrakeLimit);
    assert!(rel(braking.3.v0, v_star) < 1e-12);
    assert_eq!(braking.3.v1, 0.0);
    assert!((braking.2 + braking.3.int.s - 400.0).abs() < 1e-9);
    let dwell: Vec<_> = log
        .segments
        .iter()
        .filter(|s| s.3.limit == Limit::Stop)
        .collect();
    assert_eq!(dwell.len(), 1);
    assert_eq!((dwell[0].3.int.t, dwell[0].3.energy_j), (20.0, 0.0));
    assert!((dwell[0].2 - 400.0).abs() < 1e-9);
}

/// Regeneration into a stop, as the model has it: the motor takes
/// min(F_b, F_T, p_max/v, μ_x W) of the braking force. Here the braking
/// force m γ d − m g f_r ≈ 6.9 kN is above F_T ≈ 5.3 kN and power and grip
/// are ample, so the regenerated energy is η_r F_T times the braking
/// distance v*²/(2d).
#[test]
fn regeneration_braking_into_a_stop() {
    let mut c = constant_car();
    let (f_t, a, d, eta) = constants(&c);
    let m = c.vehicle.mass_kg + c.battery.mass_kg;
    assert!(m * c.vehicle.mass_factor * d - m * G * c.vehicle.rolling_resistance > f_t);
    c.battery.regen_efficiency = 0.6;
    c.track.stops = vec![stop(400.0, 5.0)];
    let out = run(&c, &table(&[(1000.0, 0.0, None)])).unwrap();
    let (v_star, _, w1) = rest_to_rest(400.0, a, d, f_t);
    let regen = 0.6 * f_t * v_star * v_star / (2.0 * d);
    let e = (w1 + f_t * 600.0) / eta - regen;
    assert!(rel(out.e_c_j, e) < 1e-12, "{} vs {e}", out.e_c_j);
}

/// Two stops 30 m apart, far closer than the braking distance from the
/// speed reached before the first (about 80 m): the car never reaches that
/// speed between them. Each leg is rest to rest (or rest to the finish).
#[test]
fn two_stops_closer_than_the_braking_distance() {
    let mut c = constant_car();
    let (f_t, a, d, eta) = constants(&c);
    c.track.stops = vec![stop(400.0, 10.0), stop(430.0, 15.0)];
    let out = run(&c, &table(&[(1000.0, 0.0, None)])).unwrap();
    let (v1, t1, w1) = rest_to_rest(400.0, a, d, f_t);
    let (v2, t2, w2) = rest_to_rest(30.0, a, d, f_t);
    assert!(v1 * v1 / (2.0 * d) > 30.0, "the case is what it claims");
    assert!(v2 < v1);
    let t3 = (2.0 * 570.0 / a).sqrt();
    let t = t1 + 10.0 + t2 + 15.0 + t3;
    let e = (w1 + w2 + f_t * 570.0) / eta;
    assert!(rel(out.t_final_s, t) < 1e-12, "{} vs {t}", out.t_final_s);
    assert!(rel(out.e_c_j, e) < 1e-12, "{} vs {e}", out.e_c_j);
    assert!(out.violations.is_empty());
}

/// Final speed 0 on a straight: rest to rest; the last braking segment is
/// v*²/(2d) long. A final speed v_f > 0: v*²/(2a) + (v*² − v_f²)/(2d) = L.
#[test]
fn final_speed_on_a_straight() {
    let mut c = constant_car();
    let (f_t, a, d, eta) = constants(&c);
    let len = 500.0;
    let t1 = table(&[(len, 0.0, None)]);
    c.driving.final_speed_kmh = Some(0.0);
    let (out, log) = run_logged(&c, &t1);
    let (v_star, t, w) = rest_to_rest(len, a, d, f_t);
    assert!(rel(out.t_final_s, t) < 1e-12);
    assert!(rel(out.e_c_j, w / eta) < 1e-12);
    let last = log.segments.last().unwrap().3;
    assert_eq!((last.limit, last.v1), (Limit::BrakeLimit, 0.0));
    assert!(rel(last.int.s, v_star * v_star / (2.0 * d)) < 1e-12);

    let v_f = 20.0;
    c.driving.final_speed_kmh = Some(v_f * 3.6);
    let (out, log) = run_logged(&c, &t1);
    let v_star = ((2.0 * a * d * len + a * v_f * v_f) / (a + d)).sqrt();
    let t = v_star / a + (v_star - v_f) / d;
    assert!(rel(out.t_final_s, t) < 1e-12, "{} vs {t}", out.t_final_s);
    let last = log.segments.last().unwrap().3;
    assert!(rel(last.v1, v_f) < 1e-12);
    assert!(rel(out.e_c_j, f_t * v_star * v_star / (2.0 * a) / eta) < 1e-12);

    // A final speed above the speed the car reaches changes nothing.
    c.driving.final_speed_kmh = Some(400.0);
    let capped = run(&c, &t1).unwrap();
    c.driving.final_speed_kmh = None;
    let free = run(&c, &t1).unwrap();
    assert!(free.v_peak_ms * 3.6 < 400.0);
    assert_eq!(capped, free);
}

/// The same road written with a boundary at the stop.
fn split_at(t: &SectionTable, at: f64) -> SectionTable {
    let mut out: Vec<Section> = Vec::new();
    for s in &t.sections {
        if s.x_ini_m < at && at < s.x_final_m {
            let z = s.z_ini_m + (s.z_final_m - s.z_ini_m) * (at - s.x_ini_m) / s.length_m();
            out.push(Section {
                x_final_m: at,
                z_final_m: z,
                ..s.clone()
            });
            out.push(Section {
                x_ini_m: at,
                z_ini_m: z,
                ..s.clone()
            });
        } else {
            out.push(s.clone());
        }
    }
    for (k, s) in out.iter_mut().enumerate() {
        s.id = k as u32 + 1;
    }
    SectionTable::new(out, "split".as_ref()).unwrap()
}

/// A stop inside a section and the same stop at a boundary of the road
/// split there give the same run: on a graded road with a curve (the split
/// sections' slopes come from z differences, equal to rounding), and on
/// Table A1 (a stop in section 19, a second in section 61's hairpin). The
/// two runs solve their switching points from slightly different inputs,
/// so they agree to the root tolerance, here the finest (1e-13).
#[test]
fn stop_inside_a_section_equals_the_road_split_there() {
    let mut c = Config::default();
    c.simulation.root_tolerance = 1e-13;
    let graded = table(&[
        (300.0, 0.04, None),
        (200.0, 0.01, Some(80.0)),
        (300.0, -0.03, None),
    ]);
    c.track.stops = vec![stop(420.0, 12.0)];
    let inside = run(&c, &graded).unwrap();
    let split = run(&c, &split_at(&graded, 420.0)).unwrap();
    assert!(
        rel(inside.t_final_s, split.t_final_s) < 1e-12,
        "{inside:?} {split:?}"
    );
    assert!(rel(inside.e_c_j, split.e_c_j) < 1e-12);

    let a1 = appendix_a(&c);
    let hairpin = &a1.sections[60];
    let at_hairpin = 0.5 * (hairpin.x_ini_m + hairpin.x_final_m);
    c.track.stops = vec![stop(1200.0, 20.0), stop(at_hairpin, 0.0)];
    let inside = run(&c, &a1).unwrap();
    let split = run(&c, &split_at(&split_at(&a1, 1200.0), at_hairpin)).unwrap();
    println!(
        "Table A1, stops inside vs split: dt/t {:.1e}, de/e {:.1e}",
        rel(inside.t_final_s, split.t_final_s),
        rel(inside.e_c_j, split.e_c_j)
    );
    assert!(
        rel(inside.t_final_s, split.t_final_s) < 1e-12,
        "{inside:?} {split:?}"
    );
    assert!(rel(inside.e_c_j, split.e_c_j) < 1e-12);
    // A stop costs time: braking, the dwell, starting again.
    c.track.stops.clear();
    let free = run(&c, &a1).unwrap();
    assert!(inside.t_final_s > free.t_final_s + 20.0);
}

/// Without stops or a final speed the simulator is the one before them:
/// these are the figures of commit 89aaacb (before stops existed) on Table A1
/// at its default grip μ 1.5,
/// printed with `{:?}` (which round-trips the bits). A deliberate model
/// change that moves them must re-record them.
#[test]
fn no_stops_keep_the_figures_to_the_bit() {
    let cases: [(&[&str], f64, f64); 3] = [
        (&[], 182.86190958063142, 11436832.552264728),
        (
            &["simulation.braking_rule=\"paper\""],
            181.69864065168926,
            11478087.920578003,
        ),
        (
            &["battery.regen_efficiency=0.7"],
            182.86190958063142,
            9405711.502438042,
        ),
    ];
    for (sets, t, e) in cases {
        // 89aaacb's default grip (the default is 1.891 since).
        let sets: Vec<String> = ["track.mu_x=1.5", "track.mu_y=1.5"]
            .iter()
            .chain(sets)
            .map(|s| s.to_string())
            .collect();
        let mut c = Config::from_toml_str("", "test.toml".as_ref(), &sets).unwrap();
        let base = run(&c, &appendix_a(&c)).unwrap();
        assert_eq!(base.t_final_s.to_bits(), t.to_bits(), "{sets:?}");
        assert_eq!(base.e_c_j.to_bits(), e.to_bits(), "{sets:?}");
        // An infinite final speed is no final speed.
        c.driving.final_speed_kmh = Some(f64::INFINITY);
        assert_eq!(run(&c, &appendix_a(&c)).unwrap(), base);
    }
}

/// Closed forms against quadrature across stops on Table A1 (the power law
/// out of each stop, grip and the deceleration cap into it).
#[test]
fn stops_agree_with_quadrature() {
    let mut c = Config::default();
    c.track.stops = vec![stop(800.0, 5.0), stop(2600.0, 30.0), stop(4100.5, 1.0)];
    c.driving.final_speed_kmh = Some(30.0);
    let exact = run(&c, &appendix_a(&c)).unwrap();
    c.simulation.integrator = Integrator::Quadrature;
    c.simulation.quadrature_panels = 16;
    let quad = run(&c, &appendix_a(&c)).unwrap();
    assert!(rel(exact.t_final_s, quad.t_final_s) < 1e-9);
    assert!(rel(exact.e_c_j, quad.e_c_j) < 1e-9);
}

/// The paper's braking rule does not look ahead for curves, but it plans
/// the stops: the car stops at each, no boundary of a stop is overrun.
#[test]
fn paper_rule_still_stops() {
    let mut c = constant_car();
    c.simulation.braking_rule = BrakingRule::Paper;
    let (f_t, a, d, eta) = constants(&c);
    c.track.stops = vec![stop(250.0, 4.0), stop(300.0, 4.0)];
    c.driving.final_speed_kmh = Some(0.0);
    // Three sections, so the stops are planned across boundaries.
    let t = table(&[(200.0, 0.0, None), (200.0, 0.0, None), (200.0, 0.0, None)]);
    let out = run(&c, &t).unwrap();
    assert!(out.violations.is_empty(), "{:?}", out.violations);
    let legs = [250.0, 50.0, 300.0].map(|l| rest_to_rest(l, a, d, f_t));
    let time: f64 = legs.iter().map(|l| l.1).sum::<f64>() + 8.0;
    let work: f64 = legs.iter().map(|l| l.2).sum();
    assert!(rel(out.t_final_s, time) < 1e-12);
    assert!(rel(out.e_c_j, work / eta) < 1e-12);
}

/// Infeasible starts are errors naming the key to change; a stop at the
/// start line from rest is a wait; a stop at the finish is a final speed 0
/// plus its dwell; a stop off the road names its index.
#[test]
fn edge_stops_and_infeasible_cases() {
    let road = table(&[(200.0, 0.0, None)]);
    let mut c = constant_car();
    c.driving.initial_speed_kmh = 100.0;
    c.driving.final_speed_kmh = Some(0.0);
    // 27.8 m/s needs 29.7 m at 13 m/s²: 20 m is too short.
    let short = table(&[(20.0, 0.0, None)]);
    match run(&c, &short) {
        Err(Error::Infeasible { message, .. }) => {
            assert!(message.contains("driving.final_speed_kmh"), "{message}")
        }
        other => panic!("expected infeasible, got {other:?}"),
    }
    c.driving.final_speed_kmh = None;
    c.track.stops = vec![stop(0.0, 3.0)];
    match run(&c, &road) {
        Err(Error::Infeasible { message, .. }) => {
            assert!(message.contains("track.stops"), "{message}")
        }
        other => panic!("expected infeasible, got {other:?}"),
    }
    // From rest a stop at the start line is a wait before the start.
    c.driving.initial_speed_kmh = 0.0;
    let waited = run(&c, &road).unwrap();
    c.track.stops.clear();
    let plain = run(&c, &road).unwrap();
    assert_eq!(waited.t_final_s, plain.t_final_s + 3.0);
    assert_eq!(waited.e_c_j, plain.e_c_j);
    // A stop at the finish.
    c.track.stops = vec![stop(200.0, 7.0)];
    let at_end = run(&c, &road).unwrap();
    c.track.stops.clear();
    c.driving.final_speed_kmh = Some(0.0);
    let to_rest = run(&c, &road).unwrap();
    assert_eq!(at_end.t_final_s, to_rest.t_final_s + 7.0);
    assert_eq!(at_end.e_c_j, to_rest.e_c_j);
    // Off the road.
    c.track.stops = vec![stop(50.0, 1.0), stop(200.5, 1.0)];
    match run(&c, &road) {
        Err(Error::ConfigValue { key, .. }) => assert_eq!(key, "track.stops[1].at_m"),
        other => panic!("expected a config error, got {other:?}"),
    }
}

/// The trace shows each stop: two rows at the stop at rest (`limit` stop,
/// regime 0), the dwell apart; its last row is at t_final.
#[test]
fn trace_shows_the_stop() {
    let mut c = Config::default();
    c.track.stops = vec![stop(1200.0, 20.0)];
    c.driving.final_speed_kmh = Some(0.0);
    let a1 = appendix_a(&c);
    let (out, log) = run_logged(&c, &a1);
    let track = evroute::track::Track::from_table(&a1, &c.track);
    let vehicle = evroute::vehicle::Vehicle::from_config(&c);
    let rows = evroute::sim::trace::sample(&log, &track, &vehicle, 1.0, 1e-9, 4);
    let at_stop: Vec<_> = rows.iter().filter(|r| r.limit == Limit::Stop).collect();
    assert_eq!(at_stop.len(), 2);
    assert!(
        at_stop
            .iter()
            .all(|r| (r.s_m - 1200.0).abs() < 1e-9 && r.v_ms == 0.0)
    );
    assert_eq!(at_stop[0].regime, 0);
    assert!((at_stop[1].t_s - at_stop[0].t_s - 20.0).abs() < 1e-9);
    assert!(rows.iter().all(|r| r.t_s.is_finite() && r.v_ms.is_finite()));
    let last = rows.last().unwrap();
    assert!(rel(last.t_s, out.t_final_s) < 1e-12 && last.v_ms == 0.0);
    // Speeds never go below zero or above the run's peak.
    assert!(
        rows.iter()
            .all(|r| r.v_ms >= 0.0 && r.v_ms <= out.v_peak_ms * (1.0 + 1e-12))
    );
}

/// The keys: parsed from TOML and `--set` (integers are numbers, `""` is no
/// final speed), absent from the serialized default config, and every bad
/// value an error naming its key.
#[test]
fn stop_keys_parse_and_validate() {
    let parse = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Config::from_toml_str("", "test.toml".as_ref(), &sets)
    };
    let c = parse(&[
        "track.stops=[{ at_m = 1200, dwell_s = 20 }, { at_m = 2500.5 }]",
        "driving.final_speed_kmh=0",
    ])
    .unwrap();
    assert_eq!(c.track.stops, vec![stop(1200.0, 20.0), stop(2500.5, 0.0)]);
    assert_eq!(c.driving.final_speed_kmh, Some(0.0));
    let file = "[driving]\nfinal_speed_kmh = 30.0\n";
    let unset = Config::from_toml_str(
        file,
        "t.toml".as_ref(),
        &["driving.final_speed_kmh=".into()],
    );
    assert_eq!(unset.unwrap().driving.final_speed_kmh, None);
    let text = Config::default().to_toml_string();
    assert!(!text.contains("stops") && !text.contains("final_speed"));
    let round = Config::from_toml_str(&c.to_toml_string(), "t.toml".as_ref(), &[]).unwrap();
    assert_eq!(round, c);

    let key_of = |sets: &[&str]| match parse(sets) {
        Err(Error::ConfigValue { key, .. }) => key,
        Err(Error::ConfigParse { message, .. }) => format!("parse: {message}"),
        other => panic!("expected an error for {sets:?}, got {other:?}"),
    };
    assert_eq!(
        key_of(&["track.stops=[{ at_m = 10.0, dwell_s = -1.0 }]"]),
        "track.stops[0].dwell_s"
    );
    assert_eq!(
        key_of(&["track.stops=[{ at_m = 10.0 }, { at_m = 5.0 }]"]),
        "track.stops[1].at_m"
    );
    assert_eq!(
        key_of(&["track.stops=[{ at_m = 10.0 }, { at_m = 10.0 }]"]),
        "track.stops[1].at_m"
    );
    assert_eq!(
        key_of(&["track.stops=[{ at_m = nan }]"]),
        "track.stops[0].at_m"
    );
    assert_eq!(
        key_of(&["driving.final_speed_kmh=-5"]),
        "driving.final_speed_kmh"
    );
    assert!(key_of(&["driving.final_speed_kmh=\"fast\""]).contains("final_speed_kmh"));
    assert!(key_of(&["track.stops=[{ at_m = 1.0, wait_s = 3.0 }]"]).starts_with("parse"));
}

/// Seeded random roads (5–400 m sections, grades to ±8 %, radii 10 m to
/// 1 km) with up to six stops, some at section boundaries, and a random
/// initial and final speed, under either braking rule (2,000 cases; 30,000
/// passed when this was written). Every run ends in figures or an error
/// naming a key, and the car is at rest on both sides of every dwell. Under
/// look-ahead braking a feasible run takes at least the time without its
/// stops plus their dwells (a stop only lowers the envelope), overruns no
/// boundary, and runs as on the road split at its stops.
#[test]
fn random_roads_with_stops() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(20261218);
    let (mut feasible, mut refused) = (0, 0);
    for case in 0..2000 {
        let n = rng.random_range(1..10);
        let parts: Vec<(f64, f64, Option<f64>)> = (0..n)
            .map(|_| {
                let len = 5.0 + rng.random::<f64>() * 395.0;
                let slope = (rng.random::<f64>() - 0.5) * 0.16;
                let radius =
                    (rng.random::<f64>() < 0.5).then(|| 10.0 + rng.random::<f64>() * 990.0);
                (len, slope, radius)
            })
            .collect();
        let road = table(&parts);
        let length: f64 = parts.iter().map(|p| p.0).sum();
        let mut at: Vec<f64> = (0..rng.random_range(0..7))
            .map(|_| match rng.random_range(0..4) {
                0 => road.sections[rng.random_range(0..n)].x_ini_m,
                _ => rng.random::<f64>() * length,
            })
            .collect();
        at.sort_by(f64::total_cmp);
        at.dedup();
        let mut c = Config::default();
        c.simulation.root_tolerance = 1e-13;
        let paper = rng.random::<f64>() < 0.2;
        if paper {
            c.simulation.braking_rule = BrakingRule::Paper;
        }
        c.driving.initial_speed_kmh = [0.0, 0.0, 40.0][rng.random_range(0..3)];
        c.driving.final_speed_kmh = [None, Some(0.0), Some(25.0)][rng.random_range(0..3)];
        let stops: Vec<Stop> = at
            .iter()
            .map(|&a| stop(a, rng.random::<f64>() * 30.0))
            .collect();
        let dwell: f64 = stops.iter().map(|s| s.dwell_s).sum();
        c.track.stops = stops.clone();
        let label = format!("case {case}: {parts:?}, stops {stops:?}");
        let mut log = evroute::sim::SegmentLog::default();
        let result = evroute::sim::simulate_with(
            &evroute::track::Track::from_table(&road, &c.track),
            &evroute::vehicle::Vehicle::from_config(&c),
            &evroute::sim::Options::from_config(&c),
            &mut log,
        );
        let out = match result {
            Ok(out) => out,
            Err(Error::Infeasible { message, .. }) => {
                assert!(
                    message.contains("track.stops") || message.contains("driving."),
                    "{label}: {message}"
                );
                refused += 1;
                continue;
            }
            Err(e) => panic!("{label}: {e}"),
        };
        feasible += 1;
        assert!(
            out.t_final_s.is_finite() && out.e_c_j.is_finite(),
            "{label}"
        );
        // At rest on both sides of every dwell, under either rule.
        let segs = &log.segments;
        for k in (0..segs.len()).filter(|&k| segs[k].3.limit == Limit::Stop) {
            assert!(k == 0 || segs[k - 1].3.v1 == 0.0, "{label}: arrives moving");
            assert!(segs.get(k + 1).is_none_or(|s| s.3.v0 == 0.0), "{label}");
        }
        if paper {
            continue;
        }
        assert!(out.violations.is_empty(), "{label}");
        c.track.stops.clear();
        let free = run(&c, &road).expect("feasible with stops, so without");
        assert!(
            out.t_final_s >= (free.t_final_s + dwell) * (1.0 - 1e-12),
            "{label}: {} < {} + {dwell}",
            out.t_final_s,
            free.t_final_s
        );
        c.track.stops = stops;
        let mut split = road.clone();
        for &a in &at {
            split = split_at(&split, a);
        }
        let cut = run(&c, &split).unwrap();
        assert!(rel(out.t_final_s, cut.t_final_s) < 1e-11, "{label}");
        assert!(rel(out.e_c_j, cut.e_c_j) < 1e-11, "{label}");
    }
    println!("{feasible} feasible, {refused} refused");
    assert!(
        feasible > 1000 && refused > 0,
        "{feasible} feasible, {refused} refused"
    );
}

/// A stop on a climb the car cannot start on (a 70 % ramp: with μ_x = 0.5
/// the rear axle's grip at rest is about 0.25 m g against a resistance of
/// 0.59 m g) is the stall error, at the stop, from rest; without the stop
/// the car's momentum carries it over the 6 m ramp.
#[test]
fn stop_on_a_ramp_it_cannot_start_on() {
    let mut c = Config::default();
    c.track.mu_x = 0.5;
    let road = table(&[(300.0, 0.0, None), (6.0, 0.7, None), (50.0, 0.0, None)]);
    run(&c, &road).expect("momentum carries the car over the ramp");
    c.track.stops = vec![stop(302.0, 5.0)];
    match run(&c, &road) {
        Err(Error::Infeasible {
            section_id,
            chainage_m,
            message,
        }) => {
            assert_eq!(section_id, 2);
            assert!((chainage_m - 302.0).abs() < 1e-9, "{chainage_m}");
            assert!(message.contains("from rest at the stop"), "{message}");
        }
        other => panic!("expected a stall, got {other:?}"),
    }
}

/// The design problem sees the stops and the final speed through its
/// existing API: each design's t_final and e_c are the simulator's with
/// them, and the time objective counts the dwells.
#[test]
fn the_design_problem_simulates_with_the_stops() {
    use evroute::opt::chassis::{ChassisProblem, aux};
    use evroute::opt::problem::Problem;
    let mut c = Config::default();
    c.track.stops = vec![stop(1200.0, 20.0), stop(3000.0, 10.0)];
    c.driving.final_speed_kmh = Some(0.0);
    let a1 = appendix_a(&c);
    let p = ChassisProblem::new(&c, evroute::track::Track::from_table(&a1, &c.track)).unwrap();
    let x = [30.0, 5.0];
    let e = p.evaluate(&x);
    let mut design = c.clone();
    design.battery.mass_kg = 30.0;
    design.powertrain.gear_ratio = 5.0;
    let direct = run(&design, &a1).unwrap();
    assert_eq!(e.aux[aux::T_FINAL_S], direct.t_final_s);
    design.track.stops.clear();
    design.driving.final_speed_kmh = None;
    let free = run(&design, &a1).unwrap();
    assert!(direct.t_final_s > free.t_final_s + 30.0);
}
