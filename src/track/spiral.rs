//! Clothoid elements of the chain: curvature linear in length,
//! κ(t) = κ₀ + c·t, so the heading θ(t) = θ₀ + κ₀t + ct²/2 is quadratic
//! and the position ∫(cos θ, sin θ) has no elementary closed form (Fresnel
//! integrals). Everything here is Gauss–Legendre quadrature on pieces over
//! which θ turns at most [`MAX_TURN_RAD`] (5 nodes integrate a degree-9
//! polynomial exactly; cos θ over 0.3 rad is within 1e-12 of one).
//!
//! The station residual is the signed distance to the clothoid (left +),
//! found by projecting the station onto it: Newton on the along-coordinate,
//! each step the exact foot on the osculating circle at the current guess.
//! At the foot the along-derivative of the distance vanishes, so its
//! gradient in any shape parameter p is −n(u)·∂p(u)/∂p with n the left
//! normal:
//!
//! ```text
//! ∂r/∂κ₀ = −∫₀ᵘ cos(θ(u) − θ(t))·t dt,   ∂r/∂c = −∫₀ᵘ cos(θ(u) − θ(t))·t²/2 dt
//! ```

/// Largest heading change over one quadrature piece (rad).
const MAX_TURN_RAD: f64 = 0.3;
/// Newton iterations at most when projecting a point.
const FOOT_ITERATIONS: usize = 12;

/// Gauss–Legendre nodes and weights on [−1, 1], 5 points.
const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_08),
    (0.906_179_845_938_664, 0.236_926_885_056_189_08),
];

/// A clothoid from a start pose: θ(t) = heading + k0·t + rate·t²/2.
#[derive(Debug, Clone, Copy)]
pub struct Spiral {
    /// Start (x, y, heading).
    pub pose: (f64, f64, f64),
    /// Curvature at the start (1/m).
    pub k0: f64,
    /// dκ/ds (1/m²).
    pub rate: f64,
}

impl Spiral {
    fn heading(&self, t: f64) -> f64 {
        self.pose.2 + self.k0 * t + 0.5 * self.rate * t * t
    }

    /// Quadrature pieces for [0, u].
    fn pieces(&self, u: f64) -> usize {
        let k_end = self.k0 + self.rate * u;
        let turn = self.k0.abs().max(k_end.abs()) * u.abs();
        ((turn / MAX_TURN_RAD).ceil() as usize).clamp(1, 100_000)
    }

    /// Σ over quadrature nodes t in [0, u] of weight·f(t, θ(t)).
    fn integrate<const N: usize>(&self, u: f64, f: impl Fn(f64, f64) -> [f64; N]) -> [f64; N] {
        let mut acc = [0.0; N];
        if u == 0.0 {
            return acc;
        }
        let n = self.pieces(u);
        let h = u / n as f64;
        for i in 0..n {
            let mid = (i as f64 + 0.5) * h;
            for (node, w) in GL5 {
                let t = mid + 0.5 * h * node;
                let v = f(t, self.heading(t));
                for (a, x) in acc.iter_mut().zip(v) {
                    *a += 0.5 * h * w * x;
                }
            }
        }
        acc
    }

    /// Pose (x, y, heading) `u` metres along.
    pub fn at(&self, u: f64) -> (f64, f64, f64) {
        let [dx, dy] = self.integrate(u, |_, th| [th.cos(), th.sin()]);
        (self.pose.0 + dx, self.pose.1 + dy, self.heading(u))
    }

    /// The same clothoid restarted at `u` along (its pose and curvature there).
    pub fn shifted(&self, u: f64) -> Spiral {
        Spiral {
            pose: self.at(u),
            k0: self.k0 + self.rate * u,
            rate: self.rate,
        }
    }

    /// Distance along to the foot of `q`, starting the search at `guess`
    /// (m), and the pose there.
    pub fn foot(&self, q: (f64, f64), guess: f64) -> (f64, (f64, f64, f64)) {
        let mut u = guess;
        let mut p = self.at(u);
        for _ in 0..FOOT_ITERATIONS {
            // The foot on the osculating circle at u: exact for an arc.
            let k = self.k0 + self.rate * u;
            let (s, c) = p.2.sin_cos();
            let (dx, dy) = (q.0 - p.0, q.1 - p.1);
            let (a, b) = (dx * c + dy * s, -dx * s + dy * c);
            let du = if k == 0.0 {
                a
            } else {
                (k * a).atan2(1.0 - k * b) / k
            };
            if !du.is_finite() {
                break;
            }
            // The step is short: one piece from the current pose.
            let here = Spiral {
                pose: p,
                k0: k,
                rate: self.rate,
            };
            p = here.at(du);
            u += du;
            if du.abs() < 1e-10 * (1.0 + u.abs()) {
                break;
            }
        }
        (u, p)
    }

    /// Signed distance of `q` (left +) and its foot's distance along.
    pub fn offset(&self, q: (f64, f64), guess: f64) -> (f64, f64) {
        let (u, p) = self.foot(q, guess);
        let (s, c) = p.2.sin_cos();
        (-(q.0 - p.0) * s + (q.1 - p.1) * c, u)
    }

    /// The residual and its gradient in (x, y, heading, k0, rate), at the
    /// foot `u` with pose `p` (see the module doc).
    pub fn offset_gradient(&self, q: (f64, f64), guess: f64) -> (f64, [f64; 5], f64) {
        let (u, p) = self.foot(q, guess);
        let (s, c) = p.2.sin_cos();
        let r = -(q.0 - p.0) * s + (q.1 - p.1) * c;
        let th_u = p.2;
        let [i1, i2] = self.integrate(u, |t, th| {
            let w = (th_u - th).cos();
            [w * t, w * 0.5 * t * t]
        });
        // Rotating the element about its start moves the foot by the
        // perpendicular of (p − start); its normal component is −t̂·(p − start).
        let (vx, vy) = (p.0 - self.pose.0, p.1 - self.pose.1);
        let gh = -(vx * c + vy * s);
        (r, [s, -c, gh, -i1, -i2], u)
    }

    /// Jacobian of the pose at `l` in (x, y, heading, length, k0, rate).
    pub fn end_jacobian(&self, l: f64) -> [[f64; 6]; 3] {
        let e = self.at(l);
        let [ax, ay, bx, by] = self.integrate(l, |t, th| {
            let (s, c) = th.sin_cos();
            [-s * t, c * t, -s * 0.5 * t * t, c * 0.5 * t * t]
        });
        let (vx, vy) = (e.0 - self.pose.0, e.1 - self.pose.1);
        let (se, ce) = e.2.sin_cos();
        let k_end = self.k0 + self.rate * l;
        [
            [1.0, 0.0, -vy, ce, ax, bx],
            [0.0, 1.0, vx, se, ay, by],
            [0.0, 0.0, 1.0, k_end, l, 0.5 * l * l],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The clothoid from a straight (κ₀ = 0): x, y are Fresnel integrals,
    /// here their power series x = Σ (−1)ⁿ u^{4n+1}/((4n+1)(2A²)^{2n} (2n)!),
    /// y likewise with 4n+3 and (2n+1)!.
    fn fresnel(a: f64, u: f64) -> (f64, f64) {
        let (mut x, mut y) = (0.0, 0.0);
        let q = 1.0 / (2.0 * a * a);
        let mut fact = 1.0;
        for n in 0..30 {
            let n2 = 2 * n;
            if n2 > 0 {
                fact *= n2 as f64 * (n2 - 1) as f64;
            }
            let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
            let t = q * u * u;
            x += sign * u * t.powi(n2) / ((4 * n + 1) as f64 * fact);
            y += sign * u * t.powi(n2 + 1) / ((4 * n + 3) as f64 * fact * (n2 + 1) as f64);
        }
        (x, y)
    }

    #[test]
    fn position_matches_the_fresnel_series() {
        let a = 60.0;
        let sp = Spiral {
            pose: (0.0, 0.0, 0.0),
            k0: 0.0,
            rate: 1.0 / (a * a),
        };
        for u in [5.0, 40.0, 90.0, 150.0] {
            let (x, y, h) = sp.at(u);
            let (fx, fy) = fresnel(a, u);
            assert!((x - fx).abs() < 1e-9 && (y - fy).abs() < 1e-9, "{u}");
            assert!((h - u * u / (2.0 * a * a)).abs() < 1e-12);
        }
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // j indexes the Jacobian's columns
    fn foot_and_gradients_match_finite_differences() {
        let sp = Spiral {
            pose: (3.0, -2.0, 0.4),
            k0: 0.01,
            rate: 3e-4,
        };
        for u in [0.0, 20.0, 55.0] {
            let (x, y, h) = sp.at(u);
            let q = (x - 1.3 * h.sin(), y + 1.3 * h.cos());
            let (r, g, foot) = sp.offset_gradient(q, 0.0);
            assert!(
                (r - 1.3).abs() < 1e-9 && (foot - u).abs() < 1e-8,
                "{u}: {r} {foot}"
            );
            let bump = |j: usize, d: f64| {
                let mut s = sp;
                match j {
                    0 => s.pose.0 += d,
                    1 => s.pose.1 += d,
                    2 => s.pose.2 += d,
                    3 => s.k0 += d,
                    _ => s.rate += d,
                }
                s.offset(q, u).0
            };
            for (j, gj) in g.iter().enumerate() {
                let h = if j >= 3 { 1e-8 } else { 1e-6 };
                let fd = (bump(j, h) - bump(j, -h)) / (2.0 * h);
                assert!(
                    (fd - gj).abs() < 1e-5 * (1.0 + gj.abs()),
                    "{j}: {fd} vs {gj}"
                );
            }
        }
        let l = 70.0;
        let je = sp.end_jacobian(l);
        for j in 0..6 {
            let pose = |d: f64| {
                let mut s = sp;
                let mut len = l;
                match j {
                    0 => s.pose.0 += d,
                    1 => s.pose.1 += d,
                    2 => s.pose.2 += d,
                    3 => len += d,
                    4 => s.k0 += d,
                    _ => s.rate += d,
                }
                s.at(len)
            };
            let h = if j >= 4 { 1e-8 } else { 1e-6 };
            let (p, m) = (pose(h), pose(-h));
            let fd = [
                (p.0 - m.0) / (2.0 * h),
                (p.1 - m.1) / (2.0 * h),
                (p.2 - m.2) / (2.0 * h),
            ];
            for row in 0..3 {
                assert!(
                    (fd[row] - je[row][j]).abs() < 1e-5 * (1.0 + je[row][j].abs()),
                    "{row},{j}: {} vs {}",
                    fd[row],
                    je[row][j]
                );
            }
        }
    }
}
