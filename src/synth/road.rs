//! The synthetic road's truth as an [`Alignment`]: the table's lines and
//! arcs, with clothoid transitions and parabolic vertical curves inserted
//! as a designer does, or a seeded road of clothoids only.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::alignment::{Alignment, PlanElement, StartPose, VerticalElement};
use crate::config::{SynthConfig, SynthRoad, Transitions};
use crate::error::{Error, Result};
use crate::track::SectionTable;

/// Largest share of an element a transition or vertical curve may take at
/// one end, so that every element keeps some of its length.
const MAX_TAKE: f64 = 0.49;

/// What the road builder did, for the summary.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RoadFacts {
    /// Clothoids inserted at curvature jumps.
    pub transitions: usize,
    /// Of those, how many the neighbours were too short for (A below the rule).
    pub transitions_shortened: usize,
    /// Vertical curves inserted at grade changes.
    pub vertical_curves: usize,
}

/// The truth alignment of `[synth]` from the table `table`, starting at `start`.
pub fn truth_alignment(
    sy: &SynthConfig,
    table: &SectionTable,
    start: StartPose,
) -> Result<(Alignment, RoadFacts)> {
    let base = Alignment::from_table(table, start)?;
    let mut facts = RoadFacts::default();
    let plan = match sy.road {
        SynthRoad::Table => with_transitions(sy, base.plan(), &mut facts),
        SynthRoad::Smooth => smooth_plan(sy, base.length_m()),
    };
    let profile = with_vertical_curves(sy.vertical_curve_k_m, base.profile(), &mut facts);
    let a =
        Alignment::new(start, plan, profile).map_err(|e| Error::config("synth", e.to_string()))?;
    Ok((a, facts))
}

/// The clothoid parameter A (m) the rule asks for between curvatures `k_a`
/// and `k_b` (1/m), `None` when there are no transitions.
///
/// The lateral acceleration v²κ changes by v²|Δκ| over the transition's
/// time L/v, so its jerk is J = v³|Δκ|/L, and with A² = L/|Δκ| the limit
/// reads A² ≥ v³/J (Norma 3.1-IC §4.4's L ≥ V/(46.656 J)·V²/R with V in
/// km/h, here without the superelevation credit, which only shortens it).
/// Norma 3.1-IC's visual condition, a turn of at least 1/18 rad on the
/// transition into radius R (L/(2R) ≥ 1/18), is A ≥ R/3.
pub fn transition_parameter_m(sy: &SynthConfig, k_a: f64, k_b: f64) -> Option<f64> {
    let v_mps = sy.design_speed_kmh / 3.6;
    let jerk = (v_mps.powi(3) / sy.lateral_jerk_mps3).sqrt();
    match sy.transitions {
        Transitions::Off => None,
        Transitions::Jerk => Some(jerk),
        Transitions::Norm => {
            let k_max = k_a.abs().max(k_b.abs());
            Some(jerk.max(1.0 / (3.0 * k_max)))
        }
    }
}

/// The plan with a clothoid centred on every curvature jump, half taken
/// from each neighbour. The area under κ(s) is kept (the clothoid's mean
/// curvature is the jumps' mean), so every heading past a transition is
/// the table's; the arc moves inside by the classical shift L²/(24R) and
/// the road after it by at most twice that.
fn with_transitions(
    sy: &SynthConfig,
    plan: &[PlanElement],
    facts: &mut RoadFacts,
) -> Vec<PlanElement> {
    // Length of the clothoid at each junction (between element i and i+1).
    let lengths: Vec<f64> = plan
        .windows(2)
        .map(|w| {
            let (ka, kb) = (w[0].curvature_final_per_m, w[1].curvature_ini_per_m);
            let Some(a) = transition_parameter_m(sy, ka, kb).filter(|_| ka != kb) else {
                return 0.0;
            };
            let wanted = a * a * (kb - ka).abs();
            let room = 2.0 * MAX_TAKE * w[0].length_m.min(w[1].length_m);
            facts.transitions += 1;
            if wanted > room {
                facts.transitions_shortened += 1;
            }
            wanted.min(room)
        })
        .collect();
    let mut out = Vec::with_capacity(plan.len() * 2);
    let mut s = 0.0;
    for (i, e) in plan.iter().enumerate() {
        let before = if i > 0 { lengths[i - 1] / 2.0 } else { 0.0 };
        let after = lengths.get(i).map_or(0.0, |l| l / 2.0);
        let core = e.length_m - before - after;
        out.push(PlanElement {
            s_ini_m: s,
            length_m: core,
            ..*e
        });
        s += core;
        if let Some(&l) = lengths.get(i).filter(|&&l| l > 0.0) {
            out.push(PlanElement {
                s_ini_m: s,
                length_m: l,
                curvature_ini_per_m: e.curvature_final_per_m,
                curvature_final_per_m: plan[i + 1].curvature_ini_per_m,
            });
            s += l;
        }
    }
    out
}

/// A road `length_m` long whose curvature is never constant: bends of two
/// clothoids (0 → ±1/R → 0), alternating left and right, R log-uniform
/// between `smooth_min_radius_m` and 400 m, each half 15–60 m long.
fn smooth_plan(sy: &SynthConfig, length_m: f64) -> Vec<PlanElement> {
    // Its own stream, so that the survey's draws keep their order.
    let mut rng = ChaCha8Rng::seed_from_u64(sy.seed ^ 0x005e_ed0f_c10d);
    let r_min = sy.smooth_min_radius_m;
    let r_max = 400.0_f64.max(r_min);
    let mut out = Vec::new();
    let (mut s, mut side) = (0.0, 1.0);
    while s < length_m {
        let radius = r_min * (r_max / r_min).powf(rng.random::<f64>());
        let peak = side / radius;
        side = -side;
        for (k0, k1) in [(0.0, peak), (peak, 0.0)] {
            let want = 15.0 + 45.0 * rng.random::<f64>();
            let l = want.min(length_m - s);
            if l <= 1e-9 {
                break;
            }
            // A truncated last clothoid ends at its curvature there.
            let k_end = k0 + (k1 - k0) * (l / want);
            out.push(PlanElement {
                s_ini_m: s,
                length_m: l,
                curvature_ini_per_m: k0,
                curvature_final_per_m: k_end,
            });
            s += l;
        }
    }
    out
}

/// The profile with a parabola of length K·|Δg| centred on every grade
/// change, half taken from each neighbour. A parabola tangent to both
/// grades and centred on their intersection ends on the second grade's
/// line, so the profile past it is unchanged.
fn with_vertical_curves(
    k_m: f64,
    profile: &[VerticalElement],
    facts: &mut RoadFacts,
) -> Vec<VerticalElement> {
    let lengths: Vec<f64> = profile
        .windows(2)
        .map(|w| {
            let dg = w[1].grade_ini - w[0].grade_final;
            if k_m <= 0.0 || dg == 0.0 {
                return 0.0;
            }
            facts.vertical_curves += 1;
            let room = 2.0 * MAX_TAKE * w[0].length_m.min(w[1].length_m);
            (k_m * dg.abs()).min(room)
        })
        .collect();
    if lengths.iter().all(|&l| l == 0.0) {
        return profile.to_vec();
    }
    let mut out = Vec::with_capacity(profile.len() * 2);
    for (i, v) in profile.iter().enumerate() {
        let before = if i > 0 { lengths[i - 1] / 2.0 } else { 0.0 };
        let after = lengths.get(i).map_or(0.0, |l| l / 2.0);
        out.push(VerticalElement {
            s_ini_m: v.s_ini_m + before,
            length_m: v.length_m - before - after,
            z_ini_m: v.z_at(before),
            ..*v
        });
        if let Some(&l) = lengths.get(i).filter(|&&l| l > 0.0) {
            out.push(VerticalElement {
                s_ini_m: v.s_final_m() - l / 2.0,
                length_m: l,
                z_ini_m: v.z_at(v.length_m - l / 2.0),
                grade_ini: v.grade_final,
                grade_final: profile[i + 1].grade_ini,
            });
        }
    }
    out
}
