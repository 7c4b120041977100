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
//! * [`output`] — `out/road.csv` and `out/road.geojson`;
//! * [`stage`] — the relocation as a step of `evroute ingest`.

mod coarse;
pub mod cross_section;
mod fine;
pub mod output;
pub mod relocate;
mod slabs;
pub mod stage;

pub use relocate::{Relocation, RoadStation, relocate};

use crate::config::{Config, RoadConfig};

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

/// The relocation's settings: `[road]` (read through, as `settings.slab_length_m`)
/// and the station spacing of `[centerline]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// `[road]`.
    pub road: RoadConfig,
    /// `centerline.station_spacing_m`: spacing of the output stations.
    pub station_spacing_m: f64,
}

impl Settings {
    /// From a validated config.
    pub fn from_config(config: &Config) -> Self {
        Settings {
            road: config.road.clone(),
            station_spacing_m: config.centerline.station_spacing_m,
        }
    }
}

impl std::ops::Deref for Settings {
    type Target = RoadConfig;

    fn deref(&self) -> &RoadConfig {
        &self.road
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings::from_config(&Config::default())
    }
}
