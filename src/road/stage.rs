//! The relocation as a step of `evroute ingest`: the corridor's ground
//! points and the centerline in, `out/road.csv`, `out/road.geojson` and
//! `out/road.json` out, and the plan the profile is draped on (the
//! relocated axis where the cloud saw the road, the centerline elsewhere).
//!
//! It runs inside ingest because it needs the points with their intensity
//! and flight line, which only ingest holds in memory: a separate stage
//! would read every tile again. `evroute run` lists it as its own line,
//! cached with ingest (its key includes `[road]`).

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::output::{ToWgs84, write_with};
use super::{Relocation, RoadPoint, Settings, relocate};
use crate::config::{Config, PlanSource};
use crate::error::{Error, Result};
use crate::io::atomic_write;

/// The relocation's figures, written beside road.csv.
pub const SUMMARY_FILE: &str = "road.json";

/// What the relocation did (`out/road.json`; `evroute ingest --json`'s `road`).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct RoadSummary {
    /// `road.plan_source`.
    pub plan_source: String,
    /// Stations of road.csv.
    pub stations: usize,
    /// Share of stations where the cloud saw the road.
    pub seen_fraction: f64,
    /// Median lateral σ of the axis over the seen stations (m).
    pub axis_sd_median_m: f64,
    /// Median carriageway width over the seen stations (m).
    pub width_median_m: f64,
    /// Some flight line carries intensity.
    pub intensity: bool,
    /// Ground points the relocation used.
    pub points_used: usize,
    /// The centerline's lateral σ the fusion assumed (`road.centerline_sd_m`).
    pub centerline_sd_m: f64,
    /// Share of the axis's information (1/σ², median over the seen stations)
    /// that the cloud gives; the rest is the centerline's vertices' (their
    /// count per knot over `centerline_sd_m`²).
    #[serde(default)]
    pub cloud_information_share: f64,
    /// Chainage ranges (m) where the cloud did not see the road: the
    /// centerline was kept there.
    pub fallback_stretches: Vec<[f64; 2]>,
    /// The profile and the sections follow the relocated axis (false: the
    /// centerline's vertices, `plan_note` says why).
    pub plan_used: bool,
    /// Why the relocated axis is not the plan, when it is not.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub plan_note: String,
}

impl RoadSummary {
    /// One line for `evroute run`.
    pub fn line(&self) -> String {
        let stretches = match self.fallback_stretches.len() {
            0 => "no fallback".to_string(),
            n => format!(
                "{n} fallback stretch{} ({})",
                if n == 1 { "" } else { "es" },
                self.fallback_stretches
                    .iter()
                    .take(4)
                    .map(|r| format!("{:.0}–{:.0} m", r[0], r[1]))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let plan = if self.plan_used {
            "the plan follows it".to_string()
        } else {
            format!("plan from the vertices: {}", self.plan_note)
        };
        format!(
            "axis σ {:.3} m (median), width {:.2} m, seen by the cloud {:.1} %, {stretches}; {}; {plan}",
            self.axis_sd_median_m,
            self.width_median_m,
            100.0 * self.seen_fraction,
            if self.intensity {
                "intensity"
            } else {
                "no intensity: geometry only"
            }
        )
    }
}

/// What the step produced.
#[derive(Debug, Clone)]
pub struct RoadStage {
    /// The relocated road.
    pub relocation: Relocation,
    /// Its figures.
    pub summary: RoadSummary,
    /// Files written.
    pub written: Vec<PathBuf>,
}

/// Relocates the road in `points` around `vertices` (working frame) and
/// writes its files; `None` with `road.plan_source = "vertices"` (the
/// files of an earlier relocation are removed: they would describe
/// another plan).
pub fn run(
    config: &Config,
    points: &[RoadPoint],
    vertices: &[(f64, f64)],
    to_wgs84: ToWgs84,
) -> Result<Option<RoadStage>> {
    let out_dir = &config.project.out_dir;
    if config.road.plan_source == PlanSource::Vertices {
        for f in ["road.csv", "road.geojson", SUMMARY_FILE] {
            remove_stale(&out_dir.join(f))?;
        }
        return Ok(None);
    }
    let settings = Settings::from_config(config);
    let relocation = relocate(points, vertices, config.road.centerline_sd_m, &settings)?;
    let mut summary = summarize(&relocation, config);
    summary.cloud_information_share = cloud_share(&summary, vertices, config.road.knot_spacing_m);
    if config.road.plan_source == PlanSource::Auto {
        summary.plan_note = auto_refusal(&summary);
        summary.plan_used = summary.plan_note.is_empty();
    }
    let mut written = write_with(&relocation, out_dir, Some(to_wgs84))?.to_vec();
    let path = out_dir.join(SUMMARY_FILE);
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n";
    atomic_write(&path, text.as_bytes())?;
    written.push(path);
    Ok(Some(RoadStage {
        relocation,
        summary,
        written,
    }))
}

/// Why `"auto"` keeps the vertices for the plan: the relocation is not
/// clearly better than the centerline. Without intensity the geometry alone
/// is 0.8–1.2 m off on the synthetic survey (docs/VALIDATION.md), worse than
/// a digitized line; an axis whose median σ is not below the centerline's
/// own is not worth more than it; a cloud that saw under half of the road
/// shows some other thing. Empty: the axis is the plan.
fn auto_refusal(s: &RoadSummary) -> String {
    if !s.intensity {
        "the cloud has no intensity and the geometry alone is less precise than the centerline (set road.plan_source = \"cloud\" to use it anyway)".into()
    } else if !(s.seen_fraction >= 0.5) {
        format!(
            "the cloud saw the road on {:.0} % of it only",
            100.0 * s.seen_fraction
        )
    } else if !(s.axis_sd_median_m < s.centerline_sd_m) {
        format!(
            "its axis σ {:.2} m is not below road.centerline_sd_m = {} m",
            s.axis_sd_median_m, s.centerline_sd_m
        )
    } else if !(s.cloud_information_share >= MIN_CLOUD_SHARE) {
        format!(
            "the centerline carries most of the axis's information (the cloud {:.0} %, with road.centerline_sd_m = {} m): its vertices keep their own detail, finer than the axis's knots",
            100.0 * s.cloud_information_share,
            s.centerline_sd_m
        )
    } else {
        String::new()
    }
}

/// Below this share of the information the relocated axis is mostly the
/// centerline again, resampled at the knots (5 m): an exact or surveyed line
/// keeps more curvature detail itself (CS-340's exact axis every 2 m: t_final
/// −2.84 % on the fused axis against −0.98 % on its own vertices).
const MIN_CLOUD_SHARE: f64 = 0.5;

/// The cloud's share of the fused axis's information: 1 − I_vertices / I_axis
/// with I_axis = 1/σ_axis² (median σ) and I_vertices = (vertices per knot) /
/// σ_centerline², the fusion's prior (fine.rs adds each vertex with that σ).
fn cloud_share(s: &RoadSummary, vertices: &[(f64, f64)], knot_spacing_m: f64) -> f64 {
    let length_m: f64 = vertices
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum();
    if !(length_m > 0.0) || !(s.axis_sd_median_m > 0.0) {
        return f64::NAN;
    }
    let per_knot = knot_spacing_m * vertices.len() as f64 / length_m;
    let i_vertices = per_knot / (s.centerline_sd_m * s.centerline_sd_m).max(1e-12);
    let i_axis = 1.0 / (s.axis_sd_median_m * s.axis_sd_median_m);
    (1.0 - i_vertices / i_axis).clamp(0.0, 1.0)
}

fn remove_stale(path: &Path) -> Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::io(path, e)),
        _ => Ok(()),
    }
}

fn summarize(rel: &Relocation, config: &Config) -> RoadSummary {
    let seen: Vec<_> = rel.stations.iter().filter(|s| s.seen).collect();
    let median = |v: Vec<f64>| {
        if v.is_empty() {
            f64::NAN
        } else {
            crate::stats::median(v)
        }
    };
    RoadSummary {
        plan_source: format!("{:?}", config.road.plan_source).to_lowercase(),
        stations: rel.stations.len(),
        seen_fraction: rel.seen_fraction(),
        axis_sd_median_m: median(seen.iter().map(|s| s.lateral_sd_m).collect()),
        width_median_m: median(seen.iter().map(|s| s.width_m).collect()),
        intensity: rel.intensity_available,
        points_used: rel.points_used,
        centerline_sd_m: config.road.centerline_sd_m,
        cloud_information_share: f64::NAN,
        fallback_stretches: rel.unseen_ranges().iter().map(|r| [r.0, r.1]).collect(),
        plan_used: true,
        plan_note: String::new(),
    }
}

/// The plan the profile is draped on: the relocated axis, station by
/// station (the relocation already keeps the centerline where the cloud
/// did not see the road). Consecutive stations closer than 1 cm are one.
pub fn plan_vertices(rel: &Relocation) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(rel.stations.len());
    for st in &rel.stations {
        if out
            .last()
            .is_none_or(|p| (p.0 - st.x).hypot(p.1 - st.y) > 0.01)
        {
            out.push((st.x, st.y));
        }
    }
    out
}

/// The axis as measurements for the sections' Cramér–Rao bound: one
/// sample per spline knot (`road.knot_spacing_m`; the stations between
/// knots are interpolations, not new information), each with its lateral σ.
pub fn axis_measurements(rel: &Relocation, knot_spacing_m: f64) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::new();
    let mut next_s = 0.0;
    for st in &rel.stations {
        if st.s_m + 1e-9 >= next_s {
            out.push((st.x, st.y, st.lateral_sd_m));
            next_s = st.s_m + knot_spacing_m;
        }
    }
    if let (Some(last), Some(end)) = (out.last(), rel.stations.last())
        && (last.0 - end.x).hypot(last.1 - end.y) > 1e-6
    {
        out.push((end.x, end.y, end.lateral_sd_m));
    }
    out
}

/// The files the road's relocation writes (inside ingest).
pub fn outputs(out: &Path) -> [PathBuf; 3] {
    [
        out.join("road.csv"),
        out.join("road.geojson"),
        out.join(SUMMARY_FILE),
    ]
}

/// The road's stage line, from the summary ingest wrote (`out/road.json`);
/// reused when ingest was.
pub fn stage_line(out: &Path, cached: bool) -> crate::pipeline::StageLine {
    let summary = std::fs::read_to_string(out.join(SUMMARY_FILE))
        .ok()
        .and_then(|t| serde_json::from_str::<RoadSummary>(&t).ok());
    let text = match summary {
        // Exactly the other stages' words: scripts look for them.
        Some(_) if cached => "unchanged, reused".to_string(),
        Some(s) => {
            let names: Vec<String> = outputs(out)
                .iter()
                .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                .collect();
            format!("{} -> {}/{{{}}}", s.line(), out.display(), names.join(","))
        }
        None => "no road.json: rerun `evroute run --force`".into(),
    };
    crate::pipeline::StageLine {
        stage: "road",
        cached,
        skipped: false,
        summary: text,
        seconds: 0.0,
    }
}
