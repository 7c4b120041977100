//! A head or tail wind along the route (`track.head_wind_ms`): the drag
//! acts on the air speed, F = ½ ρ C_x A (v + w)|v + w|. With a wind the
//! laws have closed forms in the air speed (src/sim/wind.rs); these tests
//! hold them to an independent fine time integration and to a 64-panel
//! quadrature.

mod common;

use common::{appendix_a, run, table};
use evroute::config::{Config, Drive};
use evroute::sim::stage::J_PER_KWH;
use evroute::vehicle::Vehicle;

fn windy(w: f64) -> Config {
    let mut c = Config::default();
    c.track.head_wind_ms = w;
    c
}

/// Time and battery energy to cover `length_m` from rest on a flat
/// straight with an all-wheel-drive car (grip μ m g never binds below the
/// torque force), by RK4 in time with step `dt`: a = (min(F_T, P/v) − m g
/// f_r − B (v + w)|v + w|) / (m γ), battery power F v / (η_m η_bat).
fn rk4_straight(v: &Vehicle, length_m: f64, dt: f64) -> (f64, f64) {
    let w = v.head_wind_ms;
    let force = |s: f64| {
        let f = v.torque_force_n();
        if s <= 0.0 {
            f
        } else {
            f.min(v.max_power_w / s)
        }
    };
    let accel = |s: f64| {
        let r = s + w;
        (force(s)
            - v.mass_kg * evroute::vehicle::G * v.rolling_resistance
            - v.drag_n_s2_per_m2 * r * r.abs())
            / v.effective_mass_kg()
    };
    let power = |s: f64| force(s) * s / v.drive_efficiency;
    // State (x, v, e); derivatives (v, a, p).
    let deriv = |st: [f64; 3]| [st[1], accel(st[1]), power(st[1])];
    let mut st = [0.0, 0.0, 0.0];
    let mut t = 0.0;
    loop {
        let k1 = deriv(st);
        let add =
            |a: [f64; 3], k: [f64; 3], h: f64| [a[0] + h * k[0], a[1] + h * k[1], a[2] + h * k[2]];
        let k2 = deriv(add(st, k1, dt / 2.0));
        let k3 = deriv(add(st, k2, dt / 2.0));
        let k4 = deriv(add(st, k3, dt));
        let next: [f64; 3] =
            std::array::from_fn(|i| st[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        if next[0] >= length_m {
            // Cubic-accurate crossing: a Newton step on x(t) from `st`.
            let tau = (length_m - st[0]) / st[1];
            let tau = tau
                - (st[0] + st[1] * tau + 0.5 * k1[1] * tau * tau - length_m)
                    / (st[1] + k1[1] * tau);
            return (t + tau, st[2] + power(st[1] + k1[1] * tau / 2.0) * tau);
        }
        st = next;
        t += dt;
    }
}

#[test]
fn wind_matches_a_fine_time_integration() {
    let parts = [(600.0, 0.0, None)];
    for w in [-6.0, -2.0, 3.0, 8.0] {
        let mut c = windy(w);
        c.vehicle.drive = Drive::All;
        let out = run(&c, &table(&parts)).unwrap();
        let (t, e) = rk4_straight(&Vehicle::from_config(&c), 600.0, 2e-4);
        let e_c = out.e_c_j;
        // RK4 at 0.2 ms with the torque/power kink and the tail wind's kink
        // at v = −w inside a step: error ~1e-7 relative; 1e-6 stated.
        assert!(
            ((out.t_final_s - t) / t).abs() < 1e-6,
            "w = {w}: t {} vs RK4 {t}",
            out.t_final_s
        );
        assert!(
            ((e_c - e) / e).abs() < 1e-6,
            "w = {w}: e_c {e_c} vs RK4 {e}"
        );
    }
}

#[test]
fn wind_on_appendix_a_matches_64_panel_quadrature() {
    for w in [-4.0, 4.0] {
        let c = windy(w);
        let t = appendix_a(&c);
        let exact = run(&c, &t).unwrap();
        let mut fine = c.clone();
        fine.simulation.integrator = evroute::config::Integrator::Quadrature;
        fine.simulation.quadrature_panels = 64;
        let f = run(&fine, &t).unwrap();
        let dt = ((exact.t_final_s - f.t_final_s) / f.t_final_s).abs();
        let de = ((exact.e_c_j - f.e_c_j) / f.e_c_j).abs();
        assert!(dt < 1e-7 && de < 1e-7, "w = {w}: Δt {dt:e}, Δe {de:e}");
    }
}

#[test]
fn head_wind_costs_time_and_energy_tail_wind_saves_them() {
    let c0 = Config::default();
    let t = appendix_a(&c0);
    let still = run(&c0, &t).unwrap();
    let head = run(&windy(3.0), &t).unwrap();
    let tail = run(&windy(-3.0), &t).unwrap();
    assert!(head.t_final_s > still.t_final_s && head.e_c_j > still.e_c_j);
    assert!(tail.t_final_s < still.t_final_s && tail.e_c_j < still.e_c_j);
    // Continuity at w = 0: a wind of 1 µm/s (the wind's forms) agrees
    // with still air (the still-air forms) to 1e-8.
    for w in [-1e-6, 1e-6] {
        let near = run(&windy(w), &t).unwrap();
        let dt = ((near.t_final_s - still.t_final_s) / still.t_final_s).abs();
        let de = ((near.e_c_j - still.e_c_j) / still.e_c_j).abs();
        assert!(dt < 1e-8 && de < 1e-8, "w = {w}: Δt {dt:e}, Δe {de:e}");
    }
    let _ = J_PER_KWH;
}

#[test]
fn still_air_is_the_closed_form_path_to_the_bit() {
    // w = 0 must not go through the wind code: the closed forms (exact) and
    // the quadrature differ in the last bits, so t_final at w = 0 equals the
    // exact run's and not the quadrature's.
    let c = Config::default();
    let t = appendix_a(&c);
    let a = run(&c, &t).unwrap();
    let b = run(&windy(0.0), &t).unwrap();
    assert_eq!(a.t_final_s.to_bits(), b.t_final_s.to_bits());
    assert_eq!(a.e_c_j.to_bits(), b.e_c_j.to_bits());
    let mut q = c.clone();
    q.simulation.integrator = evroute::config::Integrator::Quadrature;
    let qo = run(&q, &t).unwrap();
    assert_ne!(a.t_final_s.to_bits(), qo.t_final_s.to_bits());
}

#[test]
fn bad_wind_names_the_key() {
    let err = Config::from_toml_str("[track]\nhead_wind_ms = 500.0\n", "t".as_ref(), &[])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("track.head_wind_ms") && err.contains("[-100, 100]"),
        "{err}"
    );
    let set = Config::from_toml_str("", "t".as_ref(), &["track.head_wind_ms=2.5".into()]).unwrap();
    assert_eq!(set.track.head_wind_ms, 2.5);
}

/// Table A1 under head and tail winds (the robust scenarios' range, and a
/// tail wind faster than the car's low speeds): the wind's closed forms
/// against 64-panel quadrature, switching points to rounding, within the
/// tolerances the still-air cross-check holds (tests/sim_invariants.rs:
/// 1e-9 in t_final, 1e-8 in e_c), for the three drives.
#[test]
fn wind_closed_forms_match_quadrature_on_appendix_a() {
    for drive in [Drive::Rear, Drive::Front, Drive::All] {
        for w in [-5.0, -2.0, -0.4, 0.8, 2.0, 4.5] {
            let mut c = windy(w);
            c.vehicle.drive = drive;
            c.simulation.root_tolerance = 1e-13;
            let t = appendix_a(&c);
            let exact = run(&c, &t).unwrap();
            let mut q = c.clone();
            q.simulation.integrator = evroute::config::Integrator::Quadrature;
            q.simulation.quadrature_panels = 64;
            let f = run(&q, &t).unwrap();
            let dt = ((exact.t_final_s - f.t_final_s) / f.t_final_s).abs();
            let de = ((exact.e_c_j - f.e_c_j) / f.e_c_j).abs();
            eprintln!("{drive:?} w = {w}: Δt {dt:e}, Δe {de:e}");
            assert!(
                dt < 1e-9 && de < 1e-8,
                "{drive:?} w = {w}: Δt {dt:e}, Δe {de:e}"
            );
        }
    }
}
