//! Making one generation's offspring: parent selection, then SBX and
//! polynomial mutation (Deb) or intermediate crossover and adaptive-feasible
//! mutation (gamultiobj), with duplicates redrawn.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::nsga2::{Individual, Parallelism, Selection, Settings, Variation};
use super::operators::{adaptive_feasible, intermediate, polynomial_mutation, sbx};
use super::sort::pareto_dominates;

/// A 64-bit hash of a design's bit patterns (equal designs, equal keys).
pub(crate) fn design_key(x: &[f64]) -> u64 {
    x.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, v| {
        (h.rotate_left(5) ^ v.to_bits()).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95)
    })
}

/// The keys are already well-mixed 64-bit hashes: pass them through.
#[derive(Default, Clone, Copy)]
pub(crate) struct BitsHash;

impl std::hash::BuildHasher for BitsHash {
    type Hasher = PassThrough;
    fn build_hasher(&self) -> PassThrough {
        PassThrough(0)
    }
}

/// Hasher that returns the last u64 written.
pub(crate) struct PassThrough(u64);

impl std::hash::Hasher for PassThrough {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 << 8) | u64::from(b);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = x;
    }
}

/// Draws parents for one generation.
struct Parents<'a> {
    pop: &'a [Individual],
    selection: Selection,
    perm: Vec<usize>,
    next: usize,
}

impl<'a> Parents<'a> {
    fn new(pop: &'a [Individual], selection: Selection) -> Self {
        Parents {
            pop,
            selection,
            perm: Vec::new(),
            next: 0,
        }
    }

    /// Index of the next parent.
    fn draw(&mut self, rng: &mut ChaCha8Rng) -> usize {
        let n = self.pop.len();
        match self.selection {
            Selection::Tournament { size } => {
                let mut best = rng.random_range(0..n);
                for _ in 1..size.max(1) {
                    let c = rng.random_range(0..n);
                    let (a, b) = (&self.pop[c], &self.pop[best]);
                    if a.rank < b.rank || (a.rank == b.rank && a.crowding > b.crowding) {
                        best = c;
                    }
                }
                best
            }
            Selection::BinaryPermutation => {
                let a = self.next_in_permutation(rng);
                let b = self.next_in_permutation(rng);
                let (ia, ib) = (&self.pop[a], &self.pop[b]);
                if !(ia.eval.is_feasible() && ib.eval.is_feasible()) {
                    if ia.eval.violation < ib.eval.violation {
                        return a;
                    }
                    if ib.eval.violation < ia.eval.violation {
                        return b;
                    }
                } else if pareto_dominates(&ia.eval.objectives, &ib.eval.objectives) {
                    return a;
                } else if pareto_dominates(&ib.eval.objectives, &ia.eval.objectives) {
                    return b;
                }
                if ia.crowding > ib.crowding {
                    a
                } else if ib.crowding > ia.crowding {
                    b
                } else if rng.random::<f64>() < 0.5 {
                    a
                } else {
                    b
                }
            }
        }
    }

    fn next_in_permutation(&mut self, rng: &mut ChaCha8Rng) -> usize {
        if self.next >= self.perm.len() {
            // A fresh Fisher–Yates permutation of the population.
            self.perm = (0..self.pop.len()).collect();
            for i in (1..self.perm.len()).rev() {
                let j = rng.random_range(0..=i);
                self.perm.swap(i, j);
            }
            self.next = 0;
        }
        self.next += 1;
        self.perm[self.next - 1]
    }
}

/// Offspring variables per generation from which the matings run in parallel.
const PARALLEL_MATING_MIN_VARIABLES: usize = 50_000;

pub(crate) fn make_offspring(
    pop: &[Individual],
    bounds: &[(f64, f64)],
    settings: &Settings,
    scale: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<f64>> {
    let n = settings.population.max(2);
    let mut parents = Parents::new(pop, settings.selection);
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(n);
    // Duplicates of a parent or an earlier child, by a 64-bit hash of the bit
    // patterns: a (2⁻⁶⁴-rare) collision only redraws a child, which is harmless.
    let key = design_key;
    let mut seen: std::collections::HashSet<u64, BitsHash> =
        std::collections::HashSet::with_hasher(BitsHash);
    if settings.eliminate_duplicates {
        seen.extend(pop.iter().map(|p| key(&p.x)));
    }
    match settings.variation {
        Variation::SbxPm {
            crossover_prob,
            sbx_eta,
            mutation_eta,
            mutation_prob,
        } => {
            let pm = mutation_prob.unwrap_or(1.0 / bounds.len() as f64);
            // Parents and one seed per mating are drawn in order from the
            // master stream; the matings then run in parallel, each on its own
            // ChaCha8 stream, so the children do not depend on thread count.
            let mate = |p1: usize, p2: usize, seed: u64| {
                let mut r = ChaCha8Rng::seed_from_u64(seed);
                let (x1, x2) = (&pop[p1].x, &pop[p2].x);
                let (mut c1, mut c2) = if r.random::<f64>() < crossover_prob {
                    sbx(x1, x2, bounds, sbx_eta, &mut r)
                } else {
                    (x1.clone(), x2.clone())
                };
                polynomial_mutation(&mut c1, bounds, mutation_eta, pm, &mut r);
                polynomial_mutation(&mut c2, bounds, mutation_eta, pm, &mut r);
                [c1, c2]
            };
            let mut draw_mating = |rng: &mut ChaCha8Rng| {
                let a = parents.draw(rng);
                let b = parents.draw(rng);
                (a, b, rng.random::<u64>())
            };
            let matings: Vec<(usize, usize, u64)> =
                (0..n.div_ceil(2)).map(|_| draw_mating(rng)).collect();
            // A mating costs about 0.3 µs per variable: below ~50,000
            // variables a generation is faster on one thread than handed to
            // rayon (same children either way).
            let parallel = match settings.parallelism {
                Parallelism::Auto => n * bounds.len() >= PARALLEL_MATING_MIN_VARIABLES,
                Parallelism::Always => true,
                Parallelism::Never => false,
            };
            let batch: Vec<[Vec<f64>; 2]> = if parallel {
                matings
                    .par_iter()
                    .map(|&(a, b, seed)| mate(a, b, seed))
                    .collect()
            } else {
                matings
                    .iter()
                    .map(|&(a, b, seed)| mate(a, b, seed))
                    .collect()
            };
            let mut attempts = 0;
            let mut push = |c: Vec<f64>, out: &mut Vec<Vec<f64>>, attempts: &mut usize| {
                *attempts += 1;
                let fresh = !settings.eliminate_duplicates || seen.insert(key(&c));
                if out.len() < n && (fresh || *attempts > 100 * n) {
                    out.push(c);
                }
            };
            for pair in batch {
                for c in pair {
                    push(c, &mut out, &mut attempts);
                }
            }
            // Replace the duplicates that were dropped, one mating at a time.
            while out.len() < n {
                let (a, b, seed) = draw_mating(rng);
                for c in mate(a, b, seed) {
                    push(c, &mut out, &mut attempts);
                }
            }
        }
        Variation::Gamultiobj { crossover_fraction } => {
            let n_cross = (crossover_fraction * n as f64).round() as usize;
            while out.len() < n_cross.min(n) {
                let p1 = &pop[parents.draw(rng)].x;
                let p2 = &pop[parents.draw(rng)].x;
                out.push(intermediate(p1, p2, rng));
            }
            while out.len() < n {
                let p = &pop[parents.draw(rng)].x;
                out.push(adaptive_feasible(p, bounds, scale, rng));
            }
        }
    }
    out
}
