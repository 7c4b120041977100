//! The frame the relocation works in: a smooth reference curve from the
//! given centerline, every ground point as (chainage, lateral offset, z,
//! normalized intensity) on it, and the points of each cross-section slab.

use std::collections::HashMap;
use std::ops::Range;

use kiddo::{ImmutableKdTree, SquaredEuclidean};

use super::{RoadPoint, Settings};
use crate::error::{Error, Result};

/// Spacing of the reference samples (m).
const REF_STEP_M: f64 = 1.0;
/// σ of the gaussian that smooths the resampled centerline (m): removes the
/// vertex-to-vertex kinks a 5 m knot spline could not follow, and displaces
/// a R = 20 m hairpin by only κσ²/2 ≈ 0.6 m, well inside the search.
const SMOOTH_SIGMA_M: f64 = 5.0;
/// A normalized intensity above this many robust σ is a painted line.
pub(super) const BRIGHT_T: f64 = 4.0;

/// The smoothed centerline, sampled every metre.
pub(super) struct Reference {
    /// Chainage of each sample (m).
    pub s: Vec<f64>,
    /// Position of each sample.
    pub xy: Vec<[f64; 2]>,
    /// Unit tangent of each sample.
    pub tangent: Vec<[f64; 2]>,
    tree: ImmutableKdTree<f64, 2>,
}

impl Reference {
    /// Resamples `vertices` every metre and smooths them (gaussian, σ 5 m).
    pub fn from_vertices(vertices: &[(f64, f64)]) -> Result<Reference> {
        Self::smoothed(vertices, SMOOTH_SIGMA_M)
    }

    /// Resamples `vertices` every metre and smooths them (gaussian of σ
    /// `sigma_m`, twiced: its curvature bias removed to second order).
    pub fn smoothed(vertices: &[(f64, f64)], sigma_m: f64) -> Result<Reference> {
        let raw = resample(vertices)?;
        let half = (3.0 * sigma_m / REF_STEP_M).ceil() as isize;
        let kernel: Vec<f64> = (-half..=half)
            .map(|k| (-0.5 * (k as f64 * REF_STEP_M / sigma_m).powi(2)).exp())
            .collect();
        // Twicing (2S − S², Tukey): a gaussian of σ cuts a curve of
        // curvature κ by κσ²/2 (0.14 m on CS-340's R 3.5 m hairpins at the
        // second pass's σ = 1 m, 0.5 m on R 25 m at the first pass's 5 m),
        // and the edges' smoothing penalty, on offsets from this reference,
        // kept that cut: the car came out 0.9 % too fast on the default
        // survey. Smoothing the smoothed line again and taking twice the
        // first minus it removes the σ² term of the bias.
        let once = convolve(&raw, &kernel, half);
        let again = convolve(&once, &kernel, half);
        let xy: Vec<[f64; 2]> = once
            .iter()
            .zip(&again)
            .map(|(a, b)| [2.0 * a[0] - b[0], 2.0 * a[1] - b[1]])
            .collect();
        let mut s = vec![0.0; xy.len()];
        for i in 1..xy.len() {
            s[i] = s[i - 1] + (xy[i][0] - xy[i - 1][0]).hypot(xy[i][1] - xy[i - 1][1]);
        }
        let tangent = (0..xy.len())
            .map(|i| {
                let (a, b) = (xy[i.saturating_sub(1)], xy[(i + 1).min(xy.len() - 1)]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let l = dx.hypot(dy).max(1e-12);
                [dx / l, dy / l]
            })
            .collect();
        let tree = ImmutableKdTree::new_from_slice(&xy).expect("at least two samples");
        Ok(Reference {
            s,
            xy,
            tangent,
            tree,
        })
    }

    /// Length of the reference (m).
    pub fn length_m(&self) -> f64 {
        *self.s.last().unwrap_or(&0.0)
    }

    /// (chainage, signed lateral offset, left positive) of a point, or `None`
    /// beyond either end.
    pub fn project(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let j = self
            .tree
            .query(&[x, y])
            .nearest_one::<SquaredEuclidean<f64>>()
            .execute()
            .item as usize;
        let (p, t) = (self.xy[j], self.tangent[j]);
        let (dx, dy) = (x - p[0], y - p[1]);
        let along = dx * t[0] + dy * t[1];
        let s = self.s[j] + along;
        (s >= 0.0 && s <= self.length_m()).then_some((s, t[0] * dy - t[1] * dx))
    }

    /// Position and unit left normal at chainage `s`.
    pub fn at(&self, s: f64) -> ([f64; 2], [f64; 2]) {
        let i = self
            .s
            .partition_point(|&v| v <= s)
            .clamp(1, self.s.len() - 1)
            - 1;
        let f = ((s - self.s[i]) / (self.s[i + 1] - self.s[i]).max(1e-12)).clamp(0.0, 1.0);
        let lerp = |a: [f64; 2], b: [f64; 2]| [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
        let p = lerp(self.xy[i], self.xy[i + 1]);
        let t = lerp(self.tangent[i], self.tangent[i + 1]);
        let l = t[0].hypot(t[1]).max(1e-12);
        (p, [-t[1] / l, t[0] / l])
    }
}

fn mirror(about: [f64; 2], p: [f64; 2]) -> [f64; 2] {
    [2.0 * about[0] - p[0], 2.0 * about[1] - p[1]]
}

/// The polyline through `vertices`, every [`REF_STEP_M`] of arc length.
fn resample(vertices: &[(f64, f64)]) -> Result<Vec<[f64; 2]>> {
    let v: Vec<[f64; 2]> = vertices.iter().map(|&(x, y)| [x, y]).collect();
    if v.iter().any(|p| !p[0].is_finite() || !p[1].is_finite()) {
        return Err(Error::Argument {
            what: "relocate centerline",
            message: "a vertex is not a finite number".into(),
        });
    }
    let mut cum = vec![0.0];
    for w in v.windows(2) {
        cum.push(cum.last().unwrap() + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
    }
    let total = *cum.last().unwrap_or(&0.0);
    if v.len() < 2 || total < 2.0 * REF_STEP_M {
        return Err(Error::Argument {
            what: "relocate centerline",
            message: format!(
                "needs at least two vertices {} m apart, got {} vertices over {total:.2} m",
                2.0 * REF_STEP_M,
                v.len()
            ),
        });
    }
    let n = (total / REF_STEP_M).ceil() as usize;
    let mut out = Vec::with_capacity(n + 1);
    let mut seg = 0;
    for k in 0..=n {
        let s = total * k as f64 / n as f64;
        while seg + 2 < cum.len() && cum[seg + 1] < s {
            seg += 1;
        }
        let f = ((s - cum[seg]) / (cum[seg + 1] - cum[seg]).max(1e-12)).clamp(0.0, 1.0);
        out.push([
            v[seg][0] + f * (v[seg + 1][0] - v[seg][0]),
            v[seg][1] + f * (v[seg + 1][1] - v[seg][1]),
        ]);
    }
    Ok(out)
}

/// A ground point in the reference's frame.
#[derive(Debug, Clone, Copy)]
pub(super) struct Obs {
    /// Chainage on the reference (m).
    pub s: f64,
    /// Lateral offset, left positive (m).
    pub d: f64,
    /// Elevation (m).
    pub z: f64,
    /// Intensity in robust σ of its flight line (NaN: none).
    pub t: f64,
}

impl Obs {
    /// A painted-line return.
    pub fn bright(&self) -> bool {
        self.t > BRIGHT_T
    }
}

/// The ground points within `reach_m` of the reference, sorted by chainage,
/// their intensities normalized per flight line (median and MAD); and
/// whether any flight line has intensities at all.
pub(super) fn observe(
    points: &[RoadPoint],
    reference: &Reference,
    settings: &Settings,
    reach_m: f64,
) -> (Vec<Obs>, bool) {
    let mut kept: Vec<(Obs, u16, u16)> = points
        .iter()
        .filter(|p| {
            settings.ground_classes.contains(&p.class)
                && p.x.is_finite()
                && p.y.is_finite()
                && p.z.is_finite()
        })
        .filter_map(|p| {
            let (s, d) = reference.project(p.x, p.y)?;
            (d.abs() <= reach_m).then_some((
                Obs {
                    s,
                    d,
                    z: p.z,
                    t: f64::NAN,
                },
                p.intensity,
                p.source_id,
            ))
        })
        .collect();
    let mut by_source: HashMap<u16, Vec<f64>> = HashMap::new();
    for &(_, i, src) in &kept {
        by_source.entry(src).or_default().push(f64::from(i));
    }
    // A flight line whose intensities are all equal (all 0: none recorded)
    // carries no intensity cue.
    let scale: HashMap<u16, Option<(f64, f64)>> = by_source
        .into_iter()
        .map(|(src, v)| {
            let med = crate::stats::median(v.clone());
            let mad = crate::stats::median(v.iter().map(|x| (x - med).abs()).collect());
            (src, (mad > 0.0).then_some((med, 1.4826 * mad)))
        })
        .collect();
    let mut any = false;
    for (o, i, src) in &mut kept {
        if let Some(Some((med, sd))) = scale.get(src) {
            o.t = (f64::from(*i) - med) / sd;
            any = true;
        }
    }
    let mut obs: Vec<Obs> = kept.into_iter().map(|k| k.0).collect();
    obs.sort_by(|a, b| a.s.total_cmp(&b.s));
    (obs, any)
}

/// The index range of the (chainage-sorted) points of each slab.
pub(super) fn slab_ranges(obs: &[Obs], slab_m: f64, n_slabs: usize) -> Vec<Range<usize>> {
    (0..n_slabs)
        .map(|k| {
            let lo = obs.partition_point(|o| o.s < k as f64 * slab_m);
            let hi = obs.partition_point(|o| o.s < (k + 1) as f64 * slab_m);
            lo..hi
        })
        .collect()
}

/// The samples convolved with a symmetric kernel of half-width `half`,
/// mirrored about the ends so a straight stays straight there.
fn convolve(raw: &[[f64; 2]], kernel: &[f64], half: isize) -> Vec<[f64; 2]> {
    let n = raw.len() as isize;
    (0..n)
        .map(|i| {
            let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
            for (k, w) in (-half..=half).zip(kernel) {
                let j = i + k;
                let p = if j < 0 {
                    mirror(raw[0], raw[(-j).min(n - 1) as usize])
                } else if j >= n {
                    mirror(raw[n as usize - 1], raw[(2 * (n - 1) - j).max(0) as usize])
                } else {
                    raw[j as usize]
                };
                sx += w * p[0];
                sy += w * p[1];
                sw += w;
            }
            [sx / sw, sy / sw]
        })
        .collect()
}
