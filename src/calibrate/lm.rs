//! Box-bounded Levenberg–Marquardt on scaled parameters, with the
//! Jacobian by finite differences (the simulator is exact to its root
//! tolerance, so a relative step of 1e-4 keeps noise far below the slope).

use nalgebra::{DMatrix, DVector};

use crate::error::Result;

/// Relative step of the finite differences (of the scaled parameters).
const STEP: f64 = 1e-4;

/// A least-squares problem in scaled parameters x (x = 1 at the start).
pub trait Residuals {
    /// The residual vector at `x`.
    fn residuals(&self, x: &[f64]) -> Result<Vec<f64>>;
    /// Lower and upper bounds of each scaled parameter.
    fn bounds(&self) -> Vec<(f64, f64)>;
}

/// Where the search ended.
#[derive(Debug, Clone)]
pub struct Solution {
    /// The scaled parameters.
    pub x: Vec<f64>,
    /// Residuals there.
    pub residuals: Vec<f64>,
    /// The Jacobian there (stations × parameters).
    pub jacobian: DMatrix<f64>,
    /// Iterations taken.
    pub iterations: usize,
    /// Whether the cost stopped changing before `max_iterations`.
    pub converged: bool,
}

fn cost(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

/// The Jacobian at `x` by central differences, one-sided at a bound or where
/// one side cannot be simulated.
pub fn jacobian<P: Residuals>(p: &P, x: &[f64], r0: &[f64]) -> Result<DMatrix<f64>> {
    let bounds = p.bounds();
    let mut j = DMatrix::zeros(r0.len(), x.len());
    for c in 0..x.len() {
        let h = STEP * x[c].abs().max(1e-3);
        let at = |dx: f64| -> Option<Vec<f64>> {
            let mut y = x.to_vec();
            y[c] += dx;
            let (lo, hi) = bounds[c];
            if y[c] < lo || y[c] > hi {
                return None;
            }
            p.residuals(&y).ok()
        };
        let column: Vec<f64> = match (at(h), at(-h)) {
            (Some(a), Some(b)) => a.iter().zip(&b).map(|(a, b)| (a - b) / (2.0 * h)).collect(),
            (Some(a), None) => a.iter().zip(r0).map(|(a, b)| (a - b) / h).collect(),
            (None, Some(b)) => r0.iter().zip(&b).map(|(a, b)| (a - b) / h).collect(),
            (None, None) => vec![0.0; r0.len()],
        };
        for (i, v) in column.into_iter().enumerate() {
            j[(i, c)] = v;
        }
    }
    Ok(j)
}

/// Minimizes ‖r(x)‖² from `x0` within the bounds.
pub fn solve<P: Residuals>(p: &P, x0: &[f64], max_iterations: usize) -> Result<Solution> {
    let bounds = p.bounds();
    let clamp = |x: &mut [f64]| {
        for (v, (lo, hi)) in x.iter_mut().zip(&bounds) {
            *v = v.max(*lo).min(*hi);
        }
    };
    let mut x = x0.to_vec();
    clamp(&mut x);
    let mut r = p.residuals(&x)?;
    let mut j = jacobian(p, &x, &r)?;
    let mut lambda = 1e-3;
    let mut converged = false;
    let mut iterations = 0;
    while iterations < max_iterations {
        iterations += 1;
        let jt = j.transpose();
        let jtj = &jt * &j;
        let g = &jt * DVector::from_column_slice(&r);
        let c0 = cost(&r);
        let mut accepted = false;
        // Raise the damping until a step lowers the cost (or give up).
        // Keys on a bound whose descent direction points out of the box are
        // frozen for this step (a projected step would only stall on them).
        let frozen: Vec<bool> = (0..x.len())
            .map(|k| {
                let (lo, hi) = bounds[k];
                (x[k] <= lo && g[k] > 0.0) || (x[k] >= hi && g[k] < 0.0)
            })
            .collect();
        for _ in 0..12 {
            let mut a = jtj.clone();
            let mut rhs = -&g;
            for k in 0..x.len() {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
                if frozen[k] {
                    a.row_mut(k).fill(0.0);
                    a.column_mut(k).fill(0.0);
                    a[(k, k)] = 1.0;
                    rhs[k] = 0.0;
                }
            }
            let Some(step) = a.cholesky().map(|ch| ch.solve(&rhs)) else {
                lambda *= 10.0;
                continue;
            };
            let mut y: Vec<f64> = x.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            clamp(&mut y);
            let trial = match p.residuals(&y) {
                Ok(t) => t,
                // A trial the car cannot drive (a stall): a shorter step.
                Err(_) => {
                    lambda *= 10.0;
                    continue;
                }
            };
            let c1 = cost(&trial);
            if c1 < c0 {
                let moved = y
                    .iter()
                    .zip(&x)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                x = y;
                r = trial;
                lambda = (lambda / 3.0).max(1e-12);
                accepted = true;
                if (c0 - c1) <= 1e-12 * c0 || moved < 1e-9 {
                    converged = true;
                }
                break;
            }
            lambda *= 4.0;
        }
        if !accepted {
            // No step lowers the cost: a minimum to the model's resolution.
            converged = true;
        }
        j = jacobian(p, &x, &r)?;
        if converged {
            break;
        }
    }
    Ok(Solution {
        x,
        residuals: r,
        jacobian: j,
        iterations,
        converged,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// r_i = a e^{b t_i} − y_i with y from a = 2, b = −0.5 exactly.
    struct Exp {
        t: Vec<f64>,
        y: Vec<f64>,
    }
    impl Residuals for Exp {
        fn residuals(&self, x: &[f64]) -> Result<Vec<f64>> {
            Ok(self
                .t
                .iter()
                .zip(&self.y)
                .map(|(t, y)| x[0] * (x[1] * t).exp() - y)
                .collect())
        }
        fn bounds(&self) -> Vec<(f64, f64)> {
            vec![(0.0, 10.0), (-5.0, 5.0)]
        }
    }

    #[test]
    fn recovers_an_exponential_exactly() {
        let t: Vec<f64> = (0..20).map(|i| i as f64 * 0.25).collect();
        let y = t.iter().map(|t| 2.0 * (-0.5 * t).exp()).collect();
        let sol = solve(&Exp { t, y }, &[1.0, 0.1], 100).unwrap();
        assert!((sol.x[0] - 2.0).abs() < 1e-6, "{:?}", sol.x);
        assert!((sol.x[1] + 0.5).abs() < 1e-6, "{:?}", sol.x);
    }
}
