//! Point flags and classes as the LAS 1.4 specification (R15) means them:
//! withheld points are deleted, noise (classes 7 and 18) is never ground,
//! overlap points (the 1.4 overlap flag; class 12 in formats 0–5) are kept
//! unless `survey.drop_overlap`, bridge decks (class 17) are counted.

use serde::Serialize;

use super::las::PointFlags;

/// ASPRS low noise.
pub const LOW_NOISE: u8 = 7;
/// ASPRS high noise (LAS 1.4).
pub const HIGH_NOISE: u8 = 18;
/// ASPRS overlap points (formats 0–5; reserved in 6–10, which use the flag).
pub const OVERLAP_CLASS: u8 = 12;
/// ASPRS bridge deck (LAS 1.4).
pub const BRIDGE_DECK: u8 = 17;

/// True for the noise classes, which are never ground.
pub fn is_noise(class: u8) -> bool {
    class == LOW_NOISE || class == HIGH_NOISE
}

/// How many of the decoded points each rule met.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct ClassCounts {
    /// Withheld points, dropped (treated as deleted).
    pub withheld_dropped: u64,
    /// Noise points (classes 7 and 18), never used as ground.
    pub noise_points: u64,
    /// Overlap points (flag, or class 12 in formats 0–5).
    pub overlap_points: u64,
    /// Of those, dropped because `survey.drop_overlap` is set.
    pub overlap_dropped: u64,
    /// Bridge deck points (class 17).
    pub bridge_deck_points: u64,
}

impl ClassCounts {
    /// Counts one point and says whether it is kept at all.
    /// `extended` is true for point formats 6–10.
    pub fn admit(&mut self, class: u8, flags: u8, extended: bool, drop_overlap: bool) -> bool {
        if flags & PointFlags::WITHHELD != 0 {
            self.withheld_dropped += 1;
            return false;
        }
        if is_noise(class) {
            self.noise_points += 1;
        }
        if class == BRIDGE_DECK {
            self.bridge_deck_points += 1;
        }
        let overlap = flags & PointFlags::OVERLAP != 0 || (!extended && class == OVERLAP_CLASS);
        if overlap {
            self.overlap_points += 1;
            if drop_overlap {
                self.overlap_dropped += 1;
                return false;
            }
        }
        true
    }

    /// Adds another tile's counts.
    pub fn add(&mut self, o: &ClassCounts) {
        self.withheld_dropped += o.withheld_dropped;
        self.noise_points += o.noise_points;
        self.overlap_points += o.overlap_points;
        self.overlap_dropped += o.overlap_dropped;
        self.bridge_deck_points += o.bridge_deck_points;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_rule_counts_and_decides() {
        let mut c = ClassCounts::default();
        assert!(!c.admit(2, PointFlags::WITHHELD, false, false));
        assert!(c.admit(7, 0, false, false));
        assert!(c.admit(18, 0, true, false));
        assert!(c.admit(12, 0, false, false));
        // Class 12 is not overlap in formats 6-10; the flag is.
        assert!(c.admit(12, 0, true, false));
        assert!(!c.admit(2, PointFlags::OVERLAP, true, true));
        assert!(c.admit(17, 0, true, false));
        assert_eq!(
            c,
            ClassCounts {
                withheld_dropped: 1,
                noise_points: 2,
                overlap_points: 2,
                overlap_dropped: 1,
                bridge_deck_points: 1
            }
        );
    }
}
