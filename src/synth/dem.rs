//! The synthetic terrain as a GeoTIFF DTM (`synth.dem_cell_m` > 0): the
//! ground surface the LIDAR returns are drawn from, road platform included,
//! sampled at the cell centres over the corridor's bounding box; cells
//! farther from the axis than `synth.corridor_half_width_m` are nodata, as
//! a DTM clipped to its survey is.

use std::path::{Path, PathBuf};

use kiddo::SquaredEuclidean;
use rayon::prelude::*;

use super::terrain::Scene;
use crate::config::SynthConfig;
use crate::error::Result;
use crate::survey::dem::geotiff::RasterType;
use crate::survey::dem::write::{GeoTiffSpec, Layout, Samples, write};

/// The file's name in `synth.out_dir`.
pub const DEM_FILE: &str = "dtm.tif";
/// Its nodata value.
pub const NODATA: f32 = -9999.0;

/// The ground at (x, y): as the LIDAR returns take it (the road's
/// cross-section with `synth.road_signals`, else the flat platform), from
/// the nearest axis sample and the signed offset from it.
fn ground(scene: &Scene, sy: &SynthConfig, x: f64, y: f64) -> (f64, f64) {
    let nn = scene
        .near_axis
        .query(&[x, y])
        .nearest_one::<SquaredEuclidean<f64>>()
        .execute();
    let a = scene.axis[nn.item as usize];
    let d = -(x - a.x) * a.heading.sin() + (y - a.y) * a.heading.cos();
    let z = if sy.road_signals {
        super::signals::ground_z(scene, sy, a, d, (x, y))
    } else {
        scene.terrain.z(&a, d, x, y)
    };
    (z, nn.distance.sqrt())
}

/// Writes `dtm.tif` when `synth.dem_cell_m` > 0 (Float32, PixelIsArea,
/// tiles of 256 × 256, the GeoKeys of `synth.epsg` in metres).
pub fn write_terrain(scene: &Scene, sy: &SynthConfig, out_dir: &Path) -> Result<Option<PathBuf>> {
    let cell = sy.dem_cell_m;
    if cell <= 0.0 {
        return Ok(None);
    }
    let half = sy.corridor_half_width_m;
    let (mut x_min, mut y_min, mut x_max, mut y_max) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for a in scene.axis {
        x_min = x_min.min(a.x - half);
        y_min = y_min.min(a.y - half);
        x_max = x_max.max(a.x + half);
        y_max = y_max.max(a.y + half);
    }
    // Cell edges on multiples of the cell size, as national DTMs align theirs.
    let (x0, y1) = ((x_min / cell).floor() * cell, (y_max / cell).ceil() * cell);
    let width = ((x_max - x0) / cell).ceil() as u32;
    let height = ((y1 - y_min) / cell).ceil() as u32;
    // Rows in parallel: the ground is a pure function of (x, y).
    let z: Vec<f32> = (0..height)
        .into_par_iter()
        .flat_map_iter(|r| {
            let y = y1 - (f64::from(r) + 0.5) * cell;
            (0..width).map(move |c| {
                let x = x0 + (f64::from(c) + 0.5) * cell;
                let (g, dist) = ground(scene, sy, x, y);
                if dist <= half { g as f32 } else { NODATA }
            })
        })
        .collect();
    let spec = GeoTiffSpec {
        width,
        height,
        x0: x0 + 0.5 * cell,
        y0: y1 - 0.5 * cell,
        dx: cell,
        dy: -cell,
        raster_type: RasterType::PixelIsArea,
        epsg: Some(sy.epsg),
        geographic: false,
        xy_unit: Some(9001),
        z_unit: Some(9001),
        nodata: Some(format!("{NODATA}")),
        layout: Layout::Tiles(256, 256),
        transformation: false,
    };
    let path = out_dir.join(DEM_FILE);
    write(&path, &spec, &Samples::F32(z))?;
    Ok(Some(path))
}
