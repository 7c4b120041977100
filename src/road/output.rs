//! `out/road.csv` and `out/road.geojson`: the relocated road, station by
//! station, and its axis and both edges as lines for QGIS (DESIGN.md).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::Relocation;
use crate::error::{Error, Result};
use crate::io::{atomic_write, push_fixed};
use crate::survey::crs::{Crs, WGS84};

/// Columns of `road.csv`.
pub const CSV_HEADER: &str =
    "s_m,x,y,z_m,width_m,offset_m,left_edge_m,right_edge_m,lateral_sd_m,cues,seen";

/// The text of `road.csv` (z empty where the carriageway had no points).
pub fn csv_text(road: &Relocation) -> String {
    let mut out = String::with_capacity(96 * (road.stations.len() + 1));
    out.push_str(CSV_HEADER);
    out.push('\n');
    for st in &road.stations {
        for (v, dec) in [(st.s_m, 3), (st.x, 3), (st.y, 3)] {
            push_fixed(&mut out, v, dec);
            out.push(',');
        }
        if let Some(z) = st.z_m {
            push_fixed(&mut out, z, 3);
        }
        out.push(',');
        for v in [
            st.width_m,
            st.offset_m,
            st.left_edge_m,
            st.right_edge_m,
            st.lateral_sd_m,
        ] {
            push_fixed(&mut out, v, 3);
            out.push(',');
        }
        let _ = writeln!(out, "{},{}", st.cues.label(), u8::from(st.seen));
    }
    out
}

/// Turns the stations' coordinates into WGS 84 lon/lat in place.
pub type ToWgs84<'a> = &'a dyn Fn(&mut [(f64, f64)]) -> Result<()>;

/// The GeoJSON of the axis and both edges, in WGS 84 when `crs` (the
/// stations' CRS) is given, else in the stations' own coordinates.
pub fn geojson_text(road: &Relocation, crs: Option<&Crs>) -> Result<String> {
    let by_crs = |pts: &mut [(f64, f64)]| -> Result<()> {
        let Some(crs) = crs else { return Ok(()) };
        let wgs = Crs::from_epsg(WGS84).map_err(|e| Error::config("survey.crs", e.0))?;
        crs.transform(&wgs, pts)
            .map_err(|e| Error::config("survey.crs", e.0))
    };
    geojson_text_with(road, crs.map(|_| &by_crs as ToWgs84))
}

/// [`geojson_text`] with any conversion to WGS 84 (ingest's working frame
/// may be a CRS's coordinates scaled to metres); `None`: the stations' own
/// coordinates.
pub fn geojson_text_with(road: &Relocation, to_wgs84: Option<ToWgs84>) -> Result<String> {
    let line = |offset: &dyn Fn(&super::RoadStation) -> f64| -> Result<Vec<serde_json::Value>> {
        // Edges: the axis moved along the normal to its neighbours' chord.
        let st = &road.stations;
        let mut pts: Vec<(f64, f64)> = (0..st.len())
            .map(|i| {
                let (a, b) = (st[i.saturating_sub(1)], st[(i + 1).min(st.len() - 1)]);
                let (dx, dy) = (b.x - a.x, b.y - a.y);
                let l = dx.hypot(dy).max(1e-12);
                let o = offset(&st[i]);
                (st[i].x - o * dy / l, st[i].y + o * dx / l)
            })
            .collect();
        if let Some(f) = to_wgs84 {
            f(&mut pts)?;
        }
        let dec = if to_wgs84.is_some() { 1e8 } else { 1e3 };
        Ok(pts
            .iter()
            .map(|p| serde_json::json!([(p.0 * dec).round() / dec, (p.1 * dec).round() / dec]))
            .collect())
    };
    let feature = |name: &str, coords: Vec<serde_json::Value>| {
        serde_json::json!({
            "type": "Feature",
            "properties": { "name": name },
            "geometry": { "type": "LineString", "coordinates": coords }
        })
    };
    let axis = line(&|_| 0.0)?;
    let left = line(&|s| s.left_edge_m - s.offset_m)?;
    let right = line(&|s| s.right_edge_m - s.offset_m)?;
    let unseen: Vec<serde_json::Value> = road
        .unseen_ranges()
        .iter()
        .map(|r| serde_json::json!({ "from_m": r.0, "to_m": r.1 }))
        .collect();
    let geo = serde_json::json!({
        "type": "FeatureCollection",
        "properties": { "seen_fraction": road.seen_fraction(), "not_seen": unseen },
        "features": [feature("axis", axis), feature("left edge", left), feature("right edge", right)]
    });
    Ok(geo.to_string() + "\n")
}

/// Writes `road.csv` and `road.geojson` into `out_dir` atomically; returns
/// their paths.
pub fn write(road: &Relocation, out_dir: &Path, crs: Option<&Crs>) -> Result<[PathBuf; 2]> {
    write_geo(road, out_dir, geojson_text(road, crs)?)
}

/// [`write`] with any conversion to WGS 84 ([`geojson_text_with`]).
pub fn write_with(
    road: &Relocation,
    out_dir: &Path,
    to_wgs84: Option<ToWgs84>,
) -> Result<[PathBuf; 2]> {
    write_geo(road, out_dir, geojson_text_with(road, to_wgs84)?)
}

fn write_geo(road: &Relocation, out_dir: &Path, geo: String) -> Result<[PathBuf; 2]> {
    let (csv_path, geo_path) = (out_dir.join("road.csv"), out_dir.join("road.geojson"));
    atomic_write(&csv_path, csv_text(road).as_bytes())?;
    atomic_write(&geo_path, geo.as_bytes())?;
    Ok([csv_path, geo_path])
}
