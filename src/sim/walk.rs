//! The traction curve of one section from its entry speed: the bands of the
//! envelope walked in the direction of motion, as legs with their distances
//! (paper Section 2.4, regimes 1–2).

use super::bands::{Band, MAX_BANDS};
use super::forces::SectionModel;
use super::law::Law;

/// The traction curve from an entry speed: consecutive bands in the direction
/// of motion, up to the cap, a terminal speed, or a standstill.
pub(super) struct Walk<'m> {
    pub(super) bands: &'m [Band],
    legs: [(usize, f64, f64, f64); MAX_BANDS],
    n: usize,
    /// +1 accelerating, −1 decelerating under full traction, 0 steady.
    pub(super) dir: i8,
    /// The walk ends at a standstill (v = 0).
    pub(super) stalls: bool,
}

impl<'m> Walk<'m> {
    pub(super) fn new(m: &'m SectionModel, v_in: f64) -> Self {
        let bands = m.traction.as_slice();
        // At a terminal speed itself (a previous section held it) a(v) is
        // zero up to rounding, and the rounding must not choose a direction:
        // either neighbouring law takes infinite time to leave it, and a
        // wrong sign would walk the law away from its root. Within 1e-12 of
        // it the speed is held.
        let mut a = m.traction_accel(v_in);
        // (Far from a root |a| is far above 1e-6 m/s²: the scan is skipped.)
        if a.abs() < 1e-6
            && bands
                .iter()
                .any(|b| b.law.root.is_some_and(|r| (v_in - r).abs() <= 1e-12 * r))
        {
            a = 0.0;
        }
        let dir: i8 = if a > 0.0 {
            1
        } else if a < 0.0 {
            -1
        } else {
            0
        };
        let mut walk = Walk {
            bands,
            legs: [(0, 0.0, 0.0, 0.0); MAX_BANDS],
            n: 0,
            dir,
            stalls: false,
        };
        if dir == 0 {
            return walk;
        }
        let mut i = m.traction.index_of(v_in, dir > 0);
        let mut v = v_in;
        loop {
            let b = &bands[i];
            let (edge, terminal) = if dir > 0 {
                (b.hi, b.law.root == Some(b.hi))
            } else {
                (b.lo, b.law.root == Some(b.lo))
            };
            let len = if terminal {
                f64::INFINITY
            } else {
                b.law.distance(v, edge)
            };
            walk.legs[walk.n] = (i, v, edge, len);
            walk.n += 1;
            let last = terminal
                || (dir > 0 && i + 1 == bands.len())
                || (dir < 0 && i == 0)
                || walk.n == walk.legs.len();
            if last {
                walk.stalls = dir < 0 && !terminal && i == 0;
                break;
            }
            v = edge;
            i = if dir > 0 { i + 1 } else { i - 1 };
        }
        walk
    }

    pub(super) fn legs(&self) -> &[(usize, f64, f64, f64)] {
        &self.legs[..self.n]
    }

    /// Distance to the end of the walk (m).
    pub(super) fn total(&self) -> f64 {
        self.legs().iter().map(|l| l.3).sum()
    }

    /// Distance from the entry speed to `v` (m).
    pub(super) fn distance_to(&self, v: f64) -> f64 {
        let mut s = 0.0;
        for &(i, v0, v1, len) in self.legs() {
            let inside = if self.dir > 0 { v <= v1 } else { v >= v1 };
            if inside {
                return s + self.bands[i].law.distance(v0, v);
            }
            s += len;
        }
        s
    }

    /// The law of the leg holding `v` (the last leg beyond them all);
    /// `None` for a walk without legs.
    pub(super) fn law_at(&self, v: f64) -> Option<&Law> {
        self.legs()
            .iter()
            .find(|&&(_, _, v1, _)| if self.dir > 0 { v <= v1 } else { v >= v1 })
            .or(self.legs().last())
            .map(|&(i, ..)| &self.bands[i].law)
    }

    /// Net acceleration and its slope d/dv at `v` on this walk.
    pub(super) fn accel_slope_at(&self, v: f64) -> (f64, f64) {
        self.law_at(v)
            .map_or((0.0, 0.0), |law| (law.accel_at(v), law.accel_slope(v)))
    }

    /// Net acceleration at `v` on this walk.
    pub(super) fn accel_at(&self, v: f64) -> f64 {
        self.law_at(v).map_or(0.0, |law| law.accel_at(v))
    }

    /// Speed after `d` metres (d ≤ total).
    pub(super) fn speed_after(&self, mut d: f64, tol: f64) -> f64 {
        for &(i, v0, v1, len) in self.legs() {
            if d <= len {
                return self.bands[i].law.speed_after_within(v0, d, v1, len, tol);
            }
            d -= len;
        }
        self.legs().last().map_or(0.0, |l| l.2)
    }
}
