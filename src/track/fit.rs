//! Least-squares lines and circles in the plane, from running moments.
//!
//! The segmentation evaluates hundreds of thousands of candidate sections,
//! so each fit costs O(1) from moments accumulated one point at a time:
//! n, Σx, Σy, Σx², Σxy, Σy², Σxz, Σyz, Σz² with z = x² + y², all relative
//! to an origin near the points (moments relative to a far origin lose their
//! digits to cancellation).
//!
//! **Line.** The orthogonal-regression line through the centroid along the
//! major axis of the scatter matrix; the residual Σd² is its smallest
//! eigenvalue times n.
//!
//! **Circle (Taubin).** The algebraic circle A z + B x + C y + D = 0 with
//! centred coordinates minimizes Σ(A z + B x + C y + D)² subject to the mean
//! squared gradient 4A²M_z + B² + C² = 1 (Taubin 1991). The optimal D is
//! −A M_z, which leaves the 3 × 3 generalized eigenproblem Q w = η T w with
//! Q the covariance of (z, x, y) and T = diag(4 M_z, 1, 1); the smallest
//! η is the mean squared distance to the circle to first order in the
//! noise, and is found by Newton's method on det(Q − η T) from η = 0, where
//! that cubic is positive, decreasing and convex down to its first root.
//! A = 0 is a line, so nearly straight sections are not ill-conditioned.

/// Running moments of a point set relative to `origin`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moments {
    /// Points added.
    pub n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
    syy: f64,
    sxz: f64,
    syz: f64,
    szz: f64,
    /// Origin of the coordinates (m).
    pub origin: (f64, f64),
}

/// Centred second to fourth moments, means over the points.
#[derive(Debug, Clone, Copy)]
struct Centred {
    /// Centroid relative to the origin.
    mean: (f64, f64),
    xx: f64,
    xy: f64,
    yy: f64,
    xz: f64,
    yz: f64,
    /// Variance of z about its mean.
    zz: f64,
}

/// A fitted line: a point on it and its unit direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// Centroid of the points (absolute coordinates, m).
    pub point: (f64, f64),
    /// Unit direction (major axis, sign arbitrary).
    pub direction: (f64, f64),
}

/// A fitted circle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre (absolute coordinates, m).
    pub center: (f64, f64),
    /// Radius (m, > 0).
    pub radius_m: f64,
}

/// A line or circle with the sum of squared distances of its points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit<T> {
    /// The primitive.
    pub shape: T,
    /// Σ d² over the points (m²).
    pub rss_m2: f64,
}

impl Moments {
    /// Empty moments with coordinates taken relative to `origin`.
    pub fn new(origin: (f64, f64)) -> Self {
        Moments {
            origin,
            ..Default::default()
        }
    }

    /// Adds one point (absolute coordinates).
    pub fn add(&mut self, p: (f64, f64)) {
        let (x, y) = (p.0 - self.origin.0, p.1 - self.origin.1);
        let z = x * x + y * y;
        self.n += 1.0;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.sxy += x * y;
        self.syy += y * y;
        self.sxz += x * z;
        self.syz += y * z;
        self.szz += z * z;
    }

    /// Moments of a slice of points relative to its first point.
    pub fn of(points: &[(f64, f64)]) -> Self {
        let mut m = Moments::new(points.first().copied().unwrap_or((0.0, 0.0)));
        for &p in points {
            m.add(p);
        }
        m
    }

    fn centred(&self) -> Centred {
        let n = self.n;
        let (a, b) = (self.sx / n, self.sy / n);
        let (rxx, rxy, ryy) = (self.sxx / n, self.sxy / n, self.syy / n);
        let (rxz, ryz, rzz) = (self.sxz / n, self.syz / n, self.szz / n);
        let rz = rxx + ryy;
        let c = a * a + b * b;
        // Expanding x' = x − a, y' = y − b, z' = x'² + y'² = z − 2ax − 2by + c.
        let xx = rxx - a * a;
        let yy = ryy - b * b;
        let xy = rxy - a * b;
        let xz = rxz - 2.0 * a * rxx - 2.0 * b * rxy - a * rz + 2.0 * a * c;
        let yz = ryz - 2.0 * a * rxy - 2.0 * b * ryy - b * rz + 2.0 * b * c;
        let mean_z = xx + yy;
        let z2 = rzz + 4.0 * a * a * rxx + 4.0 * b * b * ryy + 8.0 * a * b * rxy
            - 4.0 * a * rxz
            - 4.0 * b * ryz
            + 2.0 * c * rz
            - 3.0 * c * c;
        Centred {
            mean: (a, b),
            xx,
            xy,
            yy,
            xz,
            yz,
            zz: (z2 - mean_z * mean_z).max(0.0),
        }
    }

    /// The orthogonal-regression line; `None` with fewer than two points or
    /// all points equal.
    pub fn line(&self) -> Option<Fit<Line>> {
        if self.n < 2.0 {
            return None;
        }
        let c = self.centred();
        let half_trace = 0.5 * (c.xx + c.yy);
        let disc = (0.25 * (c.xx - c.yy).powi(2) + c.xy * c.xy).sqrt();
        let small = (half_trace - disc).max(0.0);
        let big = half_trace + disc;
        if !(big > 0.0) {
            return None;
        }
        // Eigenvector of the largest eigenvalue.
        let (dx, dy) = if c.xx >= c.yy {
            (big - c.yy, c.xy)
        } else {
            (c.xy, big - c.xx)
        };
        let len = dx.hypot(dy);
        let direction = if len > 0.0 {
            (dx / len, dy / len)
        } else {
            (1.0, 0.0)
        };
        Some(Fit {
            shape: Line {
                point: (self.origin.0 + c.mean.0, self.origin.1 + c.mean.1),
                direction,
            },
            rss_m2: small * self.n,
        })
    }

    /// The Taubin circle; `None` with fewer than three points, collinear
    /// points (use [`Moments::line`]) or a degenerate scatter.
    pub fn circle(&self) -> Option<Fit<Circle>> {
        if self.n < 3.0 {
            return None;
        }
        let c = self.centred();
        let mz = c.xx + c.yy;
        if !(mz > 0.0) {
            return None;
        }
        let t = 4.0 * mz;
        let cov = c.xx * c.yy - c.xy * c.xy;
        // det(Q − ηT) = c0 + c1 η + c2 η² + c3 η³.
        let c3 = -t;
        let c2 = c.zz + t * mz;
        let c1 = -c.zz * mz - t * cov + c.xz * c.xz + c.yz * c.yz;
        let c0 = c.zz * cov - c.xz * c.xz * c.yy - c.yz * c.yz * c.xx + 2.0 * c.xz * c.yz * c.xy;
        let p = |e: f64| c0 + e * (c1 + e * (c2 + e * c3));
        let dp = |e: f64| c1 + e * (2.0 * c2 + e * 3.0 * c3);
        let mut eta: f64 = 0.0;
        for _ in 0..60 {
            let d = dp(eta);
            if !(d < 0.0) {
                break;
            }
            let next = eta - p(eta) / d;
            if !(next > eta) || next - eta <= 1e-15 * next.max(1e-300) {
                eta = next.max(eta);
                break;
            }
            eta = next;
        }
        let eta = eta.max(0.0);
        // Null vector of Q − ηT: the largest cross product of two rows.
        let rows = [
            [c.zz - t * eta, c.xz, c.yz],
            [c.xz, c.xx - eta, c.xy],
            [c.yz, c.xy, c.yy - eta],
        ];
        let cross = |u: [f64; 3], v: [f64; 3]| {
            [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ]
        };
        let norm = |w: [f64; 3]| w.iter().map(|x| x * x).sum::<f64>();
        let w = [
            cross(rows[0], rows[1]),
            cross(rows[0], rows[2]),
            cross(rows[1], rows[2]),
        ]
        .into_iter()
        .max_by(|a, b| norm(*a).total_cmp(&norm(*b)))?;
        let (a, b, cc) = (w[0], w[1], w[2]);
        if !(a.abs() > 0.0) || !norm(w).is_finite() {
            return None;
        }
        let center = (-b / (2.0 * a), -cc / (2.0 * a));
        let radius_m = ((b * b + cc * cc + 4.0 * a * a * mz) / (4.0 * a * a)).sqrt();
        if !radius_m.is_finite() {
            return None;
        }
        Some(Fit {
            shape: Circle {
                center: (
                    self.origin.0 + c.mean.0 + center.0,
                    self.origin.1 + c.mean.1 + center.1,
                ),
                radius_m,
            },
            rss_m2: eta * self.n,
        })
    }
}

impl Line {
    /// Signed distance of `p` (left of `direction` positive).
    pub fn signed_distance(&self, p: (f64, f64)) -> f64 {
        let (dx, dy) = (p.0 - self.point.0, p.1 - self.point.1);
        self.direction.0 * dy - self.direction.1 * dx
    }

    /// Foot of the perpendicular from `p`.
    pub fn foot(&self, p: (f64, f64)) -> (f64, f64) {
        let (dx, dy) = (p.0 - self.point.0, p.1 - self.point.1);
        let t = dx * self.direction.0 + dy * self.direction.1;
        (
            self.point.0 + t * self.direction.0,
            self.point.1 + t * self.direction.1,
        )
    }
}

impl Circle {
    /// The point of the circle nearest `p` (`None` at the centre).
    pub fn nearest(&self, p: (f64, f64)) -> Option<(f64, f64)> {
        let (dx, dy) = (p.0 - self.center.0, p.1 - self.center.1);
        let d = dx.hypot(dy);
        (d > 0.0).then(|| {
            (
                self.center.0 + self.radius_m * dx / d,
                self.center.1 + self.radius_m * dy / d,
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arc(cx: f64, cy: f64, r: f64, a0: f64, a1: f64, n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|k| {
                let a = a0 + (a1 - a0) * k as f64 / (n - 1) as f64;
                (cx + r * a.cos(), cy + r * a.sin())
            })
            .collect()
    }

    #[test]
    fn exact_arcs_recover_centre_and_radius() {
        // Far coordinates (UTM-like), short and long arcs, small and large radii.
        for &(r, sweep) in &[(12.0, 2.0), (50.0, 0.5), (800.0, 0.25), (3000.0, 0.05)] {
            let pts = arc(440_123.0, 4_474_567.0, r, 0.3, 0.3 + sweep, 40);
            let mut m = Moments::new(pts[0]);
            for &p in &pts {
                m.add(p);
            }
            let f = m.circle().unwrap();
            assert!(
                (f.shape.radius_m - r).abs() < 1e-6 * r,
                "{r}: {}",
                f.shape.radius_m
            );
            assert!((f.shape.center.0 - 440_123.0).abs() < 1e-5 * r);
            assert!(f.rss_m2 < 1e-9, "{}", f.rss_m2);
        }
    }

    #[test]
    fn full_circle_and_noisy_arc() {
        let pts = arc(0.0, 0.0, 20.0, 0.0, std::f64::consts::TAU, 100);
        let f = Moments::of(&pts).circle().unwrap();
        assert!((f.shape.radius_m - 20.0).abs() < 1e-9);
        // Alternating ±0.1 m radial noise on a 1 rad arc. The geometric
        // (orthogonal-distance) fit of these points is R = 100.0575 m,
        // centre (−0.0517, −0.0283), Σd² = 1.00941 (scipy least_squares);
        // Taubin agrees to first order in the noise.
        let noisy: Vec<_> = arc(0.0, 0.0, 100.0, 0.0, 1.0, 101)
            .iter()
            .enumerate()
            .map(|(k, &(x, y))| {
                let s = 1.0 + if k % 2 == 0 { 0.001 } else { -0.001 };
                (x * s, y * s)
            })
            .collect();
        let f = Moments::of(&noisy).circle().unwrap();
        assert!((f.shape.radius_m - 100.0575).abs() < 1e-3, "{f:?}");
        assert!((f.rss_m2 - 1.00941).abs() < 1e-3, "{f:?}");
    }

    #[test]
    fn exact_lines() {
        let pts: Vec<_> = (0..30)
            .map(|k| (500_000.0 + 3.0 * k as f64, 4_000_000.0 - 4.0 * k as f64))
            .collect();
        let m = Moments::of(&pts);
        let l = m.line().unwrap();
        assert!(l.rss_m2 < 1e-9);
        assert!((l.shape.direction.0.abs() - 0.6).abs() < 1e-12);
        assert!(l.shape.signed_distance(pts[7]).abs() < 1e-9);
        // A circle through collinear points is refused, not infinite.
        assert!(m.circle().is_none_or(|c| c.shape.radius_m > 1e6));
        // A point on the left is positive.
        let d = l.shape.direction;
        let left = (pts[3].0 - d.1, pts[3].1 + d.0);
        assert!((l.shape.signed_distance(left) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn degenerate_sets() {
        assert!(Moments::of(&[]).line().is_none());
        assert!(Moments::of(&[(1.0, 2.0)]).circle().is_none());
        assert!(
            Moments::of(&[(1.0, 2.0), (1.0, 2.0), (1.0, 2.0)])
                .circle()
                .is_none()
        );
        assert!(Moments::of(&[(1.0, 2.0), (1.0, 2.0)]).line().is_none());
        let nan = Moments::of(&[(f64::NAN, 0.0), (1.0, 0.0), (2.0, 1.0)]);
        assert!(nan.circle().is_none() && nan.line().is_none());
    }

    #[test]
    fn centred_moments_match_a_direct_computation() {
        let pts = arc(3.0, -2.0, 7.0, 0.1, 1.9, 17);
        let c = Moments::of(&pts).centred();
        let n = pts.len() as f64;
        let (mx, my) = (
            pts.iter().map(|p| p.0).sum::<f64>() / n,
            pts.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let q: Vec<_> = pts.iter().map(|p| (p.0 - mx, p.1 - my)).collect();
        let mean = |f: &dyn Fn(&(f64, f64)) -> f64| q.iter().map(f).sum::<f64>() / n;
        let mz = mean(&|p| p.0 * p.0 + p.1 * p.1);
        assert!((c.xz - mean(&|p| p.0 * (p.0 * p.0 + p.1 * p.1))).abs() < 1e-9);
        assert!((c.yz - mean(&|p| p.1 * (p.0 * p.0 + p.1 * p.1))).abs() < 1e-9);
        assert!((c.zz - (mean(&|p| (p.0 * p.0 + p.1 * p.1).powi(2)) - mz * mz)).abs() < 1e-8);
    }
}
