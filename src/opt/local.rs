//! A local optimizer for smooth, box-bounded problems with a few
//! constraints: the hybrid finish after NSGA-II (as MATLAB's gamultiobj
//! polishes its front with fgoalattain).
//!
//! An evolutionary search spreads a population over the design box but does
//! not settle on an active constraint: its chosen design moves with the seed.
//! The chassis problem is smooth in every design variable, so from the
//! NSGA-II pick a gradient method reaches the constrained optimum itself.
//!
//! **Method.** Minimize f(x) subject to cᵢ(x) ≤ 0 (i ∈ I), cⱼ(x) = 0
//! (j ∈ E) and lo ≤ x ≤ hi by the augmented Lagrangian of Powell, Hestenes
//! and Rockafellar (Nocedal & Wright, *Numerical Optimization*, 2nd ed.,
//! §17.3–17.4):
//!
//! ```text
//! L(x; λ, ρ) = f + Σ_E (λⱼcⱼ + ρcⱼ²/2) + Σ_I (max(0, λᵢ + ρcᵢ)² − λᵢ²)/(2ρ)
//! ```
//!
//! minimized over the box for fixed (λ, ρ), then λⱼ ← λⱼ + ρcⱼ,
//! λᵢ ← max(0, λᵢ + ρcᵢ), and ρ ← 10ρ when the violation did not fall to a
//! quarter. At convergence λ are the Lagrange multipliers: ∂f*/∂bᵢ = −λᵢ
//! for a constraint cᵢ(x) ≤ bᵢ. The inner problem is solved by a projected
//! quasi-Newton method (BFGS on the variables not held at a bound, started
//! from the penalty's own curvature ρ Σ∇cᵢ∇cᵢᵀ; a projected Armijo search,
//! each inner solve only as exact as the violation needs), with central
//! finite differences on the unit box: a simulation is exact to its root
//! tolerance, so a step of 1e-4 of the range keeps both truncation and
//! noise below 1e-6 of the gradient.
//!
//! Once the violation is below `POLISH_FROM_VIOLATION`, a KKT polish
//! (`local_kkt.rs`: Newton/SQP on the active set) is tried after each outer
//! iteration: where the multipliers' updates converge linearly it ends in a
//! few steps. A start whose outer iterations stop moving while still
//! infeasible is given up after `STALLED_OUTER` of them.
//!
//! Evaluations are counted and capped; the result says whether the
//! tolerances were met, never loops.

use crate::error::{Error, Result};

#[path = "local_kkt.rs"]
mod kkt;

#[path = "local_inner.rs"]
mod inner;

use inner::inner_solve;
#[cfg(test)]
use inner::penalty_inverse;

/// Violation (problem units) below which the KKT polish is tried.
const POLISH_FROM_VIOLATION: f64 = 0.1;

/// Outer iterations that neither move the design nor lower the violation
/// before a start is given up as stuck.
const STALLED_OUTER: usize = 3;

/// Polishes tried per minimization before the augmented Lagrangian is left
/// to finish alone (each failed one costs at most ~20 gradients).
const MAX_POLISH_ATTEMPTS: usize = 3;

/// The kind of a constraint c(x).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintKind {
    /// c(x) ≤ 0.
    AtMost,
    /// c(x) = 0.
    Equal,
}

/// A smooth problem: minimize `f` over a box subject to constraints.
/// Values should be scaled to order one (the optimizer works on the unit
/// box and compares violations to an absolute tolerance).
pub trait SmoothProblem: Sync {
    /// Lower and upper bound of every variable.
    fn bounds(&self) -> &[(f64, f64)];
    /// The kind of each constraint, in the order `evaluate` returns them.
    fn constraint_kinds(&self) -> &[ConstraintKind];
    /// f(x) and the constraints c(x); `None` where the problem is undefined
    /// (a design the car cannot drive), which the search steps back from.
    fn evaluate(&self, x: &[f64]) -> Option<(f64, Vec<f64>)>;
}

/// Tolerances and budget.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalSettings {
    /// Largest constraint violation accepted at the end (problem units).
    pub feasibility_tol: f64,
    /// Projected-gradient norm (unit box) that ends an inner solve.
    pub optimality_tol: f64,
    /// Most evaluations of the problem.
    pub max_evaluations: usize,
    /// Finite-difference step as a fraction of each variable's range.
    pub fd_step: f64,
}

impl Default for LocalSettings {
    fn default() -> Self {
        LocalSettings {
            feasibility_tol: 1e-7,
            optimality_tol: 1e-6,
            max_evaluations: 6000,
            fd_step: 1e-4,
        }
    }
}

/// What the local search found.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalResult {
    /// The design.
    pub x: Vec<f64>,
    /// f there.
    pub objective: f64,
    /// The constraints there.
    pub constraints: Vec<f64>,
    /// Lagrange multiplier of each constraint (≥ 0 for `AtMost`).
    pub multipliers: Vec<f64>,
    /// Largest violation (0 when feasible).
    pub violation: f64,
    /// Evaluations spent.
    pub evaluations: usize,
    /// Whether both tolerances were met.
    pub converged: bool,
}

/// Largest violation of constraints `c` of the given kinds.
pub fn violation(c: &[f64], kinds: &[ConstraintKind]) -> f64 {
    c.iter()
        .zip(kinds)
        .map(|(&v, k)| match k {
            ConstraintKind::AtMost => v.max(0.0),
            ConstraintKind::Equal => v.abs(),
        })
        .fold(0.0, f64::max)
}

/// The problem seen on the unit box, counting evaluations.
struct Scaled<'a, P: SmoothProblem> {
    problem: &'a P,
    lo: Vec<f64>,
    span: Vec<f64>,
    evaluations: std::cell::Cell<usize>,
    /// The last finite-difference gradients and where (and with which
    /// step) they were taken: an outer iteration's inner solve and the
    /// KKT polish start where the previous one ended, at the same point.
    last_gradients: std::cell::RefCell<Option<CachedGradients>>,
}

/// Gradients of f and of every cᵢ at a point, with the step they used.
struct CachedGradients {
    z: Vec<f64>,
    h: f64,
    gf: Vec<f64>,
    gc: Vec<Vec<f64>>,
}

impl<P: SmoothProblem> Scaled<'_, P> {
    fn x(&self, z: &[f64]) -> Vec<f64> {
        z.iter()
            .zip(self.lo.iter().zip(&self.span))
            .map(|(&z, (&lo, &span))| lo + z.clamp(0.0, 1.0) * span)
            .collect()
    }

    fn eval(&self, z: &[f64]) -> Option<(f64, Vec<f64>)> {
        self.evaluations.set(self.evaluations.get() + 1);
        finite_value(self.problem, &self.x(z))
    }
}

/// f and c at `x` (problem units), when the problem is defined there and
/// every value is finite; uncounted (the caller counts).
fn finite_value<P: SmoothProblem>(problem: &P, x: &[f64]) -> Option<(f64, Vec<f64>)> {
    problem
        .evaluate(x)
        .filter(|(f, c)| f.is_finite() && c.iter().all(|v| v.is_finite()))
}

/// An evaluation: f and the constraints.
type Point = (f64, Vec<f64>);

/// The augmented Lagrangian's value from f and c.
fn lagrangian(f: f64, c: &[f64], kinds: &[ConstraintKind], lambda: &[f64], rho: f64) -> f64 {
    let mut l = f;
    for ((&ci, &li), k) in c.iter().zip(lambda).zip(kinds) {
        l += match k {
            ConstraintKind::Equal => li * ci + 0.5 * rho * ci * ci,
            ConstraintKind::AtMost => ((li + rho * ci).max(0.0).powi(2) - li * li) / (2.0 * rho),
        };
    }
    l
}

/// Weight of ∇cᵢ in ∇L: λ + ρc (equality) or max(0, λ + ρc).
fn weights(c: &[f64], kinds: &[ConstraintKind], lambda: &[f64], rho: f64) -> Vec<f64> {
    c.iter()
        .zip(lambda)
        .zip(kinds)
        .map(|((&ci, &li), k)| match k {
            ConstraintKind::Equal => li + rho * ci,
            ConstraintKind::AtMost => (li + rho * ci).max(0.0),
        })
        .collect()
}

/// Gradients of f and of every cᵢ at z by central differences (one-sided
/// where a side leaves the box or is undefined).
fn gradients<P: SmoothProblem>(
    s: &Scaled<P>,
    z: &[f64],
    at: &(f64, Vec<f64>),
    h: f64,
) -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
    if let Some(c) = s.last_gradients.borrow().as_ref()
        && c.h == h
        && c.z == z
    {
        return Some((c.gf.clone(), c.gc.clone()));
    }
    let n = z.len();
    let m = at.1.len();
    let mut gf = vec![0.0; n];
    let mut gc = vec![vec![0.0; n]; m];
    // The 2n probes (+h and −h of each variable, `None` outside the box),
    // simulated in parallel: each is one independent simulation and the
    // results keep their order, so the gradients are the same bits on any
    // number of threads.
    let probes: Vec<Option<Vec<f64>>> = (0..2 * n)
        .map(|k| {
            let mut zz = z.to_vec();
            zz[k / 2] += if k % 2 == 0 { h } else { -h };
            (zz[k / 2] >= 0.0 && zz[k / 2] <= 1.0).then(|| s.x(&zz))
        })
        .collect();
    s.evaluations
        .set(s.evaluations.get() + probes.iter().flatten().count());
    let problem = s.problem;
    let values: Vec<Option<Point>> = {
        use rayon::prelude::*;
        probes
            .par_iter()
            .map(|x| x.as_ref().and_then(|x| finite_value(problem, x)))
            .collect()
    };
    for i in 0..n {
        let (plus, minus) = (&values[2 * i], &values[2 * i + 1]);
        let (a, b, width) = match (plus, minus) {
            (Some(p), Some(q)) => (p, q, 2.0 * h),
            (Some(p), None) => (p, at, h),
            (None, Some(q)) => (at, q, h),
            (None, None) => return None,
        };
        gf[i] = (a.0 - b.0) / width;
        for (g, (pa, pb)) in gc.iter_mut().zip(a.1.iter().zip(&b.1)) {
            g[i] = (pa - pb) / width;
        }
    }
    *s.last_gradients.borrow_mut() = Some(CachedGradients {
        z: z.to_vec(),
        h,
        gf: gf.clone(),
        gc: gc.clone(),
    });
    Some((gf, gc))
}

/// Minimizes `problem` from `x0` (clamped into the box).
pub fn minimize<P: SmoothProblem>(
    problem: &P,
    x0: &[f64],
    settings: &LocalSettings,
) -> Result<LocalResult> {
    let bounds = problem.bounds();
    let kinds = problem.constraint_kinds().to_vec();
    if x0.len() != bounds.len() || bounds.is_empty() {
        return Err(Error::Argument {
            what: "local::minimize x0",
            message: format!(
                "{} starting values for {} variables",
                x0.len(),
                bounds.len()
            ),
        });
    }
    if let Some((i, _)) = bounds
        .iter()
        .enumerate()
        .find(|(_, b)| !(b.0.is_finite() && b.1.is_finite() && b.1 > b.0))
    {
        return Err(Error::Argument {
            what: "local::minimize bounds",
            message: format!(
                "variable {} has bounds {:?}: need lo < hi, finite",
                i + 1,
                bounds[i]
            ),
        });
    }
    let s = Scaled {
        problem,
        lo: bounds.iter().map(|b| b.0).collect(),
        span: bounds.iter().map(|b| b.1 - b.0).collect(),
        evaluations: std::cell::Cell::new(0),
        last_gradients: std::cell::RefCell::new(None),
    };
    let mut z: Vec<f64> = x0
        .iter()
        .zip(bounds)
        .map(|(&x, b)| ((x - b.0) / (b.1 - b.0)).clamp(0.0, 1.0))
        .collect();
    let Some(mut at) = s.eval(&z) else {
        return Err(Error::Argument {
            what: "local::minimize x0",
            message: "the problem is undefined at the starting point".into(),
        });
    };
    let mut lambda = vec![0.0; kinds.len()];
    let mut rho = 10.0;
    let mut last_violation = violation(&at.1, &kinds);
    let mut converged = false;
    let mut polish_attempts = 0;
    let mut stalled = 0;
    let mut z_before = z.clone();
    for outer in 0..30 {
        // Inexact inner solves while λ is still far off (Nocedal & Wright
        // Algorithm 17.4 tightens ω_k likewise): 1e-3, 1e-4, … down to the
        // tolerance, which only the last ones must meet; and no tighter
        // than a hundredth of the violation the iteration starts from: far
        // from the constraints the penalty's minimizer is only a waypoint.
        let tol = (1e-3 * 0.1f64.powi(outer))
            .max((0.1 * last_violation).min(1e-2))
            .max(settings.optimality_tol);
        let inner_settings = LocalSettings {
            optimality_tol: tol,
            ..settings.clone()
        };
        let inner = inner_solve(&s, &mut z, &mut at, &kinds, &lambda, rho, &inner_settings)
            && tol <= settings.optimality_tol;
        let v = violation(&at.1, &kinds);
        let w = weights(&at.1, &kinds, &lambda, rho);
        let lambda_change = w
            .iter()
            .zip(&lambda)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        lambda = w;
        if inner && v <= settings.feasibility_tol && lambda_change <= 1e-6 * (1.0 + rho) {
            converged = true;
            break;
        }
        // Once near the constraints, Newton on the KKT system of the
        // active set converges in a few steps where λ's updates crawl.
        // A polish refused at its first step costs nothing (the gradients
        // at z are the inner solve's last) and is not counted.
        if polish_attempts < MAX_POLISH_ATTEMPTS && v <= POLISH_FROM_VIOLATION {
            let before = s.evaluations.get();
            let polished = kkt::polish(&s, &z, &at, &kinds, &lambda, settings);
            if s.evaluations.get() > before {
                polish_attempts += 1;
            }
            if let Some(p) = polished {
                z = p.z;
                at = p.at;
                lambda = p.multipliers;
                converged = true;
                break;
            }
        }
        // A point the outer iterations no longer move, still infeasible, is
        // a stationary point of the violation (a kink or a fold of t_final
        // the start cannot get past): more penalty will not help.
        let moved = z
            .iter()
            .zip(&z_before)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        stalled = if moved < 1e-8 && v >= 0.999 * last_violation {
            stalled + 1
        } else {
            0
        };
        if stalled >= STALLED_OUTER && v > settings.feasibility_tol {
            break;
        }
        z_before.clone_from(&z);
        if v > 0.25 * last_violation && v > settings.feasibility_tol {
            rho = (rho * 10.0).min(1e10);
        }
        last_violation = v;
        if s.evaluations.get() >= settings.max_evaluations {
            break;
        }
    }
    let v = violation(&at.1, &kinds);
    Ok(LocalResult {
        x: s.x(&z),
        objective: at.0,
        constraints: at.1.clone(),
        multipliers: lambda,
        violation: v,
        evaluations: s.evaluations.get(),
        converged: converged && v <= settings.feasibility_tol,
    })
}

#[cfg(test)]
#[path = "local_tests.rs"]
mod tests;
