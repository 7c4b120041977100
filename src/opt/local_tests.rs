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

#[test]
fn vertex_optimum_is_polished_to_its_kkt_point() {
    // min (x−2)² + (y−2)² s.t. x² + y ≤ 2, x + y² ≤ 2: both constraints
    // active at (1, 1), where ∇f = (−2, −2) = −λ₁(2, 1) − λ₂(1, 2) gives
    // λ₁ = λ₂ = 2/3. The KKT polish reaches it in a few Newton steps; the
    // augmented Lagrangian alone took ~10 outer iterations of linearly
    // converging multipliers.
    let t = Toy {
        bounds: vec![(-3.0, 3.0); 2],
        kinds: vec![ConstraintKind::AtMost, ConstraintKind::AtMost],
        f: |x| {
            (
                (x[0] - 2.0).powi(2) + (x[1] - 2.0).powi(2),
                vec![x[0] * x[0] + x[1] - 2.0, x[0] + x[1] * x[1] - 2.0],
            )
        },
    };
    let r = solve(&t, &[-1.0, 0.5]);
    assert!(r.converged, "{r:?}");
    assert!(
        (r.x[0] - 1.0).abs() < 1e-7 && (r.x[1] - 1.0).abs() < 1e-7,
        "{r:?}"
    );
    for l in &r.multipliers {
        assert!((l - 2.0 / 3.0).abs() < 1e-6, "{r:?}");
    }
    // 83 evaluations with the polish, 296 without.
    assert!(r.evaluations < 150, "{} evaluations", r.evaluations);
}

#[test]
fn a_polish_toward_another_root_is_refused() {
    // The equality x² = 1 has roots ±1; f = (x − 0.9)² + y² with y = 0.
    // From x0 = 0.8 the optimum is the root +1 (f = 0.01), not −1
    // (f = 3.61): the polish only finishes where the augmented Lagrangian
    // is heading.
    let t = Toy {
        bounds: vec![(-2.0, 2.0), (-1.0, 1.0)],
        kinds: vec![ConstraintKind::Equal, ConstraintKind::Equal],
        f: |x| {
            (
                (x[0] - 0.9).powi(2) + x[1] * x[1],
                vec![x[0] * x[0] - 1.0, x[1]],
            )
        },
    };
    let r = solve(&t, &[0.8, 0.3]);
    assert!(r.converged, "{r:?}");
    assert!((r.x[0] - 1.0).abs() < 1e-6 && r.x[1].abs() < 1e-6, "{r:?}");
    // ∇f + λ∇c = 0: 2(1 − 0.9) + 2λ₁ = 0 → λ₁ = −0.1; λ₂ = 0.
    assert!((r.multipliers[0] + 0.1).abs() < 1e-5, "{r:?}");
}

#[test]
fn a_start_stuck_on_an_infeasible_minimum_of_the_violation_gives_up_early() {
    // c(x) = (x − 1)² + 0.5 ≤ 0 never holds; its violation is least at
    // x = 1, where the penalty can push no further. The search must say
    // so (not converged) without running through every outer iteration.
    let t = Toy {
        bounds: vec![(-3.0, 3.0), (-3.0, 3.0)],
        kinds: vec![ConstraintKind::AtMost],
        f: |x| (x[1] * x[1], vec![(x[0] - 1.0).powi(2) + 0.5]),
    };
    let r = solve(&t, &[-2.0, 1.0]);
    assert!(!r.converged, "{r:?}");
    assert!((r.violation - 0.5).abs() < 1e-6, "{r:?}");
    // 126 evaluations with the stall rule, 222 without (30 outer
    // iterations of a toy).
    assert!(r.evaluations < 170, "{} evaluations", r.evaluations);
}

#[test]
fn a_corner_of_the_box_with_no_active_constraint() {
    // min x + y on [0, 1]² with x + y ≤ 5 far from binding: the corner
    // (0, 0), both variables held by their bounds, no multiplier.
    let t = Toy {
        bounds: vec![(0.0, 1.0); 2],
        kinds: vec![ConstraintKind::AtMost],
        f: |x| (x[0] + x[1], vec![x[0] + x[1] - 5.0]),
    };
    let r = solve(&t, &[0.7, 0.2]);
    assert!(r.converged, "{r:?}");
    assert_eq!(r.x, vec![0.0, 0.0]);
    assert_eq!(r.multipliers, vec![0.0]);
}

#[test]
fn gradients_at_the_same_point_are_taken_once() {
    // The inner solve of the next outer iteration and the KKT polish start
    // where the last inner solve ended: their gradients there must cost
    // nothing; at another point (or with another step) 2 n evaluations.
    let t = Toy {
        bounds: vec![(-3.0, 3.0); 2],
        kinds: vec![ConstraintKind::AtMost],
        f: |x| (x[0] * x[0] + 3.0 * x[1], vec![x[0] - x[1]]),
    };
    let s = Scaled {
        problem: &t,
        lo: vec![-3.0; 2],
        span: vec![6.0; 2],
        evaluations: std::cell::Cell::new(0),
        last_gradients: std::cell::RefCell::new(None),
    };
    let z = [0.5, 0.25];
    let at = s.eval(&z).unwrap();
    let first = gradients(&s, &z, &at, 1e-4).unwrap();
    assert_eq!(s.evaluations.get(), 1 + 4);
    let again = gradients(&s, &z, &at, 1e-4).unwrap();
    assert_eq!(s.evaluations.get(), 1 + 4);
    assert_eq!(first, again);
    // ∂f/∂z₀ = 2x · 6 at x = 0: 0; ∂f/∂z₁ = 3 · 6.
    assert!(first.0[0].abs() < 1e-9 && (first.0[1] - 18.0).abs() < 1e-9);
    gradients(&s, &z, &at, 1e-3).unwrap();
    assert_eq!(s.evaluations.get(), 1 + 8);
    let other = [0.5, 0.5];
    let at_other = s.eval(&other).unwrap();
    gradients(&s, &other, &at_other, 1e-3).unwrap();
    assert_eq!(s.evaluations.get(), 2 + 12);
}

#[test]
fn the_inner_solves_start_from_the_penalty_curvature() {
    // One equality with gradient g and an inactive inequality: the start
    // is (I + ρ g gᵀ)⁻¹ = I − ρ g gᵀ / (1 + ρ |g|²) (Sherman–Morrison);
    // the inequality (λ + ρc ≤ 0) adds nothing.
    let g = [0.6, -0.8];
    let rho = 100.0;
    let h = penalty_inverse(
        2,
        &[g.to_vec(), vec![5.0, 7.0]],
        &[0.01, -0.5],
        &[ConstraintKind::Equal, ConstraintKind::AtMost],
        &[0.3, 0.0],
        rho,
    );
    let denom = 1.0 + rho * (g[0] * g[0] + g[1] * g[1]);
    for i in 0..2 {
        for j in 0..2 {
            let expected = if i == j { 1.0 } else { 0.0 } - rho * g[i] * g[j] / denom;
            assert!((h[i][j] - expected).abs() < 1e-12, "{h:?}");
        }
    }
    // No constraint: the identity.
    assert_eq!(
        penalty_inverse(2, &[], &[], &[], &[], rho),
        vec![vec![1.0, 0.0], vec![0.0, 1.0]]
    );
}
