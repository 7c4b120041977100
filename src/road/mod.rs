//! The road from the point cloud: the carriageway found in the ground points
//! around a given centerline, and its axis, width and edges fitted to them
//! (docs/ROAD.md).
//!
//! * [`cross_section`] — the cross-section model (crown, superelevation,
//!   shoulders, ditch, cut and fill; per-surface intensities) and the seeded
//!   point generator built on it;
//! * [`relocate`] — the relocation: a coarse search in cross-section slabs
//!   (intensity contrast, platform planarity and breaklines, painted lines),
//!   then one fit of both edges as penalized splines of chainage to every
//!   point at once, fused with the digitized vertices;
//! * [`output`] — `out/road.csv` and `out/road.geojson`.

mod coarse;
pub mod cross_section;
mod fine;
pub mod output;
pub mod relocate;
mod slabs;

pub use relocate::{Relocation, RoadStation, relocate};

use crate::config::{Config, PlanSource};

/// One LIDAR return as the relocation needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadPoint {
    /// Easting (m).
    pub x: f64,
    /// Northing (m).
    pub y: f64,
    /// Elevation (m).
    pub z: f64,
    /// Raw LAS intensity (0 everywhere when the survey has none).
    pub intensity: u16,
    /// The flight line (LAS `point_source_id`); intensities are normalized
    /// per value.
    pub source_id: u16,
    /// ASPRS class.
    pub class: u8,
}

/// Which signals of the cloud fixed a station's axis (a bit set).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Cues(pub u8);

impl Cues {
    /// The carriageway is darker than its sides.
    pub const INTENSITY: u8 = 1;
    /// The platform is a plane with breaklines at its edges.
    pub const GEOMETRY: u8 = 2;
    /// Painted edge lines were hit.
    pub const PAINT: u8 = 4;

    /// `intensity+geometry+paint`, or `none`.
    pub fn label(self) -> String {
        let names = [
            (Self::INTENSITY, "intensity"),
            (Self::GEOMETRY, "geometry"),
            (Self::PAINT, "paint"),
        ];
        let used: Vec<&str> = names
            .iter()
            .filter(|(b, _)| self.0 & b != 0)
            .map(|(_, n)| *n)
            .collect();
        if used.is_empty() {
            "none".into()
        } else {
            used.join("+")
        }
    }
}

/// The relocation's settings (`[road]`, plus the station spacing of
/// `[centerline]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// `road.plan_source`.
    pub plan_source: PlanSource,
    /// `road.search_half_width_m`.
    pub search_half_width_m: f64,
    /// `road.slab_length_m`.
    pub slab_length_m: f64,
    /// `road.min_width_m`.
    pub min_width_m: f64,
    /// `road.max_width_m`.
    pub max_width_m: f64,
    /// `road.knot_spacing_m`.
    pub knot_spacing_m: f64,
    /// `road.smoothing_per_m2`.
    pub smoothing_per_m2: f64,
    /// `road.z_noise_m`.
    pub z_noise_m: f64,
    /// `road.shoulder_width_m`.
    pub shoulder_width_m: f64,
    /// `road.edge_line_inset_m`.
    pub edge_line_inset_m: f64,
    /// `road.min_points_per_slab`.
    pub min_points_per_slab: usize,
    /// `road.max_step_m`.
    pub max_step_m: f64,
    /// `road.ground_classes`.
    pub ground_classes: Vec<u8>,
    /// `centerline.station_spacing_m`: spacing of the output stations.
    pub station_spacing_m: f64,
}

impl Settings {
    /// From a validated config.
    pub fn from_config(config: &Config) -> Self {
        let r = &config.road;
        Settings {
            plan_source: r.plan_source,
            search_half_width_m: r.search_half_width_m,
            slab_length_m: r.slab_length_m,
            min_width_m: r.min_width_m,
            max_width_m: r.max_width_m,
            knot_spacing_m: r.knot_spacing_m,
            smoothing_per_m2: r.smoothing_per_m2,
            z_noise_m: r.z_noise_m,
            shoulder_width_m: r.shoulder_width_m,
            edge_line_inset_m: r.edge_line_inset_m,
            min_points_per_slab: r.min_points_per_slab,
            max_step_m: r.max_step_m,
            ground_classes: r.ground_classes.clone(),
            station_spacing_m: config.centerline.station_spacing_m,
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings::from_config(&Config::default())
    }
}
