//! The ground around the axis and the airborne-LIDAR returns over it.

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::{AXIS_STEP_M, AxisPoint, gauss};
use crate::alignment::Alignment;
use crate::config::SynthConfig;

/// One generated return.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarPoint {
    /// Easting (m).
    pub x: f64,
    /// Northing (m).
    pub y: f64,
    /// Elevation (m).
    pub z: f64,
    /// ASPRS class.
    pub class: u8,
    /// LAS intensity (0 without road signals or with `synth.intensity = false`).
    pub intensity: u16,
    /// LAS `point_source_id`: the flight line (0 without road signals).
    pub source_id: u16,
}

/// Seeded smooth terrain: lateral slope and hills around the axis.
pub struct Terrain {
    phases: [f64; 4],
    lateral_slope: f64,
}

impl Terrain {
    /// Draws the terrain's phases and slope from `rng`.
    pub fn new(rng: &mut ChaCha8Rng) -> Self {
        let mut phases = [0.0; 4];
        for p in &mut phases {
            *p = rng.random::<f64>() * std::f64::consts::TAU;
        }
        Terrain {
            phases,
            lateral_slope: 0.08 + 0.1 * rng.random::<f64>(),
        }
    }

    /// The seeded hills at (x, y) (m).
    fn hills(&self, x: f64, y: f64) -> f64 {
        let p = &self.phases;
        6.0 * ((x / 410.0) + p[0]).sin() * ((y / 530.0) + p[1]).cos()
            + 2.5 * ((x / 170.0) + p[2]).sin() * ((y / 230.0) + p[3]).sin()
    }

    /// Ground at signed lateral offset `d` from the axis point `a`.
    pub(super) fn z(&self, a: &AxisPoint, d: f64, x: f64, y: f64) -> f64 {
        let hills = self.hills(x, y);
        let w = ((d.abs() - 4.0) / 20.0).clamp(0.0, 1.0);
        // Smoothstep keeps the blend continuous in slope too.
        let w = w * w * (3.0 - 2.0 * w);
        a.z + w * (hills + self.lateral_slope * (d.abs() - 4.0).max(0.0) * d.signum())
    }
}

/// What every return is generated from.
pub struct Scene<'a> {
    /// The truth.
    pub alignment: &'a Alignment,
    /// Its samples every [`AXIS_STEP_M`].
    pub axis: &'a [AxisPoint],
    /// The samples' (x, y), for the nearest axis point of a return.
    pub near_axis: ImmutableKdTree<f64, 2>,
    /// The ground.
    pub terrain: Terrain,
    /// The road's own signals (`synth.road_signals`), else `None`.
    pub signals: Option<super::signals::Signals>,
}

/// One return: where it falls, the ground there, and what it hit.
///
/// Uniform over the corridor: s uniform, d uniform, thinned on the inside
/// of curves by the area factor (1 − d κ). The terrain is a function of
/// (x, y): its road reference is the nearest axis point, whichever part of
/// the road generated the point. (Road-surface signals belong here.)
pub fn lidar_point(scene: &Scene, sy: &SynthConfig, rng: &mut ChaCha8Rng) -> LidarPoint {
    let (ax, half) = (scene.axis, sy.corridor_half_width_m);
    let (a, d) = loop {
        let i = (rng.random::<f64>() * (ax.len() - 1) as f64) as usize;
        let d = (rng.random::<f64>() * 2.0 - 1.0) * half;
        let kappa = scene.alignment.curvature_at(ax[i].s);
        let factor = 1.0 - d * kappa;
        if rng.random::<f64>() * (1.0 + half * kappa.abs()) <= factor {
            break (ax[i], d);
        }
    };
    let t = rng.random::<f64>() * AXIS_STEP_M;
    let (x0, y0) = (a.x + t * a.heading.cos(), a.y + t * a.heading.sin());
    let (x, y) = (x0 - d * a.heading.sin(), y0 + d * a.heading.cos());
    let nn = scene
        .near_axis
        .query(&[x, y])
        .nearest_one::<SquaredEuclidean<f64>>()
        .execute();
    let ref_pt = ax[nn.item as usize];
    // Signed offset from the nearest axis point (left positive).
    let d = -(x - ref_pt.x) * ref_pt.heading.sin() + (y - ref_pt.y) * ref_pt.heading.cos();
    if let Some(sig) = &scene.signals {
        return super::signals::point(scene, sig, sy, ref_pt, d, (x, y), rng);
    }
    let ground = scene.terrain.z(&ref_pt, d, x, y);
    let noise = gauss(rng) * sy.z_noise_m;
    let off_road = d.abs() > 6.0;
    let r = rng.random::<f64>();
    let (z, class) = if r < 0.0005 {
        (ground + (rng.random::<f64>() - 0.5) * 80.0, 7)
    } else if off_road && r < 0.15 {
        (
            ground + 0.5 + 14.5 * rng.random::<f64>(),
            3 + (rng.random::<f64>() * 3.0) as u8,
        )
    } else if off_road && d.abs() > 15.0 && r < 0.18 {
        (ground + 3.0 + 7.0 * rng.random::<f64>(), 6)
    } else {
        (ground + noise, 2)
    };
    LidarPoint {
        x,
        y,
        z,
        class: class.min(7),
        intensity: 0,
        source_id: 0,
    }
}

impl Terrain {
    /// Ground with the road's cross-section `z_road(d)` (m above the axis)
    /// near it, blending into the hills and lateral slope from `d0` outward
    /// over 20 m (smoothstep: continuous in slope).
    pub fn z_with_road(
        &self,
        a: &AxisPoint,
        d: f64,
        (x, y): (f64, f64),
        d0: f64,
        z_road: impl Fn(f64) -> f64,
    ) -> f64 {
        let w = ((d.abs() - d0) / 20.0).clamp(0.0, 1.0);
        let w = w * w * (3.0 - 2.0 * w);
        let far = z_road(d0 * d.signum())
            + self.hills(x, y)
            + self.lateral_slope * (d.abs() - d0).max(0.0) * d.signum();
        a.z + (1.0 - w) * z_road(d) + w * far
    }
}
