//! The road's own signals in the synthetic survey (`synth.road_signals`):
//! the cross-section of `crate::road::cross_section` (carriageway of slowly
//! varying width, crown or superelevation, shoulders, cut with ditch or
//! fill, so the platform's edges are breaklines), intensity by surface with
//! bright painted edge lines and a gain per flight line (`point_source_id`),
//! and a few parked vehicles and overhanging trees that hide the ground.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::terrain::{LidarPoint, Scene};
use super::{AxisPoint, gauss};
use crate::config::SynthConfig;
use crate::road::cross_section::{CrossSection, SynthRoad};

/// Flight lines with their own gain (cycled across x).
const FLIGHT_LINES: usize = 64;
/// A parked vehicle's footprint (m, along × across) and roof height (m).
const VEHICLE_LENGTH_M: f64 = 4.5;
const VEHICLE_WIDTH_M: f64 = 1.8;
const VEHICLE_HEIGHT_M: f64 = 1.5;
/// Share of the returns under a crown that hit the crown, not the ground.
const CROWN_HIT: f64 = 0.6;
/// Terrain blends in this far beyond the platform's breakline (m): past the
/// ditch and the cut or fill slope.
const BLEND_FROM_M: f64 = 4.0;

/// What the signals are drawn from, fixed for the survey.
pub struct Signals {
    gains: Vec<f64>,
    /// (chainage, lateral centre) of each parked vehicle (m).
    vehicles: Vec<(f64, f64)>,
    /// (x, y, crown radius) of each tree (m).
    trees: Vec<(f64, f64, f64)>,
}

/// The carriageway's cross-section at chainage `s`, curvature `k`.
pub fn section(sy: &SynthConfig, s: f64, k: f64) -> CrossSection {
    SynthRoad {
        axis: &[],
        width_m: sy.road_width_m,
        width_wave_m: sy.road_width_wave_m,
    }
    .section_at(s, k)
}

impl Signals {
    /// Gains, vehicles and trees drawn from their own stream of
    /// `synth.seed` (the points' stream is not shifted by them).
    pub fn new(sy: &SynthConfig, axis: &[AxisPoint]) -> Signals {
        let mut rng = ChaCha8Rng::seed_from_u64(sy.seed ^ 0x5157_u64.rotate_left(40));
        let gains = (0..FLIGHT_LINES)
            .map(|_| 0.75 + 0.55 * rng.random::<f64>())
            .collect();
        let length = axis.last().map_or(0.0, |a| a.s);
        let chainage =
            |rng: &mut ChaCha8Rng| 100.0 + (length - 200.0).max(0.0) * rng.random::<f64>();
        let vehicles = (0..sy.parked_vehicles)
            .map(|_| {
                let s = chainage(&mut rng);
                // On the right lane, against its edge.
                (s, -(0.5 * sy.road_width_m - 0.3 - 0.5 * VEHICLE_WIDTH_M))
            })
            .collect();
        let trees = (0..sy.overhanging_trees)
            .map(|_| {
                let s = chainage(&mut rng);
                let side = if rng.random::<f64>() < 0.5 { 1.0 } else { -1.0 };
                let radius = 4.0 + 2.0 * rng.random::<f64>();
                let a = axis[axis.partition_point(|p| p.s < s).min(axis.len() - 1)];
                let d = side * (0.5 * sy.road_width_m + 3.0);
                (a.x - d * a.heading.sin(), a.y + d * a.heading.cos(), radius)
            })
            .collect();
        Signals {
            gains,
            vehicles,
            trees,
        }
    }
}

/// The ground with the road's cross-section at offset `d` from the nearest
/// axis point `a` (the surface the returns and synth's DTM are drawn from).
pub fn ground_z(scene: &Scene, sy: &SynthConfig, a: AxisPoint, d: f64, xy: (f64, f64)) -> f64 {
    let cs = section(sy, a.s, scene.alignment.curvature_at(a.s));
    ground_on(scene, &cs, a, d, xy)
}

fn ground_on(scene: &Scene, cs: &CrossSection, a: AxisPoint, d: f64, xy: (f64, f64)) -> f64 {
    let platform_m = 0.5 * cs.width_m + cs.shoulder_m;
    scene
        .terrain
        .z_with_road(&a, d, xy, platform_m + BLEND_FROM_M, |u| cs.z_offset(u))
}

/// One return at offset `d` from the nearest axis point `a`.
pub fn point(
    scene: &Scene,
    sig: &Signals,
    sy: &SynthConfig,
    a: AxisPoint,
    d: f64,
    (x, y): (f64, f64),
    rng: &mut ChaCha8Rng,
) -> LidarPoint {
    let cs = section(sy, a.s, scene.alignment.curvature_at(a.s));
    let platform_m = 0.5 * cs.width_m + cs.shoulder_m;
    let ground = ground_on(scene, &cs, a, d, (x, y));
    let strip = ((x / sy.flight_line_width_m).floor() as i64).rem_euclid(FLIGHT_LINES as i64);
    let gain = sig.gains[strip as usize];
    let raw = |mean: f64, sd: f64, rng: &mut ChaCha8Rng| {
        ((mean + sd * gauss(rng)) * gain).clamp(1.0, 65535.0) as u16
    };
    let s = a.s + (x - a.x) * a.heading.cos() + (y - a.y) * a.heading.sin();
    let in_vehicle = sig.vehicles.iter().any(|&(sv, dv)| {
        (s - sv).abs() <= 0.5 * VEHICLE_LENGTH_M && (d - dv).abs() <= 0.5 * VEHICLE_WIDTH_M
    });
    let in_crown = sig
        .trees
        .iter()
        .any(|&(tx, ty, r)| (x - tx).hypot(y - ty) <= r);
    let off_road = d.abs() > platform_m + 1.0;
    let r = rng.random::<f64>();
    let (z, class, intensity) = if in_vehicle {
        let z = ground + 0.3 + (VEHICLE_HEIGHT_M - 0.3) * rng.random::<f64>();
        (z, 1, raw(70.0, 30.0, rng))
    } else if in_crown && r < CROWN_HIT {
        (
            ground + 5.0 + 7.0 * rng.random::<f64>(),
            5,
            raw(60.0, 25.0, rng),
        )
    } else if r < 0.0005 {
        (
            ground + (rng.random::<f64>() - 0.5) * 80.0,
            7,
            raw(40.0, 20.0, rng),
        )
    } else if off_road && r < 0.15 {
        let class = 3 + (rng.random::<f64>() * 3.0) as u8;
        let z = ground + 0.5 + 14.5 * rng.random::<f64>();
        (z, class.min(5), raw(60.0, 25.0, rng))
    } else if off_road && d.abs() > 15.0 && r < 0.18 {
        (
            ground + 3.0 + 7.0 * rng.random::<f64>(),
            6,
            raw(80.0, 20.0, rng),
        )
    } else {
        let z = ground + sy.z_noise_m * gauss(rng);
        (z, 2, cs.intensity_draw(d, gain, rng))
    };
    LidarPoint {
        x,
        y,
        z,
        class,
        intensity: if sy.intensity { intensity } else { 0 },
        source_id: 1 + strip as u16,
    }
}
