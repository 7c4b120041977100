//! The level the road is on: where a station's search disc holds points of
//! two levels (a bridge deck over its valley, a hairpin passing beside
//! itself higher or lower, an underpass), the drape keeps those of the
//! road's own level and refuses a plane that leaves the profile's run.
//!
//! Two rules, both in docs/SURVEY.md ("Levels and bridges"):
//! - **Clusters.** The candidate points' z, sorted, are cut wherever two
//!   successive values are more than `level_gap_m` apart; the cluster taken
//!   is the one nearest the elevation the profile predicts there (the
//!   largest before the profile has one). Inside it, bridge-deck points
//!   (class 17) are the road where there are at least `min_points` of them;
//!   elsewhere they are dropped (a deck edge is not ground).
//! - **Continuity.** The prediction is the last accepted station's z plus
//!   the least-squares grade of the accepted stations of the last
//!   [`GRADE_WINDOW_M`] times the distance from it; a fitted z farther from
//!   it than `level_tolerance_m + level_grade_change × Δs` is off the road's
//!   level (a valley floor seen through a dropped deck, the other leg of a
//!   hairpin): flagged `off_level` and filled along chainage like a gap.

/// Length of profile behind a station whose grade predicts it (m).
pub const GRADE_WINDOW_M: f64 = 6.0;

/// Settings of the level rules (`survey.level_*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelSettings {
    /// Smallest empty z interval between two levels (m); 0 turns both
    /// rules off (every point is one level, no station refused).
    pub gap_m: f64,
    /// Largest departure from the predicted z at the next station (m).
    pub tolerance_m: f64,
    /// Growth of that allowance per metre from the last accepted station
    /// (a change of grade, dimensionless).
    pub grade_change: f64,
}

impl Default for LevelSettings {
    /// The defaults of `[survey]`.
    fn default() -> Self {
        LevelSettings {
            gap_m: 3.0,
            tolerance_m: 0.5,
            grade_change: 0.15,
        }
    }
}

impl LevelSettings {
    /// The rules off: one level, nothing refused (the drape before them).
    pub fn off() -> Self {
        LevelSettings {
            gap_m: 0.0,
            ..LevelSettings::default()
        }
    }

    /// True when the rules apply.
    pub fn enabled(&self) -> bool {
        self.gap_m > 0.0
    }
}

/// The indices (into `z`) of the cluster nearest `expect_m`, or of the
/// largest cluster without an expectation (the first of equals). One
/// cluster (or rules off): every index, in their order.
pub fn pick_level(z: &[f64], gap_m: f64, expect_m: Option<f64>) -> Vec<usize> {
    let mut order: Vec<usize> = (0..z.len()).collect();
    if gap_m <= 0.0 || z.len() < 2 {
        return order;
    }
    order.sort_by(|&a, &b| z[a].total_cmp(&z[b]).then(a.cmp(&b)));
    // Cluster bounds as ranges of `order`.
    let mut bounds = vec![0];
    for k in 1..order.len() {
        if z[order[k]] - z[order[k - 1]] > gap_m {
            bounds.push(k);
        }
    }
    if bounds.len() == 1 {
        return (0..z.len()).collect();
    }
    bounds.push(order.len());
    let ranges: Vec<(usize, usize)> = bounds.windows(2).map(|w| (w[0], w[1])).collect();
    let score = |&(a, b): &(usize, usize)| -> f64 {
        match expect_m {
            // Distance from the expectation to the cluster's z interval.
            Some(e) => (z[order[a]] - e).max(e - z[order[b - 1]]).max(0.0),
            None => -((b - a) as f64),
        }
    };
    let best = ranges
        .iter()
        .copied()
        .min_by(|p, q| score(p).total_cmp(&score(q)))
        .expect("two clusters");
    let mut picked = order[best.0..best.1].to_vec();
    picked.sort_unstable();
    picked
}

/// The fitted stations so far of one run and what they predict.
#[derive(Debug, Clone, Default)]
pub struct Tracker {
    accepted: Vec<(f64, f64)>,
}

impl Tracker {
    /// The predicted z at chainage `s_m` and the allowance around it, or
    /// None before any station.
    pub fn predict(&self, s_m: f64, set: &LevelSettings) -> Option<(f64, f64)> {
        let &(s0, z0) = self.accepted.last()?;
        let grade = grade_before(&self.accepted, self.accepted.len() - 1);
        let ds = (s_m - s0).abs();
        Some((
            z0 + grade * (s_m - s0),
            set.tolerance_m + set.grade_change * ds,
        ))
    }

    /// Records a station.
    pub fn accept(&mut self, s_m: f64, z_m: f64) {
        self.accepted.push((s_m, z_m));
    }
}

/// The least-squares grade of the points (sorted by s) within
/// [`GRADE_WINDOW_M`] of point `k` on its side towards `k`'s neighbours
/// (those before it, or after it for the first): 0 with fewer than two.
fn grade_before(p: &[(f64, f64)], k: usize) -> f64 {
    let s0 = p[k].0;
    let lo = p[..=k].partition_point(|q| q.0 < s0 - GRADE_WINDOW_M);
    ls_slope(&p[lo..=k]).unwrap_or(0.0)
}

/// The same after point `k`.
fn grade_after(p: &[(f64, f64)], k: usize) -> f64 {
    let s0 = p[k].0;
    let hi = k + p[k..].partition_point(|q| q.0 <= s0 + GRADE_WINDOW_M);
    ls_slope(&p[k..hi]).unwrap_or(0.0)
}

/// The z the accepted stations `acc` (sorted by s) predict at `s_m` and
/// the allowance: linear between the nearest on each side, or on from the
/// nearest one along its local grade; the allowance grows with the
/// distance to the nearer.
pub fn predict_from(acc: &[(f64, f64)], s_m: f64, set: &LevelSettings) -> Option<(f64, f64)> {
    let b = acc.partition_point(|q| q.0 < s_m);
    let (z, ds) = match (b.checked_sub(1), (b < acc.len()).then_some(b)) {
        (Some(a), Some(b)) => {
            let (pa, pb) = (acc[a], acc[b]);
            let t = if pb.0 > pa.0 {
                (s_m - pa.0) / (pb.0 - pa.0)
            } else {
                0.0
            };
            (pa.1 + t * (pb.1 - pa.1), (s_m - pa.0).min(pb.0 - s_m))
        }
        (Some(a), None) => (
            acc[a].1 + grade_before(acc, a) * (s_m - acc[a].0),
            s_m - acc[a].0,
        ),
        (None, Some(b)) => (
            acc[b].1 + grade_after(acc, b) * (s_m - acc[b].0),
            acc[b].0 - s_m,
        ),
        (None, None) => return None,
    };
    Some((z, set.tolerance_m + set.grade_change * ds.abs()))
}

/// Which fitted stations `(s, z)` (in chainage order) are on the road's
/// level. The profile is cut into runs wherever a station leaves the run's
/// prediction ([`Tracker`]); the longest run (most stations; the first of
/// equals) is the road's level, and each other run, longest first, joins it
/// when at least half its stations lie within the allowance of what the
/// runs already taken predict ([`predict_from`]), over again until none
/// joins. All true with the rules off.
pub fn on_level(fits: &[(f64, f64)], set: &LevelSettings) -> Vec<bool> {
    if !set.enabled() || fits.is_empty() {
        return vec![true; fits.len()];
    }
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut start = 0;
    let mut tracker = Tracker::default();
    for (i, &(s, z)) in fits.iter().enumerate() {
        if let Some((z_e, tol)) = tracker.predict(s, set)
            && (z - z_e).abs() > tol
        {
            runs.push((start, i));
            start = i;
            tracker = Tracker::default();
        }
        tracker.accept(s, z);
    }
    runs.push((start, fits.len()));
    let mut order: Vec<(usize, usize)> = runs;
    order.sort_by(|p, q| (q.1 - q.0).cmp(&(p.1 - p.0)).then(p.0.cmp(&q.0)));
    let mut keep = vec![false; fits.len()];
    let mut taken = vec![false; order.len()];
    let mut acc: Vec<(f64, f64)> = Vec::new();
    // Until no run joins: a run judged before its neighbours were taken is
    // judged again between them.
    loop {
        let mut joined = false;
        for (k, &(a, b)) in order.iter().enumerate() {
            if taken[k] {
                continue;
            }
            let within = (a..b)
                .filter(|&i| {
                    predict_from(&acc, fits[i].0, set)
                        .is_none_or(|(z_e, tol)| (fits[i].1 - z_e).abs() <= tol)
                })
                .count();
            if k == 0 || 2 * within >= b - a {
                taken[k] = true;
                joined = true;
                keep[a..b].iter_mut().for_each(|v| *v = true);
                acc.extend_from_slice(&fits[a..b]);
                acc.sort_by(|p, q| p.0.total_cmp(&q.0));
            }
        }
        if !joined {
            break;
        }
    }
    keep
}

/// The least-squares slope dz/ds of the points, None with fewer than two
/// distinct chainages.
fn ls_slope(p: &[(f64, f64)]) -> Option<f64> {
    if p.len() < 2 {
        return None;
    }
    let n = p.len() as f64;
    let (ms, mz) = (
        p.iter().map(|q| q.0).sum::<f64>() / n,
        p.iter().map(|q| q.1).sum::<f64>() / n,
    );
    let sss: f64 = p.iter().map(|q| (q.0 - ms).powi(2)).sum();
    let ssz: f64 = p.iter().map(|q| (q.0 - ms) * (q.1 - mz)).sum();
    (sss > 1e-12).then(|| ssz / sss)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_level_keeps_every_point_in_order() {
        let z = [10.0, 11.0, 10.5, 12.9, 12.0];
        assert_eq!(pick_level(&z, 3.0, Some(100.0)), vec![0, 1, 2, 3, 4]);
        assert_eq!(pick_level(&z, 0.0, None), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn two_levels_give_the_one_nearest_the_expectation() {
        // A deck at ~130 m over a valley floor at ~100 m.
        let z = [100.0, 130.1, 100.4, 129.9, 101.0, 130.0];
        assert_eq!(pick_level(&z, 3.0, Some(129.0)), vec![1, 3, 5]);
        assert_eq!(pick_level(&z, 3.0, Some(104.0)), vec![0, 2, 4]);
        // Without one: the larger (the first of equals in z order).
        let z = [100.0, 130.1, 100.4, 129.9, 101.0];
        assert_eq!(pick_level(&z, 3.0, None), vec![0, 2, 4]);
    }

    #[test]
    fn a_run_off_the_level_is_refused_and_the_far_road_joins() {
        // Road at 5 % from 0 to 100 m, a "valley" 20 m lower from 102 to
        // 140 m (its own run), the road again from 142 m on the same grade.
        let road = |s: f64| 50.0 + 0.05 * s;
        let fits: Vec<(f64, f64)> = (0..100)
            .map(|k| {
                let s = 2.0 * k as f64;
                let z = if (102.0..=140.0).contains(&s) {
                    road(s) - 20.0
                } else {
                    road(s)
                };
                (s, z)
            })
            .collect();
        let keep = on_level(&fits, &LevelSettings::default());
        for (f, k) in fits.iter().zip(&keep) {
            assert_eq!(*k, (f.1 - road(f.0)).abs() < 1e-9, "s = {}", f.0);
        }
        // Rules off: everything kept.
        let off = LevelSettings {
            gap_m: 0.0,
            ..LevelSettings::default()
        };
        assert!(on_level(&fits, &off).iter().all(|&k| k));
    }

    #[test]
    fn the_tracker_predicts_along_the_grade_and_widens_with_distance() {
        let set = LevelSettings::default();
        let mut t = Tracker::default();
        assert_eq!(t.predict(0.0, &set), None);
        for k in 0..11 {
            let s = 2.0 * k as f64;
            t.accept(s, 50.0 + 0.05 * s);
        }
        let (z, tol) = t.predict(30.0, &set).unwrap();
        assert!((z - 51.5).abs() < 1e-9, "{z}");
        assert!((tol - (0.5 + 0.15 * 10.0)).abs() < 1e-12, "{tol}");
    }
}
