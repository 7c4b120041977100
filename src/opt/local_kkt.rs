//! The augmented Lagrangian's last mile: sequential quadratic programming
//! on the constraints it has found active.
//!
//! The multipliers of the augmented Lagrangian converge linearly — on the
//! chassis problem by a factor of about 0.4 per outer iteration, each
//! outer iteration a fresh quasi-Newton solve of 40–80 simulations — while
//! the active set is known after the first one or two. With the active set
//! A and the free variables F (those not held at a bound), the
//! Karush–Kuhn–Tucker conditions are the system
//!
//! ```text
//! ∇f_F + J_Aᵀ λ_A = 0,   c_A(x) = 0
//! ```
//!
//! and Newton's method on it is the SQP step (Nocedal & Wright, §18.1):
//!
//! ```text
//! [ B   J_Aᵀ ] [ d   ]     [ ∇f_F ]
//! [ J_A  0   ] [ λ_A ] = − [ c_A  ]
//! ```
//!
//! with B the Hessian of the Lagrangian on F (a finite-difference Hessian
//! at the first step, BFGS after it; Powell's damping keeps it positive
//! definite, N&W Procedure 18.2). When |A| = |F| — two active constraints
//! and two design variables, the usual case of the chassis problem — the
//! step is Newton's on c_A = 0 alone and B does not enter. Steps are
//! accepted on the ℓ₁ merit f + ν Σ|violation| (N&W §15.4). The polish
//! gives up (and the augmented Lagrangian carries on from where it was)
//! when an inequality's multiplier turns negative after the active set has
//! been revised, a step finds no decrease, or the problem is undefined.

use super::{ConstraintKind, LocalSettings, Point, Scaled, SmoothProblem, gradients, violation};
use nalgebra::{DMatrix, DVector};

/// Most SQP iterations of one polish.
const MAX_ITERATIONS: usize = 20;

/// Farthest the polish may take a variable from its starting point
/// (fraction of its range).
const MAX_DISPLACEMENT: f64 = 0.05;

/// A constraint this close to zero (problem units) counts as active when
/// the polish starts, whatever its multiplier.
const NEAR_ACTIVE: f64 = 1e-4;

/// A polished KKT point on the unit box.
pub(super) struct Polished {
    pub(super) z: Vec<f64>,
    pub(super) at: Point,
    pub(super) multipliers: Vec<f64>,
}

/// ∇f + Σ λᵢ∇cᵢ.
fn lagrangian_gradient(gf: &[f64], gc: &[Vec<f64>], lambda: &[f64]) -> Vec<f64> {
    (0..gf.len())
        .map(|i| gf[i] + gc.iter().zip(lambda).map(|(g, l)| l * g[i]).sum::<f64>())
        .collect()
}

/// The ℓ₁ merit: f plus ν times every violation.
fn merit(e: &Point, kinds: &[ConstraintKind], nu: f64) -> f64 {
    let v: f64 =
        e.1.iter()
            .zip(kinds)
            .map(|(&c, k)| match k {
                ConstraintKind::AtMost => c.max(0.0),
                ConstraintKind::Equal => c.abs(),
            })
            .sum();
    e.0 + nu * v
}

/// The Hessian of the Lagrangian on the unit box by differences of its
/// gradients (one gradient per variable, 2n evaluations each).
fn fd_hessian<P: SmoothProblem>(
    s: &Scaled<P>,
    z: &[f64],
    lambda: &[f64],
    h: f64,
    g0: &[f64],
) -> Option<DMatrix<f64>> {
    let n = z.len();
    let step = 10.0 * h;
    let mut b = DMatrix::zeros(n, n);
    for j in 0..n {
        let mut zz = z.to_vec();
        let sign = if zz[j] + step <= 1.0 { 1.0 } else { -1.0 };
        zz[j] += sign * step;
        let e = s.eval(&zz)?;
        let (gf, gc) = gradients(s, &zz, &e, h)?;
        let g = lagrangian_gradient(&gf, &gc, lambda);
        for i in 0..n {
            b[(i, j)] = (g[i] - g0[i]) / (sign * step);
        }
    }
    let sym = (&b + b.transpose()) * 0.5;
    // Keep it positive definite: the null-space step must descend.
    let eig = sym.clone().symmetric_eigen();
    let floor = 1e-6 * eig.eigenvalues.amax().max(1.0);
    let mut vals = eig.eigenvalues.clone();
    vals.iter_mut().for_each(|v| *v = v.abs().max(floor));
    Some(&eig.eigenvectors * DMatrix::from_diagonal(&vals) * eig.eigenvectors.transpose())
}

/// Powell's damped BFGS update of B (N&W Procedure 18.2).
fn damped_bfgs(b: &mut DMatrix<f64>, s: &DVector<f64>, y: &DVector<f64>) {
    let bs = &*b * s;
    let sbs = s.dot(&bs);
    if sbs <= 0.0 || !sbs.is_finite() {
        return;
    }
    let sy = s.dot(y);
    let theta = if sy >= 0.2 * sbs {
        1.0
    } else {
        0.8 * sbs / (sbs - sy)
    };
    let r = y * theta + &bs * (1.0 - theta);
    let sr = s.dot(&r);
    if sr <= 0.0 || !sr.is_finite() {
        return;
    }
    *b += &r * r.transpose() / sr - &bs * bs.transpose() / sbs;
}

/// Polishes `(z, at)` to a KKT point of the constraints active there, or
/// `None` when the active set or the steps do not hold.
pub(super) fn polish<P: SmoothProblem>(
    s: &Scaled<P>,
    z0: &[f64],
    at0: &Point,
    kinds: &[ConstraintKind],
    lambda0: &[f64],
    settings: &LocalSettings,
) -> Option<Polished> {
    let (feasibility_tol, optimality_tol, fd_step) = (
        settings.feasibility_tol,
        settings.optimality_tol,
        settings.fd_step,
    );
    let n = z0.len();
    let m = kinds.len();
    let mut active: Vec<bool> = (0..m)
        .map(|i| kinds[i] == ConstraintKind::Equal || lambda0[i] > 0.0 || at0.1[i] > -NEAR_ACTIVE)
        .collect();
    let mut z = z0.to_vec();
    let mut at = at0.clone();
    let mut lambda = lambda0.to_vec();
    let mut b: Option<DMatrix<f64>> = None;
    let mut revised = false;
    // The gradients at z, when the last step already took them.
    let mut cached: Option<(Vec<f64>, Vec<Vec<f64>>)> = None;
    for _ in 0..MAX_ITERATIONS {
        let (gf, gc) = match cached.take() {
            Some(g) => g,
            None => gradients(s, &z, &at, fd_step)?,
        };
        let gl = lagrangian_gradient(&gf, &gc, &lambda);
        // Variables held at a bound by the Lagrangian's gradient.
        let free: Vec<usize> = (0..n)
            .filter(|&i| !((z[i] <= 0.0 && gl[i] > 0.0) || (z[i] >= 1.0 && gl[i] < 0.0)))
            .collect();
        let act: Vec<usize> = (0..m).filter(|&i| active[i]).collect();
        if act.len() > free.len() {
            // More active constraints than freedom: drop the weakest
            // inequality, once.
            let weakest = act
                .iter()
                .copied()
                .filter(|&i| kinds[i] == ConstraintKind::AtMost)
                .min_by(|&a, &c| lambda[a].total_cmp(&lambda[c]))?;
            if revised {
                return None;
            }
            active[weakest] = false;
            lambda[weakest] = 0.0;
            revised = true;
            continue;
        }
        let (nf, na) = (free.len(), act.len());
        if nf == 0 {
            // Every variable held at a bound, no constraint active: a
            // corner of the box, a KKT point if it is feasible.
            return (violation(&at.1, kinds) <= feasibility_tol).then_some(Polished {
                z,
                at,
                multipliers: vec![0.0; m],
            });
        }
        if b.is_none() && na < nf {
            b = Some(fd_hessian(s, &z, &lambda, fd_step, &gl)?);
        }
        // The KKT system on (free, active).
        let k = nf + na;
        let mut kkt = DMatrix::zeros(k, k);
        let mut rhs = DVector::zeros(k);
        for (r, &i) in free.iter().enumerate() {
            if let Some(b) = &b {
                for (c, &j) in free.iter().enumerate() {
                    kkt[(r, c)] = b[(i, j)];
                }
            }
            for (c, &a) in act.iter().enumerate() {
                kkt[(r, nf + c)] = gc[a][i];
                kkt[(nf + c, r)] = gc[a][i];
            }
            rhs[r] = -gf[i];
        }
        for (c, &a) in act.iter().enumerate() {
            rhs[nf + c] = -at.1[a];
        }
        let sol = kkt.lu().solve(&rhs)?;
        if sol.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut new_lambda = vec![0.0; m];
        for (c, &a) in act.iter().enumerate() {
            new_lambda[a] = sol[nf + c];
        }
        // An inequality pushing the wrong way is not active.
        if let Some(wrong) = act
            .iter()
            .copied()
            .filter(|&a| kinds[a] == ConstraintKind::AtMost && new_lambda[a] < 0.0)
            .min_by(|&a, &c| new_lambda[a].total_cmp(&new_lambda[c]))
        {
            if revised {
                return None;
            }
            active[wrong] = false;
            lambda[wrong] = 0.0;
            revised = true;
            continue;
        }
        let mut d = vec![0.0; n];
        for (r, &i) in free.iter().enumerate() {
            d[i] = sol[r];
        }
        let d_norm = d.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let stationarity = (0..nf)
            .map(|r| {
                let i = free[r];
                let g = gf[i] + act.iter().map(|&a| new_lambda[a] * gc[a][i]).sum::<f64>();
                g * g
            })
            .sum::<f64>()
            .sqrt();
        if violation(&at.1, kinds) <= feasibility_tol
            && stationarity <= optimality_tol
            && d_norm <= 1e-6
        {
            return Some(Polished {
                z,
                at,
                multipliers: new_lambda,
            });
        }
        // The polish only finishes what the augmented Lagrangian started:
        // a Newton step that would leave the neighbourhood of its point may
        // be heading for another root of c_A = 0 (the paper formulation's
        // two equalities have one on either side of the time-optimal gear
        // ratio), which f, not c, must choose between.
        if (0..n).any(|i| (z[i] + d[i] - z0[i]).abs() > MAX_DISPLACEMENT) {
            return None;
        }
        let nu = 2.0 * new_lambda.iter().map(|v| v.abs()).fold(0.0, f64::max) + 1e-3;
        let phi0 = merit(&at, kinds, nu);
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..8 {
            let trial: Vec<f64> = (0..n)
                .map(|i| (z[i] + alpha * d[i]).clamp(0.0, 1.0))
                .collect();
            if let Some(e) = s.eval(&trial)
                && (merit(&e, kinds, nu) < phi0 || alpha * d_norm <= 1e-6)
            {
                accepted = Some((trial, e));
                break;
            }
            alpha *= 0.5;
        }
        let (trial, e) = accepted?;
        // A constraint the step violates joins the active set.
        for (a, &c) in active.iter_mut().zip(&e.1) {
            *a = *a || c > feasibility_tol;
        }
        if let Some(bm) = &mut b {
            let (gf1, gc1) = gradients(s, &trial, &e, fd_step)?;
            let g1 = lagrangian_gradient(&gf1, &gc1, &new_lambda);
            let g0 = lagrangian_gradient(&gf, &gc, &new_lambda);
            let sv = DVector::from_iterator(n, (0..n).map(|i| trial[i] - z[i]));
            let yv = DVector::from_iterator(n, (0..n).map(|i| g1[i] - g0[i]));
            damped_bfgs(bm, &sv, &yv);
            cached = Some((gf1, gc1));
        }
        z = trial;
        at = e;
        lambda = new_lambda;
    }
    None
}
