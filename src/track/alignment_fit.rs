//! The segmentation as an [`Alignment`]: the fitted chain's lines, arcs
//! and clothoids as plan elements, the vertical fit's grades and vertical
//! curves as profile elements ([`super::vertical`]), and each element's
//! standard deviations at the Cramér–Rao bound of the chain
//! ([`super::bound::element_bounds`]) and of the vertical least squares.
//!
//! Chainage is along the fitted axis from the first station's foot (the
//! alignment's s = 0), whatever `sections.chainage` says for the table.

use super::bound::element_bounds;
use super::g1::{Element, axis_chainages};
use super::segment::{ProfilePoint, SegmentSettings, Segmentation, segment_profile};
use super::smooth_plan::{GRID_STEP_M, smooth_plan};
use super::vertical::{Vertical, VerticalSettings, fit_vertical};
use crate::alignment::{Alignment, PlanElement, StartPose, VerticalElement};
use crate::error::{Error, Result};

/// Windows of neighbours each element's bound is computed over.
const BOUND_WINDOW: usize = 2;

/// Standard deviations of one plan element at the bound.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanSd {
    /// Length (m); `None` for the last element (held: the road runs on).
    pub length_sd_m: Option<f64>,
    /// Start curvature (1/m); `None` where held (a line, a clothoid leaving one).
    pub curvature_ini_sd_per_m: Option<f64>,
    /// End curvature (1/m); `None` where held.
    pub curvature_final_sd_per_m: Option<f64>,
}

/// Standard deviations of one profile element (least squares).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProfileSd {
    /// Start grade (dz/ds).
    pub grade_ini_sd: f64,
    /// End grade (dz/ds).
    pub grade_final_sd: f64,
}

/// The standard deviations of an alignment's elements, in element order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AlignmentSd {
    /// One per plan element.
    pub plan: Vec<PlanSd>,
    /// One per profile element.
    pub profile: Vec<ProfileSd>,
    /// The lateral noise the plan bound assumed (m).
    pub sigma_m: f64,
    /// The z noise of the stations about the vertical fit (m).
    pub sigma_z_m: f64,
}

/// Segments the profile and gives the road as an alignment. `vertices`
/// are the digitized centerline vertices (out/centerline_vertices.csv) for
/// the plan bound; without them the stations stand in (interpolated, so
/// their bound is optimistic). `Segmentation.pieces` are the constant
/// pieces of [`segment_profile`], a clothoid as one piece of its start
/// curvature.
pub fn segment_alignment(
    profile: &[ProfilePoint],
    settings: &SegmentSettings,
    vertices: Option<&[(f64, f64)]>,
) -> Result<(Alignment, AlignmentSd, Segmentation)> {
    let seg = segment_profile(profile, settings);
    let (alignment, sd) = alignment_of(profile, settings, vertices, &seg)?;
    Ok((alignment, sd, seg))
}

/// [`segment_alignment`] from a segmentation already made (its chain).
pub fn alignment_of(
    profile: &[ProfilePoint],
    settings: &SegmentSettings,
    vertices: Option<&[(f64, f64)]>,
    seg: &Segmentation,
) -> Result<(Alignment, AlignmentSd)> {
    if seg.chain.is_empty() || profile.len() < 2 {
        return Err(Error::Argument {
            what: "segment_alignment",
            message: format!(
                "an alignment needs at least two stations, got {}",
                profile.len()
            ),
        });
    }
    let xy: Vec<(f64, f64)> = profile.iter().map(|q| (q.x, q.y)).collect();
    let on = axis_chainages(&seg.chain, &xy);
    let total_m = on.chainage_m.last().copied().unwrap_or(0.0);
    let (plan, start, kept) = plan_elements(&seg.chain, &on.element_start_m, total_m);
    let (vertical, sigma_z_m) = vertical_of(profile, &on.chainage_m, settings);
    let alignment = Alignment::new(start, plan, profile_elements(&vertical, total_m))?;
    let (pts, sigma_m) = match vertices {
        Some(v) => (v.to_vec(), super::bound::vertex_noise_m(&seg.chain, v)),
        None => (xy, seg.station_scatter_m),
    };
    let bounds = if sigma_m > 0.0 {
        element_bounds(&seg.chain, &pts, sigma_m, BOUND_WINDOW).unwrap_or_default()
    } else {
        Vec::new()
    };
    let plan_sd = kept
        .iter()
        .map(|&k| {
            let b = bounds.get(k).copied().unwrap_or_default();
            PlanSd {
                length_sd_m: b.length_sd_m,
                curvature_ini_sd_per_m: b.curvature_ends_sd_per_m.0,
                curvature_final_sd_per_m: b.curvature_ends_sd_per_m.1,
            }
        })
        .collect();
    let sd = AlignmentSd {
        plan: plan_sd,
        profile: profile_sd(&vertical),
        sigma_m,
        sigma_z_m,
    };
    Ok((alignment, sd))
}

/// The road as a smoothed axis ([`smooth_plan`]: curvature varying all
/// along, one clothoid per metre) with the vertical fit on its chainage:
/// `sections.plan = "smooth"`. The plan is fitted to the digitized
/// `vertices` where given (the stations between them are interpolations:
/// fitted as data, they would pass for noise-free), else to the stations.
/// Its plan standard deviations are not computed (`None`); `sigma_m` is
/// the scatter the smoothing found.
pub fn smooth_alignment_of(
    profile: &[ProfilePoint],
    settings: &SegmentSettings,
    vertices: Option<&[(f64, f64)]>,
) -> Result<(Alignment, AlignmentSd)> {
    let xy: Vec<(f64, f64)> = profile.iter().map(|q| (q.x, q.y)).collect();
    let fit = smooth_plan(vertices.unwrap_or(&xy), GRID_STEP_M)?;
    let total_m = fit.node_chainage_m.last().copied().unwrap_or(0.0);
    let chainage: Vec<f64> = fit
        .chainages_of(&xy)
        .into_iter()
        .map(|s| s.clamp(0.0, total_m))
        .collect();
    let (vertical, sigma_z_m) = vertical_of(profile, &chainage, settings);
    let plan_sd = vec![PlanSd::default(); fit.plan.len()];
    let alignment = Alignment::new(fit.start, fit.plan, profile_elements(&vertical, total_m))?;
    let sd = AlignmentSd {
        plan: plan_sd,
        profile: profile_sd(&vertical),
        sigma_m: fit.sigma_m,
        sigma_z_m,
    };
    Ok((alignment, sd))
}

/// The vertical fit of the stations' z at `chainage_m` (grades and
/// parabolic vertical curves) and the z noise about it.
fn vertical_of(
    profile: &[ProfilePoint],
    chainage_m: &[f64],
    settings: &SegmentSettings,
) -> (Vec<Vertical>, f64) {
    let z: Vec<f64> = profile.iter().map(|q| q.z).collect();
    let vsettings = VerticalSettings {
        section_penalty: settings.section_penalty,
        curve_penalty: settings.curve_penalty,
        max_length_m: settings.max_length_m,
    };
    fit_vertical(chainage_m, &z, &vsettings)
}

fn profile_sd(vertical: &[Vertical]) -> Vec<ProfileSd> {
    vertical
        .iter()
        .map(|v| ProfileSd {
            grade_ini_sd: v.grade_sd.0,
            grade_final_sd: v.grade_sd.1,
        })
        .collect()
}

/// The chain's elements cut to [0, total] on the axis chainage (`starts`:
/// each element's start there): plan elements, the start pose, and the
/// chain index of each kept element.
fn plan_elements(
    chain: &[Element],
    starts: &[f64],
    total_m: f64,
) -> (Vec<PlanElement>, StartPose, Vec<usize>) {
    let mut plan = Vec::with_capacity(chain.len());
    let mut kept = Vec::with_capacity(chain.len());
    let mut start = None;
    for (k, e) in chain.iter().enumerate() {
        // The first element kept reaches back to the first station's foot
        // (chainage 0) and the last on to the last station's.
        let lo = if plan.is_empty() {
            0.0
        } else {
            starts[k].max(0.0)
        };
        let hi = if k + 1 < chain.len() {
            starts[k + 1].min(total_m)
        } else {
            total_m
        };
        if hi - lo <= 1e-6 {
            continue;
        }
        let (u0, u1) = (lo - starts[k], hi - starts[k]);
        if start.is_none() {
            let (x, y, h) = e.at(u0);
            start = Some(StartPose {
                x_m: x,
                y_m: y,
                heading_rad: h,
            });
        }
        let s_ini_m = plan.last().map_or(0.0, PlanElement::s_final_m);
        let kind = |u: f64| if e.straight { 0.0 } else { e.curvature_at(u) };
        plan.push(PlanElement {
            s_ini_m,
            length_m: hi - lo,
            curvature_ini_per_m: kind(u0),
            curvature_final_per_m: kind(u1),
        });
        kept.push(k);
    }
    let start = start.unwrap_or(StartPose {
        x_m: chain[0].x,
        y_m: chain[0].y,
        heading_rad: chain[0].heading,
    });
    (plan, start, kept)
}

/// The vertical fit as profile elements from chainage 0, the last ending at
/// `total_m` (the plan's end).
fn profile_elements(vertical: &[Vertical], total_m: f64) -> Vec<VerticalElement> {
    let s0 = vertical.first().map_or(0.0, |v| v.start_m);
    let mut out: Vec<VerticalElement> = Vec::with_capacity(vertical.len());
    for (k, v) in vertical.iter().enumerate() {
        let s_ini_m = out.last().map_or(0.0, VerticalElement::s_final_m);
        let end = if k + 1 == vertical.len() {
            total_m
        } else {
            v.end_m - s0
        };
        let z_ini_m = out.last().map_or(v.z_start_m, VerticalElement::z_final_m);
        out.push(VerticalElement {
            s_ini_m,
            length_m: (end - s_ini_m).max(1e-9),
            z_ini_m,
            grade_ini: v.grade_start,
            grade_final: v.grade_end,
        });
    }
    out
}
