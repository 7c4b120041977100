//! `[road]`: relocating the road's axis and edges in the point cloud
//! (`crate::road`, docs/ROAD.md).

use serde::{Deserialize, Serialize};

/// Where the plan geometry (x, y of the axis) comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum PlanSource {
    /// The cloud where it sees the road, the centerline elsewhere.
    #[default]
    Auto,
    /// The cloud only: a stretch it cannot see is an error.
    Cloud,
    /// The digitized vertices only (no relocation).
    Vertices,
}

/// `[road]`: the carriageway search and the axis fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoadConfig {
    /// `"auto"` | `"cloud"` | `"vertices"`.
    pub plan_source: PlanSource,
    /// How far either side of the given centerline the axis is searched (m).
    pub search_half_width_m: f64,
    /// Length of one cross-section slab along the road (m).
    pub slab_length_m: f64,
    /// Narrowest carriageway considered (m).
    pub min_width_m: f64,
    /// Widest carriageway considered (m).
    pub max_width_m: f64,
    /// Spacing of the knots of the edge splines (m).
    pub knot_spacing_m: f64,
    /// Weight of the second-difference penalty of the edge splines
    /// (1/m² per knot: larger is stiffer).
    pub smoothing_per_m2: f64,
    /// Gaussian z noise σ of the ground points (m).
    pub z_noise_m: f64,
    /// Shoulder width between the carriageway edge and the platform's
    /// breakline, used when intensity cannot calibrate it (m).
    pub shoulder_width_m: f64,
    /// Distance from the carriageway edge in to the painted edge line's
    /// centre (m).
    pub edge_line_inset_m: f64,
    /// Fewest ground points in a slab's search window for it to see the road.
    pub min_points_per_slab: usize,
    /// Largest axis change between neighbouring slabs in the coarse search (m).
    pub max_step_m: f64,
    /// ASPRS classes used as ground and near-ground (road surface 11 too).
    pub ground_classes: Vec<u8>,
    /// Lateral σ of the given centerline's vertices (m): their weight
    /// against the cloud in the axis fit (0.3 digitized, ~1.5 GPS, ~3 OSM).
    pub centerline_sd_m: f64,
}

impl Default for RoadConfig {
    fn default() -> Self {
        Self {
            plan_source: PlanSource::Auto,
            search_half_width_m: 6.0,
            slab_length_m: 10.0,
            min_width_m: 3.0,
            max_width_m: 9.0,
            knot_spacing_m: 5.0,
            smoothing_per_m2: 50.0,
            z_noise_m: 0.2,
            shoulder_width_m: 0.5,
            edge_line_inset_m: 0.1,
            min_points_per_slab: 20,
            max_step_m: 1.0,
            ground_classes: vec![2, 11],
            centerline_sd_m: 0.3,
        }
    }
}
