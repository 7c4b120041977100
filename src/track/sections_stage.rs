//! The `sections` stage: out/profile.csv → out/sections.csv (+ .geojson).

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::segment::{ProfilePoint, SegmentSettings, segment_profile};
use super::table::{Section, SectionTable};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::io::atomic_write;
use crate::survey::crs::{Crs, WGS84};

/// What `evroute sections --json` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionsSummary {
    /// Sections extracted.
    pub sections: usize,
    /// Of which straights.
    pub straights: usize,
    /// Length (m).
    pub length_m: f64,
}

/// Reads out/profile.csv.
pub fn read_profile(path: &Path) -> Result<Vec<ProfilePoint>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |k: usize| -> Result<f64> {
            f.get(k)
                .and_then(|v| v.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| Error::Table {
                    path: path.to_path_buf(),
                    location: format!("row {}: ", i + 1),
                    message: "expected s_m,x,y,z_m numbers".into(),
                })
        };
        out.push(ProfilePoint {
            s: num(0)?,
            x: num(1)?,
            y: num(2)?,
            z: num(3)?,
        });
    }
    if out.len() < 2 {
        return Err(Error::Table {
            path: path.to_path_buf(),
            location: String::new(),
            message: "a profile needs at least two stations: run `evroute ingest` first".into(),
        });
    }
    Ok(out)
}

/// Segments a profile into a section table.
pub fn segment(profile: &[ProfilePoint], config: &Config) -> Result<SectionTable> {
    let se = &config.sections;
    let settings = SegmentSettings {
        min_length_m: se.min_length_m,
        max_length_m: se.max_length_m,
        section_penalty: se.section_penalty,
        curve_penalty: se.curve_penalty,
        straight_curvature_per_m: se.straight_curvature_per_m,
        junction_search_m: se.junction_search_m,
        grade_break_tolerance_m: se.grade_break_tolerance_m,
    };
    let pieces = segment_profile(profile, &settings);
    let sections: Vec<Section> = pieces
        .iter()
        .enumerate()
        .map(|(k, c)| Section {
            id: k as u32 + 1,
            x_ini_m: c.start_m,
            x_final_m: c.end_m,
            z_ini_m: c.z_start_m,
            z_final_m: c.z_end_m,
            radius_m: (c.curvature_per_m != 0.0).then(|| 1.0 / c.curvature_per_m),
            mu_x: None,
            mu_y: None,
            v_posted_kmh: None,
        })
        .collect();
    SectionTable::new(sections, "sections".as_ref())
}

/// Runs the stage: out/profile.csv → out/sections.csv, out/sections.geojson.
pub fn run(config: &Config) -> Result<(SectionsSummary, Vec<PathBuf>)> {
    let out_dir = &config.project.out_dir;
    let profile = read_profile(&out_dir.join("profile.csv"))?;
    let table = segment(&profile, config)?;
    let csv_path = out_dir.join("sections.csv");
    table.write_canonical(&csv_path)?;
    let mut written = vec![csv_path];
    // GeoJSON in WGS 84 when the ingest CRS is known (out/ingest.json).
    if let Some(crs) = std::fs::read_to_string(out_dir.join("ingest.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["epsg"].as_u64())
        .and_then(|c| Crs::from_epsg(c as u16).ok())
    {
        let wgs = Crs::from_epsg(WGS84).map_err(|e| Error::config("survey.crs", e.0))?;
        let scale = crs.to_meter();
        let mut features = Vec::new();
        for sec in &table.sections {
            let mut pts: Vec<(f64, f64)> = profile
                .iter()
                .filter(|p| p.s >= sec.x_ini_m && p.s <= sec.x_final_m)
                .map(|p| (p.x / scale, p.y / scale))
                .collect();
            crs.transform(&wgs, &mut pts)
                .map_err(|e| Error::config("survey.crs", e.0))?;
            features.push(serde_json::json!({
                "type": "Feature",
                "properties": {
                    "id": sec.id, "x_ini_m": sec.x_ini_m, "x_final_m": sec.x_final_m,
                    "radius_m": sec.radius_m, "slope": sec.slope(),
                    "kind": if sec.radius_m.is_some() { "curve" } else { "straight" },
                },
                "geometry": {"type": "LineString", "coordinates": pts.iter().map(|p| [p.0, p.1]).collect::<Vec<_>>()},
            }));
        }
        let gj = serde_json::json!({"type": "FeatureCollection", "features": features});
        let path = out_dir.join("sections.geojson");
        atomic_write(&path, (gj.to_string() + "\n").as_bytes())?;
        written.push(path);
    }
    let summary = SectionsSummary {
        sections: table.sections.len(),
        straights: table
            .sections
            .iter()
            .filter(|s| s.radius_m.is_none())
            .count(),
        length_m: table.length_m(),
    };
    Ok((summary, written))
}
