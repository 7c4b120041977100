//! Regenerative braking bounded by the motor's torque and power and the
//! driven axle's grip: hand-solved braking pieces for each limit, a
//! quadrature reference with drag and load transfer, and the issue's case.

mod common;

use common::{appendix_a, rel, run, run_logged};
use evroute::config::{Config, Drive};
use evroute::sim::braking::Braking;
use evroute::sim::forces::resistance;
use evroute::sim::law::{Law, Method};
use evroute::sim::regen::{Regen, RegenLimit};
use evroute::track::TrackSection;
use evroute::vehicle::{G, Vehicle};

/// A flat straight with grip `mu_x`.
fn flat(mu_x: f64) -> TrackSection {
    TrackSection {
        id: 1,
        x_ini_m: 0.0,
        length_m: 1000.0,
        slope: 0.0,
        radius_m: None,
        mu_x,
        mu_y: mu_x,
        v_posted_ms: f64::INFINITY,
    }
}

/// No drag, no rolling resistance, brakes at full grip (η_b = 1, no cap):
/// the braking force is the constant f_b = m g μ_x and a = −f_b / (m γ).
fn plain_vehicle(drive: Drive) -> Vehicle {
    let mut c = Config::default();
    c.vehicle.frontal_area_m2 = 0.0;
    c.vehicle.rolling_resistance = 0.0;
    c.vehicle.drive = drive;
    c.driving.braking_efficiency = 1.0;
    c.driving.max_braking_decel_ms2 = 1e3;
    let mut v = Vehicle::from_config(&c);
    v.max_long_accel_ms2 = f64::INFINITY;
    v.regen_efficiency = 0.7;
    v
}

/// The braking law of `sec` (one band) and its regeneration bounds.
fn law_and_regen(v: &Vehicle, sec: &TrackSection) -> (Law, Regen) {
    let b = Braking::of_section(v, sec, Method::Exact(8)).unwrap();
    assert_eq!(b.as_slice().len(), 1, "one constant-force band");
    let res = resistance(v, sec);
    (b.as_slice()[0].law, Regen::of_section(v, sec, &res))
}

fn regen_energy(v: &Vehicle, sec: &TrackSection, v0: f64, v1: f64) -> (f64, Regen, Law) {
    let (law, regen) = law_and_regen(v, sec);
    let work = law.integrals(v0, v1).work;
    (regen.energy_j(&law, v0, v1, work, 8), regen, law)
}

/// Torque binding throughout: E = −η F_T s with s = m γ (v0² − v1²) / (2 f_b).
#[test]
fn torque_limit_closed_form() {
    let mut v = plain_vehicle(Drive::All);
    v.max_power_w = 1e9;
    v.max_torque_nm = 100.0; // F_T = 100 · 9.5 / 0.3 ≈ 3.2 kN, far below f_b
    let sec = flat(1.5);
    let (v0, v1) = (40.0, 10.0);
    let (e, regen, law) = regen_energy(&v, &sec, v0, v1);
    let f_b = v.mass_kg * G * 1.5;
    let f_t = v.torque_force_n();
    assert!(f_t < f_b);
    assert_eq!(
        regen.force_n(f_b, 20.0, law.accel_at(20.0)).1,
        RegenLimit::Torque
    );
    let s = v.effective_mass_kg() * (v0 * v0 - v1 * v1) / (2.0 * f_b);
    assert!(rel(e, -0.7 * f_t * s) < 1e-12, "{e}");
}

/// Power binding throughout: E = −η p_max t with t = m γ (v0 − v1) / f_b.
#[test]
fn power_limit_closed_form() {
    let mut v = plain_vehicle(Drive::All);
    v.max_torque_nm = 1e6;
    v.max_power_w = 20e3; // p/v ≤ 2 kN above 10 m/s, far below f_b
    let sec = flat(1.5);
    let (v0, v1) = (40.0, 10.0);
    let (e, _, _) = regen_energy(&v, &sec, v0, v1);
    let f_b = v.mass_kg * G * 1.5;
    let t = v.effective_mass_kg() * (v0 - v1) / f_b;
    assert!(rel(e, -0.7 * v.max_power_w * t) < 1e-12, "{e}");
}

/// Torque below v_c = p_max / F_T, power above: the switch is found and each
/// piece has its closed form.
#[test]
fn torque_then_power_switch() {
    let mut v = plain_vehicle(Drive::All);
    v.max_torque_nm = 100.0;
    v.max_power_w = 60e3;
    let sec = flat(1.5);
    let (v0, v1) = (40.0, 5.0);
    let (e, _, _) = regen_energy(&v, &sec, v0, v1);
    let f_b = v.mass_kg * G * 1.5;
    let m_eff = v.effective_mass_kg();
    let f_t = v.torque_force_n();
    let v_c = v.max_power_w / f_t;
    assert!(v1 < v_c && v_c < v0, "v_c = {v_c}");
    let power_j = v.max_power_w * m_eff * (v0 - v_c) / f_b;
    let torque_j = f_t * m_eff * (v_c * v_c - v1 * v1) / (2.0 * f_b);
    assert!(rel(e, -0.7 * (power_j + torque_j)) < 1e-11, "{e}");
}

/// Rear drive with ample motor: the rear axle's grip under braking binds,
/// μ m (g l1 + h a) / L with a = −f_b / (m γ), over s.
#[test]
fn rear_axle_grip_closed_form() {
    let mut v = plain_vehicle(Drive::Rear);
    v.max_torque_nm = 1e6;
    v.max_power_w = 1e9;
    let mu = 1.5;
    let sec = flat(mu);
    let (v0, v1) = (40.0, 10.0);
    let (e, regen, law) = regen_energy(&v, &sec, v0, v1);
    let m = v.mass_kg;
    let f_b = m * G * mu;
    let a = -f_b / v.effective_mass_kg();
    assert!(rel(law.accel_at(20.0), a) < 1e-12);
    let grip = mu * m * (G * v.cg_to_front_axle_m + v.cg_height_m * a) / v.wheelbase_m;
    assert!(0.0 < grip && grip < f_b);
    assert_eq!(regen.force_n(f_b, 20.0, a).1, RegenLimit::Grip);
    let s = (v0 * v0 - v1 * v1) / (2.0 * -a);
    assert!(rel(e, -0.7 * grip * s) < 1e-12, "{e}");
    // Front drive takes the transferred load: more than its static share.
    let mut front = v.clone();
    front.drive = Drive::Front;
    let (e_front, _, _) = regen_energy(&front, &sec, v0, v1);
    let static_front = mu * m * G * v.cg_to_rear_axle_m() / v.wheelbase_m;
    assert!(-e_front > 0.7 * static_front * s, "{e_front}");
}

/// No bound binds: the whole braking work, η_r f_b s (the unbounded value).
#[test]
fn brake_force_itself_binds() {
    let mut v = plain_vehicle(Drive::All);
    v.max_torque_nm = 1e6;
    v.max_power_w = 1e9;
    v.braking_efficiency = 0.5; // the brakes ask for half the all-wheel grip
    let sec = flat(1.5);
    let (v0, v1) = (40.0, 10.0);
    let (law, regen) = law_and_regen(&v, &sec);
    let int = law.integrals(v0, v1);
    let e = regen.energy_j(&law, v0, v1, int.work, 8);
    assert!(rel(e, 0.7 * int.work) < 1e-12, "{e} vs {}", 0.7 * int.work);
}

/// With drag and a descent, every limit varies with v: the exact pieces
/// against a fine Simpson rule of η F_regen(v) v / |a(v)| dv.
#[test]
fn mixed_limits_match_quadrature() {
    let c = Config::default();
    for drive in [Drive::Rear, Drive::Front, Drive::All] {
        let mut v = Vehicle::from_config(&c);
        v.drive = drive;
        v.regen_efficiency = 0.6;
        let mut sec = flat(1.2);
        sec.slope = -0.04;
        let b = Braking::of_section(&v, &sec, Method::Exact(8)).unwrap();
        let regen = Regen::of_section(&v, &sec, &resistance(&v, &sec));
        for band in b.as_slice() {
            let (hi, lo) = (band.hi.min(70.0), band.lo.max(3.0));
            if hi <= lo {
                continue;
            }
            let law = band.law;
            let exact = regen.energy_j(&law, hi, lo, law.integrals(hi, lo).work, 8);
            let n = 20_000;
            let f = |x: f64| {
                let (force, _) = regen.force_n(-law.force_at(x), x, law.accel_at(x));
                force * x / -law.accel_at(x)
            };
            let h = (hi - lo) / n as f64;
            let mut sum = f(lo) + f(hi);
            for k in 1..n {
                sum += f(lo + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
            }
            let reference = -0.6 * sum * h / 3.0;
            // Simpson across the kinks of the min converges as h²: 1e-6.
            assert!(
                rel(exact, reference) < 1e-6,
                "{drive:?} {exact} vs {reference}"
            );
        }
    }
}

/// The issue's case: the default 120 kW rear-drive car at regen 0.7 on
/// appendix A. The battery never takes more than η_r p_max, and e_c falls by
/// less than the unbounded share of the braking work would make it.
#[test]
fn issue_case_bounded_by_motor_power() {
    let mut c = Config::default();
    let table = appendix_a(&c);
    let base = run(&c, &table).unwrap();
    c.battery.regen_efficiency = 0.7;
    let (out, log) = run_logged(&c, &table);
    let vehicle = Vehicle::from_config(&c);
    let track = evroute::track::Track::from_table(&table, &c.track);
    let rows = evroute::sim::trace::sample(&log, &track, &vehicle, 1.0, 1e-13, 8);
    let p_min = rows.iter().map(|r| r.battery_power_w).fold(0.0, f64::min);
    assert!(
        p_min >= -0.7 * vehicle.max_power_w * (1.0 + 1e-9),
        "{p_min}"
    );
    assert!(p_min < -0.5 * vehicle.max_power_w, "regenerates: {p_min}");
    // The unbounded figure: η_r times every braking segment's work.
    let braking_work: f64 = log
        .segments
        .iter()
        .filter(|s| s.3.limit.regime() == 4)
        .map(|s| (-s.3.int.work).max(0.0))
        .sum();
    let unbounded = base.e_c_j - 0.7 * braking_work;
    assert!(out.e_c_j > unbounded, "{} vs {unbounded}", out.e_c_j);
    assert!(out.e_c_j < base.e_c_j);
    // The trace's running energy ends at e_c, and the times are unchanged.
    let last = rows.last().unwrap();
    assert!(rel(last.energy_j, out.e_c_j) < 1e-9);
    assert_eq!(out.t_final_s, base.t_final_s);
}

/// Regeneration off: every braking segment's battery energy is zero.
#[test]
fn regen_off_braking_costs_nothing() {
    let c = Config::default();
    let (_, log) = run_logged(&c, &appendix_a(&c));
    let braking: Vec<_> = log
        .segments
        .iter()
        .filter(|s| s.3.limit.regime() == 4)
        .collect();
    assert!(!braking.is_empty());
    assert!(braking.iter().all(|s| s.3.energy_j == 0.0));
}
