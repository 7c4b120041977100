//! Position and heading along an element whose curvature is linear in
//! length (line, arc or clothoid).
//!
//! With κ(t) = κ₀ + (κ₁ − κ₀)t/L the heading is
//! θ(t) = θ₀ + κ₀t + (κ₁ − κ₀)t²/(2L), and the position is
//! ∫₀ᵘ (cos θ, sin θ) dt. Here the integral is taken by Gauss–Legendre
//! quadrature on pieces short enough that θ turns by at most 0.05 rad each
//! (5 nodes integrate cos θ to ~1e-16 relative there).

/// Gauss–Legendre nodes and weights on [−1, 1], 5 points.
const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_08),
    (0.906_179_845_938_664, 0.236_926_885_056_189_08),
];

/// The pose `u` metres along an element of length `length_m` from `pose`
/// (x, y, heading), curvature going linearly from `k0` to `k1`.
pub fn advance(pose: (f64, f64, f64), k0: f64, k1: f64, length_m: f64, u: f64) -> (f64, f64, f64) {
    let (x0, y0, h0) = pose;
    let rate = if length_m > 0.0 {
        (k1 - k0) / length_m
    } else {
        0.0
    };
    let heading = |t: f64| h0 + k0 * t + 0.5 * rate * t * t;
    if u == 0.0 {
        return pose;
    }
    if rate == 0.0 {
        // Line or arc: the chord in closed form.
        let t = k0 * u;
        let (a, b) = if t.abs() < 1e-6 {
            (u * (1.0 - t * t / 6.0), u * (t / 2.0 - t * t * t / 24.0))
        } else {
            (t.sin() / k0, (1.0 - t.cos()) / k0)
        };
        let (s, c) = h0.sin_cos();
        return (x0 + a * c - b * s, y0 + a * s + b * c, heading(u));
    }
    let turn = (k0.abs().max(k1.abs())) * u.abs();
    let pieces = ((turn / 0.05).ceil() as usize).clamp(1, 1_000_000);
    let h = u / pieces as f64;
    let (mut x, mut y) = (x0, y0);
    for i in 0..pieces {
        let mid = (i as f64 + 0.5) * h;
        for (node, w) in GL5 {
            let t = mid + 0.5 * h * node;
            let (s, c) = heading(t).sin_cos();
            x += 0.5 * h * w * c;
            y += 0.5 * h * w * s;
        }
    }
    (x, y, heading(u))
}
