//! A tangent-continuous chain of straights, arcs and clothoids fitted to
//! points.
//!
//! Each element carries its own start pose (x, y, heading), length and
//! curvature; continuity of position and heading between neighbours is a
//! heavily weighted residual. That keeps the normal equations banded (an
//! element only meets its neighbours), so a Levenberg–Marquardt step costs
//! O(stations + elements), and a local change (merging two elements,
//! straightening one) can be refitted in a window.
//!
//! A station's residual is its signed distance to its element's circle,
//! written in the element's start frame (a along the heading, b to the
//! left) in a form that stays exact as κ → 0, where it becomes b:
//!
//! ```text
//! r = (2b − κ(a² + b²)) / (1 + √(κ²a² + (1 − κb)²))
//! ```
//!
//! (it is ρ − sign ρ·|q − c| with ρ = 1/κ and c = (0, ρ), multiplied
//! through by the conjugate). Stations are assigned to elements by
//! chainage: each element owns the stations from where its start point
//! projects onto the station polyline to where the next one's does
//! ([`assign`]).
//!
//! A clothoid (curvature linear in length, [`super::spiral`]) carries one
//! more parameter, its curvature rate; its station residual is the distance
//! to its foot found by Newton, and where it meets a neighbour the
//! curvatures must agree too (a fourth continuity residual). Lines and arcs
//! keep the closed forms above, and between two of them curvature may jump.

use std::ops::Range;

use super::axis::assign_along;
pub use super::axis::{OnAxis, assign, axis_chainages, chainages, squared_offsets, starts};
use super::band::BandMatrix;
use super::spiral::Spiral;

/// One straight, arc or clothoid of the chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Element {
    /// Start point (m).
    pub x: f64,
    /// Start point (m).
    pub y: f64,
    /// Heading at the start (rad, counter-clockwise from +x).
    pub heading: f64,
    /// Length (m).
    pub length_m: f64,
    /// Signed curvature at the start (1/m, + = left).
    pub curvature_per_m: f64,
    /// A straight keeps κ = 0.
    pub straight: bool,
    /// dκ/ds along a clothoid (1/m²); 0 for lines and arcs.
    pub curvature_rate_per_m2: f64,
    /// A clothoid: its curvature rate is free (lines and arcs keep it 0).
    pub clothoid: bool,
}

/// Parameters per element: x, y, heading, length, curvature, curvature rate.
const P: usize = 6;
/// Curvature mismatch is measured as the offset it makes over
/// `HEADING_SCALE_M` (κ·d²/2, m per 1/m).
const CURVATURE_SCALE_M2: f64 = 0.5 * HEADING_SCALE_M * HEADING_SCALE_M;
/// Weight of the continuity residuals (per metre of mismatch).
const CONTINUITY_WEIGHT: f64 = 30.0;
/// Heading mismatch is measured as an offset this far away (m).
const HEADING_SCALE_M: f64 = 20.0;

/// sin t / t, (1 − cos t)/t and their derivatives' forms, stable near 0.
fn chord(t: f64) -> (f64, f64, f64, f64) {
    if t.abs() < 1e-4 {
        let t2 = t * t;
        (
            1.0 - t2 / 6.0,
            t / 2.0 - t * t2 / 24.0,
            -t / 3.0 + t * t2 / 30.0,
            0.5 - t2 / 8.0,
        )
    } else {
        let (s, c) = t.sin_cos();
        (
            s / t,
            (1.0 - c) / t,
            (t * c - s) / (t * t),
            (t * s - 1.0 + c) / (t * t),
        )
    }
}

fn wrap(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    a - tau * ((a + std::f64::consts::PI) / tau).floor()
}

impl Element {
    /// An element from its start pose, length and signed curvature; a
    /// straight when the curvature is 0.
    pub fn new(x: f64, y: f64, heading: f64, length_m: f64, curvature_per_m: f64) -> Self {
        Element {
            x,
            y,
            heading,
            length_m,
            curvature_per_m,
            straight: curvature_per_m == 0.0,
            curvature_rate_per_m2: 0.0,
            clothoid: false,
        }
    }

    /// A clothoid from a start pose and length, curvature going linearly
    /// from `k0` to `k1` (1/m).
    pub fn clothoid(x: f64, y: f64, heading: f64, length_m: f64, k0: f64, k1: f64) -> Self {
        Element {
            x,
            y,
            heading,
            length_m,
            curvature_per_m: k0,
            straight: false,
            curvature_rate_per_m2: (k1 - k0) / length_m.max(1e-9),
            clothoid: true,
        }
    }

    /// Curvature at the end (1/m).
    pub fn end_curvature_per_m(&self) -> f64 {
        self.curvature_per_m + self.curvature_rate_per_m2 * self.length_m
    }

    /// Curvature `u` metres along (1/m).
    pub fn curvature_at(&self, u: f64) -> f64 {
        self.curvature_per_m + self.curvature_rate_per_m2 * u
    }

    /// The element as a [`Spiral`] (any kind).
    pub fn spiral(&self) -> Spiral {
        Spiral {
            pose: (self.x, self.y, self.heading),
            k0: self.curvature_per_m,
            rate: self.curvature_rate_per_m2,
        }
    }

    /// Where a clothoid's foot search starts: the foot on the arc of its
    /// mean curvature.
    fn foot_guess(&self, q: (f64, f64)) -> f64 {
        let mean = Element {
            curvature_per_m: self.curvature_at(0.5 * self.length_m),
            curvature_rate_per_m2: 0.0,
            clothoid: false,
            ..*self
        };
        mean.along(q, 0.5 * self.length_m)
    }

    /// Signed distance of `q` and the curvature at its foot.
    pub fn offset_and_curvature(&self, q: (f64, f64)) -> (f64, f64) {
        if self.clothoid {
            let (r, u) = self.spiral().offset(q, self.foot_guess(q));
            (r, self.curvature_at(u))
        } else {
            (self.offset(q), self.curvature_per_m)
        }
    }

    /// Coordinates of `q` in the start frame: along the heading, to the left.
    fn local(&self, q: (f64, f64)) -> (f64, f64) {
        let (s, c) = self.heading.sin_cos();
        let (dx, dy) = (q.0 - self.x, q.1 - self.y);
        (dx * c + dy * s, -dx * s + dy * c)
    }

    /// Signed distance of `q` to the element's line, circle or clothoid
    /// (left +).
    pub fn offset(&self, q: (f64, f64)) -> f64 {
        if self.clothoid {
            return self.spiral().offset(q, self.foot_guess(q)).0;
        }
        let (a, b) = self.local(q);
        let k = self.curvature_per_m;
        let s = (k * k * a * a + (1.0 - k * b).powi(2)).sqrt();
        (2.0 * b - k * (a * a + b * b)) / (1.0 + s)
    }

    /// The residual, its gradient in (x, y, heading, curvature, rate) and
    /// the curvature at the foot.
    fn offset_gradient(&self, q: (f64, f64)) -> (f64, [f64; 5], f64) {
        if self.clothoid {
            let (r, g, u) = self.spiral().offset_gradient(q, self.foot_guess(q));
            return (r, g, self.curvature_at(u));
        }
        let (r, g) = self.arc_offset_gradient(q);
        (r, [g[0], g[1], g[2], g[3], 0.0], self.curvature_per_m)
    }

    /// [`Self::offset_gradient`] of a line or arc, in (x, y, heading, curvature).
    fn arc_offset_gradient(&self, q: (f64, f64)) -> (f64, [f64; 4]) {
        let (sn, cs) = self.heading.sin_cos();
        let (a, b) = self.local(q);
        let k = self.curvature_per_m;
        let s = (k * k * a * a + (1.0 - k * b).powi(2)).sqrt().max(1e-12);
        let d = 1.0 + s;
        let n = 2.0 * b - k * (a * a + b * b);
        let r = n / d;
        let dr_da = (-2.0 * k * a * d - n * k * k * a / s) / (d * d);
        let dr_db = ((2.0 - 2.0 * k * b) * d + n * k * (1.0 - k * b) / s) / (d * d);
        let dr_dk = (-(a * a + b * b) * d - n * (k * a * a - b * (1.0 - k * b)) / s) / (d * d);
        // a = dx c + dy s, b = −dx s + dy c with dx = qx − x, dy = qy − y.
        let gx = dr_da * -cs + dr_db * sn;
        let gy = dr_da * -sn + dr_db * -cs;
        let gh = dr_da * b + dr_db * -a;
        (r, [gx, gy, gh, dr_dk])
    }

    /// Distance along the element to the foot of `q` on its line or circle
    /// (m; negative before the start). On a circle the foot repeats every
    /// turn; the one nearest `near_m` along is taken, so that a point on the
    /// second half of a hairpin or a full circle is not put on the first.
    ///
    /// In the start frame the circle's centre is (0, 1/κ), and the point at
    /// u along is (sin κu, 1 − cos κu)/κ, so κu = atan2(κa, 1 − κb): exact
    /// for either sign of κ and tending to a as κ → 0.
    pub fn along(&self, q: (f64, f64), near_m: f64) -> f64 {
        if self.clothoid {
            return self.spiral().foot(q, near_m).0;
        }
        let (a, b) = self.local(q);
        let k = self.curvature_per_m;
        if k == 0.0 {
            return a;
        }
        let theta = (k * a).atan2(1.0 - k * b);
        let tau = std::f64::consts::TAU;
        let turns = ((k * near_m - theta) / tau).round();
        (theta + turns * tau) / k
    }

    /// End pose (x, y, heading).
    pub fn end(&self) -> (f64, f64, f64) {
        self.at(self.length_m)
    }

    /// Pose at `u` metres along.
    pub fn at(&self, u: f64) -> (f64, f64, f64) {
        if self.clothoid {
            return self.spiral().at(u);
        }
        let t = self.curvature_per_m * u;
        let (sc, vc, _, _) = chord(t);
        let (a, b) = (u * sc, u * vc);
        let (s, c) = self.heading.sin_cos();
        (
            self.x + a * c - b * s,
            self.y + a * s + b * c,
            self.heading + t,
        )
    }

    /// Jacobian of the end pose in (x, y, heading, length, curvature, rate)
    /// (the rate column 0 for lines and arcs, which hold it).
    fn end_jacobian(&self) -> [[f64; P]; 3] {
        if self.clothoid {
            return self.spiral().end_jacobian(self.length_m);
        }
        let (l, k) = (self.length_m, self.curvature_per_m);
        let t = k * l;
        let (sc, vc, dsc, dvc) = chord(t);
        let (a, b) = (l * sc, l * vc);
        let (da_dk, db_dk) = (l * l * dsc, l * l * dvc);
        let (s, c) = self.heading.sin_cos();
        let (se, ce) = (self.heading + t).sin_cos();
        [
            [1.0, 0.0, -(a * s + b * c), ce, da_dk * c - db_dk * s, 0.0],
            [0.0, 1.0, a * c - b * s, se, da_dk * s + db_dk * c, 0.0],
            [0.0, 0.0, 1.0, k, l, 0.0],
        ]
    }

    fn params(&self) -> [f64; P] {
        [
            self.x,
            self.y,
            self.heading,
            self.length_m,
            self.curvature_per_m,
            self.curvature_rate_per_m2,
        ]
    }

    fn set_params(&mut self, v: [f64; P]) {
        self.x = v[0];
        self.y = v[1];
        self.heading = v[2];
        self.length_m = v[3].max(0.0);
        self.curvature_per_m = if self.straight { 0.0 } else { v[4] };
        self.curvature_rate_per_m2 = if self.clothoid { v[5] } else { 0.0 };
    }
}

/// Σ r² of the points assigned to elements in `range`, and the weighted
/// continuity mismatches touching it.
pub fn cost(
    chain: &[Element],
    pts: &[(f64, f64)],
    owner: &[usize],
    range: Range<usize>,
) -> (f64, f64) {
    cost_with_sag(chain, pts, None, owner, range)
}

/// [`cost`] with each point's expected inward offset κ·sag subtracted
/// (`sag`: per-point chord sag coefficients, see [`fit_to_chords`]).
fn cost_with_sag(
    chain: &[Element],
    pts: &[(f64, f64)],
    sag: Option<&[f64]>,
    owner: &[usize],
    range: Range<usize>,
) -> (f64, f64) {
    let mut rss = 0.0;
    for (i, (q, &k)) in pts.iter().zip(owner).enumerate() {
        if range.contains(&k) {
            let (r, kappa) = chain[k].offset_and_curvature(*q);
            let expected = sag.map_or(0.0, |c| kappa * c[i]);
            rss += (r - expected).powi(2);
        }
    }
    let mut cont = 0.0;
    for k in range.start.saturating_sub(1)..range.end.min(chain.len().saturating_sub(1)) {
        let e = mismatch(&chain[k], &chain[k + 1]);
        cont += e.iter().map(|v| v * v).sum::<f64>();
    }
    (rss, cont)
}

/// Weighted continuity residual between an element and the next: position,
/// heading, and curvature where either is a clothoid (0 elsewhere: between
/// lines and arcs curvature may jump).
fn mismatch(a: &Element, b: &Element) -> [f64; 4] {
    let (ex, ey, eh) = a.end();
    let w = CONTINUITY_WEIGHT;
    let dk = if a.clothoid || b.clothoid {
        w * CURVATURE_SCALE_M2 * (b.curvature_per_m - a.end_curvature_per_m())
    } else {
        0.0
    };
    [
        w * (b.x - ex),
        w * (b.y - ey),
        w * HEADING_SCALE_M * wrap(b.heading - eh),
        dk,
    ]
}

/// Levenberg–Marquardt on the elements in `free` (the others fixed),
/// reassigning points after every accepted step. Returns Σ r² over the
/// points of the free elements.
pub fn fit(
    chain: &mut [Element],
    pts: &[(f64, f64)],
    free: Range<usize>,
    iterations: usize,
) -> f64 {
    fit_with_sag(chain, pts, None, free, iterations)
}

/// [`fit`] to stations interpolated on the chords of a digitized polyline:
/// station i is expected `κ·chord_sag_m2[i]` inside its element's curve
/// (its chord's sag), not on it. Without this, an arc held tangent to its
/// neighbours grows to pass through the chord stations, overestimating
/// tight radii by 3–4 %.
pub fn fit_to_chords(
    chain: &mut [Element],
    pts: &[(f64, f64)],
    chord_sag_m2: &[f64],
    free: Range<usize>,
    iterations: usize,
) -> f64 {
    fit_with_sag(chain, pts, Some(chord_sag_m2), free, iterations)
}

/// [`fit`] or [`fit_to_chords`], as `sag` is `None` or not.
fn fit_with_sag(
    chain: &mut [Element],
    pts: &[(f64, f64)],
    sag: Option<&[f64]>,
    free: Range<usize>,
    iterations: usize,
) -> f64 {
    let n = chain.len();
    let free = free.start.min(n)..free.end.min(n);
    if free.is_empty() {
        return 0.0;
    }
    let m = free.len() * P;
    let idx = |k: usize, j: usize| (k - free.start) * P + j;
    // The points do not move: their chainages serve every reassignment.
    let cum = chainages(pts);
    let mut owner = assign_along(chain, pts, &cum);
    let total = |c: &[Element], o: &[usize]| {
        let (a, b) = cost_with_sag(c, pts, sag, o, free.clone());
        a + b
    };
    let mut current = total(chain, &owner);
    let mut lambda = 1e-3;
    for _ in 0..iterations {
        let mut jtj = BandMatrix::zeros(m, 2 * P - 1);
        let mut g = vec![0.0; m];
        for (i, (q, &k)) in pts.iter().zip(&owner).enumerate() {
            if !free.contains(&k) {
                continue;
            }
            let (mut r, mut d, kappa) = chain[k].offset_gradient(*q);
            if let Some(c) = sag {
                r -= kappa * c[i];
                d[3] -= c[i];
                if chain[k].clothoid {
                    let u = (kappa - chain[k].curvature_per_m) / chain[k].curvature_rate_per_m2;
                    if u.is_finite() {
                        d[4] -= u * c[i];
                    }
                }
            }
            let cols = [idx(k, 0), idx(k, 1), idx(k, 2), idx(k, 4), idx(k, 5)];
            // Lines and arcs have no rate column.
            let used = if chain[k].clothoid { 5 } else { 4 };
            for a in 0..used {
                g[cols[a]] += d[a] * r;
                for b in a..used {
                    jtj.add(cols[a], cols[b], d[a] * d[b]);
                }
            }
        }
        for k in free.start.saturating_sub(1)..free.end.min(n - 1) {
            let e = mismatch(&chain[k], &chain[k + 1]);
            let je = chain[k].end_jacobian();
            let w = CONTINUITY_WEIGHT;
            let curvature_row = chain[k].clothoid || chain[k + 1].clothoid;
            for row in 0..(3 + usize::from(curvature_row)) {
                let scale = match row {
                    2 => w * HEADING_SCALE_M,
                    3 => w * CURVATURE_SCALE_M2,
                    _ => w,
                };
                // (column, derivative) pairs of this residual row.
                let mut entries: Vec<(usize, f64)> = Vec::with_capacity(P + 1);
                if row == 3 {
                    // κ₀ of the next minus κ₀ + c·L of this one.
                    let (l, c) = (chain[k].length_m, chain[k].curvature_rate_per_m2);
                    if free.contains(&k) {
                        entries.extend([
                            (idx(k, 3), -scale * c),
                            (idx(k, 4), -scale),
                            (idx(k, 5), -scale * l),
                        ]);
                    }
                    if free.contains(&(k + 1)) {
                        entries.push((idx(k + 1, 4), scale));
                    }
                } else {
                    if free.contains(&k) {
                        for (j, v) in je[row].iter().enumerate() {
                            if j < 5 || chain[k].clothoid {
                                entries.push((idx(k, j), -scale * v));
                            }
                        }
                    }
                    if free.contains(&(k + 1)) {
                        entries.push((idx(k + 1, row), scale));
                    }
                }
                for (ai, &(ca, va)) in entries.iter().enumerate() {
                    g[ca] += va * e[row];
                    for &(cb, vb) in &entries[ai..] {
                        jtj.add(ca, cb, va * vb);
                    }
                }
            }
        }
        let mut improved = false;
        for _ in 0..8 {
            let mut a = jtj.clone();
            for i in 0..m {
                let d = jtj.get(i, i);
                a.add(i, i, lambda * d + 1e-9);
            }
            for k in free.clone() {
                if chain[k].straight {
                    // κ stays 0: decouple its row.
                    let i = idx(k, 4);
                    a.add(i, i, 1e12);
                    g[i] = 0.0;
                }
                if !chain[k].clothoid {
                    // Lines and arcs hold their rate at 0.
                    let i = idx(k, 5);
                    a.add(i, i, 1e12);
                    g[i] = 0.0;
                }
            }
            let Some(step) = a.solve(&g) else {
                lambda *= 10.0;
                continue;
            };
            let mut trial = chain.to_vec();
            for k in free.clone() {
                let mut v = trial[k].params();
                for (j, x) in v.iter_mut().enumerate() {
                    *x -= step[idx(k, j)];
                }
                trial[k].set_params(v);
            }
            let o = assign_along(&trial, pts, &cum);
            let c = total(&trial, &o);
            if c.is_finite() && c < current {
                let gain = current - c;
                chain.copy_from_slice(&trial);
                owner = o;
                current = c;
                lambda = (lambda / 3.0).max(1e-9);
                improved = gain > 1e-10 * current.max(1e-12);
                break;
            }
            lambda *= 5.0;
        }
        if !improved {
            break;
        }
    }
    cost_with_sag(chain, pts, sag, &owner, free).0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Straight 40 m, left arc R = 30 m over 40 m, straight 40 m; stations
    /// every metre on the chords between vertices 8 m apart on that axis,
    /// with their chord sag coefficients.
    fn chord_stations() -> (Vec<Element>, Vec<(f64, f64)>, Vec<f64>) {
        let mut truth = vec![Element::new(0.0, 0.0, 0.0, 40.0, 0.0)];
        for k in [1.0 / 30.0, 0.0] {
            let (x, y, h) = truth.last().unwrap().end();
            truth.push(Element::new(x, y, h, 40.0, k));
        }
        let pose = |s: f64| {
            let (mut left, mut i) = (s, 0);
            while i + 1 < truth.len() && left > truth[i].length_m {
                left -= truth[i].length_m;
                i += 1;
            }
            let (x, y, _) = truth[i].at(left);
            (x, y)
        };
        let (mut pts, mut sag) = (Vec::new(), Vec::new());
        for v in 0..15 {
            let (a, b) = (pose(8.0 * v as f64), pose(8.0 * (v + 1) as f64));
            let l = (b.0 - a.0).hypot(b.1 - a.1);
            for j in 0..8 {
                let t = j as f64 / 8.0;
                pts.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
                sag.push(0.5 * l * l * t * (1.0 - t));
            }
        }
        (truth, pts, sag)
    }

    #[test]
    fn fitting_to_chords_removes_the_radius_bias() {
        let (truth, pts, sag) = chord_stations();
        let start = |c: &mut Vec<Element>| {
            c[1].curvature_per_m *= 0.9;
            c[0].heading += 0.01;
        };
        let mut plain = truth.clone();
        start(&mut plain);
        fit(&mut plain, &pts, 0..3, 200);
        let mut chords = truth.clone();
        start(&mut chords);
        fit_to_chords(&mut chords, &pts, &sag, 0..3, 200);
        let radius_err = |c: &[Element]| truth[1].curvature_per_m / c[1].curvature_per_m - 1.0;
        // Chord stations pull a tangent-held arc outward into a larger radius.
        assert!(radius_err(&plain) > 0.01, "{}", radius_err(&plain));
        assert!(radius_err(&chords).abs() < 2e-3, "{}", radius_err(&chords));
        // With no sag the two fits are the same fit.
        let mut again = truth.clone();
        start(&mut again);
        fit_to_chords(&mut again, &pts, &vec![0.0; pts.len()], 0..3, 200);
        assert_eq!(again, plain);
    }

    #[test]
    fn along_inverts_at_on_lines_arcs_and_past_half_a_turn() {
        for k in [0.0, 1.0 / 30.0, -1.0 / 30.0, 1e-9] {
            let e = Element::new(5.0, -3.0, 0.4, 180.0, k);
            let mut near = 0.0;
            for u in [-2.0, 0.0, 7.5, 60.0, 100.0, 150.0, 179.0] {
                let (x, y, h) = e.at(u);
                // 0.5 m off the axis, to the left.
                let q = (x - 0.5 * h.sin(), y + 0.5 * h.cos());
                let got = e.along(q, near);
                assert!((got - u).abs() < 1e-9, "κ {k}, u {u}: {got}");
                near = got;
            }
        }
    }

    #[test]
    fn axis_chainage_is_the_fitted_length_not_the_zigzag() {
        // A straight then a left arc, stations every 2 m alternating ±0.3 m
        // across it: their polyline is longer than the axis.
        let a = Element::new(0.0, 0.0, 0.0, 100.0, 0.0);
        let (x, y, h) = a.end();
        let chain = [a, Element::new(x, y, h, 100.0, 1.0 / 50.0)];
        let pts: Vec<(f64, f64)> = (0..=100)
            .map(|i| {
                let s = 2.0 * i as f64;
                let (e, u) = if s <= 100.0 {
                    (a, s)
                } else {
                    (chain[1], s - 100.0)
                };
                let (x, y, h) = e.at(u);
                let off = if i % 2 == 0 { 0.3 } else { -0.3 };
                (x - off * h.sin(), y + off * h.cos())
            })
            .collect();
        let on = axis_chainages(&chain, &pts);
        let (axis, starts) = (&on.chainage_m, &on.element_start_m);
        let poly = chainages(&pts);
        assert!(poly[100] > 200.3, "{}", poly[100]);
        assert!((axis[100] - 200.0).abs() < 1e-9, "{}", axis[100]);
        assert_eq!(starts, &vec![0.0, 100.0]);
        for (i, c) in axis.iter().enumerate() {
            assert!((c - 2.0 * i as f64).abs() < 1e-9, "{i}: {c}");
        }
        // Each foot is 0.3 m from its station, on the axis.
        for (q, f) in pts.iter().zip(&on.foot) {
            assert!(((q.0 - f.0).hypot(q.1 - f.1) - 0.3).abs() < 1e-9);
        }
        assert!(axis_chainages(&chain, &[]).chainage_m.is_empty());
    }

    #[test]
    fn offset_is_the_distance_to_the_circle() {
        // Left arc of radius 10 from the origin heading +x: centre (0, 10).
        let e = Element::new(0.0, 0.0, 0.0, 10.0, 0.1);
        for &(q, want) in &[((0.0, 1.0), 1.0), ((10.0, 10.0), 0.0), ((0.0, -2.0), -2.0)] {
            assert!((e.offset(q) - want).abs() < 1e-12, "{q:?}");
        }
        // Straight: the left offset.
        assert!(
            (Element::new(0.0, 0.0, 0.5, 5.0, 0.0).offset((0.0, 1.0)) - 0.5f64.cos()).abs() < 1e-12
        );
    }

    #[test]
    fn gradients_match_finite_differences() {
        let e = Element::new(3.0, -2.0, 0.7, 30.0, 0.021);
        let q = (17.0, 9.0);
        let (_, g, _) = e.offset_gradient(q);
        let h = 1e-6;
        let bump = |j: usize, d: f64| {
            let mut v = e.params();
            let jj = if j == 3 { 4 } else { j };
            v[jj] += d;
            let mut f = e;
            f.straight = false;
            f.set_params(v);
            f.offset(q)
        };
        for (j, gj) in g.iter().take(4).enumerate() {
            let fd = (bump(j, h) - bump(j, -h)) / (2.0 * h);
            assert!((fd - gj).abs() < 1e-6, "{j}: {fd} vs {gj}");
        }
        let je = e.end_jacobian();
        for j in 0..P {
            let mut p1 = e.params();
            let mut p0 = e.params();
            p1[j] += h;
            p0[j] -= h;
            let (mut a, mut b) = (e, e);
            a.set_params(p1);
            b.set_params(p0);
            let (ea, eb) = (a.end(), b.end());
            let fd = [
                (ea.0 - eb.0) / (2.0 * h),
                (ea.1 - eb.1) / (2.0 * h),
                (ea.2 - eb.2) / (2.0 * h),
            ];
            for row in 0..3 {
                assert!((fd[row] - je[row][j]).abs() < 1e-6, "{row},{j}");
            }
        }
    }

    #[test]
    fn recovers_a_straight_arc_straight_chain() {
        let truth = {
            let a = Element::new(100.0, 200.0, 0.3, 60.0, 0.0);
            let (x, y, h) = a.end();
            let b = Element::new(x, y, h, 40.0, 1.0 / 35.0);
            let (x, y, h) = b.end();
            let c = Element::new(x, y, h, 70.0, 0.0);
            [a, b, c]
        };
        let mut pts = Vec::new();
        for e in &truth {
            let mut u = 0.0;
            while u < e.length_m {
                let (x, y, _) = e.at(u);
                pts.push((x, y));
                u += 2.0;
            }
        }
        // A wrong start: boundaries 6 m off, radius 20 % off, a kink.
        let mut chain = truth;
        chain[1].x += 3.0;
        chain[1].curvature_per_m *= 1.2;
        chain[1].length_m -= 6.0;
        chain[2].heading += 0.05;
        let rss = fit(&mut chain, &pts, 0..3, 50);
        assert!(rss < 1e-8, "{rss}");
        assert!(
            (1.0 / chain[1].curvature_per_m - 35.0).abs() < 1e-4,
            "{chain:?}"
        );
        assert!((chain[1].x - truth[1].x).hypot(chain[1].y - truth[1].y) < 1e-3);
        assert_eq!(chain[2].curvature_per_m, 0.0);
    }
}
