//! profile.csv and profile.geojson: the draped stations as ingest writes them.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::centerline::Centerline;
use super::drape::Station;
use super::frame::Frame;
use crate::config::Config;
use crate::error::Result;
use crate::io::atomic_write;

/// Writes `out/profile.csv` and `out/profile.geojson`; their paths.
pub fn write(
    config: &Config,
    line: &Centerline,
    frame: &Frame,
    stations: &[Station],
) -> Result<(PathBuf, PathBuf)> {
    let sag = line.chord_sag_m2(
        config.centerline.station_spacing_m,
        config.centerline.interpolation,
    );
    let out_dir = &config.project.out_dir;
    let csv_path = out_dir.join("profile.csv");
    let mut csv = String::from("s_m,x,y,z_m,z_std_m,n_points,filled,chord_sag_m2,drape\n");
    for (s, sag) in stations.iter().zip(&sag) {
        let std = if s.z_std_m.is_finite() {
            format!("{:.4}", s.z_std_m)
        } else {
            String::new()
        };
        let _ = writeln!(
            csv,
            "{:.3},{:.3},{:.3},{:.4},{std},{},{},{sag:.3},{}",
            s.s_m,
            s.x,
            s.y,
            s.z_m,
            s.n_points,
            u8::from(s.filled),
            s.support.as_str()
        );
    }
    let geo_path = out_dir.join("profile.geojson");
    let mut ll: Vec<(f64, f64)> = stations.iter().map(|s| (s.x, s.y)).collect();
    frame.work_to_wgs84(&mut ll)?;
    let coords: Vec<serde_json::Value> = ll
        .iter()
        .zip(stations)
        .map(|(p, s)| serde_json::json!([round(p.0, 8), round(p.1, 8), round(s.z_m, 3)]))
        .collect();
    let geo = serde_json::json!({
        "type": "FeatureCollection",
        "features": [{
            "type": "Feature",
            "properties": { "name": "draped centerline", "length_m": line.length_m(), "stations": stations.len() },
            "geometry": { "type": "LineString", "coordinates": coords }
        }]
    });
    atomic_write(&csv_path, csv.as_bytes())?;
    atomic_write(&geo_path, (geo.to_string() + "\n").as_bytes())?;
    Ok((csv_path, geo_path))
}

fn round(v: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (v * k).round() / k
}
