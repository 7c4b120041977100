//! The Cramér–Rao bound of a tangent-continuous chain observed through a
//! digitized centerline: how well *any* unbiased estimator can recover the
//! radii and boundaries of a known structure from vertices with lateral noise
//! σ.
//!
//! A vertex is the axis at an unknown chainage plus a lateral error
//! N(0, σ²), so its information about the chain is carried by its signed
//! distance to the chain ([`Element::offset`]); the unknown chainage is a
//! nuisance that distance already eliminates. The chain is parameterized
//! with continuity built in: the first element's lateral offset and heading,
//! then each element's length and (for curves) curvature, every start being
//! the previous end. The first start's position along the road and the last
//! element's length are not observable from distances (the road runs on past
//! the data) and are held. With A the Jacobian of the vertex distances in
//! those parameters,
//!
//! ```text
//! F = Aᵀ A / σ²,   Cov(θ̂) ⪰ F⁻¹
//! ```
//!
//! for every unbiased θ̂ (to first order in σ; least squares on the vertices
//! reaches it as σ → 0, being the maximum-likelihood estimate under Gaussian
//! noise). A boundary's error is the displacement of its junction point along
//! the road (the start of element k projected on the true tangent there), a
//! linear function g_k·θ with variance g_k F⁻¹ g_kᵀ; unlike the chainage
//! Σ_{j<k} L_j it does not carry the length of an element the vertices do not
//! determine (a 4 m kink between two vertices) into every later boundary.
//! A clothoid's curvatures are parameters too: its start curvature is its
//! predecessor's end curvature (0 after a line), its end curvature its own
//! parameter (0 before a line), and an arc next to it shares the value, so
//! curvature is continuous wherever a clothoid joins.
//! The bound scales exactly with σ. It does not bind
//! a biased estimator: a penalty or a prior (round design radii, say) can beat
//! it on the curves it favours.

use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::axis::{assign, squared_offsets};
use super::g1::Element;
use crate::error::{Error, Result};
use crate::stats::{median, quantile};

/// The bound for one chain and one set of vertices.
#[derive(Debug, Clone)]
pub struct ChainBound {
    /// Each element's curvature standard deviation (1/m); `None` for a
    /// straight (held at κ = 0).
    pub curvature_sd_per_m: Vec<Option<f64>>,
    /// Each boundary's standard deviation along the road (m): entry k − 1 is
    /// the start of element k, k = 1..n.
    pub boundary_sd_m: Vec<f64>,
    /// How many vertices each element owns (by chainage, [`assign`]).
    pub vertices_per_element: Vec<usize>,
    /// Cholesky factor L of the Fisher information F = L Lᵀ.
    fisher_factor: DMatrix<f64>,
    /// Row k − 1: the along-road displacement of element k's start per
    /// unit of each parameter.
    boundary_gradient: DMatrix<f64>,
    /// Parameter index of each arc's curvature (`None` for straights and
    /// clothoids).
    curvature_index: Vec<Option<usize>>,
    /// Each element's start curvature standard deviation (1/m); `None` where
    /// it is held (a straight, a clothoid after a straight).
    pub start_curvature_sd_per_m: Vec<Option<f64>>,
    /// Each element's end curvature standard deviation (1/m).
    pub end_curvature_sd_per_m: Vec<Option<f64>>,
    /// Each element's length standard deviation (m); `None` for the last
    /// (held: the road runs on past the data).
    pub length_sd_m: Vec<Option<f64>>,
    /// The chain's curvatures (1/m).
    curvature_per_m: Vec<f64>,
}

/// What [`ChainBound::expected`] estimates by sampling the bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpectedScores {
    /// Median over draws of the median |R̂ − R| / R over the curves.
    pub radius_rel_err_median: f64,
    /// 5th and 95th percentiles over draws of that median: the range one
    /// survey's figure falls in, nine times in ten.
    pub radius_rel_err_median_p05_p95: (f64, f64),
    /// Mean over draws of the share of boundaries within the tolerance.
    pub boundary_recall: f64,
    /// 5th and 95th percentiles over draws of that share.
    pub boundary_recall_p05_p95: (f64, f64),
}

/// One simulated survey's scores at the bound ([`ChainBound::sample`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawScores {
    /// Median |R̂ − R| / R over the curves (NaN without curves).
    pub radius_rel_err_median: f64,
    /// Share of boundaries within the tolerance (NaN without boundaries).
    pub boundary_recall: f64,
}

/// Parameter indices of the chain: lengths, start and end curvatures.
struct Indices {
    length: Vec<Option<usize>>,
    k_start: Vec<Option<usize>>,
    k_end: Vec<Option<usize>>,
    dim: usize,
}

/// Offsets 0 and 1 are the first element's lateral offset and heading;
/// then each element's length (not the last) and its own curvatures (see the
/// module doc for which are shared).
fn indices(chain: &[Element]) -> Indices {
    let n = chain.len();
    let mut next = 2;
    let mut own = || {
        next += 1;
        Some(next - 1)
    };
    let (mut length, mut k_start, mut k_end) = (vec![None; n], vec![None; n], vec![None; n]);
    for k in 0..n {
        if k + 1 < n {
            length[k] = own();
        }
        let e = &chain[k];
        if e.straight {
            continue;
        }
        k_start[k] = if k > 0 && (e.clothoid || chain[k - 1].clothoid) {
            k_end[k - 1]
        } else {
            own()
        };
        k_end[k] = if !e.clothoid {
            k_start[k]
        } else if k + 1 < n && chain[k + 1].straight {
            None
        } else {
            own()
        };
    }
    Indices {
        length,
        k_start,
        k_end,
        dim: next,
    }
}

/// The chain rebuilt from parameter offsets `p` around `truth`.
fn build(truth: &[Element], ix: &Indices, p: &[f64]) -> Vec<Element> {
    let mut chain = Vec::with_capacity(truth.len());
    let first = truth[0];
    let (s, c) = first.heading.sin_cos();
    let mut pose = (first.x - p[0] * s, first.y + p[0] * c, first.heading + p[1]);
    let off = |i: Option<usize>| i.map_or(0.0, |i| p[i]);
    for (k, t) in truth.iter().enumerate() {
        let length_m = t.length_m + off(ix.length[k]);
        let k0 = t.curvature_per_m + off(ix.k_start[k]);
        let k1 = t.end_curvature_per_m() + off(ix.k_end[k]);
        let e = Element {
            x: pose.0,
            y: pose.1,
            heading: pose.2,
            length_m,
            curvature_per_m: k0,
            curvature_rate_per_m2: if t.clothoid {
                (k1 - k0) / length_m.max(1e-9)
            } else {
                0.0
            },
            ..*t
        };
        pose = e.end();
        chain.push(e);
    }
    chain
}

/// Box–Muller standard normal.
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u = 1.0 - rng.random::<f64>();
    let v = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// The bound of `chain` (the true structure and values) observed through
/// `vertices` (noise-free positions on it, in road order) with lateral noise
/// `sigma_m`.
///
/// ```
/// use evroute::track::bound::chain_bound;
/// use evroute::track::g1::Element;
///
/// // 40 m straight, then 40 m of R = 50 m: one boundary, one curve.
/// let straight = Element::new(0.0, 0.0, 0.0, 40.0, 0.0);
/// let arc = Element::new(40.0, 0.0, 0.0, 40.0, 0.02);
/// let chain = [straight, arc];
/// let every = |step: f64| -> Vec<(f64, f64)> {
///     let n = (80.0 / step) as usize;
///     (0..=n).map(|i| {
///         let u = i as f64 * step;
///         let (x, y, _) = if u <= 40.0 { straight.at(u) } else { arc.at(u - 40.0) };
///         (x, y)
///     }).collect()
/// };
/// let sparse = chain_bound(&chain, &every(8.0), 0.3).unwrap();
/// let dense = chain_bound(&chain, &every(2.0), 0.3).unwrap();
/// // Four times the vertices: about half the radius error.
/// let ratio = dense.radius_rel_sd()[1].unwrap() / sparse.radius_rel_sd()[1].unwrap();
/// assert!(ratio > 0.4 && ratio < 0.6, "{ratio}");
/// assert_eq!(sparse.boundary_sd_m.len(), 1);
/// ```
pub fn chain_bound(chain: &[Element], vertices: &[(f64, f64)], sigma_m: f64) -> Result<ChainBound> {
    if chain.is_empty() || vertices.len() < 2 {
        return Err(Error::Argument {
            what: "chain_bound",
            message: format!(
                "a bound needs at least one element and two vertices, got {} and {}",
                chain.len(),
                vertices.len()
            ),
        });
    }
    if !(sigma_m.is_finite() && sigma_m > 0.0) {
        return Err(Error::Argument {
            what: "chain_bound sigma_m",
            message: format!("the vertex noise must be a positive number of metres, got {sigma_m}"),
        });
    }
    if let Some(i) = vertices
        .iter()
        .position(|q| !(q.0.is_finite() && q.1.is_finite()))
    {
        return Err(Error::Argument {
            what: "chain_bound vertices",
            message: format!(
                "vertex {} is ({}, {}): every vertex must be a finite position",
                i + 1,
                vertices[i].0,
                vertices[i].1
            ),
        });
    }
    if let Some(k) = chain.iter().position(|e| {
        ![e.x, e.y, e.heading, e.length_m, e.curvature_per_m]
            .iter()
            .all(|v| v.is_finite())
    }) {
        return Err(Error::Argument {
            what: "chain_bound chain",
            message: format!(
                "element {} of the chain has a value that is not finite",
                k + 1
            ),
        });
    }
    let n = chain.len();
    let ix = indices(chain);
    let dim = ix.dim;
    let is_curvature: Vec<bool> = (0..dim)
        .map(|i| ix.k_start.contains(&Some(i)) || ix.k_end.contains(&Some(i)))
        .collect();
    let owner = assign(chain, vertices);
    let mut per = vec![0usize; n];
    for &o in &owner {
        per[o] += 1;
    }
    // Central differences: the distance is smooth in every parameter, and
    // the steps keep truncation and rounding both below 1e-9 of the slopes.
    let step = |i: usize| -> f64 {
        if i == 1 {
            1e-6
        } else if is_curvature[i] {
            1e-7
        } else {
            1e-4
        }
    };
    let mut a = DMatrix::<f64>::zeros(vertices.len(), dim);
    let mut g = DMatrix::<f64>::zeros(n - 1, dim);
    let mut p = vec![0.0; dim];
    for j in 0..dim {
        let h = step(j);
        p[j] = h;
        let plus = build(chain, &ix, &p);
        p[j] = -h;
        let minus = build(chain, &ix, &p);
        p[j] = 0.0;
        for (v, (q, &o)) in vertices.iter().zip(&owner).enumerate() {
            a[(v, j)] = (plus[o].offset(*q) - minus[o].offset(*q)) / (2.0 * h);
        }
        for k in 1..n {
            let (s, c) = chain[k].heading.sin_cos();
            let (dx, dy) = (plus[k].x - minus[k].x, plus[k].y - minus[k].y);
            g[(k - 1, j)] = (dx * c + dy * s) / (2.0 * h);
        }
    }
    let mut fisher = a.transpose() * &a / (sigma_m * sigma_m);
    // A vague prior (sd 10 km on the offset and lengths, 10 rad on the
    // heading, 10 /m on curvatures) keeps F invertible where the vertices
    // leave a combination free, as for a 4 m element between two vertices:
    // that combination gets a huge variance instead of none at all, and a
    // determined parameter (information 1e4 times the prior's or more) is
    // unchanged.
    for i in 0..dim {
        let prior_sd = if i == 1 || is_curvature[i] { 10.0 } else { 1e4 };
        fisher[(i, i)] += 1.0 / (prior_sd * prior_sd);
    }
    let chol = fisher.cholesky().ok_or_else(|| {
        let (k, fewest) = per
            .iter()
            .enumerate()
            .min_by_key(|(_, c)| **c)
            .map_or((0, 0), |(k, c)| (k, *c));
        Error::Numerical {
            what: "Cramér–Rao bound",
            message: format!(
                "the vertices do not determine the chain (element {} of {n} owns {fewest} vertices): add vertices or merge short elements",
                k + 1
            ),
        }
    })?;
    let cov = chol.inverse();
    let sd = |i: &Option<usize>| i.map(|i| cov[(i, i)].sqrt());
    // An arc's curvature; a clothoid's mean curvature (κ₀ + κ₁)/2.
    let curvature_sd_per_m = (0..n)
        .map(|k| match (ix.k_start[k], ix.k_end[k]) {
            _ if chain[k].straight => None,
            (a, b) if !chain[k].clothoid => sd(&a).or(sd(&b)),
            (a, b) => {
                let v = |i: Option<usize>, j: Option<usize>| match (i, j) {
                    (Some(i), Some(j)) => cov[(i, j)],
                    _ => 0.0,
                };
                let var = 0.25 * (v(a, a) + v(b, b) + 2.0 * v(a, b));
                Some(var.max(0.0).sqrt())
            }
        })
        .collect();
    let ki: Vec<Option<usize>> = (0..n)
        .map(|k| ix.k_start[k].filter(|_| !chain[k].clothoid))
        .collect();
    let boundary_sd_m = (0..n - 1)
        .map(|k| {
            let row = g.row(k);
            (row * &cov * row.transpose())[(0, 0)].max(0.0).sqrt()
        })
        .collect();
    Ok(ChainBound {
        curvature_sd_per_m,
        boundary_sd_m,
        vertices_per_element: per,
        fisher_factor: chol.l(),
        boundary_gradient: g,
        start_curvature_sd_per_m: ix.k_start.iter().map(sd).collect(),
        end_curvature_sd_per_m: ix.k_end.iter().map(sd).collect(),
        length_sd_m: ix.length.iter().map(sd).collect(),
        curvature_index: ki,
        curvature_per_m: chain.iter().map(|e| e.curvature_per_m).collect(),
    })
}

impl ChainBound {
    /// Each curve's radius relative standard deviation, sd(κ) / |κ| (to first
    /// order, the same for R = 1/κ); `None` for straights.
    pub fn radius_rel_sd(&self) -> Vec<Option<f64>> {
        self.curvature_sd_per_m
            .iter()
            .zip(&self.curvature_per_m)
            .map(|(sd, k)| sd.map(|sd| sd / k.abs()))
            .collect()
    }

    /// The validation scores an estimator at the bound would get with the
    /// structure known, over `draws` simulated surveys: each draw samples the
    /// parameter errors from N(0, F⁻¹) (jointly, seeded) and is scored as
    /// `evroute validate` scores an extracted table (the radius error
    /// |1/(κ + δκ) − 1/κ|·|κ| exactly; a boundary matched when it moved at
    /// most `tolerance_m` along the road).
    pub fn sample(&self, draws: usize, tolerance_m: f64, seed: u64) -> Vec<DrawScores> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let dim = self.fisher_factor.nrows();
        let lt = self.fisher_factor.transpose();
        (0..draws)
            .map(|_| {
                // x = L⁻ᵀ z has covariance (L Lᵀ)⁻¹ = F⁻¹.
                let z = DVector::from_fn(dim, |_, _| gauss(&mut rng));
                let x = lt.solve_upper_triangular(&z).unwrap_or(z);
                let errs: Vec<f64> = self
                    .curvature_index
                    .iter()
                    .zip(&self.curvature_per_m)
                    .filter_map(|(i, k)| i.map(|i| (x[i] / (k + x[i])).abs()))
                    .collect();
                let moved = &self.boundary_gradient * &x;
                let within = moved.iter().filter(|d| d.abs() <= tolerance_m).count();
                DrawScores {
                    radius_rel_err_median: median(errs),
                    boundary_recall: if moved.is_empty() {
                        f64::NAN
                    } else {
                        within as f64 / moved.len() as f64
                    },
                }
            })
            .collect()
    }

    /// [`ChainBound::sample`] summarized: medians, means and 5–95 % ranges.
    pub fn expected(&self, draws: usize, tolerance_m: f64, seed: u64) -> ExpectedScores {
        let draws = self.sample(draws.max(1), tolerance_m, seed);
        let medians: Vec<f64> = draws
            .iter()
            .map(|d| d.radius_rel_err_median)
            .filter(|m| !m.is_nan())
            .collect();
        let recalls: Vec<f64> = draws
            .iter()
            .map(|d| d.boundary_recall)
            .filter(|r| !r.is_nan())
            .collect();
        let range = |v: &[f64]| (quantile(v.to_vec(), 0.05), quantile(v.to_vec(), 0.95));
        ExpectedScores {
            radius_rel_err_median: median(medians.clone()),
            radius_rel_err_median_p05_p95: range(&medians),
            boundary_recall: if recalls.is_empty() {
                f64::NAN
            } else {
                recalls.iter().sum::<f64>() / recalls.len() as f64
            },
            boundary_recall_p05_p95: range(&recalls),
        }
    }
}

/// One element's figures at the bound ([`element_bounds`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ElementBound {
    /// Curvature standard deviation (1/m); `None` for a straight.
    pub curvature_sd_per_m: Option<f64>,
    /// Standard deviation of the element's start along the road (m); `None`
    /// for the first element.
    pub start_sd_m: Option<f64>,
    /// Start and end curvature standard deviations (1/m); `None` where held
    /// (straights, a clothoid's end at a straight).
    pub curvature_ends_sd_per_m: (Option<f64>, Option<f64>),
    /// Length standard deviation (m); `None` for the last element.
    pub length_sd_m: Option<f64>,
}

/// Each element's curvature and start standard deviations at the bound
/// (`None` where its window holds fewer than two vertices), each from the
/// elements within `window` of it and the vertices they own: O(elements)
/// however long the road, and a little conservative (the information from
/// farther away is left out; `window = 2` keeps them within 0.2 % of the
/// whole chain's bound, see the tests). `vertices` may carry their noise:
/// each is moved to its foot on the chain first.
pub fn element_bounds(
    chain: &[Element],
    vertices: &[(f64, f64)],
    sigma_m: f64,
    window: usize,
) -> Result<Vec<ElementBound>> {
    if chain.is_empty() {
        return Ok(Vec::new());
    }
    let owner = assign(chain, vertices);
    let feet: Vec<(f64, f64)> = vertices
        .iter()
        .zip(&owner)
        .map(|(q, &k)| {
            let e = &chain[k];
            let (x, y, _) = e.at(e.along(*q, 0.5 * e.length_m));
            (x, y)
        })
        .collect();
    let n = chain.len();
    let mut out = vec![ElementBound::default(); n];
    for (k, o) in out.iter_mut().enumerate() {
        let (lo, hi) = (k.saturating_sub(window), (k + window).min(n - 1));
        // Owners never decrease along the road: a window's vertices are
        // one run of them.
        let first = owner.partition_point(|&e| e < lo);
        let end = owner.partition_point(|&e| e <= hi);
        let local = &feet[first..end];
        if local.len() < 2 {
            continue;
        }
        let b = chain_bound(&chain[lo..=hi], local, sigma_m)?;
        o.curvature_sd_per_m = b.curvature_sd_per_m[k - lo];
        o.start_sd_m = (k > lo).then(|| b.boundary_sd_m[k - lo - 1]);
        o.curvature_ends_sd_per_m = (
            b.start_curvature_sd_per_m[k - lo],
            b.end_curvature_sd_per_m[k - lo],
        );
        o.length_sd_m = b.length_sd_m[k - lo];
    }
    Ok(out)
}

/// The vertices' lateral noise as a fitted chain leaves it (m): the robust
/// (median-based) spread of their distances to the chain, scaled up by
/// √(n / (n − p)) for the p parameters the fit spent on them (without that
/// a chain of one element per few vertices would read 15–20 % low). NaN
/// when there are no more vertices than parameters.
pub fn vertex_noise_m(chain: &[Element], vertices: &[(f64, f64)]) -> f64 {
    if chain.is_empty() {
        return f64::NAN;
    }
    let r2 = squared_offsets(chain, vertices);
    let params = 2
        + chain.len()
        + chain.iter().filter(|e| !e.straight).count()
        + chain.iter().filter(|e| e.clothoid).count();
    let n = r2.len();
    if n <= params {
        return f64::NAN;
    }
    // The median of χ²₁ is 0.455.
    (median(r2) / 0.455 * n as f64 / (n - params) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::g1;

    /// Straight 60 m, arc R = 50 m over 60 m, straight 60 m.
    fn sas() -> Vec<Element> {
        let a = Element::new(0.0, 0.0, 0.0, 60.0, 0.0);
        let (x, y, h) = a.end();
        let b = Element::new(x, y, h, 60.0, 0.02);
        let (x, y, h) = b.end();
        vec![a, b, Element::new(x, y, h, 60.0, 0.0)]
    }

    /// Points every `step` m along the chain.
    fn along(chain: &[Element], step: f64) -> Vec<(f64, f64)> {
        let mut pts = Vec::new();
        for e in chain {
            let mut u = 0.0;
            while u < e.length_m - 1e-9 {
                let (x, y, _) = e.at(u);
                pts.push((x, y));
                u += step;
            }
        }
        let (x, y, _) = chain.last().unwrap().end();
        pts.push((x, y));
        pts
    }

    #[test]
    fn a_line_has_the_regression_slope_variance() {
        // One straight: lateral offset and heading are its only parameters
        // (its length is the last element's, held), and the heading's bound
        // is the regression slope's variance σ² / Σ (x − x̄)².
        let line = [Element::new(0.0, 0.0, 0.0, 100.0, 0.0)];
        let v: Vec<(f64, f64)> = (0..=10).map(|i| (10.0 * i as f64, 0.0)).collect();
        let b = chain_bound(&line, &v, 0.3).unwrap();
        let l = &b.fisher_factor;
        let f = l * l.transpose();
        let sxx: f64 = v.iter().map(|p| (p.0 - 50.0).powi(2)).sum();
        let var_h = f.clone().try_inverse().unwrap()[(1, 1)];
        assert!((var_h / (0.09 / sxx) - 1.0).abs() < 1e-6, "{var_h}");
        assert_eq!(b.vertices_per_element, vec![11]);
    }

    #[test]
    fn the_bound_scales_with_sigma() {
        let chain = sas();
        let v = along(&chain, 8.0);
        let b1 = chain_bound(&chain, &v, 0.3).unwrap();
        let b2 = chain_bound(&chain, &v, 0.6).unwrap();
        let k1 = b1.curvature_sd_per_m[1].unwrap();
        let k2 = b2.curvature_sd_per_m[1].unwrap();
        // Exactly but for the vague prior's share of the information.
        assert!((k2 / k1 - 2.0).abs() < 1e-6, "{}", k2 / k1);
        for (a, b) in b1.boundary_sd_m.iter().zip(&b2.boundary_sd_m) {
            assert!((b / a - 2.0).abs() < 1e-6, "{}", b / a);
        }
        assert_eq!(b1.curvature_sd_per_m[0], None);
        assert_eq!(b1.curvature_sd_per_m[2], None);
    }

    #[test]
    fn least_squares_on_the_vertices_reaches_the_bound() {
        // Monte Carlo: fit the true structure to noisy vertices, 1000 times;
        // the spread of the fitted curvature and of the first boundary's
        // chainage must match the bound within sampling error (±10 % on a
        // standard deviation from 1000 draws is 4.5 standard errors; 3000
        // draws gave 0.993 and 0.990 of the bound).
        let chain = sas();
        let truth = along(&chain, 6.0);
        let sigma = 0.3;
        let b = chain_bound(&chain, &truth, sigma).unwrap();
        let owner = assign(&chain, &truth);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut k2, mut s2) = (0.0, 0.0);
        let runs = 1000;
        for _ in 0..runs {
            let noisy: Vec<(f64, f64)> = truth
                .iter()
                .zip(&owner)
                .map(|(q, &o)| {
                    let e = &chain[o];
                    let u = e.along(*q, 0.0);
                    let (_, _, h) = e.at(u);
                    let d = sigma * gauss(&mut rng);
                    (q.0 - d * h.sin(), q.1 + d * h.cos())
                })
                .collect();
            let mut fit = chain.clone();
            g1::fit(&mut fit, &noisy, 0..3, 100);
            k2 += (fit[1].curvature_per_m - 0.02).powi(2);
            // Chainage of the first boundary from the first vertex's foot.
            let start = fit[0].along(noisy[0], 0.0);
            s2 += (fit[0].length_m - start - 60.0).powi(2);
        }
        let k_sd = (k2 / runs as f64).sqrt();
        let s_sd = (s2 / runs as f64).sqrt();
        let kb = b.curvature_sd_per_m[1].unwrap();
        let sb = b.boundary_sd_m[0];
        assert!(
            (k_sd / kb - 1.0).abs() < 0.1,
            "curvature sd {k_sd} vs bound {kb}"
        );
        assert!(
            (s_sd / sb - 1.0).abs() < 0.1,
            "boundary sd {s_sd} vs bound {sb}"
        );
    }

    #[test]
    fn expected_scores_follow_the_sds() {
        let chain = sas();
        let v = along(&chain, 8.0);
        let b = chain_bound(&chain, &v, 0.3).unwrap();
        let e = b.expected(4000, 5.0, 1);
        // One curve: the median |δκ/(κ+δκ)| is about 0.674 sd(κ)/κ.
        let rel = b.radius_rel_sd()[1].unwrap();
        assert!((e.radius_rel_err_median / (0.674 * rel) - 1.0).abs() < 0.08);
        // Recall is a probability, and lower at a tighter tolerance.
        assert!(e.boundary_recall > 0.0 && e.boundary_recall <= 1.0);
        let (lo, hi) = e.radius_rel_err_median_p05_p95;
        assert!(lo < e.radius_rel_err_median && e.radius_rel_err_median < hi);
        let (lo, hi) = e.boundary_recall_p05_p95;
        assert!(lo <= e.boundary_recall && e.boundary_recall <= hi);
        assert!(b.expected(4000, 0.5, 1).boundary_recall < e.boundary_recall);
        // Deterministic.
        assert_eq!(b.expected(50, 5.0, 3), b.expected(50, 5.0, 3));
    }

    /// Seven elements: straights and arcs of both signs.
    fn road() -> Vec<Element> {
        let mut chain = Vec::new();
        let (mut x, mut y, mut h) = (0.0, 0.0, 0.3);
        for (l, k) in [
            (80.0, 0.0),
            (60.0, 0.015),
            (40.0, 0.0),
            (50.0, -0.025),
            (30.0, -0.01),
            (70.0, 0.0),
            (45.0, 0.03),
        ] {
            let e = Element::new(x, y, h, l, k);
            (x, y, h) = e.end();
            chain.push(e);
        }
        chain
    }

    #[test]
    fn windows_keep_the_sds_of_the_whole_chain() {
        let chain = road();
        let v = along(&chain, 7.0);
        let whole = chain_bound(&chain, &v, 0.3).unwrap();
        // Less information in a window, never more: a little larger, by up
        // to 6 % with one neighbour each side, under 0.2 % with two.
        let close = |window: usize, most: f64, what: &str, w: f64, l: f64| {
            let r = l / w;
            assert!(
                (1.0 - 1e-9..most).contains(&r),
                "window {window}, {what}: {r}"
            );
        };
        for (window, most) in [(1, 1.10), (2, 1.002)] {
            let local = element_bounds(&chain, &v, 0.3, window).unwrap();
            for (k, l) in local.iter().enumerate() {
                match (whole.curvature_sd_per_m[k], l.curvature_sd_per_m) {
                    (None, None) => {}
                    (Some(w), Some(l)) => close(window, most, &format!("curvature {k}"), w, l),
                    other => panic!("element {k}: {other:?}"),
                }
                match (
                    k.checked_sub(1).map(|j| whole.boundary_sd_m[j]),
                    l.start_sd_m,
                ) {
                    (None, None) => {}
                    (Some(w), Some(l)) => close(window, most, &format!("start {k}"), w, l),
                    other => panic!("element {k}: {other:?}"),
                }
            }
        }
        // A window of the whole road is the whole bound.
        let all = element_bounds(&chain, &v, 0.3, 10).unwrap();
        for (w, a) in whole.curvature_sd_per_m.iter().zip(&all) {
            if let (Some(w), Some(a)) = (w, a.curvature_sd_per_m) {
                assert!((a / w - 1.0).abs() < 1e-9);
            }
        }
        for (w, a) in whole.boundary_sd_m.iter().zip(&all[1..]) {
            assert!((a.start_sd_m.unwrap() / w - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn vertex_noise_reads_sigma_from_a_fitted_chain() {
        // Noisy vertices every 3 m, the true structure fitted to them by least
        // squares: the robust, dof-corrected spread reads σ within 10 %.
        let chain = road();
        let truth = along(&chain, 3.0);
        let owner = assign(&chain, &truth);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let noisy: Vec<(f64, f64)> = truth
            .iter()
            .zip(&owner)
            .map(|(q, &o)| {
                let h = chain[o].at(chain[o].along(*q, 0.0)).2;
                let d = 0.3 * gauss(&mut rng);
                (q.0 - d * h.sin(), q.1 + d * h.cos())
            })
            .collect();
        let mut fit = chain.clone();
        let n = fit.len();
        g1::fit(&mut fit, &noisy, 0..n, 100);
        let sigma = vertex_noise_m(&fit, &noisy);
        assert!((sigma / 0.3 - 1.0).abs() < 0.1, "{sigma}");
        assert!(vertex_noise_m(&fit, &noisy[..5]).is_nan());
        assert!(vertex_noise_m(&[], &noisy).is_nan());
    }

    #[test]
    fn degenerate_inputs_are_errors_not_panics() {
        let chain = sas();
        assert!(chain_bound(&[], &[(0.0, 0.0), (1.0, 0.0)], 0.3).is_err());
        assert!(chain_bound(&chain, &[(0.0, 0.0)], 0.3).is_err());
        assert!(chain_bound(&chain, &along(&chain, 8.0), 0.0).is_err());
        assert!(chain_bound(&chain, &along(&chain, 8.0), f64::NAN).is_err());
        // An arc with no vertex on it is left to the vague prior: a
        // curvature sd of metres⁻¹, not an error.
        let b = chain_bound(&chain, &[(0.0, 0.0), (10.0, 0.0), (200.0, 50.0)], 0.3).unwrap();
        assert_eq!(b.vertices_per_element[1], 0);
        assert!(b.curvature_sd_per_m[1].unwrap() > 1.0);
        // A vertex that is not a number is an error naming it.
        let mut v = along(&chain, 8.0);
        v[3].0 = f64::NAN;
        let err = chain_bound(&chain, &v, 0.3).unwrap_err();
        assert!(err.to_string().contains("vertex 4"), "{err}");
        // So is an element that is not (the information is then NaN).
        let mut bad = chain.clone();
        bad[1].curvature_per_m = f64::INFINITY;
        let err = chain_bound(&bad, &along(&chain, 8.0), 0.3).unwrap_err();
        assert!(err.to_string().contains("element 2"), "{err}");
    }
}
