//! Cutting the last front that fits only partly into the next population
//! (Kukkonen & Deb 2006): drop the most crowded member, recompute, repeat.

use super::problem::Evaluation;
use super::sort::crowding_distance;

/// Removes the most crowded member of `front` one at a time, recomputing
/// the crowding distances after each removal, until `keep` remain.
/// Returns the survivors and their crowding distances.
pub(crate) fn prune(evals: &[&Evaluation], front: &[usize], keep: usize) -> (Vec<usize>, Vec<f64>) {
    if evals[front[0]].objectives.len() >= 3 {
        let kept = prune_knn(evals, front, keep);
        let crowd = crowding_distance(evals, &kept);
        return (kept, crowd);
    }
    prune_2d(evals, front, keep)
}

/// Two objectives: a front is a staircase, so a member's crowding distance
/// depends only on its two neighbours in f1 order, and removing a member
/// changes only theirs. A linked list and a lazy min-heap keep each removal
/// O(log K).
fn prune_2d(evals: &[&Evaluation], front: &[usize], keep: usize) -> (Vec<usize>, Vec<f64>) {
    let k_n = front.len();
    if k_n <= keep {
        return (front.to_vec(), crowding_distance(evals, front));
    }
    // (f1, f2, index in the population), sorted by f1 then descending f2.
    let mut pts: Vec<(f64, f64, usize)> = front
        .iter()
        .map(|&i| (evals[i].objectives[0], evals[i].objectives[1], i))
        .collect();
    pts.sort_unstable_by(|a, b| {
        a.0.total_cmp(&b.0)
            .then(b.1.total_cmp(&a.1))
            .then(a.2.cmp(&b.2))
    });
    let r1 = pts[k_n - 1].0 - pts[0].0;
    let (lo2, hi2) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.1), h.max(p.1))
        });
    let r2 = hi2 - lo2;
    let scaled = |d: f64, r: f64| if r > 0.0 && r.is_finite() { d / r } else { 0.0 };
    // prev/next in sorted position space.
    let mut prev: Vec<usize> = (0..k_n).map(|p| p.wrapping_sub(1)).collect();
    let mut next: Vec<usize> = (1..=k_n).collect();
    let dist = |p: usize, prev: &[usize], next: &[usize]| -> f64 {
        if prev[p] == usize::MAX || next[p] == k_n {
            return f64::INFINITY;
        }
        let (a, b) = (&pts[prev[p]], &pts[next[p]]);
        scaled(b.0 - a.0, r1) + scaled(a.1 - b.1, r2)
    };
    let mut crowd: Vec<f64> = (0..k_n).map(|p| dist(p, &prev, &next)).collect();
    let mut alive = vec![true; k_n];
    // The smallest distance goes; among equals, the last population index.
    // Stale heap entries (a distance since recomputed) are skipped.
    let mut heap = std::collections::BinaryHeap::with_capacity(k_n + 2 * (k_n - keep));
    heap.extend((0..k_n).map(|p| Crowded::new(crowd[p], pts[p].2, p)));
    let mut removed = 0;
    while removed < k_n - keep {
        let Some(top) = heap.pop() else { break };
        let p = top.position;
        if !alive[p] || top.distance.to_bits() != crowd[p].to_bits() {
            continue;
        }
        alive[p] = false;
        removed += 1;
        let (pv, nx) = (prev[p], next[p]);
        if pv != usize::MAX {
            next[pv] = nx;
        }
        if nx != k_n {
            prev[nx] = pv;
        }
        for q in [pv, nx] {
            if q != usize::MAX && q != k_n {
                crowd[q] = dist(q, &prev, &next);
                heap.push(Crowded::new(crowd[q], pts[q].2, q));
            }
        }
    }
    // Survivors in index order with their (final) crowding distances, which
    // equal a fresh computation: the extremes survive, so the ranges hold.
    let mut kept: Vec<(usize, f64)> = (0..k_n)
        .filter(|&p| alive[p])
        .map(|p| (pts[p].2, crowd[p]))
        .collect();
    kept.sort_unstable_by_key(|k| k.0);
    kept.into_iter().unzip()
}

/// A heap entry of [`prune_2d`]: the max-heap's top is the smallest
/// distance, ties going to the largest population index.
#[derive(Debug, Clone, Copy)]
struct Crowded {
    distance: f64,
    index: usize,
    position: usize,
}

impl Crowded {
    fn new(distance: f64, index: usize, position: usize) -> Self {
        Crowded {
            distance,
            index,
            position,
        }
    }
}

impl Ord for Crowded {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other
            .distance
            .total_cmp(&self.distance)
            .then(self.index.cmp(&other.index))
    }
}

impl PartialOrd for Crowded {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl PartialEq for Crowded {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}

impl Eq for Crowded {}

/// Neighbours kept per member in [`prune_knn`]'s rows (rebuilt when
/// removals leave fewer than M of them).
const ROW_KEEP: usize = 16;

/// Many-objective pruning (Kukkonen & Deb 2006): repeatedly remove the
/// member whose product of distances to its M nearest living neighbours (in
/// objectives normalized by the front's range) is smallest.
fn prune_knn(evals: &[&Evaluation], front: &[usize], keep: usize) -> Vec<usize> {
    let k_n = front.len();
    let m = evals[front[0]].objectives.len();
    let f = |i: usize, k: usize| evals[front[i]].objectives[k];
    let lo: Vec<f64> = (0..m)
        .map(|k| (0..k_n).map(|i| f(i, k)).fold(f64::INFINITY, f64::min))
        .collect();
    let hi: Vec<f64> = (0..m)
        .map(|k| (0..k_n).map(|i| f(i, k)).fold(f64::NEG_INFINITY, f64::max))
        .collect();
    // Normalized objectives, row-major, computed once (not per pair).
    let (lo, hi) = (&lo, &hi);
    let norm: Vec<f64> = (0..k_n)
        .flat_map(|i| {
            (0..m).map(move |k| {
                let r = hi[k] - lo[k];
                if r > 0.0 && r.is_finite() {
                    (f(i, k) - lo[k]) / r
                } else {
                    0.0
                }
            })
        })
        .collect();
    let mut protected = vec![false; k_n];
    for k in 0..m {
        let best = (0..k_n)
            .min_by(|&a, &b| f(a, k).total_cmp(&f(b, k)).then(a.cmp(&b)))
            .expect("non-empty");
        protected[best] = true;
    }
    // The nearest living neighbours of member i, closest first: only the
    // first ROW_KEEP of the sorted row are kept (a partial selection, not a
    // full sort), with a flag saying whether that is all of them. The order
    // is total, (distance, index), so the kept prefix is the full sort's.
    let row_of = |i: usize, alive: &[bool]| -> (Vec<(f64, usize)>, bool) {
        let a = &norm[i * m..(i + 1) * m];
        let mut row: Vec<(f64, usize)> = (0..k_n)
            .filter(|&j| j != i && alive[j])
            .map(|j| {
                let b = &norm[j * m..(j + 1) * m];
                let d2: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
                (d2.sqrt(), j)
            })
            .collect();
        let order = |a: &(f64, usize), b: &(f64, usize)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        let complete = row.len() <= ROW_KEEP;
        if !complete {
            row.select_nth_unstable_by(ROW_KEEP - 1, order);
            row.truncate(ROW_KEEP);
        }
        row.sort_unstable_by(order);
        (row, complete)
    };
    let mut alive = vec![true; k_n];
    let mut living = k_n;
    let (mut neighbours, mut complete): (Vec<Vec<(f64, usize)>>, Vec<bool>) =
        (0..k_n).map(|i| row_of(i, &alive)).unzip();
    let mut score = |i: usize, alive: &[bool], neighbours: &mut Vec<Vec<(f64, usize)>>| -> f64 {
        neighbours[i].retain(|&(_, j)| alive[j]);
        // Removals used up the kept prefix: rebuild the row from the living.
        if neighbours[i].len() < m && !complete[i] {
            (neighbours[i], complete[i]) = row_of(i, alive);
        }
        neighbours[i]
            .iter()
            .take(m)
            .map(|&(d, _)| d.max(1e-300))
            .product()
    };
    let mut scores: Vec<f64> = (0..k_n)
        .map(|i| score(i, &alive, &mut neighbours))
        .collect();
    while living > keep {
        let worst = (0..k_n)
            .filter(|&i| alive[i] && !protected[i])
            .min_by(|&a, &b| scores[a].total_cmp(&scores[b]).then(b.cmp(&a)));
        let Some(worst) = worst else { break };
        alive[worst] = false;
        living -= 1;
        // Only members that counted `worst` among their M nearest change.
        for i in 0..k_n {
            if alive[i] && neighbours[i].iter().take(m).any(|&(_, j)| j == worst) {
                scores[i] = score(i, &alive, &mut neighbours);
            }
        }
    }
    (0..k_n).filter(|&i| alive[i]).map(|i| front[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The same pruning with full neighbour rows, recomputed from scratch
    /// for every score: slow, and plainly the definition.
    fn prune_knn_reference(evals: &[&Evaluation], front: &[usize], keep: usize) -> Vec<usize> {
        let n = front.len();
        let m = evals[front[0]].objectives.len();
        let f = |i: usize, k: usize| evals[front[i]].objectives[k];
        let norm = |i: usize, k: usize| {
            let lo = (0..n).map(|j| f(j, k)).fold(f64::INFINITY, f64::min);
            let hi = (0..n).map(|j| f(j, k)).fold(f64::NEG_INFINITY, f64::max);
            let r = hi - lo;
            if r > 0.0 && r.is_finite() {
                (f(i, k) - lo) / r
            } else {
                0.0
            }
        };
        let mut protected = vec![false; n];
        for k in 0..m {
            let best = (0..n)
                .min_by(|&a, &b| f(a, k).total_cmp(&f(b, k)).then(a.cmp(&b)))
                .unwrap();
            protected[best] = true;
        }
        let mut alive = vec![true; n];
        let score = |i: usize, alive: &[bool]| -> f64 {
            let mut row: Vec<(f64, usize)> = (0..n)
                .filter(|&j| j != i && alive[j])
                .map(|j| {
                    let d2: f64 = (0..m).map(|k| (norm(i, k) - norm(j, k)).powi(2)).sum();
                    (d2.sqrt(), j)
                })
                .collect();
            row.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            row.iter().take(m).map(|&(d, _)| d.max(1e-300)).product()
        };
        let mut living = n;
        while living > keep {
            let scores: Vec<f64> = (0..n).map(|i| score(i, &alive)).collect();
            let Some(worst) = (0..n)
                .filter(|&i| alive[i] && !protected[i])
                .min_by(|&a, &b| scores[a].total_cmp(&scores[b]).then(b.cmp(&a)))
            else {
                break;
            };
            alive[worst] = false;
            living -= 1;
        }
        (0..n).filter(|&i| alive[i]).map(|i| front[i]).collect()
    }

    #[test]
    fn knn_pruning_with_short_rows_matches_the_definition() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for &(n, m) in &[(4, 3), (12, 3), (40, 3), (50, 4), (40, 2)] {
            let evals: Vec<Evaluation> = (0..n)
                .map(|_| Evaluation::feasible((0..m).map(|_| rng.random::<f64>()).collect()))
                .collect();
            let refs: Vec<&Evaluation> = evals.iter().collect();
            let front: Vec<usize> = (0..n).collect();
            // Down to one member: rows of 16 run out and are rebuilt.
            for keep in [1, n / 4, n / 2, n - 1] {
                assert_eq!(
                    prune_knn(&refs, &front, keep),
                    prune_knn_reference(&refs, &front, keep),
                    "n {n}, m {m}, keep {keep}"
                );
            }
        }
    }
}
