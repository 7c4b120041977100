//! Tests of [`super`]: the closed forms against quadrature.

use super::*;

fn res() -> Resistance {
    Resistance {
        a: 375.0,
        b: 0.2224,
        c: 0.0,
        wind_ms: 0.0,
    }
}

fn check_against_quadrature(force: Force, v1: f64, v2: f64, tol: f64) {
    let exact = Law::new(force, 535.0, res(), Method::Exact(8));
    let mut numeric = Law::new(force, 535.0, res(), Method::Quadrature(64));
    numeric.root = exact.zero_in(0.0, 1e3);
    let e = exact.integrals(v1, v2);
    let n = numeric.integrals(v1, v2);
    for (x, y, what) in [(e.s, n.s, "s"), (e.t, n.t, "t"), (e.work, n.work, "work")] {
        assert!(
            ((x - y) / y).abs() < tol,
            "{force:?} {v1}->{v2} {what}: exact {x} quadrature {y}"
        );
    }
    assert!((exact.distance(v1, v2) - e.s).abs() <= 1e-12 * e.s.abs());
}

#[test]
fn closed_forms_match_quadrature() {
    let torque = Force::Poly {
        f0: 5300.0,
        f1: 0.0,
        f2: 0.0,
    };
    check_against_quadrature(torque, 0.0, 20.0, 1e-12);
    check_against_quadrature(torque, 3.0, 3.0 + 1e-6, 1e-7);
    let grip = Force::Poly {
        f0: 4500.0,
        f1: 0.05,
        f2: 0.0,
    };
    check_against_quadrature(grip, 0.5, 30.0, 1e-12);
    let power = Force::Power { p: 120_000.0 };
    check_against_quadrature(power, 22.0, 60.0, 1e-11);
    check_against_quadrature(power, 40.0, 40.0 + 1e-5, 1e-6);
    // Decelerating at full power above the terminal speed.
    let r = Law::new(power, 535.0, res(), Method::Exact(8))
        .zero_in(0.0, 1e3)
        .unwrap();
    check_against_quadrature(power, r + 20.0, r + 1.0, 1e-9);
    check_against_quadrature(power, 30.0, r - 0.01, 1e-9);
    let brake = Force::Poly {
        f0: -6000.0,
        f1: 0.0,
        f2: 0.0,
    };
    check_against_quadrature(brake, 40.0, 5.0, 1e-12);
    check_against_quadrature(Force::Accel { a: -13.0 }, 40.0, 5.0, 1e-12);
    // A descent where the resistance is negative: downhill power band.
    let down = Resistance { a: -900.0, ..res() };
    let e = Law::new(power, 535.0, down, Method::Exact(8)).integrals(25.0, 50.0);
    let n = Law::new(power, 535.0, down, Method::Quadrature(64)).integrals(25.0, 50.0);
    assert!(((e.t - n.t) / n.t).abs() < 1e-11 && ((e.s - n.s) / n.s).abs() < 1e-11);
}

#[test]
fn constant_force_closed_form() {
    // No drag, flat: a = (F − A)/m; s = v²/(2a), t = v/a, W = F s.
    let r0 = Resistance {
        a: 100.0,
        b: 0.0,
        c: 0.0,
        wind_ms: 0.0,
    };
    let law = Law::new(
        Force::Poly {
            f0: 1100.0,
            f1: 0.0,
            f2: 0.0,
        },
        500.0,
        r0,
        Method::Exact(8),
    );
    let i = law.integrals(0.0, 10.0);
    assert!((i.s - 100.0 / 4.0).abs() < 1e-12);
    assert!((i.t - 5.0).abs() < 1e-12);
    assert!((i.work - 1100.0 * 25.0).abs() < 1e-9);
    let v = law.speed_after(0.0, 25.0, 1e3, 1e-14).unwrap();
    assert!((v - 10.0).abs() < 1e-12);
}

#[test]
fn inversion_round_trips() {
    let power = Law::new(
        Force::Power { p: 120_000.0 },
        535.0,
        res(),
        Method::Exact(8),
    );
    let r = power.zero_in(0.0, 1e3).unwrap();
    for d in [1e-6, 1.0, 50.0, 400.0, 5000.0] {
        let v = power.speed_after(25.0, d, r, 1e-15).unwrap();
        assert!(
            (power.distance(25.0, v) - d).abs() < 1e-9 * d.max(1.0),
            "{d}"
        );
    }
    let grip = Law::new(
        Force::Poly {
            f0: 4500.0,
            f1: 0.05,
            f2: 0.0,
        },
        535.0,
        res(),
        Method::Exact(8),
    );
    let v = grip.speed_after(5.0, 80.0, 1e3, 1e-15).unwrap();
    assert!((grip.distance(5.0, v) - 80.0).abs() < 1e-10);
}
