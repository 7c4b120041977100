//! What `synth` writes beside the tiles: the digitized centerline and the
//! truth files; and the LAZ tiles themselves.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::terrain::LidarPoint;
use super::{AxisPoint, TILE_M, gauss};
use crate::alignment::{Alignment, csv as alignment_csv};
use crate::error::{Error, Result};
use crate::io::atomic_write;
use crate::survey::crs::{Crs, WGS84};

/// The digitized centerline: vertices every 5–12 m with lateral noise σ
/// `noise_m`, written as WGS 84 GeoJSON; returns the vertex count.
pub fn write_centerline(
    path: &Path,
    ax: &[AxisPoint],
    epsg: u16,
    noise_m: f64,
    seed: u64,
    rng: &mut ChaCha8Rng,
) -> Result<usize> {
    let length = ax.last().map_or(0.0, |a| a.s);
    let mut verts = Vec::new();
    let mut s = 0.0;
    let tree_pts: Vec<[f64; 1]> = ax.iter().map(|a| [a.s]).collect();
    let by_s = ImmutableKdTree::new_from_slice(&tree_pts).expect("axis");
    while s < length {
        let nn = by_s
            .query(&[s])
            .nearest_one::<SquaredEuclidean<f64>>()
            .execute();
        let a = ax[nn.item as usize];
        let e = gauss(rng) * noise_m;
        verts.push((a.x - e * a.heading.sin(), a.y + e * a.heading.cos()));
        s += 5.0 + 7.0 * rng.random::<f64>();
    }
    let end = ax.last().expect("axis");
    verts.push((end.x, end.y));
    write_vertices(path, &verts, epsg, seed)
}

/// Writes `verts` (in EPSG `epsg`) as a WGS 84 GeoJSON line; returns the
/// vertex count.
pub fn write_vertices(path: &Path, verts: &[(f64, f64)], epsg: u16, seed: u64) -> Result<usize> {
    let utm = Crs::from_epsg(epsg).map_err(|e| Error::config("synth.epsg", e.0))?;
    let wgs = Crs::from_epsg(WGS84).map_err(|e| Error::config("synth.epsg", e.0))?;
    let mut ll = verts.to_vec();
    utm.transform(&wgs, &mut ll)
        .map_err(|e| Error::config("synth.epsg", e.0))?;
    let coords: Vec<serde_json::Value> = ll.iter().map(|p| serde_json::json!([p.0, p.1])).collect();
    let gj = serde_json::json!({
        "type": "FeatureCollection",
        "features": [{"type": "Feature", "properties": {"name": "synthetic centerline", "seed": seed},
                      "geometry": {"type": "LineString", "coordinates": coords}}]
    });
    atomic_write(path, (gj.to_string() + "\n").as_bytes())?;
    Ok(verts.len())
}

/// `truth_axis.csv` (the axis every 0.5 m) and `truth_alignment.csv`.
pub fn write_truth(out_dir: &Path, ax: &[AxisPoint], a: &Alignment) -> Result<Vec<PathBuf>> {
    let mut axis_csv = String::from("s_m,x,y,z_m\n");
    for p in ax {
        let _ = writeln!(axis_csv, "{:.3},{:.4},{:.4},{:.4}", p.s, p.x, p.y, p.z);
    }
    let axis_path = out_dir.join("truth_axis.csv");
    atomic_write(&axis_path, axis_csv.as_bytes())?;
    let al_path = out_dir.join("truth_alignment.csv");
    alignment_csv::write(&al_path, a, &Default::default())?;
    Ok(vec![axis_path, al_path])
}

/// `truth_road.csv`: the carriageway's width and both edges every 0.5 m
/// (`width_of(s)`, the cross-section's width at chainage s).
pub fn write_truth_road(
    out_dir: &Path,
    ax: &[AxisPoint],
    width_of: impl Fn(f64) -> f64,
) -> Result<PathBuf> {
    let mut text = String::from("s_m,x,y,width_m,left_x,left_y,right_x,right_y\n");
    for p in ax {
        let w = width_of(p.s);
        let (nx, ny) = (-p.heading.sin(), p.heading.cos());
        let _ = writeln!(
            text,
            "{:.3},{:.4},{:.4},{w:.4},{:.4},{:.4},{:.4},{:.4}",
            p.s,
            p.x,
            p.y,
            p.x + 0.5 * w * nx,
            p.y + 0.5 * w * ny,
            p.x - 0.5 * w * nx,
            p.y - 0.5 * w * ny
        );
    }
    let path = out_dir.join("truth_road.csv");
    atomic_write(&path, text.as_bytes())?;
    Ok(path)
}

/// Writes one LAZ tile (format 6, 1 mm scale, the CRS as WKT) atomically.
pub fn write_tile(path: &Path, pts: &[LidarPoint], wkt: &str) -> Result<()> {
    let to_err = |e: las::Error| Error::Table {
        path: path.to_path_buf(),
        location: String::new(),
        message: format!("cannot write the tile: {e}"),
    };
    let mut b = las::Builder::from(las::Version::new(1, 4));
    b.point_format = las::point::Format::new(6).map_err(to_err)?;
    let (ox, oy) = (
        (pts[0].x / TILE_M).floor() * TILE_M,
        (pts[0].y / TILE_M).floor() * TILE_M,
    );
    b.transforms = las::Vector {
        x: las::Transform {
            scale: 0.001,
            offset: ox,
        },
        y: las::Transform {
            scale: 0.001,
            offset: oy,
        },
        z: las::Transform {
            scale: 0.001,
            offset: 0.0,
        },
    };
    let mut header = b.into_header().map_err(to_err)?;
    header
        .set_wkt_crs(wkt.as_bytes().to_vec())
        .map_err(to_err)?;
    let tmp = crate::io::temp_path(path).with_extension("laz");
    {
        let mut w = las::Writer::from_path(&tmp, header).map_err(to_err)?;
        for p in pts {
            w.write_point(las::Point {
                x: p.x,
                y: p.y,
                z: p.z,
                intensity: p.intensity,
                point_source_id: p.source_id,
                return_number: 1,
                number_of_returns: 1,
                classification: las::point::Classification::new(p.class).map_err(to_err)?,
                gps_time: Some(0.0),
                ..Default::default()
            })
            .map_err(to_err)?;
        }
        w.close().map_err(to_err)?;
    }
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}
