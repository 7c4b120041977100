//! Tests of [`super`]: analytic problems with known optima and multipliers.

use super::*;

/// A quadratic with linear constraints, defined by closures.
struct Toy {
    bounds: Vec<(f64, f64)>,
    kinds: Vec<ConstraintKind>,
    f: fn(&[f64]) -> (f64, Vec<f64>),
}

impl SmoothProblem for Toy {
    fn bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }
    fn constraint_kinds(&self) -> &[ConstraintKind] {
        &self.kinds
    }
    fn evaluate(&self, x: &[f64]) -> Option<(f64, Vec<f64>)> {
        Some((self.f)(x))
    }
}

fn solve(t: &Toy, x0: &[f64]) -> LocalResult {
    minimize(t, x0, &LocalSettings::default()).unwrap()
}

#[test]
fn active_inequality_and_its_multiplier() {
    // min x² + y² s.t. x + y ≥ 1 → (½, ½), λ = 1 (∇f = λ∇(1 − x − y)).
    let t = Toy {
        bounds: vec![(-5.0, 5.0); 2],
        kinds: vec![ConstraintKind::AtMost],
        f: |x| (x[0] * x[0] + x[1] * x[1], vec![1.0 - x[0] - x[1]]),
    };
    let r = solve(&t, &[3.0, -2.0]);
    assert!(r.converged, "{r:?}");
    assert!(
        (r.x[0] - 0.5).abs() < 1e-5 && (r.x[1] - 0.5).abs() < 1e-5,
        "{r:?}"
    );
    assert!((r.multipliers[0] - 1.0).abs() < 1e-4, "{r:?}");
}

#[test]
fn inactive_inequality_has_no_multiplier() {
    // min (x−1)² + (y−2)² s.t. x + y ≤ 10: the unconstrained optimum.
    let t = Toy {
        bounds: vec![(-5.0, 5.0); 2],
        kinds: vec![ConstraintKind::AtMost],
        f: |x| {
            (
                (x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2),
                vec![x[0] + x[1] - 10.0],
            )
        },
    };
    let r = solve(&t, &[-4.0, 4.0]);
    assert!(r.converged, "{r:?}");
    assert!((r.x[0] - 1.0).abs() < 1e-5 && (r.x[1] - 2.0).abs() < 1e-5);
    assert_eq!(r.multipliers[0], 0.0);
}

#[test]
fn bound_active_variable_and_equality() {
    // min (x+3)² + (y−1)² + z² s.t. y = 2z, x ≥ 0 (a bound):
    // x = 0; min (y−1)² + y²/4 → y = 0.8, z = 0.4; λ from 2(y−1) + λ = 0.
    let t = Toy {
        bounds: vec![(0.0, 4.0), (-3.0, 3.0), (-3.0, 3.0)],
        kinds: vec![ConstraintKind::Equal],
        f: |x| {
            (
                (x[0] + 3.0).powi(2) + (x[1] - 1.0).powi(2) + x[2] * x[2],
                vec![x[1] - 2.0 * x[2]],
            )
        },
    };
    let r = solve(&t, &[2.0, -1.0, 2.0]);
    assert!(r.converged, "{r:?}");
    assert_eq!(r.x[0], 0.0);
    assert!(
        (r.x[1] - 0.8).abs() < 1e-5 && (r.x[2] - 0.4).abs() < 1e-5,
        "{r:?}"
    );
    assert!((r.multipliers[0] - 0.4).abs() < 1e-4, "{r:?}");
}

#[test]
fn nonlinear_two_active_constraints() {
    // min x + y on the disc x² + y² ≤ 2 with x ≥ y³ − 1 … the optimum
    // (−1, −1) lies on the circle; the cubic is inactive there
    // (−1 ≥ −2): multiplier ½ of the circle, 0 of the cubic.
    let t = Toy {
        bounds: vec![(-3.0, 3.0); 2],
        kinds: vec![ConstraintKind::AtMost, ConstraintKind::AtMost],
        f: |x| {
            (
                x[0] + x[1],
                vec![x[0] * x[0] + x[1] * x[1] - 2.0, x[1].powi(3) - 1.0 - x[0]],
            )
        },
    };
    let r = solve(&t, &[1.0, 0.5]);
    assert!(r.converged, "{r:?}");
    assert!(
        (r.x[0] + 1.0).abs() < 1e-5 && (r.x[1] + 1.0).abs() < 1e-5,
        "{r:?}"
    );
    assert!((r.multipliers[0] - 0.5).abs() < 1e-4 && r.multipliers[1] < 1e-6);
}

#[test]
fn bad_arguments_are_errors() {
    let t = Toy {
        bounds: vec![(1.0, 1.0)],
        kinds: vec![],
        f: |x| (x[0], vec![]),
    };
    assert!(minimize(&t, &[1.0], &LocalSettings::default()).is_err());
    assert!(minimize(&t, &[1.0, 2.0], &LocalSettings::default()).is_err());
}
