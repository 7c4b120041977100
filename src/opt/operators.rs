//! Variation operators: Deb's SBX and polynomial mutation (bounded forms of
//! the NSGA-II reference code), and MATLAB gamultiobj's intermediate
//! crossover and adaptive-feasible mutation.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// Below this parental gap SBX copies the variable.
const SBX_EPS: f64 = 1e-14;

/// Fair coins, 64 to a draw: SBX flips two per variable, and a whole
/// `f64` for each would be most of its cost.
struct Coins {
    bits: u64,
    left: u32,
}

impl Coins {
    fn new() -> Self {
        Coins { bits: 0, left: 0 }
    }

    #[inline]
    fn flip(&mut self, rng: &mut ChaCha8Rng) -> bool {
        if self.left == 0 {
            self.bits = rng.random::<u64>();
            self.left = 64;
        }
        let heads = self.bits & 1 == 1;
        self.bits >>= 1;
        self.left -= 1;
        heads
    }
}

/// Simulated binary crossover (Deb & Agrawal 1995), bounded: each variable
/// is crossed with probability ½ (as pymoo), children are swapped with
/// probability ½. Returns two children.
pub fn sbx(
    p1: &[f64],
    p2: &[f64],
    bounds: &[(f64, f64)],
    eta: f64,
    rng: &mut ChaCha8Rng,
) -> (Vec<f64>, Vec<f64>) {
    let mut c1 = p1.to_vec();
    let mut c2 = p2.to_vec();
    let mut coins = Coins::new();
    for i in 0..p1.len() {
        if !coins.flip(rng) || (p1[i] - p2[i]).abs() <= SBX_EPS {
            continue;
        }
        let (yl, yu) = bounds[i];
        let (y1, y2) = if p1[i] < p2[i] {
            (p1[i], p2[i])
        } else {
            (p2[i], p1[i])
        };
        let rand = rng.random::<f64>();
        let betaq = |beta: f64| {
            let alpha = 2.0 - pow_neg(beta, eta + 1.0);
            if rand <= 1.0 / alpha {
                root(rand * alpha, eta + 1.0)
            } else {
                root(1.0 / (2.0 - rand * alpha), eta + 1.0)
            }
        };
        let gap = y2 - y1;
        let b1 = betaq(1.0 + 2.0 * (y1 - yl) / gap);
        let b2 = betaq(1.0 + 2.0 * (yu - y2) / gap);
        let a = (0.5 * ((y1 + y2) - b1 * gap)).clamp(yl, yu);
        let b = (0.5 * ((y1 + y2) + b2 * gap)).clamp(yl, yu);
        if coins.flip(rng) {
            c1[i] = b;
            c2[i] = a;
        } else {
            c1[i] = a;
            c2[i] = b;
        }
    }
    (c1, c2)
}

/// x^(1/e): repeated square roots when e is 2, 4, 8, 16 or 32 (η = 15 gives
/// 16), else `powf`. The same value to rounding, at a fraction of the cost.
#[inline]
fn root(x: f64, e: f64) -> f64 {
    match e {
        2.0 => x.sqrt(),
        4.0 => x.sqrt().sqrt(),
        8.0 => x.sqrt().sqrt().sqrt(),
        16.0 => x.sqrt().sqrt().sqrt().sqrt(),
        32.0 => x.sqrt().sqrt().sqrt().sqrt().sqrt(),
        _ => x.powf(1.0 / e),
    }
}

/// x^(−e): `powi` when e is a small whole number (η = 15 gives 16), else `powf`.
#[inline]
fn pow_neg(x: f64, e: f64) -> f64 {
    if e == 16.0 {
        // The default η = 15: four squarings, the products `powi` makes.
        let x2 = x * x;
        let x4 = x2 * x2;
        let x8 = x4 * x4;
        return 1.0 / (x8 * x8);
    }
    if e.fract() == 0.0 && e <= 64.0 {
        x.powi(-(e as i32))
    } else {
        x.powf(-e)
    }
}

/// x^e by `powi` when e is a small whole number.
#[inline]
fn pow_int(x: f64, e: f64) -> f64 {
    if e.fract() == 0.0 && e <= 64.0 {
        x.powi(e as i32)
    } else {
        x.powf(e)
    }
}

/// Polynomial mutation (Deb & Goyal 1996), bounded, each variable with
/// probability `prob`.
///
/// The mutated variables are found by geometric skips (the gap to the next
/// one is ⌊ln U / ln(1 − prob)⌋, the same law as a coin per variable) so a
/// child costs a draw per mutation, not one per variable.
pub fn polynomial_mutation(
    x: &mut [f64],
    bounds: &[(f64, f64)],
    eta: f64,
    prob: f64,
    rng: &mut ChaCha8Rng,
) {
    if prob.is_nan() || prob <= 0.0 {
        return;
    }
    let log_miss = (-prob).ln_1p();
    let mut i = 0usize;
    loop {
        if prob < 1.0 {
            // U in (0, 1]: ln U is finite.
            let u = 1.0 - rng.random::<f64>();
            let skip = u.ln() / log_miss;
            if skip >= (x.len() - i) as f64 {
                return;
            }
            i += skip as usize;
        }
        if i >= x.len() {
            return;
        }
        mutate_one(&mut x[i], bounds[i], eta, rng);
        i += 1;
    }
}

/// One variable of [`polynomial_mutation`].
#[inline]
fn mutate_one(xi: &mut f64, (yl, yu): (f64, f64), eta: f64, rng: &mut ChaCha8Rng) {
    let range = yu - yl;
    if range <= 0.0 {
        return;
    }
    let y = *xi;
    let delta1 = (y - yl) / range;
    let delta2 = (yu - y) / range;
    let rnd = rng.random::<f64>();
    let mut_pow = 1.0 / (eta + 1.0);
    let deltaq = if rnd <= 0.5 {
        let xy = 1.0 - delta1;
        let val = 2.0 * rnd + (1.0 - 2.0 * rnd) * pow_int(xy, eta + 1.0);
        val.powf(mut_pow) - 1.0
    } else {
        let xy = 1.0 - delta2;
        let val = 2.0 * (1.0 - rnd) + 2.0 * (rnd - 0.5) * pow_int(xy, eta + 1.0);
        1.0 - val.powf(mut_pow)
    };
    *xi = (y + deltaq * range).clamp(yl, yu);
}

/// MATLAB's `crossoverintermediate` with Ratio = 1: each variable a uniform
/// point between the parents, child = p1 + r (p2 − p1).
pub fn intermediate(p1: &[f64], p2: &[f64], rng: &mut ChaCha8Rng) -> Vec<f64> {
    p1.iter()
        .zip(p2)
        .map(|(a, b)| a + rng.random::<f64>() * (b - a))
        .collect()
}

/// A standard normal draw (Box–Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Adaptive-feasible mutation in the spirit of MATLAB's
/// `mutationadaptfeasible` for a box: a random direction, a step of `scale`
/// times each variable's range, halved until the mutant is inside the box.
pub fn adaptive_feasible(
    x: &[f64],
    bounds: &[(f64, f64)],
    scale: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<f64> {
    let mut dir: Vec<f64> = (0..x.len()).map(|_| normal(rng)).collect();
    let norm = dir.iter().map(|d| d * d).sum::<f64>().sqrt().max(1e-300);
    for d in &mut dir {
        *d /= norm;
    }
    let mut step = scale;
    for _ in 0..30 {
        let y: Vec<f64> = x
            .iter()
            .zip(&dir)
            .zip(bounds)
            .map(|((xi, di), (lo, hi))| xi + step * di * (hi - lo))
            .collect();
        if y.iter().zip(bounds).all(|(v, (lo, hi))| v >= lo && v <= hi) {
            return y;
        }
        step *= 0.5;
    }
    x.iter()
        .zip(&dir)
        .zip(bounds)
        .map(|((xi, di), (lo, hi))| (xi + step * di * (hi - lo)).clamp(*lo, *hi))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn operators_stay_in_bounds_and_are_seeded() {
        let bounds = vec![(0.0, 1.0); 5];
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let p1 = vec![0.0, 0.2, 0.5, 0.9, 1.0];
        let p2 = vec![1.0, 0.3, 0.5, 0.1, 0.0];
        for _ in 0..1000 {
            let (mut a, b) = sbx(&p1, &p2, &bounds, 15.0, &mut rng);
            polynomial_mutation(&mut a, &bounds, 20.0, 1.0, &mut rng);
            let c = intermediate(&p1, &p2, &mut rng);
            let d = adaptive_feasible(&p1, &bounds, 0.5, &mut rng);
            for v in a.iter().chain(&b).chain(&c).chain(&d) {
                assert!((0.0..=1.0).contains(v));
            }
        }
        let mut r1 = ChaCha8Rng::seed_from_u64(3);
        let mut r2 = ChaCha8Rng::seed_from_u64(3);
        assert_eq!(
            sbx(&p1, &p2, &bounds, 15.0, &mut r1),
            sbx(&p1, &p2, &bounds, 15.0, &mut r2)
        );
    }

    #[test]
    fn the_sixteenth_power_has_the_bits_of_powi() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..10_000 {
            let x = 1.0 + 40.0 * rng.random::<f64>();
            assert_eq!(pow_neg(x, 16.0).to_bits(), x.powi(-16).to_bits());
        }
    }

    #[test]
    fn sbx_children_average_to_parents_mean() {
        // SBX preserves the parents' mean in each crossed variable.
        let bounds = vec![(-10.0, 10.0)];
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..100 {
            let (a, b) = sbx(&[1.0], &[2.0], &bounds, 15.0, &mut rng);
            assert!(((a[0] + b[0]) / 2.0 - 1.5).abs() < 1e-12);
        }
    }

    #[test]
    fn mutation_rate_is_prob_per_variable() {
        // Geometric skips must mutate each variable with probability `prob`,
        // independently of its position.
        let n = 30;
        let bounds = vec![(0.0, 1.0); n];
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let trials = 20_000;
        for prob in [1.0 / 30.0, 0.3] {
            let mut hits = vec![0usize; n];
            for _ in 0..trials {
                let mut x = vec![0.5; n];
                polynomial_mutation(&mut x, &bounds, 20.0, prob, &mut rng);
                for (h, v) in hits.iter_mut().zip(&x) {
                    *h += usize::from(*v != 0.5);
                }
            }
            // Binomial: 4.5 standard deviations per position, and the total.
            let sd = (trials as f64 * prob * (1.0 - prob)).sqrt();
            for h in &hits {
                assert!((*h as f64 - trials as f64 * prob).abs() < 4.5 * sd, "{h}");
            }
            let total: usize = hits.iter().sum();
            let expect = (trials * n) as f64 * prob;
            assert!((total as f64 - expect).abs() < 4.5 * sd * (n as f64).sqrt());
        }
        let mut x = vec![0.5; n];
        polynomial_mutation(&mut x, &bounds, 20.0, 1.0, &mut rng);
        assert!(x.iter().all(|v| *v != 0.5));
        let mut y = vec![0.5; n];
        polynomial_mutation(&mut y, &bounds, 20.0, 0.0, &mut rng);
        polynomial_mutation(&mut y, &bounds, 20.0, f64::NAN, &mut rng);
        assert!(y.iter().all(|v| *v == 0.5));
    }
}
