//! Tests of [`super`] under a wind: the closed forms of `wind.rs` against
//! 64-panel quadrature (split at the kink v = −w, where the integrand's
//! second derivative jumps and Gauss–Legendre across it would not be the
//! reference), for head and tail winds, near terminal speeds, at w → 0.

use super::*;

const M: f64 = 535.0;
const WINDS: [f64; 6] = [-6.0, -2.0, -0.3, 0.7, 3.0, 8.0];

fn res(w: f64) -> Resistance {
    Resistance {
        a: 375.0,
        b: 0.2224,
        c: 0.0,
        wind_ms: w,
    }
}

/// The 64-panel quadrature of `law` from v1 to v2, split at the kink; with
/// the logarithmic substitution only next to the terminal speed (far from
/// it, on a short interval, y = ln|v_r − v| would cost digits: Δy is a
/// difference of two nearly equal logarithms).
fn reference(law: &Law, v1: f64, v2: f64) -> Integrals {
    let near = |r: f64| (r - v1).abs().min((r - v2).abs()) < (v2 - v1).abs();
    let q = Law {
        closed: Closed::None(64),
        root: law.root.filter(|&r| near(r)),
        ..*law
    };
    let k = -law.res.wind_ms;
    if (k - v1) * (k - v2) < 0.0 {
        let (a, b) = (q.integrals(v1, k), q.integrals(k, v2));
        Integrals {
            s: a.s + b.s,
            t: a.t + b.t,
            work: a.work + b.work,
        }
    } else {
        q.integrals(v1, v2)
    }
}

/// The exact law with its terminal speed (if any) in [0, 1000] recorded,
/// asserting that it takes a closed form.
fn exact(force: Force, r: Resistance) -> Law {
    let mut law = Law::new(force, M, r, Method::Exact(8));
    assert!(
        !matches!(law.closed, Closed::None(_)),
        "{force:?} {r:?}: no closed form"
    );
    law.root = law.zero_in(0.0, 1e3);
    law
}

fn check(law: &Law, v1: f64, v2: f64, tol: f64) {
    let e = law.integrals(v1, v2);
    let n = reference(law, v1, v2);
    for (x, y, what) in [(e.s, n.s, "s"), (e.t, n.t, "t"), (e.work, n.work, "work")] {
        assert!(
            ((x - y) / y).abs() < tol,
            "{:?} w {} {v1}->{v2} {what}: exact {x} quadrature {y}",
            law.force,
            law.res.wind_ms
        );
    }
    assert!((law.distance(v1, v2) - e.s).abs() <= 1e-12 * e.s.abs());
}

#[test]
fn held_acceleration_matches_quadrature() {
    for w in WINDS {
        let up = exact(Force::Accel { a: 2.5 }, res(w));
        check(&up, 0.0, 25.0, 1e-12);
        check(&up, 1.0, 7.0, 1e-12);
        check(&up, 3.0, 3.0 + 1e-6, 1e-9);
        let down = exact(Force::Accel { a: -13.0 }, res(w));
        check(&down, 40.0, 5.0, 1e-12);
        check(&down, 6.5, 0.0, 1e-12);
    }
}

#[test]
fn poly_laws_match_quadrature() {
    let torque = Force::Poly {
        f0: 5300.0,
        f1: 0.0,
        f2: 0.0,
    };
    let grip = Force::Poly {
        f0: 4500.0,
        f1: 0.05,
        f2: 0.0,
    };
    let brake = Force::Poly {
        f0: -6000.0,
        f1: 0.0,
        f2: 0.0,
    };
    for w in WINDS {
        let t = exact(torque, res(w));
        check(&t, 0.0, 20.0, 1e-12);
        check(&t, 0.2, 9.0, 1e-12);
        check(&t, 3.0, 3.0 + 1e-6, 1e-9);
        let g = exact(grip, res(w));
        check(&g, 0.5, 30.0, 1e-12);
        check(&g, 0.0, 45.0, 1e-12);
        let b = exact(brake, res(w));
        check(&b, 40.0, 5.0, 1e-12);
        check(&b, 12.0, 0.0, 1e-12);
        // A descent: the resistance is negative.
        let d = exact(
            grip,
            Resistance {
                a: -900.0,
                ..res(w)
            },
        );
        check(&d, 1.0, 35.0, 1e-12);
    }
}

/// A weak grip limit with a terminal speed v_r (D(v_r) = (f0 − A)/(b − f1)):
/// up to it, down to it from above, and the root itself.
#[test]
fn poly_terminal_speeds_match_quadrature() {
    let weak = Force::Poly {
        f0: 700.0,
        f1: 0.05,
        f2: 0.0,
    };
    for w in WINDS {
        let law = exact(weak, res(w));
        let vr = law.root.expect("terminal speed");
        let d = (700.0 - 375.0) / (0.2224 - 0.05);
        assert!((law.res.shape(vr) - d).abs() < 1e-12 * d, "w {w}: {vr}");
        assert!(law.accel_at(vr).abs() < 1e-13, "w {w}");
        check(&law, 10.0, vr - 0.01, 1e-9);
        // 1e-5 from the root: its last bit moves ln|v − v_r| by ~1e-10.
        check(&law, vr - 1.0, vr - 1e-5, 1e-9);
        check(&law, vr + 20.0, vr + 1.0, 1e-9);
        check(&law, vr + 1.0, vr + 1e-5, 1e-9);
        assert_eq!(law.distance(5.0, vr), f64::INFINITY);
        assert_eq!(law.integrals(vr + 3.0, vr).t, f64::INFINITY);
        // From the root with the root not recorded (a(v1) = 0 in the form):
        // the quadrature answers, not a NaN.
        let bare = Law { root: None, ..law };
        let i = bare.integrals(vr, vr + 1.0);
        assert!(
            !(i.s.is_nan() || i.t.is_nan() || i.work.is_nan()),
            "w {w}: {i:?}"
        );
    }
    // A tail wind faster than the terminal speed: the root below the kink,
    // where a tail wind pushes the braking car (D < 0).
    let push = exact(
        Force::Poly {
            f0: -100.0,
            f1: 0.0,
            f2: 0.0,
        },
        Resistance {
            a: 50.0,
            ..res(-40.0)
        },
    );
    let vr = push.root.expect("terminal speed below the kink");
    assert!(vr < 40.0 && push.accel_at(vr).abs() < 1e-13, "{vr}");
    check(&push, 0.0, vr - 0.5, 1e-9);
    check(&push, 39.0, vr + 0.5, 1e-9);
}

#[test]
fn power_law_matches_quadrature() {
    let power = Force::Power { p: 120_000.0 };
    for w in WINDS {
        let law = exact(power, res(w));
        let top = w.min(0.0).abs() + 1.0;
        check(&law, top.max(22.0), 60.0, 1e-11);
        check(&law, 40.0, 40.0 + 1e-5, 1e-6);
        check(&law, top, 30.0, 1e-11);
        let r = law.root.expect("terminal speed");
        assert!(
            law.accel_at(r).abs() < 1e-12,
            "w {w}: a({r}) = {}",
            law.accel_at(r)
        );
        check(&law, r + 20.0, r + 1.0, 1e-9);
        check(&law, 30.0, r - 0.01, 1e-9);
        check(&law, r - 1e-3, r - 1e-5, 1e-9);
        assert_eq!(law.distance(30.0, r), f64::INFINITY);
        for a in [-2500.0, -900.0, 1500.0] {
            let hill = exact(power, Resistance { a, ..res(w) });
            let r = hill.root.expect("terminal speed");
            check(
                &hill,
                top.max(25.0),
                0.5 * (top + r).max(25.0 + r) - 0.5 * 25.0,
                1e-10,
            );
            check(&hill, r + 10.0, r + 0.1, 1e-9);
        }
    }
}

/// Below the kink (a tail wind faster than the car) the power law takes the
/// quadrature: the same bits as the quadrature with the same panels.
#[test]
fn power_below_the_kink_is_the_quadrature() {
    let power = Force::Power { p: 60_000.0 };
    let law = exact(power, res(-6.0));
    let mut q = Law::new(power, M, res(-6.0), Method::Quadrature(8));
    q.root = law.root;
    for (v1, v2) in [(2.0, 30.0), (0.5, 5.0), (5.9, 6.1)] {
        assert_eq!(law.integrals(v1, v2), q.integrals(v1, v2), "{v1}->{v2}");
    }
    // Steeper than the power can climb at the tail wind's speed: no cubic.
    let steep = Law::new(
        power,
        M,
        Resistance {
            a: 12_000.0,
            ..res(-6.0)
        },
        Method::Exact(8),
    );
    assert!(matches!(steep.closed, Closed::None(8)));
}

/// w → 0: the wind forms tend to the still-air ones.
#[test]
fn wind_forms_are_continuous_at_still_air() {
    let forces = [
        Force::Accel { a: 2.0 },
        Force::Poly {
            f0: 4500.0,
            f1: 0.05,
            f2: 0.0,
        },
        Force::Power { p: 120_000.0 },
    ];
    for f in forces {
        let still = Law::new(f, M, res(0.0), Method::Exact(8)).integrals(20.0, 35.0);
        for w in [-1e-9, 1e-9] {
            let near = exact(f, res(w)).integrals(20.0, 35.0);
            for (x, y) in [
                (near.s, still.s),
                (near.t, still.t),
                (near.work, still.work),
            ] {
                assert!(((x - y) / y).abs() < 1e-9, "{f:?} w {w}: {x} vs {y}");
            }
        }
    }
}

/// Never NaN: a grid of awkward coefficients and speeds (speeds at the kink,
/// at rest, tiny and huge winds, near-cancelling weight transfer, steep
/// grades) gives finite or infinite values.
#[test]
fn wind_forms_never_give_nan() {
    let speeds = [0.0, 1e-9, 0.3, 2.0, 5.999_999, 6.0, 6.000_001, 17.0, 60.0];
    for w in [-60.0, -6.0, -1e-12, 1e-12, 6.0, 90.0] {
        for a in [-5000.0, 0.0, 375.0, 9000.0] {
            for force in [
                Force::Accel { a: -3.0 },
                Force::Poly {
                    f0: 2000.0,
                    f1: 0.2224 * (1.0 - 1e-12),
                    f2: 0.0,
                },
                Force::Poly {
                    f0: a,
                    f1: 0.01,
                    f2: 0.0,
                },
                Force::Power { p: 3e4 },
            ] {
                let mut law = Law::new(force, M, Resistance { a, ..res(w) }, Method::Exact(4));
                law.root = law.zero_in(0.0, 1e3);
                for v1 in speeds {
                    for v2 in speeds {
                        // Bands are split at terminal speeds: no interval
                        // holds one inside.
                        if law.root.is_some_and(|r| (r - v1) * (r - v2) < 0.0) {
                            continue;
                        }
                        let i = law.integrals(v1, v2);
                        let d = law.distance(v1, v2);
                        assert!(
                            !(i.s.is_nan() || i.t.is_nan() || i.work.is_nan() || d.is_nan()),
                            "{force:?} A {a} w {w} {v1}->{v2}: {i:?} {d}"
                        );
                    }
                }
            }
        }
    }
}
