//! `out/alignment.geojson`: the alignment for a GIS, one LineString feature
//! per plan element.
//!
//! Coordinates follow `out/profile.geojson` and `out/sections.geojson`:
//! with the working CRS known (`out/ingest.json`'s EPSG) they are WGS 84
//! longitude, latitude (RFC 7946, 8 decimals ≈ 1 mm) and elevation; without
//! it (a synthetic or hand-made road) they stay in the alignment's own
//! metres, 4 decimals, and the collection's `frame` member says so.
//!
//! Each element is sampled so that no chord departs from the curve by more
//! than 5 mm: an arc's chord of length h sags κh²/8, so h = √(8·0.005/κ)
//! with κ the element's largest |curvature| (a line needs its two ends).
//! Properties: `index` (1-based), `element` (line | clothoid | arc),
//! `s_ini_m`, `length_m`, `curvature_ini_1pm`, `curvature_final_1pm`
//! (signed, + = left), `radius_ini_m`, `radius_final_m` (signed, null for
//! zero curvature), `clothoid_A_m` (null unless a clothoid), and `profile`:
//! the vertical elements that overlap the plan element, each with
//! `s_ini_m`, `length_m`, `z_ini_m`, `grade_ini`, `grade_final` and `kind`
//! (grade | vertical_curve).

use std::path::Path;

use serde_json::{Value, json};

use super::{Alignment, PlanElement};
use crate::error::{Error, Result};
use crate::io::atomic_write;
use crate::survey::crs::{Crs, WGS84};

/// Largest chord sag the sampling allows (m).
const MAX_SAG_M: f64 = 0.005;

/// Writes `alignment` to `path` as GeoJSON; `frame` is the CRS of its
/// coordinates (then written as WGS 84), or `None` to keep them in metres.
pub fn write(path: &Path, alignment: &Alignment, frame: Option<&Crs>) -> Result<()> {
    let value = to_value(alignment, frame)?;
    atomic_write(path, (value.to_string() + "\n").as_bytes())
}

/// The GeoJSON document [`write`] writes.
pub fn to_value(alignment: &Alignment, frame: Option<&Crs>) -> Result<Value> {
    let wgs = match frame {
        Some(_) => Some(Crs::from_epsg(WGS84).map_err(|e| Error::config("survey.crs", e.0))?),
        None => None,
    };
    let mut features = Vec::with_capacity(alignment.plan().len());
    for (k, element) in alignment.plan().iter().enumerate() {
        let stations = sample_chainages(element);
        let mut xy: Vec<(f64, f64)> = stations
            .iter()
            .map(|&s| {
                let (x, y, _) = alignment.pose_at(s);
                (x, y)
            })
            .collect();
        let digits = match (frame, &wgs) {
            (Some(crs), Some(wgs)) => {
                let scale = crs.to_meter();
                xy.iter_mut().for_each(|p| *p = (p.0 / scale, p.1 / scale));
                crs.transform(wgs, &mut xy)
                    .map_err(|e| Error::config("survey.crs", e.0))?;
                8
            }
            _ => 4,
        };
        let coordinates: Vec<Value> = xy
            .iter()
            .zip(&stations)
            .map(|(p, &s)| {
                json!([
                    round(p.0, digits),
                    round(p.1, digits),
                    round(alignment.z_at(s), 4)
                ])
            })
            .collect();
        features.push(json!({
            "type": "Feature",
            "properties": properties(alignment, k, element),
            "geometry": { "type": "LineString", "coordinates": coordinates },
        }));
    }
    let frame_name = match frame {
        Some(crs) => format!("WGS 84 (from EPSG:{})", crs.epsg),
        None => "the alignment's own metres (x east, y north)".to_string(),
    };
    Ok(json!({
        "type": "FeatureCollection",
        "name": "alignment",
        "frame": frame_name,
        "length_m": alignment.length_m(),
        "features": features,
    }))
}

/// Chainages sampled along `element`: its ends and enough between that no
/// chord sags more than [`MAX_SAG_M`].
pub fn sample_chainages(element: &PlanElement) -> Vec<f64> {
    let k_max = element
        .curvature_ini_per_m
        .abs()
        .max(element.curvature_final_per_m.abs());
    let pieces = if k_max > 0.0 {
        let step = (8.0 * MAX_SAG_M / k_max).sqrt();
        (element.length_m / step).ceil().clamp(1.0, 1e6) as usize
    } else {
        1
    };
    (0..=pieces)
        .map(|i| element.s_ini_m + element.length_m * i as f64 / pieces as f64)
        .collect()
}

fn properties(alignment: &Alignment, k: usize, e: &PlanElement) -> Value {
    let radius = |kappa: f64| (kappa != 0.0).then(|| 1.0 / kappa);
    let (s0, s1) = (e.s_ini_m, e.s_final_m());
    let profile: Vec<Value> = alignment
        .profile()
        .iter()
        .filter(|v| v.s_final_m() > s0 && v.s_ini_m < s1)
        .map(|v| {
            json!({
                "s_ini_m": v.s_ini_m, "length_m": v.length_m, "z_ini_m": v.z_ini_m,
                "grade_ini": v.grade_ini, "grade_final": v.grade_final,
                "kind": if v.is_vertical_curve() { "vertical_curve" } else { "grade" },
            })
        })
        .collect();
    json!({
        "index": k + 1,
        "element": e.kind().name(),
        "s_ini_m": e.s_ini_m,
        "length_m": e.length_m,
        "curvature_ini_1pm": e.curvature_ini_per_m,
        "curvature_final_1pm": e.curvature_final_per_m,
        "radius_ini_m": radius(e.curvature_ini_per_m),
        "radius_final_m": radius(e.curvature_final_per_m),
        "clothoid_A_m": e.clothoid_parameter_m(),
        "profile": profile,
    })
}

fn round(v: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (v * k).round() / k
}
