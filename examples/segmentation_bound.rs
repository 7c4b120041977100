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
//! ```text
//! cargo run --release --example segmentation_bound -- [profile.csv] [truth.csv]
//! ```
//! Defaults: out/profile.csv and data/appendix_a.csv (the synth's truth).

use evroute::config::Config;
use evroute::stats::median;
use evroute::synth::axis;
use evroute::track::g1::{self, Element};
use evroute::track::refine::Selection;
use evroute::track::sections_stage::read_profile;
use evroute::track::segment::robust_variance;
use evroute::track::{Finish, SectionTable};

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
    let rel: Vec<f64> = chain_truth
        .iter()
        .zip(&chain)
        .filter(|(a, _)| !a.straight)
        .map(|(a, b)| (a.curvature_per_m / b.curvature_per_m - 1.0).abs())
        .collect();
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
    Ok(())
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
