//! A symmetric positive definite banded matrix and its Cholesky factor: the
//! normal equations of the edge splines couple only neighbouring knots, so a
//! 5 km road's 2000 unknowns solve in O(n·b²).

/// The lower band of a symmetric matrix: `a[i·(b+1) + k] = A(i, i − k)`.
pub(super) struct Banded {
    n: usize,
    b: usize,
    a: Vec<f64>,
}

impl Banded {
    /// An n × n zero matrix of half-bandwidth `b`.
    pub fn zeros(n: usize, b: usize) -> Banded {
        Banded {
            n,
            b,
            a: vec![0.0; n * (b + 1)],
        }
    }

    /// A(i, j) += v (and A(j, i)); |i − j| must be within the band.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        debug_assert!(i - j <= self.b);
        self.a[i * (self.b + 1) + (i - j)] += v;
    }

    fn get(&self, i: usize, j: usize) -> f64 {
        self.a[i * (self.b + 1) + (i - j)]
    }

    /// The Cholesky factor L (A = L Lᵀ), or `None` if A is not positive
    /// definite.
    pub fn cholesky(&self) -> Option<Banded> {
        let (n, b) = (self.n, self.b);
        let mut l = Banded::zeros(n, b);
        for i in 0..n {
            for k in i.saturating_sub(b)..=i {
                let mut sum = self.get(i, k);
                for j in i.saturating_sub(b)..k {
                    sum -= l.get(i, j) * l.get(k, j);
                }
                if k == i {
                    if !(sum > 0.0) {
                        return None;
                    }
                    l.a[i * (b + 1)] = sum.sqrt();
                } else {
                    l.a[i * (b + 1) + (i - k)] = sum / l.get(k, k);
                }
            }
        }
        Some(l)
    }

    /// Solves L Lᵀ x = rhs with `self` the factor L.
    pub fn solve(&self, rhs: &[f64]) -> Vec<f64> {
        let (n, b) = (self.n, self.b);
        let mut y = rhs.to_vec();
        for i in 0..n {
            for j in i.saturating_sub(b)..i {
                y[i] -= self.get(i, j) * y[j];
            }
            y[i] /= self.get(i, i);
        }
        for i in (0..n).rev() {
            for j in i + 1..(i + b + 1).min(n) {
                y[i] -= self.get(j, i) * y[j];
            }
            y[i] /= self.get(i, i);
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_tridiagonal_system_like_the_dense_solver() {
        let n = 12;
        let mut m = Banded::zeros(n, 2);
        let mut dense = nalgebra::DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            for (d, v) in [(0, 4.0 + i as f64 * 0.1), (1, -1.0), (2, 0.3)] {
                if i >= d {
                    m.add(i, i - d, v);
                    dense[(i, i - d)] = v;
                    dense[(i - d, i)] = v;
                }
            }
        }
        let rhs: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let x = m.cholesky().expect("SPD").solve(&rhs);
        let xd = dense.lu().solve(&nalgebra::DVector::from_vec(rhs)).unwrap();
        for i in 0..n {
            assert!((x[i] - xd[i]).abs() < 1e-12, "{i}: {} {}", x[i], xd[i]);
        }
    }

    #[test]
    fn an_indefinite_matrix_has_no_factor() {
        let mut m = Banded::zeros(2, 1);
        m.add(0, 0, 1.0);
        m.add(1, 1, 1.0);
        m.add(1, 0, 2.0);
        assert!(m.cholesky().is_none());
    }
}
