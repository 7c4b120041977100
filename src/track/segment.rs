//! Cutting a draped profile into straights and circular arcs.
//!
//! The road axis is a chain of straights and arcs joined with a common
//! tangent; a digitized centerline is that chain plus lateral noise. Four
//! steps, each a least-squares problem (and a final refit of step 3's chain
//! to the chords the stations were interpolated on, see
//! [`super::g1::fit_to_chords`]):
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
//!    straighten, split, insert a straight, and put in, vary or remove a
//!    clothoid, [`super::spiral`]). A boundary then comes from
//!    every station of both neighbours, not from the few near it, where a
//!    straight and an arc differ by only κδ²/2.
//! 4. **Elevation.** z(s) is fitted as a continuous piecewise-linear
//!    function with knots at the boundaries (least squares over all
//!    stations, a banded system), giving each section's end elevations and
//!    slope; a section is split where the fit misses a station by more than
//!    the grade-break tolerance.
//!
//! Chainage is measured along the fitted chain (`sections.chainage =
//! "axis"`, [`super::g1::axis_chainages`]): the stations' own polyline is
//! longer than the road wherever digitizing noise makes it zig-zag (about
//! σ²/spacing per vertex: +1.9 m over the 5.3 km of the default synthetic
//! survey, +169 m with 1.5 m of noise), and that error would shift every
//! later boundary and lengthen every section.

use super::breakpoints::{
    JUNCTION_ROUNDS, Shape, Span, breakpoints, move_junctions, noise_variance, refit,
};
use super::elevation::elevation;
use super::g1::{self, Element};
use super::refine::Selection;
pub use crate::config::Chainage;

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
    /// How far inside a curve of curvature κ the station sits, per unit κ,
    /// because it was interpolated on a chord of the digitized polyline
    /// (m²; 0 at vertices or for stations on a spline). See
    /// `Centerline::chord_sag_m2`.
    pub chord_sag_m2: f64,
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
    /// What the pieces' chainages measure.
    pub chainage: Chainage,
    /// Try clothoids between lines and arcs (`sections.clothoids`).
    pub clothoids: bool,
}

impl SegmentSettings {
    /// The settings of `[sections]`.
    pub fn from_config(se: &crate::config::SectionsConfig) -> Self {
        SegmentSettings {
            min_length_m: se.min_length_m,
            max_length_m: se.max_length_m,
            section_penalty: se.section_penalty,
            curve_penalty: se.curve_penalty,
            straight_curvature_per_m: se.straight_curvature_per_m,
            junction_search_m: se.junction_search_m,
            grade_break_tolerance_m: se.grade_break_tolerance_m,
            chainage: se.chainage,
            clothoids: se.clothoids,
        }
    }
}

/// The result of [`segment_profile`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Segmentation {
    /// The sections in road order, covering the profile end to end.
    pub pieces: Vec<Piece>,
    /// The chainage of every input station on the pieces' scale (the
    /// stations' own `s` under [`Chainage::Profile`]; along the fitted axis
    /// under [`Chainage::Axis`]), non-decreasing: to draw a piece from the
    /// stations between its ends.
    pub station_chainage_m: Vec<f64>,
    /// Every station's foot on the fitted chain (m, the stations' frame):
    /// the road as fitted, to draw the sections with.
    pub station_on_axis: Vec<(f64, f64)>,
    /// How far the stations scatter about the chain the model selection
    /// chose (m): the robust σ of [`robust_variance`], the digitizing noise
    /// as the stations carry it (interpolation between vertices lowers it
    /// below the vertices' own). 0 without a fit.
    pub station_scatter_m: f64,
    /// The fitted tangent-continuous chain the pieces were cut from, in the
    /// stations' frame (for its uncertainty, [`crate::track::bound`]).
    pub chain: Vec<Element>,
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
    /// The element of [`Segmentation::chain`] the piece lies on (the first
    /// of them for straights joined across elements).
    pub element: usize,
}

/// Segments the profile. A profile of fewer than two stations gives no
/// section; callers report that.
pub fn segment_profile(p: &[ProfilePoint], settings: &SegmentSettings) -> Segmentation {
    if p.len() < 2 {
        return Segmentation {
            pieces: Vec::new(),
            station_chainage_m: p.iter().map(|q| q.s).collect(),
            station_on_axis: p.iter().map(|q| (q.x, q.y)).collect(),
            station_scatter_m: 0.0,
            chain: Vec::new(),
        };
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
        clothoids: settings.clothoids,
    };
    selection.run(&mut chain, &xy);
    let n_el = chain.len();
    g1::fit(&mut chain, &xy, 0..n_el, 100);
    // Stations interpolated on the chords of the digitized polyline sit
    // inside every curve by their chord's sag. The structure is chosen on
    // the stations as they are (with the sag in the selection too, F1 and
    // t_final came out worse on the synthetic seeds); the final numbers
    // are fitted to the chords.
    let sag: Vec<f64> = p.iter().map(|q| q.chord_sag_m2).collect();
    if sag.iter().any(|c| *c > 0.0) {
        g1::fit_to_chords(&mut chain, &xy, &sag, 0..n_el, 100);
    }
    // Chainage: along the fitted axis, or the stations' own.
    let on = g1::axis_chainages(&chain, &xy);
    let (stations, spans) = match settings.chainage {
        Chainage::Axis => {
            let on_axis: Vec<ProfilePoint> = p
                .iter()
                .zip(&on.chainage_m)
                .map(|(q, &s)| ProfilePoint {
                    s: p[0].s + s,
                    ..*q
                })
                .collect();
            let starts = on.element_start_m.iter().map(|s| p[0].s + s);
            let spans = intervals(&on_axis, &chain, starts);
            (on_axis, spans)
        }
        Chainage::Profile => (p.to_vec(), chain_pieces(p, &chain, &xy)),
    };
    let mut pieces: Vec<Piece> = spans
        .into_iter()
        .map(|(start_m, end_m, k, element)| Piece {
            start_m,
            end_m,
            curvature_per_m: if k.abs() >= settings.straight_curvature_per_m {
                k
            } else {
                0.0
            },
            z_start_m: 0.0,
            z_end_m: 0.0,
            element,
        })
        .collect();
    pieces = join_straights(pieces);
    elevation(&stations, &mut pieces, settings);
    Segmentation {
        pieces,
        station_chainage_m: stations.iter().map(|q| q.s).collect(),
        station_on_axis: on.foot,
        station_scatter_m: selection.sigma2.sqrt(),
        chain,
    }
}

/// The noise the fitted chain leaves: the median squared residual over
/// its χ²₁ median (0.455), robust to a stretch the chain fits badly. The
/// σ² of the model selection ([`Selection::sigma2`]).
pub fn robust_variance(chain: &[Element], xy: &[(f64, f64)]) -> f64 {
    let mut r2 = g1::squared_offsets(chain, xy);
    if r2.is_empty() {
        return 1e-4;
    }
    r2.sort_by(f64::total_cmp);
    (r2[r2.len() / 2] / 0.455).max(1e-6)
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
            // Direction of travel over the span (start to end station).
            let travel = (p1.1 - p0.1).atan2(p1.0 - p0.0);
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
                        curvature_rate_per_m2: 0.0,
                        clothoid: false,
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
                        curvature_rate_per_m2: 0.0,
                        clothoid: false,
                    }
                }
                None => Element::new(p0.0, p0.1, travel, length_m, 0.0),
            }
        })
        .collect()
}

/// The chain's elements as chainage intervals on the profile with their
/// curvature ([`g1::starts`]; the first starts at the first station).
fn chain_pieces(
    p: &[ProfilePoint],
    chain: &[Element],
    xy: &[(f64, f64)],
) -> Vec<(f64, f64, f64, usize)> {
    let at = |(i, t): (usize, f64)| {
        let j = (i + 1).min(p.len() - 1);
        p[i].s + t * (p[j].s - p[i].s)
    };
    intervals(p, chain, g1::starts(chain, xy).into_iter().map(at))
}

/// (start, end, curvature) of each element from its start chainage: the
/// first starts at the first station, the last ends at the last; an element
/// within a millimetre of its predecessor's start, or past the last
/// station, is dropped.
fn intervals(
    p: &[ProfilePoint],
    chain: &[Element],
    starts: impl IntoIterator<Item = f64>,
) -> Vec<(f64, f64, f64, usize)> {
    let first = p[0].s;
    let last = p[p.len() - 1].s;
    let mut kept: Vec<(f64, usize)> = vec![(first, 0)];
    for (k, s) in starts.into_iter().enumerate().skip(1) {
        if s > kept.last().expect("non-empty").0 + 1e-3 && s < last - 1e-3 {
            kept.push((s, k));
        }
    }
    (0..kept.len())
        .map(|i| {
            let end = kept.get(i + 1).map_or(last, |x| x.0);
            let k = kept[i].1;
            (kept[i].0, end, chain[k].curvature_per_m, k)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn pieces_of(p: &[ProfilePoint], settings: &SegmentSettings) -> Vec<Piece> {
        segment_profile(p, settings).pieces
    }

    fn settings() -> SegmentSettings {
        SegmentSettings {
            min_length_m: 4.0,
            max_length_m: 400.0,
            section_penalty: 30.0,
            curve_penalty: 20.0,
            straight_curvature_per_m: 5e-4,
            junction_search_m: 15.0,
            grade_break_tolerance_m: 0.0,
            chainage: Chainage::Axis,
            clothoids: false,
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
                chord_sag_m2: 0.0,
            });
            s += 2.0;
            k += 1;
        }
        out
    }

    #[test]
    fn straight_arc_straight_is_found_exactly() {
        let pieces = pieces_of(&profile(0.0), &settings());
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
        let pieces = pieces_of(&profile(0.3), &settings());
        assert_eq!(pieces.len(), 3, "{pieces:?}");
        assert!((pieces[1].start_m - 100.0).abs() < 5.0, "{pieces:?}");
        assert!((pieces[1].end_m - 180.0).abs() < 5.0, "{pieces:?}");
        assert!(
            (1.0 / pieces[1].curvature_per_m - 100.0).abs() < 10.0,
            "{pieces:?}"
        );
    }

    #[test]
    fn axis_chainage_measures_the_road_not_the_zigzag() {
        // The noisy stations with chainage as ingest gives it: the length
        // of their own polyline, which the zig-zag makes longer than 280 m.
        let mut p = profile(0.3);
        let mut s = 0.0;
        for i in 1..p.len() {
            s += (p[i].x - p[i - 1].x).hypot(p[i].y - p[i - 1].y);
            p[i].s = s;
        }
        assert!(s > 283.0, "{s}");
        let axis = pieces_of(&p, &settings());
        let on_profile = pieces_of(
            &p,
            &SegmentSettings {
                chainage: Chainage::Profile,
                ..settings()
            },
        );
        assert_eq!(axis.len(), 3, "{axis:?}");
        assert_eq!(on_profile.len(), 3, "{on_profile:?}");
        assert_eq!(on_profile[2].end_m, s);
        // Along the axis: the true lengths 100, 80 and 100 m.
        for (c, (a, b)) in axis
            .iter()
            .zip([(0.0, 100.0), (100.0, 180.0), (180.0, 280.0)])
        {
            assert!(
                (c.start_m - a).abs() < 2.0 && (c.end_m - b).abs() < 2.0,
                "{axis:?}"
            );
        }
        // Along the polyline the curve's end is several metres late.
        assert!(on_profile[1].end_m > 182.0, "{on_profile:?}");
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
        let pieces = pieces_of(
            &p,
            &SegmentSettings {
                grade_break_tolerance_m: 0.5,
                ..settings()
            },
        );
        assert_eq!(pieces.len(), 4, "{pieces:?}");
        assert!(
            pieces.iter().any(|c| (c.end_m - 140.0).abs() < 1e-6),
            "{pieces:?}"
        );
    }

    #[test]
    fn one_bad_station_is_not_a_grade_break() {
        let mut p = profile(0.0);
        for q in p.iter_mut() {
            q.z = 0.05 * q.s;
        }
        // One station draped 0.8 m low (a hole in the ground points).
        let k = p.len() / 3;
        p[k].z -= 0.8;
        let settings = SegmentSettings {
            grade_break_tolerance_m: 0.5,
            ..settings()
        };
        let without = {
            let mut clean = p.clone();
            clean[k].z += 0.8;
            pieces_of(&clean, &settings).len()
        };
        assert_eq!(pieces_of(&p, &settings).len(), without);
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
                    chord_sag_m2: 0.0,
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
            chord_sag_m2: 0.0,
        }];
        assert!(pieces_of(&one, &settings()).is_empty());
        // Two stations: one straight.
        let two = [
            one[0],
            ProfilePoint {
                s: 2.0,
                x: 2.0,
                ..one[0]
            },
        ];
        let pieces = pieces_of(&two, &settings());
        assert_eq!(pieces.len(), 1);
        assert_eq!(pieces[0].curvature_per_m, 0.0);
        // A straight only, longer than the longest piece: one straight.
        let line: Vec<ProfilePoint> = (0..=600)
            .map(|k| ProfilePoint {
                s: 2.0 * k as f64,
                x: 1.2 * k as f64,
                y: -1.6 * k as f64,
                z: 0.0,
                chord_sag_m2: 0.0,
            })
            .collect();
        let pieces = pieces_of(&line, &settings());
        assert_eq!(pieces.len(), 1, "{pieces:?}");
        assert_eq!(pieces[0].curvature_per_m, 0.0);
        assert_eq!(pieces[0].end_m, 1200.0);
        // A full circle: one curve of its radius.
        let pieces = pieces_of(&circle(30.0, std::f64::consts::TAU, 2.0), &settings());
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
                ProfilePoint {
                    s,
                    x,
                    y,
                    z: 0.0,
                    chord_sag_m2: 0.0,
                }
            })
            .collect();
        let seg = segment_profile(&stations, &settings());
        let pieces = seg.pieces;
        assert!(!pieces.is_empty());
        // Along the fitted axis the turn is a half circle, so the road is a
        // little longer than the stations' polyline cutting across it.
        let total = *seg.station_chainage_m.last().unwrap();
        let polyline = stations.last().unwrap().s;
        assert!(
            total > polyline && total < polyline + 1.0,
            "{total} vs {polyline}"
        );
        assert!(seg.station_chainage_m.windows(2).all(|w| w[0] <= w[1]));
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
}
