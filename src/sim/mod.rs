//! The vehicle simulator (paper Sections 2.2–2.4, eq. 9–59).
//!
//! [`simulate`] drives a [`Track`] with a [`Vehicle`]: a backward pass sets the
//! highest admissible speed at every section boundary (eq. 51, with look-ahead
//! over any number of short sections), then a forward pass drives each section
//! exactly (see [`section`]). The result is t_final, e_c (eq. 59) and, on
//! request, every motion segment for the trace.
//!
//! ```
//! use evroute::config::Config;
//! use evroute::sim::{simulate, Options};
//! use evroute::track::{Section, SectionTable, Track};
//! use evroute::vehicle::Vehicle;
//!
//! let config = Config::default();
//! let straight = Section {
//!     id: 1, x_ini_m: 0.0, x_final_m: 400.0, z_ini_m: 0.0, z_final_m: 0.0,
//!     radius_m: None, mu_x: None, mu_y: None, v_posted_kmh: None,
//! };
//! let table = SectionTable::new(vec![straight], "inline".as_ref()).unwrap();
//! let track = Track::from_table(&table, &config.track);
//! let vehicle = Vehicle::from_config(&config);
//! let out = simulate(&track, &vehicle, &Options::from_config(&config)).unwrap();
//! assert!(out.t_final_s > 8.0 && out.t_final_s < 15.0);
//! ```

pub mod bands;
pub mod braking;
mod closed;
mod envelope;
pub mod forces;
pub mod law;
mod quad;
pub mod regen;
mod route;
pub mod section;
pub mod stage;
pub mod trace;
mod walk;
mod wind;

use crate::config::{BrakingRule, Config, Integrator};
use crate::error::{Error, Result};
use crate::track::Track;
use crate::vehicle::Vehicle;
use forces::{Braking, Limit, ModelError, SectionModel, speed_limit};
use law::{Integrals, Method};
use route::Route;
use section::{Driver, NoSink, SectionFailure, Segment, SegmentSink};

/// Numerical and rule options of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Closed forms or quadrature.
    pub method: Method,
    /// Look-ahead or the paper's next-section rule.
    pub braking_rule: BrakingRule,
    /// Root tolerance.
    pub tol: f64,
    /// Quadrature panels (map energy and non-closed laws).
    pub panels: usize,
}

impl Options {
    /// From `[simulation]`.
    pub fn from_config(c: &Config) -> Self {
        let s = &c.simulation;
        Options {
            method: match s.integrator {
                Integrator::Exact => Method::Exact(s.quadrature_panels),
                Integrator::Quadrature => Method::Quadrature(s.quadrature_panels),
            },
            braking_rule: s.braking_rule,
            tol: s.root_tolerance,
            panels: s.quadrature_panels,
        }
    }
}

/// A boundary entered faster than the next section's v_max (paper rule only).
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Chainage of the boundary (m).
    pub chainage_m: f64,
    /// Id of the section entered.
    pub section_id: u32,
    /// Speed at the boundary (m/s).
    pub speed_ms: f64,
    /// The limit there (m/s).
    pub limit_ms: f64,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "section {} entered at {:.1} km/h, above its limit {:.1} km/h (s = {:.1} m; braking_rule = \"paper\")",
            self.section_id,
            self.speed_ms * 3.6,
            self.limit_ms * 3.6,
            self.chainage_m
        )
    }
}

/// Result of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// t_final (s).
    pub t_final_s: f64,
    /// e_c, battery energy consumed (J), eq. 59.
    pub e_c_j: f64,
    /// Highest speed reached (m/s).
    pub v_peak_ms: f64,
    /// Boundaries passed too fast (empty under look-ahead braking).
    pub violations: Vec<Violation>,
}

/// Receives per-section events and segments (for traces).
pub trait Recorder: SegmentSink {
    /// A section starts at chainage `s0_m` (from the track start).
    fn begin_section(&mut self, _index: usize, _id: u32, _s0_m: f64) {}
}

impl Recorder for NoSink {}

/// Simulates the whole track; the fast path (no trace).
pub fn simulate(track: &Track, vehicle: &Vehicle, opts: &Options) -> Result<Outcome> {
    simulate_with(track, vehicle, opts, &mut NoSink)
}

/// Simulates the whole track, passing every segment to `rec`.
pub fn simulate_with<R: Recorder>(
    track: &Track,
    vehicle: &Vehicle,
    opts: &Options,
    rec: &mut R,
) -> Result<Outcome> {
    let n = track.sections.len();
    if n == 0 {
        return Err(Error::Numerical {
            what: "simulate",
            message: "the track has no sections".into(),
        });
    }
    let cannot_brake = |i: usize, slope: f64| Error::Infeasible {
        section_id: track.sections[i].id,
        chainage_m: track.sections[i].x_ini_m,
        message: format!(
            "a descent of {:.1} % is steeper than the brakes can hold (mu_x η_b too low): check the elevations of this section",
            slope * 100.0
        ),
    };
    // The braking law of every section, used by both passes.
    let mut brakes: Vec<Braking> = Vec::with_capacity(n);
    for (i, sec) in track.sections.iter().enumerate() {
        // A match, not map_err and `?`: each of those moved the 300-byte law.
        match Braking::of_section(vehicle, sec, opts.method) {
            Ok(b) => brakes.push(b),
            Err(ModelError::CannotBrake { slope }) => return Err(cannot_brake(i, slope)),
        }
    }
    // Backward pass: the highest admissible speed at every piece boundary
    // (a piece is a section, or its part between stops).
    let route = Route::of_track(track)?;
    let v_max: Vec<f64> = track
        .sections
        .iter()
        .map(|s| speed_limit(vehicle, s))
        .collect();
    let limits = route.limits(&v_max, &brakes, vehicle.final_speed_ms, opts);
    check_initial_speed(track, vehicle, opts, &route, &brakes, &limits)?;

    let driver = Driver {
        vehicle,
        tol: opts.tol,
        panels: opts.panels,
    };
    let v0 = vehicle.initial_speed_ms;
    let mut out = Outcome {
        t_final_s: 0.0,
        e_c_j: 0.0,
        v_peak_ms: v0,
        violations: Vec::new(),
    };
    let mut v = v0;
    let mut s0 = 0.0;
    // One model, rebuilt in place for each section (its band arrays are
    // large enough that moving them showed up as memcpy in profiles).
    let mut slot: Option<SectionModel> = None;
    for (k, piece) in route.pieces.iter().enumerate() {
        let i = piece.section;
        let sec = &track.sections[i];
        if piece.starts_section {
            match &mut slot {
                Some(m) => m.rebuild(vehicle, sec, opts.method, &brakes[i]),
                None => {
                    slot = Some(SectionModel::with_braking(
                        vehicle,
                        sec,
                        opts.method,
                        &brakes[i],
                    ))
                }
            }
            rec.begin_section(i, sec.id, s0);
        }
        let Some(model) = slot.as_ref() else {
            return Err(Error::Numerical {
                what: "simulate",
                message: "a piece was driven before its section's model was built".into(),
            });
        };
        if let Some(dwell_s) = route.dwell_s[k] {
            stand(dwell_s, &mut out, rec);
            v = 0.0;
        }
        let target = limits[k + 1];
        let run = driver
            .drive(model, v, target, piece.length_m, rec)
            .map_err(|SectionFailure::Stall { at_m, v_in }| Error::Infeasible {
                section_id: sec.id,
                chainage_m: sec.x_ini_m + piece.offset_m + at_m,
                message: format!(
                    "the car stalls {:.1} m into the section (entered {}): a grade of {:.1} % is beyond its grip or power; raise powertrain.max_torque_nm or powertrain.gear_ratio, or check the elevations",
                    piece.offset_m + at_m,
                    if piece.starts_section || v_in > 0.0 {
                        format!("at {:.1} km/h", v_in * 3.6)
                    } else {
                        format!("from rest at the stop {:.1} m into it", piece.offset_m)
                    },
                    sec.slope * 100.0
                ),
            })?;
        if run.v_out > target * (1.0 + 1e-9) + 1e-9 {
            let next_id = match piece.ends_section {
                true => track.sections.get(i + 1).map_or(sec.id, |s| s.id),
                false => sec.id,
            };
            out.violations.push(Violation {
                chainage_m: sec.x_ini_m + piece.offset_m + piece.length_m,
                section_id: next_id,
                speed_ms: run.v_out,
                limit_ms: target,
            });
        }
        out.t_final_s += run.time_s;
        out.e_c_j += run.energy_j;
        out.v_peak_ms = out.v_peak_ms.max(run.v_peak);
        v = run.v_out;
        if piece.ends_section {
            s0 += sec.length_m;
        }
    }
    if let Some(dwell_s) = route.dwell_s[route.pieces.len()] {
        stand(dwell_s, &mut out, rec);
    }
    Ok(out)
}

/// The car at rest for `dwell_s` seconds: time, no energy (the model has no
/// auxiliary load), and a segment of zero length for the trace.
fn stand<R: Recorder>(dwell_s: f64, out: &mut Outcome, rec: &mut R) {
    out.t_final_s += dwell_s;
    rec.segment(&Segment {
        limit: Limit::Stop,
        law: None,
        v0: 0.0,
        v1: 0.0,
        int: Integrals {
            s: 0.0,
            t: dwell_s,
            work: 0.0,
        },
        energy_j: 0.0,
        cruise_force_n: 0.0,
    });
}

/// The initial speed must not exceed what the start allows (under the
/// paper's rule only the stops and the final speed are checked: it does not
/// plan for curves ahead).
fn check_initial_speed(
    track: &Track,
    vehicle: &Vehicle,
    opts: &Options,
    route: &Route,
    brakes: &[Braking],
    limits: &[f64],
) -> Result<()> {
    let v0 = vehicle.initial_speed_ms;
    let planned = !track.stops.is_empty() || vehicle.final_speed_ms.is_finite();
    let hard = || route.hard_limits(brakes, vehicle.final_speed_ms, opts.tol)[0];
    let bound = match opts.braking_rule {
        BrakingRule::Lookahead => limits[0],
        BrakingRule::Paper if planned => hard(),
        BrakingRule::Paper => return Ok(()),
    };
    if v0 <= bound * (1.0 + 1e-12) {
        return Ok(());
    }
    let reason = if planned && v0 > hard() * (1.0 + 1e-12) {
        route.hard_reason()
    } else {
        "driving.initial_speed_kmh".to_string()
    };
    Err(Error::Infeasible {
        section_id: track.sections[0].id,
        chainage_m: track.sections[0].x_ini_m,
        message: format!(
            "the initial speed {:.1} km/h is above the {:.1} km/h this start allows ({reason})",
            v0 * 3.6,
            bound * 3.6
        ),
    })
}

/// Collects every segment with its section and start chainage.
#[derive(Debug, Default)]
pub struct SegmentLog {
    /// (section index, section id, chainage at segment start, segment).
    pub segments: Vec<(usize, u32, f64, Segment)>,
    current: (usize, u32, f64),
}

impl SegmentSink for SegmentLog {
    fn segment(&mut self, seg: &Segment) {
        let (i, id, s) = self.current;
        self.segments.push((i, id, s, *seg));
        self.current.2 += seg.int.s;
    }
}

impl Recorder for SegmentLog {
    fn begin_section(&mut self, index: usize, id: u32, s0_m: f64) {
        self.current = (index, id, s0_m);
    }
}
