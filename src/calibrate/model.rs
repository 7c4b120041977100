//! The simulated speed at given stations: the exact simulator's segments
//! evaluated where the telemetry is compared (no resampling error).

use crate::config::Config;
use crate::error::Result;
use crate::sim::forces::Limit;
use crate::sim::{Options, SegmentLog, simulate_with};
use crate::track::{SectionTable, Track};
use crate::vehicle::Vehicle;

/// The simulated speed (m/s) at each of `stations_m` (chainage from the
/// table's start, increasing) for the vehicle and driver of `config`.
pub fn speeds_at(config: &Config, table: &SectionTable, stations_m: &[f64]) -> Result<Vec<f64>> {
    let track = Track::from_table(table, &config.track);
    let vehicle = Vehicle::from_config(config);
    let opts = Options::from_config(config);
    let mut log = SegmentLog::default();
    simulate_with(&track, &vehicle, &opts, &mut log)?;
    let mut out = Vec::with_capacity(stations_m.len());
    let mut k = 0;
    let segments = &log.segments;
    for &s in stations_m {
        // Segments are in driving order; a station belongs to the first
        // segment whose end is at or beyond it.
        while k + 1 < segments.len() {
            let (_, _, s0, seg) = &segments[k];
            if seg.limit != Limit::Stop && s <= s0 + seg.int.s {
                break;
            }
            k += 1;
        }
        let Some((_, _, s0, seg)) = segments.get(k) else {
            out.push(f64::NAN);
            continue;
        };
        let d = (s - s0).clamp(0.0, seg.int.s);
        let v = match &seg.law {
            None => seg.v0,
            Some(_) if d >= seg.int.s => seg.v1,
            Some(law) => law
                .speed_after(seg.v0, d, seg.v1, opts.tol)
                .unwrap_or(seg.v1),
        };
        out.push(v);
    }
    Ok(out)
}
