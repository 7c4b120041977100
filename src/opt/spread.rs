//! The measure of gamultiobj's stall rule.

use super::nsga2::Individual;

/// gamultiobj's spread of the first front: how unevenly its members are
/// spaced, plus how far its extreme points moved since the last generation,
/// in objectives normalized by the front's range.
#[derive(Debug, Default)]
pub(crate) struct SpreadState {
    extremes: Option<Vec<Vec<f64>>>,
}

impl SpreadState {
    pub(crate) fn update(&mut self, pop: &[Individual]) -> f64 {
        let front: Vec<&[f64]> = pop
            .iter()
            .filter(|i| i.rank == 0)
            .map(|i| i.eval.objectives.as_slice())
            .collect();
        if front.is_empty() {
            return 0.0;
        }
        let m = front[0].len();
        let lo: Vec<f64> = (0..m)
            .map(|k| front.iter().map(|f| f[k]).fold(f64::INFINITY, f64::min))
            .collect();
        let hi: Vec<f64> = (0..m)
            .map(|k| front.iter().map(|f| f[k]).fold(f64::NEG_INFINITY, f64::max))
            .collect();
        let norm = |f: &[f64]| -> Vec<f64> {
            (0..m)
                .map(|k| {
                    let r = hi[k] - lo[k];
                    if r > 0.0 && r.is_finite() {
                        (f[k] - lo[k]) / r
                    } else {
                        0.0
                    }
                })
                .collect()
        };
        let pts: Vec<Vec<f64>> = front.iter().map(|f| norm(f)).collect();
        let dist = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y) * (x - y))
                .sum::<f64>()
                .sqrt()
        };
        // Extreme point of each objective (its minimizer), in normalized space.
        let extremes: Vec<Vec<f64>> = (0..m)
            .map(|k| {
                let i = (0..front.len())
                    .min_by(|&a, &b| front[a][k].total_cmp(&front[b][k]).then(a.cmp(&b)))
                    .expect("non-empty");
                pts[i].clone()
            })
            .collect();
        let moved: f64 = match &self.extremes {
            Some(prev) => prev.iter().zip(&extremes).map(|(a, b)| dist(a, b)).sum(),
            None => 0.0,
        };
        self.extremes = Some(extremes);
        if pts.len() < 2 {
            return moved;
        }
        let nearest: Vec<f64> = (0..pts.len())
            .map(|i| {
                (0..pts.len())
                    .filter(|&j| j != i)
                    .map(|j| dist(&pts[i], &pts[j]))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let mean = nearest.iter().sum::<f64>() / nearest.len() as f64;
        let uneven: f64 = nearest.iter().map(|d| (d - mean).abs()).sum();
        let den = moved + nearest.len() as f64 * mean;
        if den > 0.0 {
            (moved + uneven) / den
        } else {
            0.0
        }
    }
}
