//! How well can any segmentation do on this centerline? Fits the
//! tangent-continuous chain to a profile's stations starting from the TRUE
//! sections (the structure given, only the numbers fitted) and reports how
//! many boundaries still land more than 5 m away and the median radius
//! error: a bound on what the structure search can reach with least squares.
//!
//!
//! Then it runs the model selection of `evroute sections` ([`Selection`],
//! the default penalties) from that fitted true chain and reports the F1 it
//! settles on: where that is below the first figure, the penalized cost
//! itself prefers a simpler chain than the truth on this noise, and no
//! search can recover what it gives away.
//!
//! Last, the Cramér–Rao bound ([`evroute::track::bound`]) on the digitized
//! vertices themselves: the radius error and boundary recall that no
//! unbiased estimator can beat with this centerline, even given the
//! structure, and the vertex noise at which the median radius error would
//! reach 5 %.
//!
//! ```text
//! cargo run --release --example segmentation_bound -- [profile.csv] [truth.csv] [centerline]
//! ```
//! Defaults: out/profile.csv, data/appendix_a.csv (the synth's truth) and
//! data/survey/centerline.geojson (the synth's digitized centerline).

use evroute::config::Config;
use evroute::stats::median;
use evroute::survey::centerline;
use evroute::survey::crs::Crs;
use evroute::synth::axis;
use evroute::track::bound::chain_bound;
use evroute::track::g1::{self, Element};
use evroute::track::refine::Selection;
use evroute::track::sections_stage::read_profile;
use evroute::track::segment::robust_variance;
use evroute::track::{Finish, SectionTable};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let profile = args.first().map_or("out/profile.csv", String::as_str);
    let truth = args.get(1).map_or("data/appendix_a.csv", String::as_str);
    let table = SectionTable::read(
        truth.as_ref(),
        Finish {
            x_m: 5275.0,
            z_m: 359.0,
        },
    )?
    .table;
    let ax = axis(&table, 0.5);
    let s0 = table.sections[0].x_ini_m;
    let chain_truth: Vec<Element> = table
        .sections
        .iter()
        .map(|sec| {
            let i = ax.partition_point(|a| a.s < sec.x_ini_m - s0 - 1e-9);
            let a = &ax[i.min(ax.len() - 1)];
            Element {
                x: a.x,
                y: a.y,
                heading: a.heading,
                length_m: sec.length_m(),
                curvature_per_m: sec.radius_m.map_or(0.0, |r| 1.0 / r),
                straight: sec.radius_m.is_none(),
                curvature_rate_per_m2: 0.0,
                clothoid: false,
            }
        })
        .collect();
    // The same reader as `evroute sections` (chord sag column included).
    let stations = read_profile(profile.as_ref())?;
    let pts: Vec<(f64, f64)> = stations.iter().map(|q| (q.x, q.y)).collect();
    let sag: Vec<f64> = stations.iter().map(|q| q.chord_sag_m2).collect();
    let n = chain_truth.len();
    let owner = g1::assign(&chain_truth, &pts);
    let (rss_truth, _) = g1::cost(&chain_truth, &pts, &owner, 0..n);
    let mut chain = chain_truth.clone();
    let rss = if sag.iter().any(|c| *c > 0.0) {
        g1::fit_to_chords(&mut chain, &pts, &sag, 0..n, 200)
    } else {
        g1::fit(&mut chain, &pts, 0..n, 200)
    };
    let off: Vec<f64> = chain_truth
        .iter()
        .zip(&chain)
        .skip(1)
        .map(|(a, b)| (a.x - b.x).hypot(a.y - b.y))
        .collect();
    let far = off.iter().filter(|d| **d > 5.0).count();
    let rel = radius_errors(&chain_truth, &chain);
    println!("stations {}, sections {n}", pts.len());
    println!("sum of squared offsets: true chain {rss_truth:.1} m², fitted {rss:.1} m²");
    println!(
        "boundaries more than 5 m from the truth: {far} of {} (F1 at best {:.3})",
        off.len(),
        1.0 - far as f64 / off.len() as f64
    );
    println!("median relative radius error: {:.4}", median(rel));
    // The selection from the fitted truth, with the pipeline's noise
    // estimate and penalties.
    let defaults = Config::default().sections;
    let selection = Selection {
        sigma2: robust_variance(&chain, &pts),
        section_penalty: defaults.section_penalty,
        curve_penalty: defaults.curve_penalty,
        min_length_m: defaults.min_length_m,
        clothoids: defaults.clothoids,
    };
    let mut selected = chain.clone();
    selection.run(&mut selected, &pts);
    let m = selected.len();
    g1::fit(&mut selected, &pts, 0..m, 100);
    println!(
        "selection started at the truth: {m} elements, F1 {:.3} (boundaries matched within 5 m)",
        planar_f1(&chain_truth, &selected)
    );
    // Signed: fitted radius over true radius, by true radius class (a bias
    // here moves t_final; a spread alone mostly averages out).
    for (lo, hi) in [
        (0.0, 30.0),
        (30.0, 60.0),
        (60.0, 120.0),
        (120.0, f64::INFINITY),
    ] {
        let ratios: Vec<f64> = chain_truth
            .iter()
            .zip(&chain)
            .filter(|(a, _)| !a.straight && (lo..hi).contains(&(1.0 / a.curvature_per_m.abs())))
            .map(|(a, b)| a.curvature_per_m / b.curvature_per_m)
            .collect();
        if !ratios.is_empty() {
            println!(
                "  |R| in [{lo}, {hi}) m: {} curves, median fitted/true radius {:.4}",
                ratios.len(),
                median(ratios)
            );
        }
    }
    let path = args
        .get(2)
        .map_or("data/survey/centerline.geojson", String::as_str);
    cramer_rao(&chain_truth, path.as_ref())
}

/// The Cramér–Rao bound of the true chain from the centerline's vertices,
/// moved onto the truth (their lateral errors are the noise; the bound is
/// evaluated at the truth).
fn cramer_rao(truth: &[Element], path: &std::path::Path) -> anyhow::Result<()> {
    let raw = centerline::read(path)?;
    let from = centerline::resolve_crs(&raw, "auto", path)?;
    let to = Crs::from_epsg(evroute::synth::SYNTH_EPSG).map_err(|e| anyhow::anyhow!(e.0))?;
    let mut verts = raw.vertices.clone();
    from.transform(&to, &mut verts)
        .map_err(|e| anyhow::anyhow!(e.0))?;
    let owner = g1::assign(truth, &verts);
    let mut on_axis = Vec::with_capacity(verts.len());
    let mut sq = 0.0;
    for (q, &k) in verts.iter().zip(&owner) {
        let e = &truth[k];
        let d = e.offset(*q);
        sq += d * d;
        let (x, y, _) = e.at(e.along(*q, 0.5 * e.length_m));
        on_axis.push((x, y));
    }
    let sigma = (sq / verts.len() as f64).sqrt();
    let b = chain_bound(truth, &on_axis, sigma)?;
    let e = b.expected(2000, 5.0, 1);
    let draws = b.sample(2000, 5.0, 1);
    let share = |f: &dyn Fn(&evroute::track::bound::DrawScores) -> bool| {
        draws.iter().filter(|d| f(d)).count() as f64 / draws.len() as f64
    };
    let empty = b.vertices_per_element.iter().filter(|c| **c == 0).count();
    println!(
        "Cramér–Rao bound: {} vertices, RMS lateral error {sigma:.3} m; {empty} of {} elements own no vertex",
        verts.len(),
        truth.len()
    );
    println!(
        "  at the bound, structure known: median radius error {:.4} ({:.4}-{:.4}), boundary recall at 5 m {:.3} ({:.3}-{:.3}) (5-95 % of surveys)",
        e.radius_rel_err_median,
        e.radius_rel_err_median_p05_p95.0,
        e.radius_rel_err_median_p05_p95.1,
        e.boundary_recall,
        e.boundary_recall_p05_p95.0,
        e.boundary_recall_p05_p95.1
    );
    println!(
        "  share of simulated surveys meeting the targets at the bound: radius <= 5 % {:.3}, recall >= 0.90 {:.3}, both {:.3}",
        share(&|d| d.radius_rel_err_median <= 0.05),
        share(&|d| d.boundary_recall >= 0.90),
        share(&|d| d.radius_rel_err_median <= 0.05 && d.boundary_recall >= 0.90)
    );
    let rel: Vec<f64> = b.radius_rel_sd().into_iter().flatten().collect();
    println!(
        "  per-curve radius sd / R: median {:.4}, max {:.2}; boundary sd along the road: median {:.2} m, over 2.5 m at {} and over 5 m at {} of {}",
        median(rel.clone()),
        rel.iter().copied().fold(0.0, f64::max),
        median(b.boundary_sd_m.clone()),
        b.boundary_sd_m.iter().filter(|s| **s > 2.5).count(),
        b.boundary_sd_m.iter().filter(|s| **s > 5.0).count(),
        b.boundary_sd_m.len()
    );
    // A check of the linearization on the whole road: least squares on the
    // vertices themselves, re-noised from the truth (the same layout and σ),
    // started at the truth.
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut uniform = move || rng.random::<f64>();
    let mut checks = Vec::new();
    for _ in 0..200 {
        let noisy: Vec<(f64, f64)> = on_axis
            .iter()
            .zip(&owner)
            .map(|(q, &k)| {
                let e = &truth[k];
                let (_, _, h) = e.at(e.along(*q, 0.5 * e.length_m));
                let g = (-2.0 * (1.0 - uniform()).ln()).sqrt()
                    * (std::f64::consts::TAU * uniform()).cos();
                (q.0 - sigma * g * h.sin(), q.1 + sigma * g * h.cos())
            })
            .collect();
        let mut fit = truth.to_vec();
        let n = fit.len();
        g1::fit(&mut fit, &noisy, 0..n, 100);
        checks.push(median(radius_errors(truth, &fit)));
    }
    println!(
        "  least squares on the vertices, 200 re-noised surveys from the truth: median radius error {:.4} ({:.4}-{:.4}), <= 5 % in {:.3}",
        median(checks.clone()),
        evroute::stats::quantile(checks.clone(), 0.05),
        evroute::stats::quantile(checks.clone(), 0.95),
        checks.iter().filter(|m| **m <= 0.05).count() as f64 / checks.len() as f64
    );
    // The bound scales with σ; the median error does too, to first order.
    println!(
        "  vertex noise for a 5 % median radius error at the bound: about {:.3} m",
        sigma * 0.05 / e.radius_rel_err_median
    );
    Ok(())
}

/// |R̂ − R| / R of every true curve against the same element of `fit`.
fn radius_errors(truth: &[Element], fit: &[Element]) -> Vec<f64> {
    truth
        .iter()
        .zip(fit)
        .filter(|(a, _)| !a.straight)
        .map(|(a, b)| (a.curvature_per_m / b.curvature_per_m - 1.0).abs())
        .collect()
}

/// Boundary F1 at 5 m between two chains, by the distance between element
/// start points (greedy one-to-one, closest pairs first, as `validate`).
fn planar_f1(truth: &[Element], got: &[Element]) -> f64 {
    let mut pairs = Vec::new();
    for (i, a) in truth.iter().enumerate().skip(1) {
        for (j, b) in got.iter().enumerate().skip(1) {
            let d = (a.x - b.x).hypot(a.y - b.y);
            if d <= 5.0 {
                pairs.push((d, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let (mut used_t, mut used_g) = (vec![false; truth.len()], vec![false; got.len()]);
    let mut tp = 0.0;
    for (_, i, j) in pairs {
        if !used_t[i] && !used_g[j] {
            used_t[i] = true;
            used_g[j] = true;
            tp += 1.0;
        }
    }
    let precision = tp / (got.len().max(2) - 1) as f64;
    let recall = tp / (truth.len().max(2) - 1) as f64;
    if precision + recall > 0.0 {
        2.0 * precision * recall / (precision + recall)
    } else {
        0.0
    }
}
