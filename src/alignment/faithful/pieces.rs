//! Cutting an alignment into constant pieces and simulating the result.
//!
//! The road is first split at every plan and profile boundary into
//! *intervals*, each inside one plan element and one profile element. An
//! interval whose curvature and grade are both constant is *constant*: one
//! section holds it exactly. Any other interval is cut into dyadic pieces:
//! piece `i` of depth `d` covers the fractions `[i, i + 1] / 2^d` of it, so
//! that the pieces of every cut are unions of the pieces of any finer cut
//! and their ends are the same floating-point numbers at every depth.

use crate::alignment::{Alignment, PlanElement};
use crate::config::TrackConfig;
use crate::error::{Error, Result};
use crate::sim::section::{Segment, SegmentSink};
use crate::sim::{Options, Outcome, Recorder, simulate_with};
use crate::track::{Section, SectionTable, Track};
use crate::vehicle::Vehicle;

/// Boundaries of plan and profile closer than this are one cut (m), as the
/// alignment joins its chains within 1e-6 m.
const MERGE_M: f64 = 1e-6;

/// Below this |mean curvature| a piece is a straight (1/m): R > 1000 km,
/// where no car is limited by the curve and a radius would only overflow.
const STRAIGHT_CURVATURE_PER_M: f64 = 1e-9;

/// A stretch of road inside one profile element and one plan element (or
/// one run of curvature-continuous clothoids).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Chainage of the start (m).
    pub s0_m: f64,
    /// Chainage of the end (m).
    pub s1_m: f64,
    /// Curvature or grade varies along it.
    pub variable: bool,
}

impl Interval {
    /// Length (m).
    pub fn length_m(&self) -> f64 {
        self.s1_m - self.s0_m
    }

    /// Chainage of the dyadic point `i / 2^depth` (the end exactly at i = 2^depth).
    pub fn point_m(&self, index: u64, depth: u32) -> f64 {
        let n = 1u64 << depth;
        if index >= n {
            self.s1_m
        } else {
            // i / 2^d is exact in f64, so equal fractions give equal chainages.
            self.s0_m + self.length_m() * (index as f64 / n as f64)
        }
    }
}

/// The intervals of an alignment, in chainage order. A run of short
/// clothoids joined with continuous curvature (a smoothed axis, a road
/// through its nodes: a clothoid per metre) is one interval, so that a
/// piece may span several of them where the speed envelope allows (on
/// CS-340's smoothed axis, 17,461 sections against 25,177).
pub fn intervals(alignment: &Alignment) -> Vec<Interval> {
    let plan = alignment.plan();
    let mut cuts: Vec<f64> = plan
        .iter()
        .enumerate()
        .filter(|&(k, e)| k == 0 || !continues(&plan[k - 1], e))
        .map(|(_, e)| e.s_ini_m)
        .chain(alignment.profile().iter().map(|e| e.s_ini_m))
        .collect();
    cuts.sort_by(f64::total_cmp);
    cuts.dedup_by(|later, kept| (*later - *kept).abs() < MERGE_M);
    let end = alignment.length_m();
    cuts.retain(|&s| s < end - MERGE_M);
    cuts.push(end);
    cuts.windows(2)
        .map(|w| {
            let mid = 0.5 * (w[0] + w[1]);
            let plan = &alignment.plan()[alignment.plan_index(mid)];
            let profile = &alignment.profile()[alignment.profile_index(mid)];
            Interval {
                s0_m: w[0],
                s1_m: w[1],
                variable: plan.curvature_ini_per_m != plan.curvature_final_per_m
                    || profile.is_vertical_curve(),
            }
        })
        .collect()
}

/// Clothoids shorter than this join their curvature-continuous neighbours
/// in one interval (m). Longer ones stay intervals of their own: a dyadic
/// cut of each fits the envelope better than one of their union (on the
/// sine road of tests/faithful_table.rs, 3,146 pieces against 3,685).
const JOIN_SHORTER_THAN_M: f64 = 4.0;

/// True where clothoid `b` continues clothoid `a` with the curvature `a`
/// ends on, and one of them is short.
fn continues(a: &PlanElement, b: &PlanElement) -> bool {
    let clothoid = |e: &PlanElement| e.curvature_ini_per_m != e.curvature_final_per_m;
    let (ka, kb) = (a.curvature_final_per_m, b.curvature_ini_per_m);
    clothoid(a)
        && clothoid(b)
        && a.length_m.min(b.length_m) < JOIN_SHORTER_THAN_M
        && (ka - kb).abs() <= 1e-12 + 1e-9 * ka.abs().max(kb.abs())
}

/// The plan elements [a, b] lies on, (first, last): the one `a` starts in
/// and the one `b` ends in (not the next one, which starts at `b`).
fn element_span(alignment: &Alignment, a: f64, b: f64) -> (usize, usize) {
    let plan = alignment.plan();
    let mut j = alignment.plan_index(b);
    let mut i = alignment.plan_index(a).min(j);
    while i < j && plan[i].s_final_m() <= a {
        i += 1;
    }
    while j > i && plan[j].s_ini_m >= b {
        j -= 1;
    }
    (i, j)
}

/// The plan's curvature at `a`, at `b` and at every element join between
/// them (the extremes of a piecewise-linear curvature lie among them).
pub fn curvature_breaks(alignment: &Alignment, a: f64, b: f64) -> Vec<f64> {
    let plan = alignment.plan();
    let (i, j) = element_span(alignment, a, b);
    let at = |k: usize, s: f64| plan[k].curvature_at(s - plan[k].s_ini_m);
    let mut out = vec![at(i, a)];
    for e in &plan[i + 1..=j] {
        if e.s_ini_m > a && e.s_ini_m < b {
            out.push(e.curvature_ini_per_m);
        }
    }
    out.push(at(j, b));
    out
}

/// One constant piece: dyadic part `index` of depth `depth` of an interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Piece {
    /// Index of the interval.
    pub interval: usize,
    /// Dyadic depth (0 = the whole interval).
    pub depth: u32,
    /// Index among the 2^depth parts.
    pub index: u64,
}

impl Piece {
    /// The two halves of this piece.
    pub fn halves(self) -> [Piece; 2] {
        let child = |index| Piece {
            interval: self.interval,
            depth: self.depth + 1,
            index,
        };
        [child(2 * self.index), child(2 * self.index + 1)]
    }

    /// Start and end chainage (m).
    pub fn span_m(&self, intervals: &[Interval]) -> (f64, f64) {
        let iv = &intervals[self.interval];
        (
            iv.point_m(self.index, self.depth),
            iv.point_m(self.index + 1, self.depth),
        )
    }
}

/// Every interval cut into 2^depth(interval) pieces, in chainage order.
pub fn dyadic_cut(intervals: &[Interval], depth: impl Fn(usize) -> u32) -> Vec<Piece> {
    let mut pieces = Vec::new();
    for k in 0..intervals.len() {
        let d = depth(k);
        pieces.extend((0..1u64 << d).map(|index| Piece {
            interval: k,
            depth: d,
            index,
        }));
    }
    pieces
}

/// The canonical section table of a cut: contiguous chainage, z at piece
/// ends from the alignment, each piece's radius from its mean curvature
/// (curvature is linear in chainage inside a plan element, so the mean is
/// the curvature at the middle) and its grade the chord's. Grip and posted
/// speed are left to the `[track]` defaults.
pub fn table_of(
    alignment: &Alignment,
    intervals: &[Interval],
    pieces: &[Piece],
) -> Result<SectionTable> {
    let mut sections = Vec::with_capacity(pieces.len());
    for (n, p) in pieces.iter().enumerate() {
        let (a, b) = p.span_m(intervals);
        let id = u32::try_from(n + 1).map_err(|_| Error::Argument {
            what: "faithful table",
            message: format!("{} pieces do not fit u32 section ids", pieces.len()),
        })?;
        sections.push(section(alignment, id, a, b));
    }
    SectionTable::new(sections, "faithful table".as_ref())
}

/// The section over [a, b] (inside one interval).
pub fn section(alignment: &Alignment, id: u32, a: f64, b: f64) -> Section {
    Section {
        id,
        x_ini_m: a,
        x_final_m: b,
        z_ini_m: alignment.z_at(a),
        z_final_m: alignment.z_at(b),
        radius_m: radius_of(alignment, a, b),
        mu_x: None,
        mu_y: None,
        v_posted_kmh: None,
    }
}

/// Signed radius of the mean curvature over [a, b]: inside one element the
/// curvature at the middle (it is linear), across several the turn over
/// the length (each element's ∫κ = L·(κ₀ + κ₁)/2 over its part).
fn radius_of(alignment: &Alignment, a: f64, b: f64) -> Option<f64> {
    let plan = alignment.plan();
    let (i, j) = element_span(alignment, a, b);
    let k = if i == j {
        let e = &plan[i];
        if e.curvature_ini_per_m == e.curvature_final_per_m {
            e.curvature_ini_per_m
        } else {
            0.5 * (e.curvature_at(a - e.s_ini_m) + e.curvature_at(b - e.s_ini_m))
        }
    } else {
        let turn: f64 = plan[i..=j]
            .iter()
            .map(|e| {
                let (u0, u1) = (
                    (a - e.s_ini_m).clamp(0.0, e.length_m),
                    (b - e.s_ini_m).clamp(0.0, e.length_m),
                );
                0.5 * (e.curvature_at(u0) + e.curvature_at(u1)) * (u1 - u0)
            })
            .sum();
        turn / (b - a)
    };
    (k.abs() >= STRAIGHT_CURVATURE_PER_M).then(|| 1.0 / k)
}

/// Time and battery energy of every section of one run.
#[derive(Debug, Clone, Default)]
pub struct PerSection {
    /// Time in section i (s).
    pub time_s: Vec<f64>,
    /// Battery energy in section i (J).
    pub energy_j: Vec<f64>,
    /// Speed entering section i (m/s).
    pub v_in_ms: Vec<f64>,
    current: usize,
    fresh: bool,
}

impl SegmentSink for PerSection {
    fn segment(&mut self, seg: &Segment) {
        let i = self.current;
        self.time_s[i] += seg.int.t;
        self.energy_j[i] += seg.energy_j;
        if self.fresh {
            self.v_in_ms[i] = seg.v0;
            self.fresh = false;
        }
    }
}

impl Recorder for PerSection {
    fn begin_section(&mut self, index: usize, _id: u32, _s0_m: f64) {
        self.current = index;
        self.fresh = true;
    }
}

/// A table simulated, with what each of its sections took.
#[derive(Debug, Clone)]
pub struct Run {
    /// The whole run.
    pub outcome: Outcome,
    /// Per section.
    pub per_section: PerSection,
}

/// Simulates `table` on the `[track]` defaults, recording each section.
pub fn run_table(
    table: &SectionTable,
    defaults: &TrackConfig,
    vehicle: &Vehicle,
    options: &Options,
) -> Result<Run> {
    let track = Track::from_table(table, defaults);
    let n = track.sections.len();
    let mut per_section = PerSection {
        time_s: vec![0.0; n],
        energy_j: vec![0.0; n],
        v_in_ms: vec![0.0; n],
        current: 0,
        fresh: false,
    };
    let outcome = simulate_with(&track, vehicle, options, &mut per_section)?;
    Ok(Run {
        outcome,
        per_section,
    })
}

/// Simulates a cut of the alignment.
pub fn run_cut(
    alignment: &Alignment,
    intervals: &[Interval],
    pieces: &[Piece],
    defaults: &TrackConfig,
    vehicle: &Vehicle,
    options: &Options,
) -> Result<Run> {
    let table = table_of(alignment, intervals, pieces)?;
    run_table(&table, defaults, vehicle, options)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alignment::{PlanElement, StartPose, VerticalElement};
    use crate::config::Config;

    fn road() -> Alignment {
        let plan = |s, l, k0, k1| PlanElement {
            s_ini_m: s,
            length_m: l,
            curvature_ini_per_m: k0,
            curvature_final_per_m: k1,
        };
        let start = StartPose {
            x_m: 0.0,
            y_m: 0.0,
            heading_rad: 0.0,
        };
        Alignment::new(
            start,
            vec![
                plan(0.0, 100.0, 0.0, 0.0),
                plan(100.0, 50.0, 0.0, 0.02),
                plan(150.0, 80.0, 0.02, 0.02),
            ],
            vec![
                VerticalElement {
                    s_ini_m: 0.0,
                    length_m: 130.0,
                    z_ini_m: 10.0,
                    grade_ini: 0.05,
                    grade_final: 0.05,
                },
                VerticalElement {
                    s_ini_m: 130.0,
                    length_m: 100.0,
                    z_ini_m: 16.5,
                    grade_ini: 0.05,
                    grade_final: -0.03,
                },
            ],
        )
        .unwrap()
    }

    /// 40 clothoids of 1 m, κ = 0.001·k at metre k (continuous), on a line
    /// of 10 m, a level profile.
    fn metre_clothoids() -> Alignment {
        let mut plan = vec![PlanElement {
            s_ini_m: 0.0,
            length_m: 10.0,
            curvature_ini_per_m: 0.0,
            curvature_final_per_m: 0.0,
        }];
        for k in 0..40 {
            plan.push(PlanElement {
                s_ini_m: 10.0 + f64::from(k),
                length_m: 1.0,
                curvature_ini_per_m: 0.001 * f64::from(k) + 0.001,
                curvature_final_per_m: 0.001 * f64::from(k) + 0.002,
            });
        }
        let start = StartPose {
            x_m: 0.0,
            y_m: 0.0,
            heading_rad: 0.0,
        };
        let profile = vec![VerticalElement {
            s_ini_m: 0.0,
            length_m: 50.0,
            z_ini_m: 0.0,
            grade_ini: 0.0,
            grade_final: 0.0,
        }];
        Alignment::new(start, plan, profile).unwrap()
    }

    #[test]
    fn short_continuous_clothoids_are_one_interval() {
        let a = metre_clothoids();
        let ivs = intervals(&a);
        // The line's end is a curvature jump (0 → 0.001): a cut; the 40
        // clothoids join continuously: one interval.
        let spans: Vec<_> = ivs.iter().map(|i| (i.s0_m, i.s1_m, i.variable)).collect();
        assert_eq!(spans, [(0.0, 10.0, false), (10.0, 50.0, true)]);
        // A piece over several of them: the mean curvature, ∫κ / length,
        // here κ linear in s from 0.001 at 10 m: mean over [12, 30] is κ(21).
        let r = section(&a, 1, 12.0, 30.0).radius_m.unwrap();
        assert!((1.0 / r - 0.012).abs() < 1e-12, "{}", 1.0 / r);
        // The extremes the envelope sees over [12.5, 14.5]: the ends and the
        // joins at 13 and 14 m.
        let ks = curvature_breaks(&a, 12.5, 14.5);
        let want = [0.0035, 0.004, 0.005, 0.0055];
        assert!(
            ks.iter().zip(want).all(|(k, w)| (k - w).abs() < 1e-12),
            "{ks:?}"
        );
        // A piece ending exactly at a join sees only its own element.
        assert_eq!(curvature_breaks(&a, 13.0, 14.0).len(), 2);
    }

    #[test]
    fn dyadic_points_are_the_same_numbers_at_every_depth() {
        let iv = Interval {
            s0_m: 3.7,
            s1_m: 123.456,
            variable: true,
        };
        for d in 0..12 {
            assert_eq!(iv.point_m(0, d), iv.s0_m);
            assert_eq!(iv.point_m(1 << d, d), iv.s1_m);
            for i in 0..=(1u64 << d) {
                assert_eq!(iv.point_m(i, d), iv.point_m(2 * i, d + 1), "{i}/2^{d}");
            }
        }
    }

    #[test]
    fn intervals_split_at_plan_and_profile_boundaries() {
        let ivs = intervals(&road());
        let spans: Vec<_> = ivs.iter().map(|i| (i.s0_m, i.s1_m, i.variable)).collect();
        assert_eq!(
            spans,
            [
                (0.0, 100.0, false),
                (100.0, 130.0, true),
                (130.0, 150.0, true),
                (150.0, 230.0, true)
            ]
        );
    }

    #[test]
    fn a_piece_takes_its_mean_curvature_and_its_chord() {
        let a = road();
        // The clothoid 0 → 0.02 over [100, 150]: its first half has mean 0.005.
        let s = section(&a, 1, 100.0, 125.0);
        assert!((s.radius_m.unwrap() - 200.0).abs() < 1e-9);
        assert_eq!(section(&a, 1, 0.0, 100.0).radius_m, None);
        // The chord of the vertical curve keeps the climb exactly.
        let s = section(&a, 1, 130.0, 230.0);
        assert!((s.z_final_m - (16.5 + 0.01 * 100.0)).abs() < 1e-12);
    }

    #[test]
    fn per_section_records_sum_to_the_run() {
        let a = road();
        let ivs = intervals(&a);
        let cut = dyadic_cut(&ivs, |k| if ivs[k].variable { 3 } else { 0 });
        assert_eq!(cut.len(), 1 + 3 * 8);
        let config = Config::default();
        let vehicle = Vehicle::from_config(&config);
        let run = run_cut(
            &a,
            &ivs,
            &cut,
            &config.track,
            &vehicle,
            &Options::from_config(&config),
        )
        .unwrap();
        let t: f64 = run.per_section.time_s.iter().sum();
        let e: f64 = run.per_section.energy_j.iter().sum();
        assert!((t - run.outcome.t_final_s).abs() <= 1e-9 * t);
        assert!((e - run.outcome.e_c_j).abs() <= 1e-9 * e.abs());
        assert_eq!(run.per_section.v_in_ms[0], vehicle.initial_speed_ms);
    }
}
