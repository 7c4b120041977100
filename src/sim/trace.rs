//! The full trace: speed, acceleration, regime, force, power and energy
//! along the road, sampled from the exact segments (out/trace.csv).

use std::fmt::Write as _;
use std::path::Path;

use super::SegmentLog;
use super::forces::{Limit, resistance};
use super::regen::Regen;
use super::section::Segment;
use crate::error::Result;
use crate::io::{atomic_write, push_fixed};
use crate::track::Track;
use crate::vehicle::Vehicle;

/// One row of out/trace.csv.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceRow {
    /// Chainage (m).
    pub s_m: f64,
    /// Time (s).
    pub t_s: f64,
    /// Speed (m/s).
    pub v_ms: f64,
    /// Net acceleration (m/s²).
    pub a_ms2: f64,
    /// Regime 1–4 (Fig. 9); 0 at rest at a stop.
    pub regime: u8,
    /// Wheel force (N); negative while braking.
    pub traction_force_n: f64,
    /// Battery power (W).
    pub battery_power_w: f64,
    /// Battery energy used so far (J).
    pub energy_j: f64,
    /// Section id.
    pub section_id: u32,
    /// What limits the force.
    pub limit: Limit,
}

/// The CSV header of out/trace.csv.
pub const HEADER: &str =
    "s_m,t_s,v_ms,a_ms2,regime,traction_force_n,battery_power_w,energy_j,section_id,limit";

/// Samples the segments every `step_m` metres of chainage, plus both ends of
/// every segment (so each switching point appears exactly). `track` is the
/// one the log was driven on (its sections bound regeneration).
pub fn sample(
    log: &SegmentLog,
    track: &Track,
    vehicle: &Vehicle,
    step_m: f64,
    tol: f64,
    panels: usize,
) -> Vec<TraceRow> {
    let mut rows = Vec::new();
    let mut t0 = 0.0;
    let mut e0 = 0.0;
    let regens: Vec<Regen> = track
        .sections
        .iter()
        .map(|sec| Regen::of_section(vehicle, sec, &resistance(vehicle, sec)))
        .collect();
    for (i, id, s_start, seg) in &log.segments {
        let ctx = Context {
            vehicle,
            regen: &regens[*i],
            tol,
            panels,
        };
        if seg.limit == Limit::Stop {
            // A dwell: two rows at the stop, as the car halts and as it
            // starts again.
            for t in [t0, t0 + seg.int.t] {
                rows.push(at_rest(*id, *s_start, t, e0));
            }
            t0 += seg.int.t;
            continue;
        }
        let len = seg.int.s;
        let first = (s_start / step_m).floor() as i64 + 1;
        let mut locals = vec![0.0];
        let mut k = first;
        loop {
            let d = k as f64 * step_m - s_start;
            // Coming to rest, a sample a rounding short of the end would show
            // the residue √(rounding)·v of the closed form's speed.
            if d >= len || (seg.v1 == 0.0 && d >= len - 1e-9 * len.max(1.0)) {
                break;
            }
            if d > 0.0 {
                locals.push(d);
            }
            k += 1;
        }
        locals.push(len);
        for d in locals {
            rows.push(row_at(seg, *id, *s_start, d, t0, e0, &ctx));
        }
        t0 += seg.int.t;
        e0 += seg.energy_j;
    }
    rows
}

/// A row at rest at a stop: no force, no power, the energy so far.
fn at_rest(id: u32, s_m: f64, t_s: f64, energy_j: f64) -> TraceRow {
    TraceRow {
        s_m,
        t_s,
        v_ms: 0.0,
        a_ms2: 0.0,
        regime: Limit::Stop.regime(),
        traction_force_n: 0.0,
        battery_power_w: 0.0,
        energy_j,
        section_id: id,
        limit: Limit::Stop,
    }
}

/// What every row of one segment is sampled with.
struct Context<'a> {
    vehicle: &'a Vehicle,
    regen: &'a Regen,
    tol: f64,
    panels: usize,
}

fn row_at(
    seg: &Segment,
    id: u32,
    s_start: f64,
    d: f64,
    t0: f64,
    e0: f64,
    ctx: &Context,
) -> TraceRow {
    let Context {
        vehicle,
        regen,
        tol,
        panels,
    } = *ctx;
    let regime = seg.limit.regime();
    let (v, t, e, a, force) = match &seg.law {
        None => {
            let v = seg.v0;
            let t = d / v;
            let p = vehicle.battery_power_w(seg.cruise_force_n, v);
            // A braking hold (a section too short to change the speed): its
            // regenerated energy accrues evenly over its length.
            let e = if regime == 4 && seg.int.s > 0.0 {
                seg.energy_j * d / seg.int.s
            } else {
                p * t
            };
            (v, t, e, 0.0, seg.cruise_force_n)
        }
        Some(law) => {
            let v = if d >= seg.int.s {
                seg.v1
            } else {
                law.speed_after(seg.v0, d, seg.v1, tol).unwrap_or(seg.v1)
            };
            let int = law.integrals(seg.v0, v);
            let e = if regime == 4 {
                regen.energy_j(law, seg.v0, v, int.work, panels)
            } else if vehicle.power_map_pij.is_some() {
                law.integrate_dt(seg.v0, v, panels, |x| {
                    vehicle.battery_power_w(law.force_at(x), x)
                })
            } else {
                int.work.max(0.0) / vehicle.drive_efficiency
            };
            (v, int.t, e, law.accel_at(v), law.force_at(v))
        }
    };
    let power = if regime == 4 {
        match (&seg.law, regen.efficiency == 0.0) {
            // Regeneration off: exactly the unbounded expression.
            (_, true) => -regen.efficiency * (-force).max(0.0) * v,
            (Some(law), false) => regen.battery_power_w(law, v),
            (None, false) => -regen.efficiency * regen.force_n(-force, v, 0.0).0 * v,
        }
    } else {
        vehicle.battery_power_w(force, v)
    };
    TraceRow {
        s_m: s_start + d,
        t_s: t0 + t,
        v_ms: v,
        a_ms2: a,
        regime,
        traction_force_n: force,
        battery_power_w: power,
        energy_j: e0 + e,
        section_id: id,
        limit: seg.limit,
    }
}

/// The rows as CSV text.
pub fn to_csv(rows: &[TraceRow]) -> String {
    let mut out = String::with_capacity(rows.len() * 100);
    out.push_str(HEADER);
    out.push('\n');
    // Field by field with the fast fixed-point writer: the same text as
    // "{:.4},{:.5},{:.5},{:.5},{},{:.3},{:.2},{:.2},{},{}".
    for r in rows {
        for (x, decimals) in [(r.s_m, 4), (r.t_s, 5), (r.v_ms, 5), (r.a_ms2, 5)] {
            push_fixed(&mut out, x, decimals);
            out.push(',');
        }
        let _ = write!(out, "{},", r.regime);
        for (x, decimals) in [
            (r.traction_force_n, 3),
            (r.battery_power_w, 2),
            (r.energy_j, 2),
        ] {
            push_fixed(&mut out, x, decimals);
            out.push(',');
        }
        let _ = writeln!(out, "{},{}", r.section_id, r.limit.name());
    }
    out
}

/// Writes out/trace.csv atomically.
pub fn write_csv(rows: &[TraceRow], path: &Path) -> Result<()> {
    atomic_write(path, to_csv(rows).as_bytes())
}
