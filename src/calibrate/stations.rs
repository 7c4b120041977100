//! The common stations where measured and simulated speeds are compared.

use super::telemetry::Telemetry;
use crate::config::Config;
use crate::error::{Error, Result};

/// Stations every `calibrate.station_step_m` over the part of the road the
/// log covers (its distances shifted by `calibrate.start_m`), less
/// `calibrate.trim_m` at either end and around each stop, and the measured
/// speed at each, interpolated linearly between the logged samples.
pub fn compare(
    tel: &Telemetry,
    road_length_m: f64,
    config: &Config,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let c = &config.calibrate;
    let shift = c.start_m;
    let first = tel.samples.first().map_or(0.0, |s| s.s_m + shift);
    let last = tel.samples.last().map_or(0.0, |s| s.s_m + shift);
    let lo = first.max(0.0) + c.trim_m;
    let hi = last.min(road_length_m) - c.trim_m;
    let near_stop = |s: f64| {
        config
            .track
            .stops
            .iter()
            .any(|st| c.trim_m > 0.0 && (s - st.at_m).abs() < c.trim_m)
    };
    let mut stations = Vec::new();
    let mut measured = Vec::new();
    let mut k = 0;
    let samples = &tel.samples;
    let mut i = (lo / c.station_step_m).ceil() as i64;
    while (i as f64) * c.station_step_m <= hi + 1e-9 {
        let s = i as f64 * c.station_step_m;
        i += 1;
        if near_stop(s) {
            continue;
        }
        // The last sample at or before s; the speed between it and the next.
        while k + 1 < samples.len() && samples[k + 1].s_m + shift <= s {
            k += 1;
        }
        let a = &samples[k];
        let v = match samples.get(k + 1) {
            Some(b) if b.s_m > a.s_m => {
                let w = ((s - shift - a.s_m) / (b.s_m - a.s_m)).clamp(0.0, 1.0);
                a.v_ms + w * (b.v_ms - a.v_ms)
            }
            _ => a.v_ms,
        };
        stations.push(s);
        measured.push(v);
    }
    if stations.len() < 3 {
        return Err(Error::Table {
            path: tel.path.clone(),
            location: String::new(),
            message: format!(
                "the log covers {:.1}–{:.1} m of a {:.1} m road ({} stations): check calibrate.start_m, the distance unit, or that the log belongs to this road",
                first,
                last,
                road_length_m,
                stations.len()
            ),
        });
    }
    Ok((stations, measured))
}
