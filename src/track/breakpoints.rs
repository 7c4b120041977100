//! Steps 1 and 2 of the segmentation: breakpoints by dynamic programming
//! over line and circle fits, then junctions of the fitted neighbours.
//! See [`super::segment`] for the whole method.

use super::fit::{Circle, Line, Moments};
use super::segment::{ProfilePoint, SegmentSettings};
use crate::geom::nearest_on_polyline;

/// The shape fitted to one piece.
#[derive(Debug, Clone, Copy)]
pub(super) enum Shape {
    Straight(Line),
    /// Circle and the sign of the turn (+1 left).
    Curve(Circle, f64),
}

/// A piece during fitting: stations [first, last] and its shape.
#[derive(Debug, Clone, Copy)]
pub(super) struct Span {
    pub(super) start_m: f64,
    pub(super) end_m: f64,
    pub(super) curve: bool,
    pub(super) shape: Option<Shape>,
}

/// Station noise variance (m²): the median of Σd²/(n − 3) of circles
/// fitted to short windows, floored at (1 cm)².
pub fn noise_variance(xy: &[(f64, f64)]) -> f64 {
    const WINDOW: usize = 12;
    let mut v: Vec<f64> = xy
        .windows(WINDOW)
        .step_by(WINDOW / 2)
        .filter_map(|w| {
            let m = Moments::of(w);
            let line = m.line()?.rss_m2;
            let rss = m.circle().map_or(line, |c| c.rss_m2.min(line));
            Some(rss / (WINDOW - 3) as f64)
        })
        .filter(|r| r.is_finite())
        .collect();
    if v.is_empty() {
        return 1e-4;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2].max(1e-4)
}

/// Penalties of the breakpoint search (per section, per curve), in units
/// of the window noise estimate: low, so that it over-segments and the
/// selection on the fitted chain prunes.
fn dp_penalties() -> (f64, f64) {
    (100.0, 30.0)
}

/// Rounds of junction moves before the chain fit (a better start for it).
pub(super) const JUNCTION_ROUNDS: usize = 4;

/// Dynamic programming over breakpoints (step 1).
///
/// Two states per station, the kind of the piece that ends there, because
/// a straight never follows a straight on a tangent-continuous road: two
/// straights meeting at an angle are a curve too short to see, or a missed
/// one. A straight may follow a straight only at a large extra cost (a
/// straight longer than `max_length_m`), and the two are joined later.
pub(super) fn breakpoints(
    p: &[ProfilePoint],
    xy: &[(f64, f64)],
    sigma2: f64,
    settings: &SegmentSettings,
) -> Vec<Span> {
    const STRAIGHT: usize = 0;
    const CURVE: usize = 1;
    let (sp, cp) = dp_penalties();
    let repeat = 4.0 * sp + cp;
    let n = p.len();
    let mut best = vec![[f64::INFINITY; 2]; n];
    // (start station, kind of the previous piece).
    let mut from = vec![[(0usize, STRAIGHT); 2]; n];
    best[0] = [0.0, 0.0];
    for j in 1..n {
        let mut m = Moments::new(xy[j]);
        m.add(xy[j]);
        for i in (0..j).rev() {
            m.add(xy[i]);
            let len = p[j].s - p[i].s;
            if len > settings.max_length_m && i + 1 < j {
                break;
            }
            let edge = i == 0 || j == n - 1;
            if len < settings.min_length_m && !edge {
                continue;
            }
            let Some(line) = m.line().map(|f| f.rss_m2) else {
                continue;
            };
            // A straight after a curve (or at the start), or after a straight.
            let after_curve = best[i][CURVE];
            // Straight after straight only where the first was cut at the
            // longest piece (a long straight).
            let long_before = p[i].s - p[from[i][STRAIGHT].0].s >= 0.9 * settings.max_length_m;
            let after_straight = if i == 0 {
                0.0
            } else if long_before {
                best[i][STRAIGHT] + repeat
            } else {
                f64::INFINITY
            };
            let (prev, base) = if after_curve <= after_straight {
                (CURVE, after_curve)
            } else {
                (STRAIGHT, after_straight)
            };
            let cost = base + line / sigma2 + sp;
            if cost < best[j][STRAIGHT] {
                best[j][STRAIGHT] = cost;
                from[j][STRAIGHT] = (i, prev);
            }
            if let Some(c) = m.circle() {
                let (prev, base) = if best[i][CURVE] <= best[i][STRAIGHT] {
                    (CURVE, best[i][CURVE])
                } else {
                    (STRAIGHT, best[i][STRAIGHT])
                };
                let cost = base + c.rss_m2.min(line) / sigma2 + sp + cp;
                if cost < best[j][CURVE] {
                    best[j][CURVE] = cost;
                    from[j][CURVE] = (i, prev);
                }
            }
        }
        if !best[j][STRAIGHT].is_finite() && !best[j][CURVE].is_finite() {
            // No admissible piece ends here (a gap longer than max_length_m):
            // continue the previous station's.
            best[j] = best[j - 1];
            from[j] = [(j - 1, STRAIGHT), (j - 1, CURVE)];
        }
    }
    let mut spans = Vec::new();
    let mut j = n - 1;
    let mut kind = if best[j][CURVE] < best[j][STRAIGHT] {
        CURVE
    } else {
        STRAIGHT
    };
    while j > 0 {
        let (i, prev) = from[j][kind];
        spans.push(Span {
            start_m: p[i].s,
            end_m: p[j].s,
            curve: kind == CURVE,
            shape: None,
        });
        j = i;
        kind = prev;
    }
    spans.reverse();
    spans
}

/// Stations inside [start, end] (by chainage).
pub(super) fn stations(p: &[ProfilePoint], start_m: f64, end_m: f64) -> std::ops::Range<usize> {
    let a = p.partition_point(|q| q.s < start_m - 1e-9);
    let b = p.partition_point(|q| q.s <= end_m + 1e-9);
    a..b.max(a)
}

/// Refits each span's shape to its stations and decides again whether it
/// is a curve: the circle must beat the line by more than the curve penalty.
pub(super) fn refit(p: &[ProfilePoint], xy: &[(f64, f64)], sigma2: f64, spans: &mut [Span]) {
    for sp in spans.iter_mut() {
        let r = stations(p, sp.start_m, sp.end_m);
        if r.len() < 2 {
            continue;
        }
        let pts = &xy[r.clone()];
        let m = Moments::of(pts);
        let Some(line) = m.line() else { continue };
        let circle = m
            .circle()
            .filter(|c| (line.rss_m2 - c.rss_m2) / sigma2 > dp_penalties().1);
        sp.curve = circle.is_some();
        sp.shape = Some(match circle {
            Some(c) => Shape::Curve(c.shape, turn_sign(pts, c.shape.center)),
            None => Shape::Straight(line.shape),
        });
    }
}

/// +1 when the points go counter-clockwise about `centre` (a left turn):
/// the sign of Σ (pᵢ − c) × (pᵢ₊₁ − pᵢ), which holds for a full circle too.
fn turn_sign(pts: &[(f64, f64)], centre: (f64, f64)) -> f64 {
    let m: f64 = pts
        .windows(2)
        .map(|w| (w[0].0 - centre.0) * (w[1].1 - w[0].1) - (w[0].1 - centre.1) * (w[1].0 - w[0].0))
        .sum();
    if m >= 0.0 { 1.0 } else { -1.0 }
}

/// Where two fitted neighbours come closest (step 2).
fn junction(a: Shape, b: Shape, near: (f64, f64)) -> Option<(f64, f64)> {
    let mid = |u: (f64, f64), v: (f64, f64)| (0.5 * (u.0 + v.0), 0.5 * (u.1 + v.1));
    match (a, b) {
        (Shape::Straight(l), Shape::Curve(c, _)) | (Shape::Curve(c, _), Shape::Straight(l)) => {
            let f = l.foot(c.center);
            Some(mid(f, c.nearest(f)?))
        }
        (Shape::Curve(c1, _), Shape::Curve(c2, _)) => {
            let (dx, dy) = (c2.center.0 - c1.center.0, c2.center.1 - c1.center.1);
            let d = dx.hypot(dy);
            if !(d > 1e-6 * c1.radius_m.max(c2.radius_m)) {
                return None;
            }
            let (ux, uy) = (dx / d, dy / d);
            // Each circle meets the line of centres twice; the touch point is
            // the closest pair, and of those the one nearest the breakpoint.
            let mut bestp = None;
            let mut best = f64::INFINITY;
            for s1 in [-1.0, 1.0] {
                for s2 in [-1.0, 1.0] {
                    let p1 = (
                        c1.center.0 + s1 * c1.radius_m * ux,
                        c1.center.1 + s1 * c1.radius_m * uy,
                    );
                    let p2 = (
                        c2.center.0 + s2 * c2.radius_m * ux,
                        c2.center.1 + s2 * c2.radius_m * uy,
                    );
                    let m = mid(p1, p2);
                    let score = (p1.0 - p2.0).hypot(p1.1 - p2.1)
                        + 1e-3 * (m.0 - near.0).hypot(m.1 - near.1);
                    if score < best {
                        best = score;
                        bestp = Some(m);
                    }
                }
            }
            bestp
        }
        (Shape::Straight(_), Shape::Straight(_)) => None,
    }
}

/// Chainage of the point of the station polyline nearest `q`, searching
/// within ±`search_m` of `around_m`.
fn project(p: &[ProfilePoint], q: (f64, f64), around_m: f64, search_m: f64) -> Option<(f64, f64)> {
    let r = stations(p, around_m - search_m, around_m + search_m);
    let (a, b) = (r.start.saturating_sub(1), r.end.min(p.len()));
    nearest_on_polyline(q, a..b.saturating_sub(1), |k| (p[k].x, p[k].y))
        .map(|(k, t, d)| (p[k].s + t * (p[k + 1].s - p[k].s), d))
}

/// Moves every boundary to its junction (step 2).
pub(super) fn move_junctions(p: &[ProfilePoint], spans: &mut [Span], settings: &SegmentSettings) {
    let mut new = Vec::with_capacity(spans.len());
    for k in 1..spans.len() {
        let s0 = spans[k].start_m;
        let at = {
            let i = p.partition_point(|q| q.s < s0).min(p.len() - 1);
            (p[i].x, p[i].y)
        };
        let moved = match (spans[k - 1].shape, spans[k].shape) {
            (Some(a), Some(b)) => junction(a, b, at)
                .and_then(|q| project(p, q, s0, settings.junction_search_m))
                .map(|(s, _)| s),
            _ => None,
        };
        new.push(moved.unwrap_or(s0));
    }
    // Keep the order and the minimum length; a boundary that would violate
    // them stays where it was.
    for k in 1..spans.len() {
        let s = new[k - 1];
        let lo = spans[k - 1].start_m + settings.min_length_m;
        let hi = spans[k].end_m - settings.min_length_m;
        if s >= lo && s <= hi {
            spans[k - 1].end_m = s;
            spans[k].start_m = s;
        }
    }
}
