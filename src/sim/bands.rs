//! Speed bands: a contiguous cover of a speed interval, each band with one
//! law and the limit that sets its force (the trace's `limit` column).

use super::law::Law;

/// The most bands one traction envelope can have.
pub const MAX_BANDS: usize = 8;

/// What limits the force in a band (the trace's `limit` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// Motor torque, eq. 26 below v_c (regime 1).
    Torque,
    /// Tyre grip on the driven axle(s), eq. 36–39 (regime 1).
    Grip,
    /// Longitudinal comfort limit a_x (regime 1).
    Comfort,
    /// Motor power, eq. 26 above v_c (regime 2).
    Power,
    /// Constant speed at v_max, eq. 57 (regime 3).
    Cruise,
    /// Braking at the grip limit, eq. 40–41 (regime 4).
    BrakeGrip,
    /// Braking at the deceleration limit, eq. 42 (regime 4).
    BrakeLimit,
    /// At rest at a stop (`track.stops`) for its dwell; "regime 0", none of
    /// the paper's four.
    Stop,
}

impl Limit {
    /// The paper's regime number (Fig. 9).
    pub fn regime(self) -> u8 {
        match self {
            Limit::Torque | Limit::Grip | Limit::Comfort => 1,
            Limit::Power => 2,
            Limit::Cruise => 3,
            Limit::BrakeGrip | Limit::BrakeLimit => 4,
            Limit::Stop => 0,
        }
    }

    /// Lower-case name for files.
    pub fn name(self) -> &'static str {
        match self {
            Limit::Torque => "torque",
            Limit::Grip => "grip",
            Limit::Comfort => "comfort",
            Limit::Power => "power",
            Limit::Cruise => "cruise",
            Limit::BrakeGrip => "brake_grip",
            Limit::BrakeLimit => "brake_limit",
            Limit::Stop => "stop",
        }
    }
}

/// A speed interval [lo, hi] with one law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Lower speed (m/s).
    pub lo: f64,
    /// Upper speed (m/s).
    pub hi: f64,
    /// The law.
    pub law: Law,
    /// What limits the force.
    pub limit: Limit,
}

/// Up to N bands sorted by speed, contiguous, covering [0, top].
#[derive(Debug, Clone, Copy)]
pub struct Bands<const N: usize> {
    pub(super) len: usize,
    pub(super) items: [Band; N],
}

impl<const N: usize> Bands<N> {
    pub(super) fn new(first: Band) -> Self {
        Bands {
            len: 1,
            items: [first; N],
        }
    }

    pub(super) fn push(&mut self, band: Band) {
        if self.len < N {
            self.items[self.len] = band;
            self.len += 1;
        }
    }

    /// Inserts `band` at position `at`, dropping the last band if full.
    pub(super) fn insert(&mut self, at: usize, band: Band) {
        let end = self.len.min(N - 1);
        for k in (at..end).rev() {
            self.items[k + 1] = self.items[k];
        }
        self.items[at] = band;
        self.len = (self.len + 1).min(N);
    }

    /// The bands as a slice.
    pub fn as_slice(&self) -> &[Band] {
        &self.items[..self.len]
    }

    /// Index of the band holding `v`; at a shared edge, the upper band when
    /// `upward`, else the lower.
    pub fn index_of(&self, v: f64, upward: bool) -> usize {
        let bands = self.as_slice();
        for (i, b) in bands.iter().enumerate() {
            let inside = if upward {
                v >= b.lo && v < b.hi
            } else {
                v > b.lo && v <= b.hi
            };
            if inside {
                return i;
            }
        }
        if v <= bands[0].lo { 0 } else { self.len - 1 }
    }
}
