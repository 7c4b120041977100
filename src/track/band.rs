//! Symmetric positive definite band systems (Cholesky, O(n b²)).

/// A symmetric matrix stored by its upper band: `a[i * (bw + 1) + d]` is
/// A[i][i + d] for d ≤ bw.
#[derive(Debug, Clone)]
pub struct BandMatrix {
    n: usize,
    bw: usize,
    a: Vec<f64>,
}

impl BandMatrix {
    /// An n × n zero matrix of half bandwidth `bw`.
    pub fn zeros(n: usize, bw: usize) -> Self {
        BandMatrix {
            n,
            bw,
            a: vec![0.0; n * (bw + 1)],
        }
    }

    /// Size.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True for a 0 × 0 matrix.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Adds `v` to `A[i][j]` (and so to `A[j][i]`); |i − j| must be ≤ bw.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        debug_assert!(j - i <= self.bw);
        self.a[i * (self.bw + 1) + (j - i)] += v;
    }

    /// `A[i][j]`.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        if j - i > self.bw {
            0.0
        } else {
            self.a[i * (self.bw + 1) + (j - i)]
        }
    }

    /// Solves A x = b; `None` when A is not positive definite.
    pub fn solve(&self, b: &[f64]) -> Option<Vec<f64>> {
        self.factor().map(|l| l.solve(b))
    }

    /// The Cholesky factor L (A = L Lᵀ), to solve for several right-hand
    /// sides; `None` when A is not positive definite.
    pub fn factor(&self) -> Option<BandCholesky> {
        let (n, bw) = (self.n, self.bw);
        // L stored by rows: l[i * (bw + 1) + (i − j)] = L[i][j], j ≤ i.
        let mut l = vec![0.0; n * (bw + 1)];
        let at = |i: usize, j: usize| i * (bw + 1) + (i - j);
        for j in 0..n {
            let lo = j.saturating_sub(bw);
            let mut s = self.get(j, j);
            for k in lo..j {
                s -= l[at(j, k)] * l[at(j, k)];
            }
            if !(s > 0.0) || !s.is_finite() {
                return None;
            }
            let d = s.sqrt();
            l[at(j, j)] = d;
            for i in j + 1..n.min(j + bw + 1) {
                let mut s = self.get(i, j);
                for k in i.saturating_sub(bw)..j {
                    s -= l[at(i, k)] * l[at(j, k)];
                }
                l[at(i, j)] = s / d;
            }
        }
        Some(BandCholesky { n, bw, l })
    }
}

/// The Cholesky factor of a [`BandMatrix`].
#[derive(Debug, Clone)]
pub struct BandCholesky {
    n: usize,
    bw: usize,
    l: Vec<f64>,
}

impl BandCholesky {
    /// Solves L Lᵀ x = b.
    pub fn solve(&self, b: &[f64]) -> Vec<f64> {
        let (n, bw, l) = (self.n, self.bw, &self.l);
        let at = |i: usize, j: usize| i * (bw + 1) + (i - j);
        let mut x = b.to_vec();
        for i in 0..n {
            for k in i.saturating_sub(bw)..i {
                x[i] -= l[at(i, k)] * x[k];
            }
            x[i] /= l[at(i, i)];
        }
        for i in (0..n).rev() {
            for k in i + 1..n.min(i + bw + 1) {
                x[i] -= l[at(k, i)] * x[k];
            }
            x[i] /= l[at(i, i)];
        }
        x
    }

    /// The entries of A⁻¹ within the band, `z[i * (bw + 1) + d]` = A⁻¹[i][i + d]
    /// (d ≤ bw), without forming the inverse (O(n b²)).
    ///
    /// From Lᵀ Z = L⁻¹, whose upper triangle is diag(1/Lᵢᵢ): row i gives
    /// Lᵢᵢ Zᵢⱼ + Σ_{k>i} Lₖᵢ Zₖⱼ = δᵢⱼ/Lᵢᵢ for j ≥ i. Going up from the last
    /// row, every Zₖⱼ it needs (k, j in (i, i + bw]) is already known.
    pub fn inverse_band(&self) -> Vec<f64> {
        let (n, bw, l) = (self.n, self.bw, &self.l);
        let at = |i: usize, j: usize| i * (bw + 1) + (i - j);
        let mut z = vec![0.0; n * (bw + 1)];
        let zget = |z: &[f64], i: usize, j: usize| {
            let (i, j) = if i <= j { (i, j) } else { (j, i) };
            z[i * (bw + 1) + (j - i)]
        };
        for i in (0..n).rev() {
            let hi = n.min(i + bw + 1);
            let lii = l[at(i, i)];
            for j in (i + 1..hi).rev() {
                let s: f64 = (i + 1..hi).map(|k| l[at(k, i)] * zget(&z, k, j)).sum();
                z[i * (bw + 1) + (j - i)] = -s / lii;
            }
            let s: f64 = (i + 1..hi).map(|k| l[at(k, i)] * zget(&z, k, i)).sum();
            z[i * (bw + 1)] = (1.0 / lii - s) / lii;
        }
        z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_band_is_the_dense_inverse_in_the_band() {
        let (n, bw) = (15, 3);
        let mut m = BandMatrix::zeros(n, bw);
        let mut dense = nalgebra::DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            for j in i..n.min(i + bw + 1) {
                let v = if i == j {
                    9.0 + (i % 4) as f64
                } else {
                    ((i * 5 + j * 3) % 7) as f64 * 0.5 - 1.5
                };
                m.add(i, j, v);
                dense[(i, j)] = v;
                dense[(j, i)] = v;
            }
        }
        let z = m.factor().unwrap().inverse_band();
        let inv = dense.try_inverse().unwrap();
        for i in 0..n {
            for d in 0..=bw.min(n - 1 - i) {
                let (got, want) = (z[i * (bw + 1) + d], inv[(i, i + d)]);
                assert!(
                    (got - want).abs() < 1e-13,
                    "({i}, {}): {got} vs {want}",
                    i + d
                );
            }
        }
    }

    #[test]
    fn solves_a_band_system_like_a_dense_one() {
        let (n, bw) = (12, 3);
        let mut m = BandMatrix::zeros(n, bw);
        let mut dense = nalgebra::DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            for j in i..n.min(i + bw + 1) {
                let v = if i == j {
                    10.0 + i as f64
                } else {
                    ((i * 7 + j * 3) % 5) as f64 - 2.0
                };
                m.add(i, j, v);
                dense[(i, j)] = v;
                dense[(j, i)] = v;
            }
        }
        let b: Vec<f64> = (0..n).map(|k| (k as f64).sin()).collect();
        let x = m.solve(&b).unwrap();
        let want = dense
            .cholesky()
            .unwrap()
            .solve(&nalgebra::DVector::from_vec(b));
        for k in 0..n {
            assert!((x[k] - want[k]).abs() < 1e-12);
        }
    }

    #[test]
    fn one_factor_serves_several_right_hand_sides() {
        let mut m = BandMatrix::zeros(5, 1);
        for i in 0..5 {
            m.add(i, i, 2.0);
            if i > 0 {
                m.add(i, i - 1, -1.0);
            }
        }
        let l = m.factor().expect("positive definite");
        for k in 0..5 {
            let mut e = vec![0.0; 5];
            e[k] = 1.0;
            assert_eq!(l.solve(&e), m.solve(&e).unwrap());
        }
    }

    #[test]
    fn refuses_an_indefinite_matrix() {
        let mut m = BandMatrix::zeros(2, 1);
        m.add(0, 0, 1.0);
        m.add(1, 1, 1.0);
        m.add(0, 1, 2.0);
        assert!(m.solve(&[1.0, 1.0]).is_none());
        assert!(
            BandMatrix::zeros(0, 2)
                .solve(&[])
                .is_some_and(|x| x.is_empty())
        );
    }
}
