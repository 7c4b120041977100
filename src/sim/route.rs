//! The route as the forward pass drives it: the sections cut at the stops
//! (`track.stops`) into pieces, the stops as zeros of the speed envelope,
//! and the backward pass that gives the highest admissible speed at every
//! piece boundary (eq. 51 with look-ahead, and the stops and the final speed
//! as hard limits).
//!
//! Without stops every piece is a whole section and the backward pass is
//! the same arithmetic as before stops existed, so the figures are the same
//! to the last bit.

use super::Options;
use super::forces::Braking;
use crate::config::BrakingRule;
use crate::error::{Error, Result};
use crate::track::Track;

/// A stretch of one section driven with that section's model: the whole
/// section, or its part between two stops (or a stop and a section end).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Piece {
    /// Index of the section in the track.
    pub(super) section: usize,
    /// Distance from the section's start to the piece's start (m).
    pub(super) offset_m: f64,
    /// Length (m).
    pub(super) length_m: f64,
    /// The piece starts its section (the model is built here).
    pub(super) starts_section: bool,
    /// The piece ends its section.
    pub(super) ends_section: bool,
}

/// The pieces and where the car stands still between them.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Route {
    /// Pieces in driving order.
    pub(super) pieces: Vec<Piece>,
    /// `dwell_s[k]`: the car is at rest at the start of piece k (k = the
    /// piece count: at the finish) for this long (s); `None`: no stop there.
    pub(super) dwell_s: Vec<Option<f64>>,
    /// The chainage of each stop, in the same order (for messages).
    pub(super) stop_at_m: Vec<f64>,
}

/// A stop this close to a section boundary (relative to its chainage, at
/// least a nanometre) is at the boundary: a piece of rounding's length
/// would only add rounding.
const SNAP_REL: f64 = 1e-12;

impl Route {
    /// Cuts `track`'s sections at its stops; an error names the stop that
    /// lies off the road.
    pub(super) fn of_track(track: &Track) -> Result<Route> {
        let n = track.sections.len();
        let start = track.sections[0].x_ini_m;
        let last = &track.sections[n - 1];
        let end = last.x_ini_m + last.length_m;
        if track.stops.is_empty() {
            return Ok(Route::whole_sections(track));
        }
        let snap = |x: f64| SNAP_REL * x.abs().max(1e3);
        for (k, stop) in track.stops.iter().enumerate() {
            if stop.at_m < start - snap(start) || stop.at_m > end + snap(end) {
                return Err(Error::config(
                    format!("track.stops[{k}].at_m"),
                    format!(
                        "a stop at {} m lies off the road, which runs from {start} m to {end} m on the section table's chainage: move it onto the road or remove it",
                        stop.at_m
                    ),
                ));
            }
        }
        let mut route = Route {
            pieces: Vec::with_capacity(n + track.stops.len()),
            dwell_s: Vec::with_capacity(n + track.stops.len() + 1),
            stop_at_m: track.stops.iter().map(|s| s.at_m).collect(),
        };
        let mut stops = track.stops.iter().peekable();
        for (i, sec) in track.sections.iter().enumerate() {
            let x0 = sec.x_ini_m;
            let x1 = x0 + sec.length_m;
            // Stops at the section's start (the finish's are taken last).
            let mut dwell = None;
            while let Some(s) = stops.next_if(|s| s.at_m <= x0 + snap(x0)) {
                *dwell.get_or_insert(0.0) += s.dwell_s;
            }
            let (mut offset, mut first) = (0.0, true);
            // Stops strictly inside: each ends a piece.
            while let Some(s) = stops.next_if(|s| s.at_m < x1 - snap(x1)) {
                let cut = s.at_m - x0;
                route.push(i, offset, cut - offset, first, false, dwell);
                (dwell, offset, first) = (Some(s.dwell_s), cut, false);
            }
            route.push(i, offset, sec.length_m - offset, first, true, dwell);
        }
        // Stops at the finish.
        let mut dwell = None;
        for s in stops {
            *dwell.get_or_insert(0.0) += s.dwell_s;
        }
        route.dwell_s.push(dwell);
        Ok(route)
    }

    /// No stops: every piece is a whole section (the optimizer's common
    /// case, kept to a plain copy).
    fn whole_sections(track: &Track) -> Route {
        let pieces = track
            .sections
            .iter()
            .enumerate()
            .map(|(section, sec)| Piece {
                section,
                offset_m: 0.0,
                length_m: sec.length_m,
                starts_section: true,
                ends_section: true,
            })
            .collect();
        Route {
            pieces,
            dwell_s: vec![None; track.sections.len() + 1],
            stop_at_m: Vec::new(),
        }
    }

    fn push(
        &mut self,
        section: usize,
        offset_m: f64,
        length_m: f64,
        starts_section: bool,
        ends_section: bool,
        dwell_before: Option<f64>,
    ) {
        self.pieces.push(Piece {
            section,
            offset_m,
            length_m,
            starts_section,
            ends_section,
        });
        self.dwell_s.push(dwell_before);
    }

    /// The highest speed at every piece boundary (P + 1 values).
    ///
    /// A section boundary allows min(v_max either side) (eq. 51), a stop
    /// zero, the finish min(v_max of the last section, the final speed);
    /// under look-ahead braking each boundary also allows no more than the
    /// speed from which full braking (the same law as everywhere) reaches
    /// the next boundary's limit. The paper's rule brakes for the next
    /// section only, but stops and the final speed are planned ahead under
    /// it too ([`Route::hard_limits`]): a bus does not overrun its stop.
    pub(super) fn limits(
        &self,
        v_max: &[f64],
        brakes: &[Braking],
        final_speed_ms: f64,
        opts: &Options,
    ) -> Vec<f64> {
        let p = self.pieces.len();
        let mut limits = vec![0.0f64; p + 1];
        let hard = match opts.braking_rule {
            BrakingRule::Paper => self.hard_limits(brakes, final_speed_ms, opts.tol),
            BrakingRule::Lookahead => Vec::new(),
        };
        limits[p] = v_max[v_max.len() - 1].min(self.end_limit(final_speed_ms));
        for k in (0..p).rev() {
            let piece = &self.pieces[k];
            let i = piece.section;
            let boundary = if self.dwell_s[k].is_some() {
                0.0
            } else if !piece.starts_section {
                v_max[i]
            } else if i == 0 {
                v_max[0]
            } else {
                v_max[i].min(v_max[i - 1])
            };
            limits[k] = match opts.braking_rule {
                BrakingRule::Paper => boundary.min(hard[k]),
                BrakingRule::Lookahead if boundary == 0.0 => 0.0,
                BrakingRule::Lookahead => {
                    boundary.min(brakes[i].brake_back(limits[k + 1], piece.length_m, opts.tol))
                }
            };
        }
        limits
    }

    /// The stops and the final speed alone, planned with full braking
    /// ahead: +inf where neither constrains the speed.
    pub(super) fn hard_limits(
        &self,
        brakes: &[Braking],
        final_speed_ms: f64,
        tol: f64,
    ) -> Vec<f64> {
        let p = self.pieces.len();
        let mut hard = vec![f64::INFINITY; p + 1];
        hard[p] = self.end_limit(final_speed_ms);
        for k in (0..p).rev() {
            let piece = &self.pieces[k];
            hard[k] = if self.dwell_s[k].is_some() {
                0.0
            } else if hard[k + 1].is_finite() {
                brakes[piece.section].brake_back(hard[k + 1], piece.length_m, tol)
            } else {
                f64::INFINITY
            };
        }
        hard
    }

    /// The speed the finish allows apart from the last section's v_max.
    fn end_limit(&self, final_speed_ms: f64) -> f64 {
        if self.dwell_s[self.pieces.len()].is_some() {
            0.0
        } else {
            final_speed_ms
        }
    }

    /// What makes the start too fast, when the stops or the final speed do
    /// (for the initial-speed error): names the key to change.
    pub(super) fn hard_reason(&self) -> String {
        match self.stop_at_m.first() {
            Some(at) => format!(
                "the car cannot brake to rest at the stop at {at} m (track.stops) from it: move the stop or lower driving.initial_speed_kmh"
            ),
            None => "the car cannot brake to driving.final_speed_kmh by the finish from it: raise the final speed or lower driving.initial_speed_kmh".into(),
        }
    }
}
