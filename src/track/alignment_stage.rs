//! The road as built, written by the `sections` stage beside the section
//! table: `out/alignment.csv`, `alignment.geojson`, `alignment.xml`
//! (LandXML 1.2) and `road.xodr` (OpenDRIVE), and how faithfully the
//! written constant-section table keeps the alignment's own time and energy
//! (issue 20: a constant arc holds one speed through a bend whose curvature
//! varies; the table's error is stated, and `sections.table = "faithful"`
//! cuts the varying elements until it is within `sections.fidelity_tol`).

use std::path::PathBuf;

use serde::Serialize;

use super::Track;
use super::alignment_fit::{AlignmentSd, alignment_of, smooth_alignment_of};
use super::segment::{ProfilePoint, SegmentSettings, Segmentation};
use super::table::SectionTable;
use crate::alignment::faithful::{faithful_table, reference_figures};
use crate::alignment::{Alignment, PlanKind, csv, geojson, landxml, opendrive};
use crate::config::{Config, PlanModel, SectionTableKind, TrackConfig};
use crate::error::Result;
use crate::sim::{Options, simulate};
use crate::survey::crs::Crs;
use crate::vehicle::Vehicle;

/// What the stage says of the alignment and the table's fidelity.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct AlignmentSummary {
    /// Plan elements (lines, arcs, clothoids).
    pub plan_elements: usize,
    /// Clothoids among them.
    pub clothoids: usize,
    /// Profile elements (grades and vertical curves).
    pub profile_elements: usize,
    /// Parabolic vertical curves among them.
    pub vertical_curves: usize,
    /// The table written (`"constant"` or `"faithful"`; constant when the
    /// faithful one was asked for but could not be built).
    pub table: SectionTableKind,
    /// The simulator's t_final on the alignment itself (s), error-controlled.
    pub reference_t_final_s: Option<f64>,
    /// The same for e_c (kWh).
    pub reference_e_c_kwh: Option<f64>,
    /// (t_final on sections.csv − reference) / reference.
    pub table_t_final_rel_error: Option<f64>,
    /// (e_c on sections.csv − reference) / reference.
    pub table_e_c_rel_error: Option<f64>,
    /// Why the fidelity is unknown, when it is.
    pub fidelity_note: Option<String>,
}

/// Fits the alignment to the stations (sharing the segmentation's chain),
/// writes its four files, measures the fidelity of `table` against it and,
/// with `sections.table = "faithful"`, replaces `table` by the faithful one.
pub fn run(
    config: &Config,
    profile: &[ProfilePoint],
    seg: &Segmentation,
    vertices: Option<&[(f64, f64)]>,
    frame: Option<&Crs>,
    table: &mut SectionTable,
) -> Result<(AlignmentSummary, Vec<PathBuf>)> {
    let settings = SegmentSettings::from_config(&config.sections);
    let (alignment, sd) = match config.sections.plan {
        PlanModel::Elements => alignment_of(profile, &settings, vertices, seg)?,
        PlanModel::Smooth => smooth_alignment_of(profile, &settings, vertices)?,
    };
    let written = write_files(config, &alignment, &sd, frame)?;
    let mut summary = describe(&alignment);
    fidelity(config, &alignment, table, &mut summary);
    Ok((summary, written))
}

fn describe(a: &Alignment) -> AlignmentSummary {
    AlignmentSummary {
        plan_elements: a.plan().len(),
        clothoids: a
            .plan()
            .iter()
            .filter(|e| e.kind() == PlanKind::Clothoid)
            .count(),
        profile_elements: a.profile().len(),
        vertical_curves: a.profile().iter().filter(|e| e.is_vertical_curve()).count(),
        ..Default::default()
    }
}

fn write_files(
    config: &Config,
    alignment: &Alignment,
    sd: &AlignmentSd,
    frame: Option<&Crs>,
) -> Result<Vec<PathBuf>> {
    let out = &config.project.out_dir;
    let name = &config.project.name;
    let csv_sd = csv::AlignmentSd {
        plan: sd
            .plan
            .iter()
            .map(|p| csv::PlanSd {
                s_ini_m: None,
                length_m: p.length_sd_m,
                curvature_ini_per_m: p.curvature_ini_sd_per_m,
                curvature_final_per_m: p.curvature_final_sd_per_m,
            })
            .collect(),
        profile: sd
            .profile
            .iter()
            .map(|p| csv::VerticalSd {
                grade_ini: Some(p.grade_ini_sd).filter(|v| v.is_finite()),
                grade_final: Some(p.grade_final_sd).filter(|v| v.is_finite()),
            })
            .collect(),
    };
    let files = [
        out.join("alignment.csv"),
        out.join("alignment.geojson"),
        out.join("alignment.xml"),
        out.join("road.xodr"),
    ];
    csv::write(&files[0], alignment, &csv_sd)?;
    geojson::write(&files[1], alignment, frame)?;
    landxml::write(&files[2], alignment, name)?;
    opendrive::write(&files[3], alignment, name)?;
    Ok(files.to_vec())
}

/// The table's t_final and e_c against the alignment's own (the faithful
/// table's reference), and the faithful table in its place when asked for.
/// A failure here (a road the car cannot drive) leaves the fidelity unknown
/// and the constant table as it is: the simulate stage reports the physics.
fn fidelity(
    config: &Config,
    alignment: &Alignment,
    table: &mut SectionTable,
    summary: &mut AlignmentSummary,
) {
    let vehicle = Vehicle::from_config(config);
    let opts = Options::from_config(config);
    let defaults: &TrackConfig = &config.track;
    let tol = config.sections.fidelity_tol;
    let wants_faithful = config.sections.table == SectionTableKind::Faithful;
    if wants_faithful && config.sections.ranges.is_empty() {
        match faithful_table(alignment, defaults, &vehicle, &opts, tol) {
            Ok(f) => {
                summary.reference_t_final_s = Some(f.reference_t_final_s);
                summary.reference_e_c_kwh = Some(f.reference_e_c_j / 3.6e6);
                summary.table_t_final_rel_error = Some(f.t_final_rel_error);
                summary.table_e_c_rel_error = Some(f.e_c_rel_error);
                summary.table = SectionTableKind::Faithful;
                *table = f.table;
            }
            Err(e) => summary.fidelity_note = Some(format!("no reference on the alignment: {e}")),
        }
        return;
    }
    if wants_faithful {
        summary.fidelity_note = Some(
            "sections.ranges are set: the constant table is kept (the faithful table does not cut at ranges yet)"
                .into(),
        );
    }
    // The constant table against the reference alone (no faithful table built).
    let (t_ref_s, e_ref_j) = match reference_figures(alignment, defaults, &vehicle, &opts, tol) {
        Ok(r) => r,
        Err(e) => {
            summary.fidelity_note = Some(format!("no reference on the alignment: {e}"));
            return;
        }
    };
    summary.reference_t_final_s = Some(t_ref_s);
    summary.reference_e_c_kwh = Some(e_ref_j / 3.6e6);
    match simulate(&Track::from_table(table, defaults), &vehicle, &opts) {
        Ok(out) => {
            summary.table_t_final_rel_error = Some(out.t_final_s / t_ref_s - 1.0);
            summary.table_e_c_rel_error = Some(out.e_c_j / e_ref_j - 1.0);
        }
        Err(e) => summary.fidelity_note = Some(format!("the table cannot be simulated: {e}")),
    }
}
