//! Driving one section (paper Section 2.4, eq. 50–58).
//!
//! The speed over the section is the lowest of three curves: full traction
//! from the entry speed (regimes 1–2), the cap v_max (regime 3, eq. 57), and
//! full braking back from the exit target (regime 4). Each switching point is
//! the root of a monotone, smooth function of speed, solved to the root
//! tolerance; nothing is quantized.

use super::forces::{Band, Limit, SectionModel};
use super::law::{Integrals, Law};
use super::quad::solve_from_halley;
use super::walk::Walk;
use crate::vehicle::Vehicle;

/// One piece of motion with a single law.
#[derive(Debug, Clone, Copy)]
pub struct Segment {
    /// What limits the force (gives the regime).
    pub limit: Limit,
    /// The law (`None` while cruising at constant speed).
    pub law: Option<Law>,
    /// Speed at the start (m/s).
    pub v0: f64,
    /// Speed at the end (m/s).
    pub v1: f64,
    /// Distance, time and wheel work.
    pub int: Integrals,
    /// Battery energy (J); negative when regenerating.
    pub energy_j: f64,
    /// Wheel force while cruising (N).
    pub cruise_force_n: f64,
}

/// Receives segments as they are computed (a trace recorder, or nothing).
pub trait SegmentSink {
    /// Called for every segment in driving order.
    fn segment(&mut self, _seg: &Segment) {}
}

/// Discards segments: the optimizer's fast path.
pub struct NoSink;
impl SegmentSink for NoSink {}

/// Result of one section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionRun {
    /// Exit speed (m/s).
    pub v_out: f64,
    /// Time spent (s).
    pub time_s: f64,
    /// Battery energy (J).
    pub energy_j: f64,
    /// Highest speed in the section (m/s).
    pub v_peak: f64,
}

/// Why a section cannot be driven.
#[derive(Debug, Clone, PartialEq)]
pub enum SectionFailure {
    /// The car comes to a standstill at this distance into the section.
    Stall {
        /// Distance from the section start (m).
        at_m: f64,
        /// Speed at the section start (m/s).
        v_in: f64,
    },
}

/// Context shared by all sections of one run.
pub struct Driver<'a> {
    /// The vehicle (battery power law).
    pub vehicle: &'a Vehicle,
    /// Root tolerance.
    pub tol: f64,
    /// Quadrature panels for map energy.
    pub panels: usize,
}

impl Driver<'_> {
    /// Drives a section of length `len` from `v_in`, ending at or below `w`.
    pub fn drive<S: SegmentSink>(
        &self,
        m: &SectionModel,
        v_in: f64,
        w: f64,
        len: f64,
        sink: &mut S,
    ) -> Result<SectionRun, SectionFailure> {
        let mut run = SectionRun {
            v_out: v_in,
            time_s: 0.0,
            energy_j: 0.0,
            v_peak: v_in,
        };
        let mut v = v_in;
        let mut left = len;
        // Too fast to reach the exit target even braking all the way (only
        // under the paper's braking rule; at the look-ahead envelope this is
        // the exact full-braking case): brake throughout.
        if v > w && m.brake_distance(v, w) >= left {
            // To rest by the end (a stop, or a final speed of 0) from the
            // envelope itself: the braking distance is the length to
            // rounding, which the speed after it would turn into a residue
            // of order √(rounding)·v. The car comes to rest at the end.
            if w == 0.0 && m.brake_distance(v, 0.0) - left <= 1e-9 * left.max(1.0) {
                self.brake(m, v, 0.0, &mut run, sink);
                run.v_out = 0.0;
                return Ok(run);
            }
            let v_end = self.brake_forward(m, v, left);
            if v_end < v {
                self.brake(m, v, v_end, &mut run, sink);
            } else {
                // A section so short that braking changes the speed by less
                // than its last digit.
                let b = &m.braking.as_slice()[m.braking.index_of(v, false)];
                self.hold_brake(m, b, v, left, &mut run, sink);
            }
            run.v_out = v_end;
            return Ok(run);
        }
        // Entered faster than this section allows (paper rule): brake to v_max.
        if v > m.v_max * (1.0 + 1e-12) {
            let d = m.brake_distance(v, m.v_max);
            self.brake(m, v, m.v_max, &mut run, sink);
            left -= d;
            v = m.v_max;
        }

        let walk = Walk::new(m, v);
        if walk.dir == 0 {
            // Exactly at a terminal speed: hold it, then brake if needed.
            let s_brake = m.brake_distance(v, w.min(v));
            self.cruise(m, v, (left - s_brake).max(0.0), &mut run, sink);
            self.brake(m, v, w.min(v), &mut run, sink);
            run.v_out = w.min(v);
            return Ok(run);
        }
        let end = walk.legs().last().map_or(v, |l| l.2);
        let total = walk.total();
        if walk.stalls && total <= left {
            return Err(SectionFailure::Stall {
                at_m: len - left + total,
                v_in,
            });
        }
        // Where does full traction alone end, and must the car brake?
        // `hi`/`lo` bracket the crossing speed v* with the braking curve.
        let (lo, hi) = if walk.dir > 0 {
            let reaches_cap = end >= m.v_max && total <= left;
            if reaches_cap {
                let s_brake = m.brake_distance(end, w);
                if total + s_brake <= left {
                    self.traction(m, &walk, end, None, &mut run, sink);
                    self.cruise(m, end, left - total - s_brake, &mut run, sink);
                    self.brake(m, end, w.min(end), &mut run, sink);
                    run.v_out = w.min(end);
                    return Ok(run);
                }
            } else if v < w && (end <= w || walk.distance_to(w) >= left) {
                // Never reaches the exit target: no braking.
                let v_out = walk.speed_after(left, self.tol);
                self.traction(m, &walk, v_out, Some(left), &mut run, sink);
                run.v_out = v_out;
                return Ok(run);
            }
            (v.max(w), end)
        } else {
            // Slowing under full traction (a grade above the terminal speed).
            let v_out = walk.speed_after(left, self.tol);
            if v_out <= w {
                self.traction(m, &walk, v_out, Some(left), &mut run, sink);
                run.v_out = v_out;
                return Ok(run);
            }
            (v_out, v)
        };
        // The traction and braking curves cross at v*: g(v*) = 0 with
        // g(v) = s_traction(v) + s_brake(v → w) − left, monotone in v.
        // g′ = v/a + v/d, g″ = (a − v a′)/a² + (d − v d′)/d².
        let g = |x: f64| {
            let val = walk.distance_to(x) + m.brake_distance(x, w) - left;
            let (a, da) = walk.accel_slope_at(x);
            let (d, dd) = m.brake_decel_slope(x);
            let slope = x / a + x / d;
            let curv = (a - x * da) / (a * a) + (d - x * dd) / (d * d);
            (val, slope, curv)
        };
        // First guess: constant accelerations, taken at the midpoints of the
        // speed ranges of a first constant-acceleration guess.
        let cross =
            |a: f64, d: f64| ((v * v * d + w * w * a + 2.0 * a * d * left) / (a + d)).sqrt();
        let g0 = cross(walk.accel_at(v).abs(), m.brake_decel(w)).clamp(lo, hi);
        let guess = cross(
            walk.accel_at(0.5 * (v + g0)).abs(),
            m.brake_decel(0.5 * (w + g0)),
        );
        let sign_lo = -f64::from(walk.dir);
        // Rounding at the envelope can put the crossing at the bracket's end.
        let v_star = if walk.dir > 0 && g(lo).0 >= 0.0 {
            lo
        } else if walk.dir < 0 && g(hi).0 >= 0.0 {
            hi
        } else {
            solve_from_halley(g, lo, hi, sign_lo, guess, self.tol, 1e-9 * len.max(1.0))
        };
        let s_brake = m.brake_distance(v_star, w);
        self.traction(m, &walk, v_star, Some(left - s_brake), &mut run, sink);
        self.brake(m, v_star, w, &mut run, sink);
        run.v_out = w;
        Ok(run)
    }

    /// Emits the traction legs of `walk` up to speed `v_to`. When the legs
    /// must cover exactly `length` metres (the end is set by distance, not by
    /// speed), the last leg's distance is that remainder: near a terminal
    /// speed, v cannot be represented finely enough to match it otherwise.
    fn traction<S: SegmentSink>(
        &self,
        m: &SectionModel,
        walk: &Walk,
        v_to: f64,
        length: Option<f64>,
        run: &mut SectionRun,
        sink: &mut S,
    ) {
        let mut covered = 0.0;
        let legs = walk.legs();
        for (k, &(i, v0, v1, _)) in legs.iter().enumerate() {
            let inside = if walk.dir > 0 { v_to <= v1 } else { v_to >= v1 };
            // The last leg ends the walk even when rounding put `v_to` a hair
            // past its edge (the closed form for the speed after a distance
            // can overshoot a terminal speed by an ulp).
            let reached = inside || k + 1 == legs.len();
            let end = if inside { v_to } else { v1 };
            let band = &m.traction.as_slice()[i];
            let rest = length
                .filter(|_| reached)
                .map(|total| (total - covered).max(0.0));
            if end != v0 {
                let mut int = band.law.integrals(v0, end);
                if let Some(rest) = rest {
                    if !(int.t.is_finite() && int.work.is_finite()) {
                        self.traction_to_terminal(band, v0, end, rest, run, sink);
                        break;
                    }
                    // The remainder, not the law's distance to `end`: near a
                    // terminal speed v cannot be represented finely enough.
                    int.s = rest;
                }
                covered += int.s;
                let energy_j = self.traction_energy(&band.law, v0, end, &int);
                self.emit(
                    band.limit,
                    Some(band.law),
                    v0,
                    end,
                    int,
                    energy_j,
                    0.0,
                    run,
                    sink,
                );
            } else if let Some(rest) = rest.filter(|&r| r > 0.0 && end > 0.0) {
                // A section so short that the speed changes by less than its
                // last digit: it is driven at that speed.
                self.hold(band.limit, end, rest, band.law.force_at(end), run, sink);
            }
            if reached {
                break;
            }
        }
    }

    /// The last traction leg when its end speed has rounded onto the
    /// terminal speed, which the law only reaches after infinite time (a long
    /// section driven at it): the law to a millionth of the leg's speed range
    /// short of it (the closed forms lose their digits within a few ulps of
    /// the root), then the speed held for the rest of `rest` metres.
    #[cold]
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn traction_to_terminal<S: SegmentSink>(
        &self,
        band: &Band,
        v0: f64,
        end: f64,
        rest: f64,
        run: &mut SectionRun,
        sink: &mut S,
    ) {
        let to = end - (end - v0) * 1e-6;
        let mut int = band.law.integrals(v0, to);
        let usable = (to - v0) * (end - to) > 0.0
            && int.t.is_finite()
            && int.work.is_finite()
            && int.s <= rest;
        let (hold, v_hold) = if !usable {
            // Nothing representable: the whole rest at the mean speed.
            (rest, 0.5 * (v0 + end))
        } else if end > 0.0 {
            (rest - int.s, end)
        } else {
            // Coming to rest: the last rounding-sized bit of the stop is the
            // law's (there is no holding a zero speed).
            int.s = rest;
            (0.0, end)
        };
        if usable {
            let energy_j = self.traction_energy(&band.law, v0, to, &int);
            self.emit(
                band.limit,
                Some(band.law),
                v0,
                to,
                int,
                energy_j,
                0.0,
                run,
                sink,
            );
        }
        if hold > 0.0 {
            // At the terminal speed the wheel force equals R(v).
            self.hold(
                band.limit,
                v_hold,
                hold,
                band.law.force_at(v_hold),
                run,
                sink,
            );
        }
    }

    fn traction_energy(&self, law: &Law, v0: f64, v1: f64, int: &Integrals) -> f64 {
        match self.vehicle.power_map_pij {
            None => int.work.max(0.0) / self.vehicle.drive_efficiency,
            Some(_) => law.integrate_dt(v0, v1, self.panels, |v| {
                self.vehicle.battery_power_w(law.force_at(v), v)
            }),
        }
    }

    fn cruise<S: SegmentSink>(
        &self,
        m: &SectionModel,
        v: f64,
        d: f64,
        run: &mut SectionRun,
        sink: &mut S,
    ) {
        if d > 0.0 {
            self.hold(Limit::Cruise, v, d, m.res.at(v), run, sink);
        }
    }

    fn brake<S: SegmentSink>(
        &self,
        m: &SectionModel,
        v_hi: f64,
        v_lo: f64,
        run: &mut SectionRun,
        sink: &mut S,
    ) {
        for b in m.braking.as_slice().iter().rev() {
            let top = v_hi.min(b.hi);
            let bottom = v_lo.max(b.lo);
            if top > bottom {
                let int = b.law.integrals(top, bottom);
                let energy_j = m.regen.energy_j(&b.law, top, bottom, int.work, self.panels);
                self.emit(
                    b.limit,
                    Some(b.law),
                    top,
                    bottom,
                    int,
                    energy_j,
                    0.0,
                    run,
                    sink,
                );
            }
        }
    }

    /// Emits `d` metres braking on band `b` at a speed `v` the section is
    /// too short to change: the regenerated share of the bounded force.
    fn hold_brake<S: SegmentSink>(
        &self,
        m: &SectionModel,
        b: &Band,
        v: f64,
        d: f64,
        run: &mut SectionRun,
        sink: &mut S,
    ) {
        let force = b.law.force_at(v);
        let int = Integrals {
            s: d,
            t: d / v,
            work: force * d,
        };
        let energy_j = if m.regen.efficiency == 0.0 {
            -m.regen.efficiency * (-int.work).max(0.0)
        } else {
            let (f, _) = m.regen.force_n(-force, v, b.law.accel_at(v));
            -m.regen.efficiency * f * d
        };
        self.emit(b.limit, None, v, v, int, energy_j, force, run, sink);
    }

    /// Emits `d` metres at constant speed `v` under `limit` with wheel
    /// force `force` (no law: the speed does not change there). The battery
    /// energy is the battery power for that force and speed over the time
    /// (zero for a braking force; braking goes through [`Self::hold_brake`]).
    fn hold<S: SegmentSink>(
        &self,
        limit: Limit,
        v: f64,
        d: f64,
        force: f64,
        run: &mut SectionRun,
        sink: &mut S,
    ) {
        let t = d / v;
        let int = Integrals {
            s: d,
            t,
            work: force * d,
        };
        let energy_j = self.vehicle.battery_power_w(force, v) * t;
        self.emit(limit, None, v, v, int, energy_j, force, run, sink);
    }

    /// Speed after braking `d` metres from `v` (m/s).
    fn brake_forward(&self, m: &SectionModel, v: f64, d: f64) -> f64 {
        let mut v = v;
        let mut left = d;
        for b in m.braking.as_slice().iter().rev() {
            if v <= b.lo {
                continue;
            }
            let full = b.law.distance(v, b.lo);
            if full >= left {
                return b.law.speed_after(v, left, b.lo, self.tol).unwrap_or(0.0);
            }
            left -= full;
            v = b.lo;
        }
        v
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn emit<S: SegmentSink>(
        &self,
        limit: Limit,
        law: Option<Law>,
        v0: f64,
        v1: f64,
        int: Integrals,
        energy_j: f64,
        cruise_force_n: f64,
        run: &mut SectionRun,
        sink: &mut S,
    ) {
        run.time_s += int.t;
        run.energy_j += energy_j;
        run.v_peak = run.v_peak.max(v0).max(v1);
        sink.segment(&Segment {
            limit,
            law,
            v0,
            v1,
            int,
            energy_j,
            cruise_force_n,
        });
    }
}
