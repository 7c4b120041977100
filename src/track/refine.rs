//! Model selection on a fitted tangent-continuous chain.
//!
//! The breakpoint search proposes a chain; this pass edits it where the
//! data say so, scoring every edit by the whole chain's penalized cost
//!
//! ```text
//! J = Σ r² / σ² + section_penalty · sections + curve_penalty · curves
//! ```
//!
//! after refitting the elements around the edit ([`super::g1::fit`] on a
//! window), a clothoid counting once more `curve_penalty` (its one more
//! parameter, the curvature rate). Edits: merge two neighbours; straighten
//! a curve; split an element (a curve into two curves, a straight into
//! straight–curve–straight); put a short straight between two curves; put
//! a clothoid where curvature jumps between two neighbours (taking length
//! from both: line–arc, arc–arc of either sign); remove a clothoid (its
//! neighbours meet at its middle); let an arc's curvature vary (arc to
//! clothoid) or not (clothoid to arc). Where curvature varies all through a
//! bend, clothoids inserted and split become a chain of them. Each round applies
//! the best non-overlapping improving edits; it stops when none improves J
//! (at most `MAX_ROUNDS`, so it always ends).

use super::g1::{self, Element};

/// Rounds of edits at most.
const MAX_ROUNDS: usize = 40;
/// LM iterations for a local refit.
const LOCAL_ITERATIONS: usize = 12;

/// Penalties and limits of the selection.
#[derive(Debug, Clone, Copy)]
pub struct Selection {
    /// Station noise variance (m²).
    pub sigma2: f64,
    /// Cost of one more section (units of σ²).
    pub section_penalty: f64,
    /// Extra cost of a curve.
    pub curve_penalty: f64,
    /// Shortest element (m).
    pub min_length_m: f64,
    /// Whether the clothoid edits are tried (`sections.clothoids`).
    pub clothoids: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Edit {
    Merge(usize),
    Straighten(usize),
    Split(usize),
    InsertStraight(usize),
    InsertClothoid(usize),
    MergeClothoid(usize),
    RemoveClothoid(usize),
    ToClothoid(usize),
    ToArc(usize),
}

impl Edit {
    /// The edits that make, move or remove a clothoid.
    fn is_clothoid(self) -> bool {
        matches!(
            self,
            Edit::InsertClothoid(_)
                | Edit::MergeClothoid(_)
                | Edit::RemoveClothoid(_)
                | Edit::ToClothoid(_)
                | Edit::ToArc(_)
        )
    }
}

/// Every edit at element `k`.
fn edits_at(k: usize) -> [Edit; 9] {
    [
        Edit::Merge(k),
        Edit::Straighten(k),
        Edit::Split(k),
        Edit::InsertStraight(k),
        Edit::InsertClothoid(k),
        Edit::MergeClothoid(k),
        Edit::RemoveClothoid(k),
        Edit::ToClothoid(k),
        Edit::ToArc(k),
    ]
}

/// One scored edit: replace `chain[a..b]` by `sub`, changing J by `gain`.
struct Scored {
    gain: f64,
    a: usize,
    b: usize,
    sub: Vec<Element>,
}

impl Selection {
    /// J of a chain.
    pub fn cost(&self, chain: &[Element], pts: &[(f64, f64)]) -> f64 {
        let owner = g1::assign(chain, pts);
        let (rss, cont) = g1::cost(chain, pts, &owner, 0..chain.len());
        let curves = chain.iter().filter(|e| !e.straight).count() as f64;
        let clothoids = chain.iter().filter(|e| e.clothoid).count() as f64;
        (rss + cont) / self.sigma2
            + self.section_penalty * chain.len() as f64
            + self.curve_penalty * (curves + clothoids)
    }

    /// The edit applied to the elements around it: (a, b, edited copy of
    /// chain[a..b], index of the edit in the copy), or `None` when the edit
    /// does not apply.
    fn apply(&self, chain: &[Element], edit: Edit) -> Option<(usize, usize, Vec<Element>)> {
        let n = chain.len();
        let k = match edit {
            Edit::Merge(k)
            | Edit::Straighten(k)
            | Edit::Split(k)
            | Edit::InsertStraight(k)
            | Edit::InsertClothoid(k)
            | Edit::MergeClothoid(k)
            | Edit::RemoveClothoid(k)
            | Edit::ToClothoid(k)
            | Edit::ToArc(k) => k,
        };
        let a = k.saturating_sub(2);
        let b = (k + 4).min(n);
        let mut c = chain[a..b].to_vec();
        let j = k - a;
        match edit {
            Edit::Merge(_) => {
                if k + 1 >= n {
                    return None;
                }
                let (e, f) = (chain[k], chain[k + 1]);
                let l = e.length_m + f.length_m;
                let straight = e.straight && f.straight;
                if e.clothoid || f.clothoid {
                    // Two pieces of varying curvature: one clothoid across both.
                    let k1 = f.end_curvature_per_m();
                    c[j] = Element::clothoid(e.x, e.y, e.heading, l, e.curvature_per_m, k1);
                    c.remove(j + 1);
                    return Some((a, b, c));
                }
                c[j] = Element {
                    length_m: l,
                    curvature_per_m: if straight {
                        0.0
                    } else {
                        (e.curvature_per_m * e.length_m + f.curvature_per_m * f.length_m)
                            / l.max(1e-9)
                    },
                    straight,
                    ..e
                };
                c.remove(j + 1);
            }
            Edit::Straighten(_) => {
                if chain[k].straight
                    || chain[k].clothoid
                    || (k > 0 && chain[k - 1].straight)
                    || (k + 1 < n && chain[k + 1].straight)
                {
                    // Two straights in a row would follow; merging covers that.
                    return None;
                }
                c[j].straight = true;
                c[j].curvature_per_m = 0.0;
            }
            Edit::Split(_) => {
                let e = chain[k];
                if e.straight {
                    if e.length_m < 3.0 * self.min_length_m {
                        return None;
                    }
                    let third = e.length_m / 3.0;
                    let parts: Vec<Element> = [true, false, true]
                        .into_iter()
                        .enumerate()
                        .map(|(i, straight)| {
                            let (x, y, heading) = e.at(third * i as f64);
                            Element {
                                x,
                                y,
                                heading,
                                length_m: third,
                                curvature_per_m: 0.0,
                                straight,
                                curvature_rate_per_m2: 0.0,
                                clothoid: false,
                            }
                        })
                        .collect();
                    c.splice(j..=j, parts);
                } else {
                    if e.length_m < 2.0 * self.min_length_m {
                        return None;
                    }
                    let half = e.length_m / 2.0;
                    let (x, y, heading) = e.at(half);
                    c[j].length_m = half;
                    c.insert(
                        j + 1,
                        Element {
                            x,
                            y,
                            heading,
                            length_m: half,
                            curvature_per_m: e.curvature_at(half),
                            ..e
                        },
                    );
                }
            }
            Edit::InsertStraight(_) => {
                if k + 1 >= n
                    || chain[k].straight
                    || chain[k + 1].straight
                    || chain[k].clothoid
                    || chain[k + 1].clothoid
                {
                    return None;
                }
                let cut = 0.25 * chain[k].length_m.min(chain[k + 1].length_m);
                if cut < 0.5 * self.min_length_m {
                    return None;
                }
                c[j].length_m -= cut;
                let (x, y, heading) = c[j].end();
                let f = chain[k + 1];
                let (fx, fy, fh) = f.at(cut);
                c[j + 1] = Element {
                    x: fx,
                    y: fy,
                    heading: fh,
                    length_m: f.length_m - cut,
                    ..f
                };
                c.insert(j + 1, Element::new(x, y, heading, 2.0 * cut, 0.0));
            }
            Edit::InsertClothoid(_) => self.insert_clothoid(chain, k, &mut c, j)?,
            Edit::RemoveClothoid(_) => remove_clothoid(chain, k, &mut c, j)?,
            Edit::MergeClothoid(_) => {
                // Two neighbours of different curvature (a staircase of
                // pieces where curvature varies) as one clothoid.
                let (e, f) = (chain[k], *chain.get(k + 1)?);
                if e.clothoid || f.clothoid || (e.straight && f.straight) {
                    return None;
                }
                let l = e.length_m + f.length_m;
                let (k0, _) = bridge(chain, k, e.curvature_per_m, 0.0);
                let (_, k1) = bridge(chain, k + 1, 0.0, f.curvature_per_m);
                c[j] = Element::clothoid(e.x, e.y, e.heading, l, k0, k1);
                c.remove(j + 1);
            }
            Edit::ToClothoid(_) => {
                let e = chain[k];
                if e.straight || e.clothoid {
                    return None;
                }
                // From the curvature before it to the curvature after it.
                let (k0, k1) = bridge(chain, k, e.curvature_per_m, e.curvature_per_m);
                c[j] = Element::clothoid(e.x, e.y, e.heading, e.length_m, k0, k1);
            }
            Edit::ToArc(_) => {
                let e = chain[k];
                if !e.clothoid {
                    return None;
                }
                c[j] = Element::new(
                    e.x,
                    e.y,
                    e.heading,
                    e.length_m,
                    e.curvature_at(0.5 * e.length_m),
                );
                c[j].straight = false;
            }
        }
        Some((a, b, c))
    }

    /// A clothoid at the junction of `chain[k]` and `chain[k + 1]`, taking
    /// a quarter of the shorter one's length from each; `c` starts at the
    /// copy of `chain[k]`. `None` when the junction has no curvature jump
    /// or is too short.
    fn insert_clothoid(
        &self,
        chain: &[Element],
        k: usize,
        c: &mut Vec<Element>,
        j: usize,
    ) -> Option<()> {
        let (e, f) = (*chain.get(k)?, *chain.get(k + 1)?);
        if e.clothoid || f.clothoid || (e.straight && f.straight) {
            return None;
        }
        let cut = 0.25 * e.length_m.min(f.length_m);
        if cut < 0.5 * self.min_length_m {
            return None;
        }
        c[j].length_m -= cut;
        let (x, y, heading) = c[j].end();
        let (fx, fy, fh) = f.at(cut);
        c[j + 1] = Element {
            x: fx,
            y: fy,
            heading: fh,
            length_m: f.length_m - cut,
            ..f
        };
        let k0 = e.end_curvature_per_m();
        let spiral = Element::clothoid(x, y, heading, 2.0 * cut, k0, f.curvature_per_m);
        c.insert(j + 1, spiral);
        Some(())
    }

    /// Edits `chain` until no edit lowers J. Returns the rounds run.
    pub fn run(&self, chain: &mut Vec<Element>, pts: &[(f64, f64)]) -> usize {
        for round in 0..MAX_ROUNDS {
            let owner = g1::assign(chain, pts);
            let n = chain.len();
            // Points owned by elements a..b: a contiguous run (owner is monotone).
            let span = |a: usize, b: usize| {
                let lo = owner.partition_point(|&o| o < a);
                let hi = owner.partition_point(|&o| o < b);
                lo..hi
            };
            let mut scored: Vec<Scored> = Vec::new();
            let mut baseline: std::collections::HashMap<(usize, usize), f64> = Default::default();
            for k in 0..n {
                for edit in edits_at(k) {
                    if !self.clothoids && edit.is_clothoid() {
                        continue;
                    }
                    let Some((a, b, mut sub)) = self.apply(chain, edit) else {
                        continue;
                    };
                    let local = &pts[span(a, b)];
                    // The outermost elements stay put unless they end the chain.
                    let lo = usize::from(a > 0);
                    let free = |len: usize| lo..len - usize::from(b < n);
                    // The unedited window gets the same refit, so that an edit
                    // is not credited with what more iterations alone would give.
                    let before = *baseline.entry((a, b)).or_insert_with(|| {
                        let mut same = chain[a..b].to_vec();
                        let f = free(same.len());
                        g1::fit(&mut same, local, f, LOCAL_ITERATIONS);
                        self.cost(&same, local).min(self.cost(&chain[a..b], local))
                    });
                    let f = free(sub.len());
                    g1::fit(&mut sub, local, f, LOCAL_ITERATIONS);
                    let after = self.cost(&sub, local);
                    if after < before - 1e-9 {
                        scored.push(Scored {
                            gain: after - before,
                            a,
                            b,
                            sub,
                        });
                    }
                }
            }
            if scored.is_empty() {
                return round;
            }
            // The best edits whose windows do not overlap, applied from the
            // end so that earlier indices stay valid.
            scored.sort_by(|x, y| x.gain.total_cmp(&y.gain).then(x.a.cmp(&y.a)));
            let mut taken: Vec<Scored> = Vec::new();
            for s in scored {
                if taken.iter().all(|t| s.b <= t.a || s.a >= t.b) {
                    taken.push(s);
                }
            }
            taken.sort_by_key(|t| std::cmp::Reverse(t.a));
            for t in taken {
                chain.splice(t.a..t.b, t.sub);
            }
            let n = chain.len();
            g1::fit(chain, pts, 0..n, LOCAL_ITERATIONS);
        }
        MAX_ROUNDS
    }
}

/// Removes the clothoid `chain[k]` (`c[j]` in the window copy `c`): its
/// neighbours grow to meet at its middle (one takes it all at a chain end).
fn remove_clothoid(chain: &[Element], k: usize, c: &mut Vec<Element>, j: usize) -> Option<()> {
    let e = chain[k];
    if !e.clothoid || chain.len() < 2 {
        return None;
    }
    let (has_prev, has_next) = (k > 0, k + 1 < chain.len());
    let to_prev = match (has_prev, has_next) {
        (true, true) => 0.5 * e.length_m,
        (true, false) => e.length_m,
        _ => 0.0,
    };
    let to_next = e.length_m - to_prev;
    if has_prev {
        c[j - 1].length_m += to_prev;
    }
    if has_next {
        let f = chain[k + 1];
        let (x, y, heading) = f.at(-to_next);
        c[j + 1] = Element {
            x,
            y,
            heading,
            length_m: f.length_m + to_next,
            curvature_per_m: f.curvature_at(-to_next),
            ..f
        };
    }
    c.remove(j);
    Some(())
}

/// The curvatures a clothoid replacing `chain[k]` would join: the end
/// curvature of the element before and the start curvature of the one
/// after (`own_start`, `own_end` at the chain's ends).
fn bridge(chain: &[Element], k: usize, own_start: f64, own_end: f64) -> (f64, f64) {
    let k0 = if k > 0 {
        chain[k - 1].end_curvature_per_m()
    } else {
        own_start
    };
    let k1 = chain.get(k + 1).map_or(own_end, |f| f.curvature_per_m);
    (k0, k1)
}
