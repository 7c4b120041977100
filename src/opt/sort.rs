//! Fast non-dominated sorting and crowding distance (Deb et al. 2002),
//! with Deb's constrained domination.

use super::problem::Evaluation;

/// Does `a` constrained-dominate `b`? A feasible design beats an infeasible
/// one; of two infeasible designs the smaller violation wins; of two feasible
/// ones, Pareto dominance decides.
#[inline]
pub fn dominates(a: &Evaluation, b: &Evaluation) -> bool {
    let (fa, fb) = (a.is_feasible(), b.is_feasible());
    match (fa, fb) {
        (true, false) => true,
        (false, true) => false,
        (false, false) => a.violation < b.violation,
        (true, true) => pareto_dominates(&a.objectives, &b.objectives),
    }
}

/// Plain Pareto dominance of objective vectors (minimization).
#[inline]
pub fn pareto_dominates(a: &[f64], b: &[f64]) -> bool {
    let mut strictly = false;
    for (x, y) in a.iter().zip(b) {
        if x > y {
            return false;
        }
        if x < y {
            strictly = true;
        }
    }
    strictly
}

/// Sorts `evals` into fronts; returns the fronts (indices, in ascending
/// order within each front) and the rank of every element (0 = best).
///
/// Feasible designs come first, sorted by Pareto dominance (O(N log N) for
/// two objectives, Deb's O(M N²) otherwise); infeasible ones follow, one
/// front per distinct violation, smallest first (constrained domination).
pub fn non_dominated_sort(evals: &[&Evaluation]) -> (Vec<Vec<usize>>, Vec<usize>) {
    let mut fronts = fronts(evals);
    for front in &mut fronts {
        front.sort_unstable();
    }
    let mut rank = vec![0usize; evals.len()];
    for (r, f) in fronts.iter().enumerate() {
        for &i in f {
            rank[i] = r;
        }
    }
    (fronts, rank)
}

/// The fronts of [`non_dominated_sort`] with their members in an order that
/// depends only on the evaluations (ascending f1 for two objectives, which
/// makes the crowding sorts that follow nearly free).
pub(crate) fn fronts(evals: &[&Evaluation]) -> Vec<Vec<usize>> {
    let feasible: Vec<usize> = (0..evals.len())
        .filter(|&i| evals[i].is_feasible())
        .collect();
    let mut infeasible: Vec<usize> = (0..evals.len())
        .filter(|&i| !evals[i].is_feasible())
        .collect();
    let m = evals.first().map_or(0, |e| e.objectives.len());
    let mut fronts = if m == 2 {
        sort_2d(evals, &feasible)
    } else {
        let sub: Vec<&Evaluation> = feasible.iter().map(|&i| evals[i]).collect();
        let (local, _) = sort_generic(&sub);
        local
            .into_iter()
            .map(|f| f.into_iter().map(|j| feasible[j]).collect())
            .collect()
    };
    infeasible.sort_unstable_by(|&a, &b| {
        evals[a]
            .violation
            .total_cmp(&evals[b].violation)
            .then(a.cmp(&b))
    });
    let mut k = 0;
    while k < infeasible.len() {
        let v = evals[infeasible[k]].violation;
        let mut group = Vec::new();
        while k < infeasible.len() && evals[infeasible[k]].violation == v {
            group.push(infeasible[k]);
            k += 1;
        }
        fronts.push(group);
    }
    fronts
}

/// Two-objective sort: after ordering by (f1, f2), each point joins the first
/// front whose last member does not dominate it; the last members' f2 grow
/// with the front index, so a binary search finds it. Members stay in
/// (f1, f2, index) order.
fn sort_2d(evals: &[&Evaluation], idx: &[usize]) -> Vec<Vec<usize>> {
    // Contiguous keys: the sort then touches one array, not two pointers deep.
    // Integer keys in `total_cmp` order sort faster than float comparisons.
    let mut keys: Vec<(u64, u64, usize)> = idx
        .iter()
        .map(|&i| {
            let o = &evals[i].objectives;
            (total_order_bits(o[0]), total_order_bits(o[1]), i)
        })
        .collect();
    keys.sort_unstable();
    // Front of each point in key order, then the fronts at their final
    // sizes (no regrowing vectors).
    let mut front_of: Vec<usize> = Vec::with_capacity(keys.len());
    // (f1, f2) of each front's last member.
    let mut last: Vec<(f64, f64)> = Vec::new();
    for &(_, _, i) in &keys {
        let (p0, p1) = (evals[i].objectives[0], evals[i].objectives[1]);
        // First front whose last member does not dominate p.
        let (mut lo, mut hi) = (0, last.len());
        while lo < hi {
            let mid = (lo + hi) / 2;
            let (l0, l1) = last[mid];
            let dominated = l0 <= p0 && l1 <= p1 && (l0 < p0 || l1 < p1);
            if dominated {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        if lo == last.len() {
            last.push((p0, p1));
        } else {
            last[lo] = (p0, p1);
        }
        front_of.push(lo);
    }
    let mut sizes = vec![0usize; last.len()];
    for &f in &front_of {
        sizes[f] += 1;
    }
    let mut fronts: Vec<Vec<usize>> = sizes.iter().map(|&k| Vec::with_capacity(k)).collect();
    for (&(_, _, i), &f) in keys.iter().zip(&front_of) {
        fronts[f].push(i);
    }
    fronts
}

/// The bits of `x` as an unsigned integer that sorts as [`f64::total_cmp`]:
/// negative numbers have every bit flipped, positive ones the sign bit set.
#[inline]
fn total_order_bits(x: f64) -> u64 {
    let bits = x.to_bits();
    if bits >> 63 == 1 {
        !bits
    } else {
        bits | (1 << 63)
    }
}

/// Deb's fast non-dominated sort, O(M N²), for any number of objectives.
fn sort_generic(evals: &[&Evaluation]) -> (Vec<Vec<usize>>, Vec<usize>) {
    let n = evals.len();
    let mut dominated_by_count = vec![0usize; n];
    let mut dominates_list: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in (i + 1)..n {
            if dominates(evals[i], evals[j]) {
                dominates_list[i].push(j);
                dominated_by_count[j] += 1;
            } else if dominates(evals[j], evals[i]) {
                dominates_list[j].push(i);
                dominated_by_count[i] += 1;
            }
        }
    }
    let mut rank = vec![0usize; n];
    let mut fronts = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| dominated_by_count[i] == 0).collect();
    let mut r = 0;
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            rank[i] = r;
            for &j in &dominates_list[i] {
                dominated_by_count[j] -= 1;
                if dominated_by_count[j] == 0 {
                    next.push(j);
                }
            }
        }
        next.sort_unstable();
        fronts.push(current);
        current = next;
        r += 1;
    }
    (fronts, rank)
}

/// Crowding distance of the members of one front (same order as `front`).
/// Boundary points get +inf; interior points the sum over objectives of the
/// normalized gap between their neighbours.
pub fn crowding_distance(evals: &[&Evaluation], front: &[usize]) -> Vec<f64> {
    let n = front.len();
    let mut dist = vec![0.0; n];
    if n <= 2 {
        return vec![f64::INFINITY; n];
    }
    let m = evals[front[0]].objectives.len();
    let mut order: Vec<usize> = (0..n).collect();
    for k in 0..m {
        let f = |i: usize| evals[front[i]].objectives[k];
        // Stable sort with the index as tie-break keeps the result deterministic.
        order.sort_unstable_by(|&a, &b| f(a).total_cmp(&f(b)).then(a.cmp(&b)));
        let (lo, hi) = (f(order[0]), f(order[n - 1]));
        dist[order[0]] = f64::INFINITY;
        dist[order[n - 1]] = f64::INFINITY;
        let range = hi - lo;
        if range <= 0.0 || !range.is_finite() {
            continue;
        }
        for w in 1..n - 1 {
            let gap = f(order[w + 1]) - f(order[w - 1]);
            dist[order[w]] += gap / range;
        }
    }
    dist
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(o: &[f64], v: f64) -> Evaluation {
        Evaluation {
            objectives: o.to_vec(),
            violation: v,
            aux: vec![],
        }
    }

    #[test]
    fn fronts_of_a_small_set() {
        let e = [
            ev(&[1.0, 4.0], 0.0),
            ev(&[2.0, 3.0], 0.0),
            ev(&[2.0, 5.0], 0.0), // dominated by 0 and 1
            ev(&[4.0, 1.0], 0.0),
            ev(&[3.0, 4.0], 0.0), // dominated by 1
            ev(&[0.0, 0.0], 0.5), // infeasible: last
        ];
        let refs: Vec<&Evaluation> = e.iter().collect();
        let (fronts, rank) = non_dominated_sort(&refs);
        assert_eq!(fronts[0], vec![0, 1, 3]);
        assert_eq!(fronts[1], vec![2, 4]);
        assert_eq!(fronts[2], vec![5]);
        assert_eq!(rank, vec![0, 0, 1, 0, 1, 2]);
    }

    #[test]
    fn two_objective_sort_matches_the_generic_sort() {
        // Deterministic pseudo-random points with ties and duplicates.
        let mut x = 12345u64;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 33) % 20) as f64
        };
        let e: Vec<Evaluation> = (0..300).map(|_| ev(&[next(), next()], 0.0)).collect();
        let refs: Vec<&Evaluation> = e.iter().collect();
        let (fast, _) = non_dominated_sort(&refs);
        let (slow, _) = sort_generic(&refs);
        assert_eq!(fast, slow);
    }

    #[test]
    fn integer_keys_sort_as_total_cmp() {
        let xs = [
            f64::NEG_INFINITY,
            -3.5,
            -1e-300,
            -0.0,
            0.0,
            1e-300,
            2.0,
            f64::INFINITY,
            f64::NAN,
        ];
        for a in xs {
            for b in xs {
                assert_eq!(
                    total_order_bits(a).cmp(&total_order_bits(b)),
                    a.total_cmp(&b),
                    "{a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn constrained_domination_rules() {
        assert!(dominates(&ev(&[9.0], 0.0), &ev(&[0.0], 1.0)));
        assert!(dominates(&ev(&[9.0], 0.5), &ev(&[0.0], 1.0)));
        assert!(!dominates(&ev(&[1.0, 1.0], 0.0), &ev(&[1.0, 1.0], 0.0)));
    }

    #[test]
    fn crowding_boundaries_are_infinite() {
        let e = [
            ev(&[0.0, 3.0], 0.0),
            ev(&[1.0, 2.0], 0.0),
            ev(&[3.0, 0.0], 0.0),
        ];
        let refs: Vec<&Evaluation> = e.iter().collect();
        let d = crowding_distance(&refs, &[0, 1, 2]);
        assert!(d[0].is_infinite() && d[2].is_infinite());
        assert!((d[1] - (3.0 / 3.0 + 3.0 / 3.0)).abs() < 1e-12);
    }
}
