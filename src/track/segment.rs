//! Cutting a draped profile into straights and circular arcs.
//!
//! The road axis is a chain of straights and arcs joined with a common
//! tangent; a digitized centerline is that chain plus lateral noise. Four
//! steps, each a least-squares problem:
//!
//! 1. **Breakpoints by dynamic programming.** Over all cuts of the stations
//!    into pieces, minimize Σ (Σd² / σ² + penalty), where Σd² is the sum of
//!    squared distances of a piece's stations to its best line, or to its
//!    best circle plus an extra penalty for the curvature parameter
//!    ([`super::fit`], O(1) per piece from running moments); a straight
//!    never follows a straight. σ² is a window estimate of the station
//!    noise. Fitting positions rather than thresholding a differentiated
//!    curvature keeps the whole noise budget: a curvature estimate needs a
//!    window, which blurs every boundary by that window.
//! 2. **Junctions.** With tangent continuity, two neighbours touch where
//!    their fitted shapes come closest: the foot of the perpendicular from
//!    an arc's centre to a straight, or the point on the line of centres of
//!    two arcs. Stations are reassigned to the new boundaries and the pieces
//!    refitted, a few times. This gives the next step a good start.
//! 3. **The tangent-continuous chain.** All pieces are fitted together as
//!    one chain with continuous position and heading ([`super::g1`]), then
//!    edited where the penalized cost says so ([`super::refine`]: merge,
//!    straighten, split, insert a straight). A boundary then comes from
//!    every station of both neighbours, not from the few near it, where a
//!    straight and an arc differ by only κδ²/2.
//! 4. **Elevation.** z(s) is fitted as a continuous piecewise-linear
//!    function with knots at the boundaries (least squares over all
//!    stations, a banded system), giving each section's end elevations and
//!    slope; a section is split where the fit misses a station by more than
//!    the grade-break tolerance.

use super::band::BandMatrix;
use super::fit::{Circle, Line, Moments, closest_on_segment};
use super::g1::{self, Element};
use super::refine::Selection;

/// A profile station as read from profile.csv.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfilePoint {
    /// Chainage (m).
    pub s: f64,
    /// Easting (m).
    pub x: f64,
    /// Northing (m).
    pub y: f64,
    /// Elevation (m).
    pub z: f64,
}

/// Segmentation settings (the `[sections]` keys).
#[derive(Debug, Clone, Copy)]
pub struct SegmentSettings {
    /// Shortest section (m).
    pub min_length_m: f64,
    /// Longest piece the breakpoint search considers (m); longer straights
    /// or arcs come out as several pieces that are then joined.
    pub max_length_m: f64,
    /// Cost of one more section, in units of one station's noise variance.
    pub section_penalty: f64,
    /// Extra cost of a curve over a straight (its curvature parameter).
    pub curve_penalty: f64,
    /// Curvature below which a fitted arc is a straight (1/m).
    pub straight_curvature_per_m: f64,
    /// How far a junction may move from its breakpoint (m).
    pub junction_search_m: f64,
    /// Split where the elevation fit misses a station by more (m); 0 = never.
    pub grade_break_tolerance_m: f64,
}

/// One extracted section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Chainage of the start (m).
    pub start_m: f64,
    /// Chainage of the end (m).
    pub end_m: f64,
    /// Signed curvature (1/m, + = left); 0 for a straight.
    pub curvature_per_m: f64,
    /// Elevation at the start (m).
    pub z_start_m: f64,
    /// Elevation at the end (m).
    pub z_end_m: f64,
}

/// The shape fitted to one piece.
#[derive(Debug, Clone, Copy)]
enum Shape {
    Straight(Line),
    /// Circle and the sign of the turn (+1 left).
    Curve(Circle, f64),
}

/// A piece during fitting: stations [first, last] and its shape.
#[derive(Debug, Clone, Copy)]
struct Span {
    start_m: f64,
    end_m: f64,
    curve: bool,
    shape: Option<Shape>,
}

/// Segments the profile. A profile of fewer than two stations gives no
/// section; callers report that.
pub fn segment_profile(p: &[ProfilePoint], settings: &SegmentSettings) -> Vec<Piece> {
    if p.len() < 2 {
        return Vec::new();
    }
    let xy: Vec<(f64, f64)> = p.iter().map(|q| (q.x, q.y)).collect();
    let sigma2 = noise_variance(&xy);
    let mut spans = breakpoints(p, &xy, sigma2, settings);
    for _ in 0..JUNCTION_ROUNDS {
        refit(p, &xy, sigma2, &mut spans);
        move_junctions(p, &mut spans, settings);
    }
    refit(p, &xy, sigma2, &mut spans);
    let mut chain = initial_chain(p, &spans);
    let n_el = chain.len();
    g1::fit(&mut chain, &xy, 0..n_el, 100);
    let selection = Selection {
        sigma2: robust_variance(&chain, &xy),
        section_penalty: settings.section_penalty,
        curve_penalty: settings.curve_penalty,
        min_length_m: settings.min_length_m,
    };
    selection.run(&mut chain, &xy);
    let n_el = chain.len();
    g1::fit(&mut chain, &xy, 0..n_el, 100);
    let mut pieces: Vec<Piece> = chain_pieces(p, &chain, &xy)
        .into_iter()
        .map(|(start_m, end_m, k)| Piece {
            start_m,
            end_m,
            curvature_per_m: if k.abs() >= settings.straight_curvature_per_m {
                k
            } else {
                0.0
            },
            z_start_m: 0.0,
            z_end_m: 0.0,
        })
        .collect();
    pieces = join_straights(pieces);
    elevation(p, &mut pieces, settings);
    pieces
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
const JUNCTION_ROUNDS: usize = 4;

/// The noise the fitted chain leaves: the median squared residual over
/// its χ²₁ median (0.455), robust to a stretch the chain fits badly.
fn robust_variance(chain: &[Element], xy: &[(f64, f64)]) -> f64 {
    let owner = g1::assign(chain, xy);
    let mut r2: Vec<f64> = xy
        .iter()
        .zip(&owner)
        .map(|(q, &k)| chain[k].offset(*q).powi(2))
        .filter(|v| v.is_finite())
        .collect();
    if r2.is_empty() {
        return 1e-4;
    }
    r2.sort_by(f64::total_cmp);
    (r2[r2.len() / 2] / 0.455).max(1e-6)
}

/// Dynamic programming over breakpoints (step 1).
///
/// Two states per station, the kind of the piece that ends there, because
/// a straight never follows a straight on a tangent-continuous road: two
/// straights meeting at an angle are a curve too short to see, or a missed
/// one. A straight may follow a straight only at a large extra cost (a
/// straight longer than `max_length_m`), and the two are joined later.
fn breakpoints(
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
fn stations(p: &[ProfilePoint], start_m: f64, end_m: f64) -> std::ops::Range<usize> {
    let a = p.partition_point(|q| q.s < start_m - 1e-9);
    let b = p.partition_point(|q| q.s <= end_m + 1e-9);
    a..b.max(a)
}

/// Refits each span's shape to its stations and decides again whether it
/// is a curve: the circle must beat the line by more than the curve penalty.
fn refit(p: &[ProfilePoint], xy: &[(f64, f64)], sigma2: f64, spans: &mut [Span]) {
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
    let mut best: Option<(f64, f64)> = None;
    for k in a..b.saturating_sub(1) {
        let (u, v) = (p[k], p[k + 1]);
        let (t, d) = closest_on_segment(q, (u.x, u.y), (v.x, v.y));
        if best.is_none_or(|b| d < b.1) {
            best = Some((u.s + t * (v.s - u.s), d));
        }
    }
    best
}

/// Moves every boundary to its junction (step 2).
fn move_junctions(p: &[ProfilePoint], spans: &mut [Span], settings: &SegmentSettings) {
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

/// Profile position at chainage `s` (linear between stations).
fn position_at(p: &[ProfilePoint], s: f64) -> (f64, f64) {
    let i = p.partition_point(|q| q.s < s).clamp(1, p.len() - 1);
    let (a, b) = (p[i - 1], p[i]);
    let t = if b.s > a.s {
        ((s - a.s) / (b.s - a.s)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a.x + t * (b.x - a.x), a.y + t * (b.y - a.y))
}

/// The chain the spans describe: each element starts on its fitted shape
/// at the span's start, heading along the direction of travel.
fn initial_chain(p: &[ProfilePoint], spans: &[Span]) -> Vec<Element> {
    spans
        .iter()
        .map(|sp| {
            let p0 = position_at(p, sp.start_m);
            let p1 = position_at(p, sp.end_m);
            let travel = (p1.0 - p0.0).atan2(p1.1 - p0.1);
            let travel = (p1.1 - p0.1).atan2(p1.0 - p0.0) + 0.0 * travel;
            let length_m = (sp.end_m - sp.start_m).max(0.0);
            match sp.shape {
                Some(Shape::Curve(c, sign)) => {
                    let q = c.nearest(p0).unwrap_or(p0);
                    let to_centre = (c.center.1 - q.1).atan2(c.center.0 - q.0);
                    Element {
                        x: q.0,
                        y: q.1,
                        heading: to_centre - sign * std::f64::consts::FRAC_PI_2,
                        length_m,
                        curvature_per_m: sign / c.radius_m,
                        straight: false,
                    }
                }
                Some(Shape::Straight(l)) => {
                    let q = l.foot(p0);
                    let mut h = l.direction.1.atan2(l.direction.0);
                    if (h - travel).cos() < 0.0 {
                        h += std::f64::consts::PI;
                    }
                    Element {
                        x: q.0,
                        y: q.1,
                        heading: h,
                        length_m,
                        curvature_per_m: 0.0,
                        straight: true,
                    }
                }
                None => Element {
                    x: p0.0,
                    y: p0.1,
                    heading: travel,
                    length_m,
                    curvature_per_m: 0.0,
                    straight: true,
                },
            }
        })
        .collect()
}

/// The chain's elements as chainage intervals on the profile with their
/// curvature ([`g1::starts`]; the first starts at the first station). An
/// element that projects to no length is dropped.
fn chain_pieces(p: &[ProfilePoint], chain: &[Element], xy: &[(f64, f64)]) -> Vec<(f64, f64, f64)> {
    let first = p[0].s;
    let last = p[p.len() - 1].s;
    let at = |(i, t): (usize, f64)| {
        let j = (i + 1).min(p.len() - 1);
        p[i].s + t * (p[j].s - p[i].s)
    };
    let mut starts: Vec<(f64, usize)> = vec![(first, 0)];
    for (k, st) in g1::starts(chain, xy).into_iter().enumerate().skip(1) {
        let s = at(st);
        if s > starts.last().expect("non-empty").0 + 1e-3 && s < last - 1e-3 {
            starts.push((s, k));
        }
    }
    (0..starts.len())
        .map(|i| {
            let end = starts.get(i + 1).map_or(last, |x| x.0);
            (starts[i].0, end, chain[starts[i].1].curvature_per_m)
        })
        .collect()
}

/// Joins neighbouring straights (a long straight split at max_length_m, or
/// an arc flattened to a straight).
fn join_straights(pieces: Vec<Piece>) -> Vec<Piece> {
    let mut out: Vec<Piece> = Vec::with_capacity(pieces.len());
    for c in pieces {
        if let Some(last) = out.last_mut()
            && last.curvature_per_m == 0.0
            && c.curvature_per_m == 0.0
        {
            last.end_m = c.end_m;
            continue;
        }
        out.push(c);
    }
    out
}

/// Fits z(s) as a continuous piecewise-linear function with knots at the
/// piece boundaries; splits at grade breaks (step 3).
fn elevation(p: &[ProfilePoint], pieces: &mut Vec<Piece>, settings: &SegmentSettings) {
    for _ in 0..64 {
        let knots: Vec<f64> = std::iter::once(pieces[0].start_m)
            .chain(pieces.iter().map(|c| c.end_m))
            .collect();
        let z = linear_spline(p, &knots);
        for (k, c) in pieces.iter_mut().enumerate() {
            c.z_start_m = z[k];
            c.z_end_m = z[k + 1];
        }
        if settings.grade_break_tolerance_m <= 0.0 {
            return;
        }
        // The worst misfit over the whole profile, where a split is allowed.
        let mut worst: Option<(usize, f64, f64)> = None;
        for (k, c) in pieces.iter().enumerate() {
            for q in &p[stations(p, c.start_m, c.end_m)] {
                let t = (q.s - c.start_m) / (c.end_m - c.start_m);
                let dev = (q.z - (c.z_start_m + t * (c.z_end_m - c.z_start_m))).abs();
                let room = q.s - c.start_m >= settings.min_length_m
                    && c.end_m - q.s >= settings.min_length_m;
                if dev > settings.grade_break_tolerance_m && room && worst.is_none_or(|w| dev > w.2)
                {
                    worst = Some((k, q.s, dev));
                }
            }
        }
        let Some((k, s, _)) = worst else { return };
        let mut second = pieces[k];
        pieces[k].end_m = s;
        second.start_m = s;
        pieces.insert(k + 1, second);
    }
}

/// Least-squares knot values of a continuous piecewise-linear z(s) with
/// the given knots (increasing), with a tiny second-difference penalty so
/// that knots with no station between them stay determined.
pub fn linear_spline(p: &[ProfilePoint], knots: &[f64]) -> Vec<f64> {
    let m = knots.len();
    if m < 2 || p.is_empty() {
        return vec![p.first().map_or(0.0, |q| q.z); m];
    }
    let mut a = BandMatrix::zeros(m, 2);
    let mut rhs = vec![0.0f64; m];
    let mut k = 0;
    for q in p {
        while k + 2 < m && q.s > knots[k + 1] {
            k += 1;
        }
        let h = knots[k + 1] - knots[k];
        let t = if h > 0.0 {
            ((q.s - knots[k]) / h).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (w0, w1) = (1.0 - t, t);
        a.add(k, k, w0 * w0);
        a.add(k, k + 1, w0 * w1);
        a.add(k + 1, k + 1, w1 * w1);
        rhs[k] += w0 * q.z;
        rhs[k + 1] += w1 * q.z;
    }
    // λ Σ (z_{k−1} − 2 z_k + z_{k+1})², and every knot pinned as weakly to
    // its nearest station: the system stays definite with empty sections.
    let lambda = 1e-9;
    let w = [1.0, -2.0, 1.0];
    for k in 1..m - 1 {
        for i in 0..3 {
            for j in i..3 {
                a.add(k - 1 + i, k - 1 + j, lambda * w[i] * w[j]);
            }
        }
    }
    for (k, &s) in knots.iter().enumerate() {
        let i = p.partition_point(|q| q.s < s).min(p.len() - 1);
        a.add(k, k, lambda);
        rhs[k] += lambda * p[i].z;
    }
    a.solve(&rhs).unwrap_or_else(|| {
        knots
            .iter()
            .map(|&s| p[p.partition_point(|q| q.s < s).min(p.len() - 1)].z)
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> SegmentSettings {
        SegmentSettings {
            min_length_m: 4.0,
            max_length_m: 400.0,
            section_penalty: 30.0,
            curve_penalty: 20.0,
            straight_curvature_per_m: 5e-4,
            junction_search_m: 15.0,
            grade_break_tolerance_m: 0.0,
        }
    }

    /// Stations every 2 m along straight (100 m) – left arc R = 100 m (80 m)
    /// – straight (100 m), with alternating lateral noise of `noise` metres.
    fn profile(noise: f64) -> Vec<ProfilePoint> {
        let r: f64 = 100.0;
        let mut out = Vec::new();
        let mut k = 0;
        let mut s: f64 = 0.0;
        while s <= 280.0 + 1e-9 {
            let (x, y, h) = if s <= 100.0 {
                (s, 0.0, 0.0)
            } else if s <= 180.0 {
                let a = (s - 100.0) / r;
                (100.0 + r * a.sin(), r * (1.0 - a.cos()), a)
            } else {
                let a = 80.0 / r;
                let (x0, y0) = (100.0 + r * a.sin(), r * (1.0 - a.cos()));
                (x0 + (s - 180.0) * a.cos(), y0 + (s - 180.0) * a.sin(), a)
            };
            // A deterministic noise pattern with no long-range structure.
            let e = noise * [1.0, -0.5, 0.3, -1.1, 0.6, -0.2, 0.9][k % 7];
            out.push(ProfilePoint {
                s,
                x: 440_000.0 + x - e * h.sin(),
                y: 4_474_000.0 + y + e * h.cos(),
                z: 10.0 + 0.05 * s,
            });
            s += 2.0;
            k += 1;
        }
        out
    }

    #[test]
    fn straight_arc_straight_is_found_exactly() {
        let pieces = segment_profile(&profile(0.0), &settings());
        assert_eq!(pieces.len(), 3, "{pieces:?}");
        assert!((pieces[1].start_m - 100.0).abs() < 0.5, "{pieces:?}");
        assert!((pieces[1].end_m - 180.0).abs() < 0.5, "{pieces:?}");
        assert!(
            (1.0 / pieces[1].curvature_per_m - 100.0).abs() < 0.1,
            "{pieces:?}"
        );
        assert_eq!(
            (pieces[0].curvature_per_m, pieces[2].curvature_per_m),
            (0.0, 0.0)
        );
        // z is linear: the spline reproduces it at the boundaries.
        assert!((pieces[1].z_start_m - (10.0 + 0.05 * pieces[1].start_m)).abs() < 1e-6);
    }

    #[test]
    fn straight_arc_straight_is_found_through_noise() {
        let pieces = segment_profile(&profile(0.3), &settings());
        assert_eq!(pieces.len(), 3, "{pieces:?}");
        assert!((pieces[1].start_m - 100.0).abs() < 5.0, "{pieces:?}");
        assert!((pieces[1].end_m - 180.0).abs() < 5.0, "{pieces:?}");
        assert!(
            (1.0 / pieces[1].curvature_per_m - 100.0).abs() < 10.0,
            "{pieces:?}"
        );
    }

    #[test]
    fn grade_breaks_split_at_the_worst_station() {
        let mut p = profile(0.0);
        for q in p.iter_mut() {
            q.z = if q.s <= 140.0 {
                0.1 * q.s
            } else {
                14.0 - 0.1 * (q.s - 140.0)
            };
        }
        let pieces = segment_profile(
            &p,
            &SegmentSettings {
                grade_break_tolerance_m: 0.5,
                ..settings()
            },
        );
        assert_eq!(pieces.len(), 4, "{pieces:?}");
        assert!(pieces.iter().any(|c| c.end_m == 140.0), "{pieces:?}");
    }

    fn circle(r: f64, sweep: f64, spacing: f64) -> Vec<ProfilePoint> {
        let n = (r * sweep / spacing).round() as usize;
        (0..=n)
            .map(|k| {
                let s = k as f64 * spacing;
                let a = s / r;
                ProfilePoint {
                    s,
                    x: r * a.sin(),
                    y: r * (1.0 - a.cos()),
                    z: 0.0,
                }
            })
            .collect()
    }

    #[test]
    fn degenerate_profiles() {
        let one = [ProfilePoint {
            s: 0.0,
            x: 0.0,
            y: 0.0,
            z: 0.0,
        }];
        assert!(segment_profile(&one, &settings()).is_empty());
        // Two stations: one straight.
        let two = [
            one[0],
            ProfilePoint {
                s: 2.0,
                x: 2.0,
                ..one[0]
            },
        ];
        let pieces = segment_profile(&two, &settings());
        assert_eq!(pieces.len(), 1);
        assert_eq!(pieces[0].curvature_per_m, 0.0);
        // A straight only, longer than the longest piece: one straight.
        let line: Vec<ProfilePoint> = (0..=600)
            .map(|k| ProfilePoint {
                s: 2.0 * k as f64,
                x: 1.2 * k as f64,
                y: -1.6 * k as f64,
                z: 0.0,
            })
            .collect();
        let pieces = segment_profile(&line, &settings());
        assert_eq!(pieces.len(), 1, "{pieces:?}");
        assert_eq!(pieces[0].curvature_per_m, 0.0);
        assert_eq!(pieces[0].end_m, 1200.0);
        // A full circle: one curve of its radius.
        let pieces = segment_profile(&circle(30.0, std::f64::consts::TAU, 2.0), &settings());
        assert_eq!(pieces.len(), 1, "{pieces:?}");
        assert!(
            (1.0 / pieces[0].curvature_per_m - 30.0).abs() < 0.05,
            "{pieces:?}"
        );
    }

    #[test]
    fn a_hairpin_tighter_than_the_station_spacing_gives_sane_sections() {
        // 60 m east, a U-turn of radius 0.8 m (stations 2 m apart), 60 m back.
        let mut p = Vec::new();
        for k in 0..=30 {
            p.push((2.0 * k as f64, 0.0));
        }
        p.push((60.8, 0.8));
        for k in 0..=30 {
            p.push((60.0 - 2.0 * k as f64, 1.6));
        }
        let mut s = 0.0;
        let stations: Vec<ProfilePoint> = p
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| {
                if i > 0 {
                    s += (x - p[i - 1].0).hypot(y - p[i - 1].1);
                }
                ProfilePoint { s, x, y, z: 0.0 }
            })
            .collect();
        let pieces = segment_profile(&stations, &settings());
        assert!(!pieces.is_empty());
        let total = stations.last().unwrap().s;
        assert_eq!(pieces[0].start_m, 0.0);
        assert_eq!(pieces.last().unwrap().end_m, total);
        for w in pieces.windows(2) {
            assert_eq!(w[0].end_m, w[1].start_m);
        }
        for c in &pieces {
            assert!(
                c.end_m > c.start_m && c.curvature_per_m.is_finite(),
                "{pieces:?}"
            );
        }
        // The turn is found as a curve, turning left.
        assert!(
            pieces.iter().any(|c| c.curvature_per_m > 0.05),
            "{pieces:?}"
        );
    }

    #[test]
    fn linear_spline_reproduces_a_broken_line() {
        let p: Vec<ProfilePoint> = (0..=50)
            .map(|k| {
                let s = 2.0 * k as f64;
                ProfilePoint {
                    s,
                    x: s,
                    y: 0.0,
                    z: if s < 40.0 {
                        0.1 * s
                    } else {
                        4.0 - 0.05 * (s - 40.0)
                    },
                }
            })
            .collect();
        let z = linear_spline(&p, &[0.0, 40.0, 100.0]);
        assert!(
            (z[0] - 0.0).abs() < 1e-6 && (z[1] - 4.0).abs() < 1e-6 && (z[2] - 1.0).abs() < 1e-6,
            "{z:?}"
        );
        // A knot pair with no station between them stays determined.
        let z = linear_spline(&p, &[0.0, 40.0, 40.5, 100.0]);
        assert!(z.iter().all(|v| v.is_finite()), "{z:?}");
    }
}
