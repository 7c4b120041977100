//! The augmented Lagrangian's inner problem: projected BFGS on
//! L(·; λ, ρ) over the unit box, started from the penalty's curvature,
//! with a compass step across kinks.

use super::{
    ConstraintKind, LocalSettings, Point, Scaled, SmoothProblem, gradients, lagrangian, weights,
};

/// Projected BFGS on L(·; λ, ρ) over the unit box from `z` (updated with its
/// evaluation `at`). Returns whether the projected gradient fell below the
/// tolerance within the budget.
pub(super) fn inner_solve<P: SmoothProblem>(
    s: &Scaled<P>,
    z: &mut Vec<f64>,
    at: &mut (f64, Vec<f64>),
    kinds: &[ConstraintKind],
    lambda: &[f64],
    rho: f64,
    settings: &LocalSettings,
) -> bool {
    let n = z.len();
    let l_of = |e: &(f64, Vec<f64>)| lagrangian(e.0, &e.1, kinds, lambda, rho);
    // ∇L and the constraints' gradients (for the penalty's curvature).
    let grad_of = |z: &[f64], e: &(f64, Vec<f64>)| -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
        let (gf, gc) = gradients(s, z, e, settings.fd_step)?;
        let w = weights(&e.1, kinds, lambda, rho);
        let g = (0..n)
            .map(|i| gf[i] + gc.iter().zip(&w).map(|(g, wj)| wj * g[i]).sum::<f64>())
            .collect();
        Some((g, gc))
    };
    let Some((mut g, mut gc)) = grad_of(z, at) else {
        return false;
    };
    let start_inverse =
        |gc: &[Vec<f64>], at: &Point| penalty_inverse(n, gc, &at.1, kinds, lambda, rho);
    let mut h_inv = start_inverse(&gc, at);
    let mut free_before: Vec<bool> = vec![true; n];
    for _ in 0..200 {
        if s.evaluations.get() >= settings.max_evaluations {
            return false;
        }
        // Variables held at a bound by the gradient.
        let free: Vec<bool> = (0..n)
            .map(|i| !((z[i] <= 0.0 && g[i] > 0.0) || (z[i] >= 1.0 && g[i] < 0.0)))
            .collect();
        let pg = (0..n)
            .filter(|&i| free[i])
            .map(|i| g[i] * g[i])
            .sum::<f64>()
            .sqrt();
        if pg <= settings.optimality_tol {
            return true;
        }
        if free != free_before {
            h_inv = start_inverse(&gc, at);
            free_before = free.clone();
        }
        // −H⁻¹ g over the free variables.
        let descent = |h_inv: &[Vec<f64>]| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    if !free[i] {
                        return 0.0;
                    }
                    -(0..n)
                        .filter(|&j| free[j])
                        .map(|j| h_inv[i][j] * g[j])
                        .sum::<f64>()
                })
                .collect()
        };
        let mut d = descent(&h_inv);
        let slope: f64 = d.iter().zip(&g).map(|(a, b)| a * b).sum();
        if slope >= 0.0 {
            h_inv = start_inverse(&gc, at);
            d = descent(&h_inv);
        }
        // A first step of at most a tenth of the box.
        let dn = d.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut alpha = if dn > 0.1 { 0.1 / dn } else { 1.0 };
        let l0 = l_of(at);
        let mut accepted = None;
        for _ in 0..40 {
            let trial: Vec<f64> = (0..n)
                .map(|i| (z[i] + alpha * d[i]).clamp(0.0, 1.0))
                .collect();
            let step: f64 = trial
                .iter()
                .zip(z.iter())
                .zip(&g)
                .map(|((a, b), gi)| (a - b) * gi)
                .sum();
            if let Some(e) = s.eval(&trial)
                && l_of(&e) <= l0 + 1e-4 * step.min(0.0)
            {
                accepted = Some((trial, e));
                break;
            }
            alpha *= 0.5;
        }
        let (trial, e) = match accepted {
            Some(a) => a,
            // No descent along the quasi-Newton direction: a kink (a speed
            // cap that starts to bind on one more straight makes t_final
            // piecewise smooth) or the resolution of the differences. A
            // compass search steps across a kink; at the resolution it
            // finds nothing and the outer loop judges.
            None => match compass_step(s, z, l0, &l_of) {
                Some(a) => {
                    h_inv = start_inverse(&gc, at);
                    a
                }
                None => return true,
            },
        };
        let Some((g_new, gc_new)) = grad_of(&trial, &e) else {
            return false;
        };
        let sv: Vec<f64> = trial.iter().zip(z.iter()).map(|(a, b)| a - b).collect();
        let yv: Vec<f64> = g_new.iter().zip(&g).map(|(a, b)| a - b).collect();
        bfgs_update(&mut h_inv, &sv, &yv);
        let moved = sv.iter().map(|v| v.abs()).fold(0.0, f64::max);
        *z = trial;
        *at = e;
        g = g_new;
        gc = gc_new;
        if moved < 1e-12 {
            return true;
        }
    }
    false
}

/// One improving move of a compass (coordinate pattern) search on L from
/// `z`, steps 1e-2 down to 1e-9 of the box: the first coordinate step that
/// lowers L, with its evaluation; `None` when none does.
fn compass_step<P: SmoothProblem>(
    s: &Scaled<P>,
    z: &[f64],
    l0: f64,
    l_of: &impl Fn(&(f64, Vec<f64>)) -> f64,
) -> Option<(Vec<f64>, Point)> {
    let mut step = 1e-2;
    while step >= 1e-9 {
        for i in 0..z.len() {
            for sign in [1.0, -1.0] {
                let mut trial = z.to_vec();
                trial[i] = (trial[i] + sign * step).clamp(0.0, 1.0);
                if trial[i] == z[i] {
                    continue;
                }
                if let Some(e) = s.eval(&trial)
                    && l_of(&e) < l0
                {
                    return Some((trial, e));
                }
            }
        }
        step *= 0.1;
    }
    None
}

/// The quasi-Newton start of an inner solve: the inverse of
/// I + ρ Σ ∇cᵢ∇cᵢᵀ over the constraints the penalty acts on (every
/// equality, the inequalities with λᵢ + ρcᵢ > 0). That part of ∇²L is
/// known from the constraints' gradients (the Gauss–Newton term of the
/// quadratic penalty, N&W eq. 17.20); BFGS learns the rest. From the
/// identity alone it had to learn a curvature growing tenfold with ρ at
/// every outer iteration (16–26 iterations of two-variable inner solves).
pub(super) fn penalty_inverse(
    n: usize,
    gc: &[Vec<f64>],
    c: &[f64],
    kinds: &[ConstraintKind],
    lambda: &[f64],
    rho: f64,
) -> Vec<Vec<f64>> {
    let mut b = nalgebra::DMatrix::<f64>::identity(n, n);
    for ((g, (&ci, &li)), k) in gc.iter().zip(c.iter().zip(lambda)).zip(kinds) {
        if *k == ConstraintKind::AtMost && li + rho * ci <= 0.0 {
            continue;
        }
        let v = nalgebra::DVector::from_column_slice(g);
        b += &v * v.transpose() * rho;
    }
    let identity = || {
        (0..n)
            .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
            .collect()
    };
    if b.iter().any(|v| !v.is_finite()) {
        return identity();
    }
    match b.cholesky() {
        Some(ch) => {
            let inv = ch.inverse();
            (0..n)
                .map(|i| (0..n).map(|j| inv[(i, j)]).collect())
                .collect()
        }
        None => identity(),
    }
}

/// The BFGS update of an inverse Hessian, skipped when sᵀy is not positive
/// (the curvature condition; Nocedal & Wright eq. 6.17).
fn bfgs_update(h: &mut [Vec<f64>], s: &[f64], y: &[f64]) {
    let n = s.len();
    let sy: f64 = s.iter().zip(y).map(|(a, b)| a * b).sum();
    let yy: f64 = y.iter().map(|v| v * v).sum();
    if sy <= 1e-12 * yy.sqrt() * s.iter().map(|v| v * v).sum::<f64>().sqrt() || sy <= 0.0 {
        return;
    }
    let r = 1.0 / sy;
    let hy: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| h[i][j] * y[j]).sum())
        .collect();
    let yhy: f64 = y.iter().zip(&hy).map(|(a, b)| a * b).sum();
    for i in 0..n {
        for j in 0..n {
            h[i][j] += (1.0 + r * yhy) * r * s[i] * s[j] - r * (hy[i] * s[j] + s[i] * hy[j]);
        }
    }
}
