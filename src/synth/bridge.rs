//! A bridge over a valley (`synth.bridge_*`): the road's returns between
//! the abutments become deck points (class 17) at the road's own level, and
//! everything beyond the deck's half width drops into a valley that crosses
//! the road, its sides falling 1:1 from the abutments to a flat floor
//! `bridge_valley_depth_m` below. The deck hides the valley under it (no
//! return there). A data gap (`synth.gap_*`): no return within
//! `gap_half_width_m` of the axis between two chainages. Draws nothing from
//! the survey's random stream.

use kiddo::SquaredEuclidean;

use super::terrain::{LidarPoint, Scene};
use crate::config::SynthConfig;

/// ASPRS bridge deck.
const DECK_CLASS: u8 = 17;
/// Classes that are the road surface, and so the deck on a bridge.
const GROUND_CLASS: u8 = 2;

/// True when `[synth]` asks for a bridge.
pub fn enabled(sy: &SynthConfig) -> bool {
    sy.bridge_to_m > sy.bridge_from_m && sy.bridge_valley_depth_m > 0.0
}

/// Depth of the valley below the road's level at chainage `s_m` (m): 0
/// outside the deck, the sides falling 1:1 from each abutment.
pub fn valley_depth_m(sy: &SynthConfig, s_m: f64) -> f64 {
    if !enabled(sy) {
        return 0.0;
    }
    (s_m - sy.bridge_from_m)
        .min(sy.bridge_to_m - s_m)
        .min(sy.bridge_valley_depth_m)
        .max(0.0)
}

/// The return `p` with the bridge: on the deck (within its half width of
/// the nearest axis point) ground becomes deck; beyond it, in the valley,
/// every return drops by the valley's depth there. None in the data gap.
pub fn apply(scene: &Scene, sy: &SynthConfig, p: LidarPoint) -> Option<LidarPoint> {
    let gap = sy.gap_to_m > sy.gap_from_m;
    if !enabled(sy) && !gap {
        return Some(p);
    }
    let nn = scene
        .near_axis
        .query(&[p.x, p.y])
        .nearest_one::<SquaredEuclidean<f64>>()
        .execute();
    let a = scene.axis[nn.item as usize];
    let (c, s) = (a.heading.cos(), a.heading.sin());
    let along = a.s + (p.x - a.x) * c + (p.y - a.y) * s;
    let across = -(p.x - a.x) * s + (p.y - a.y) * c;
    if gap && (sy.gap_from_m..=sy.gap_to_m).contains(&along) && across.abs() <= sy.gap_half_width_m
    {
        return None;
    }
    let depth = valley_depth_m(sy, along);
    if depth <= 0.0 {
        return Some(p);
    }
    Some(if across.abs() <= sy.bridge_deck_half_width_m {
        LidarPoint {
            class: if p.class == GROUND_CLASS {
                DECK_CLASS
            } else {
                p.class
            },
            ..p
        }
    } else {
        LidarPoint {
            z: p.z - depth,
            ..p
        }
    })
}
