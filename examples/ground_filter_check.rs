//! The ground filter against a file's own ground class: strips the classes,
//! filters, drapes a grid of stations both ways and prints the RMS and max
//! difference of z (docs/SURVEY.md's figures).
//!
//! `cargo run --profile fast --example ground_filter_check -- FILE [smrf|envelope|lowest] [key=value…]`
//! with keys cell, slope, window, threshold, scaling, outlier, band, iterations,
//! spacing (m), diag (1: where the drapes differ), holdout (1: a fifth of
//! class 2 predicted by the rest and by the filter).

use evroute::survey::drape::{DrapeSettings, Station, Support, drape};
use evroute::survey::ground::{GroundFilter, SmrfSettings, ground_mask};
use evroute::survey::las::Tile;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .ok_or_else(|| anyhow::anyhow!("give a LAS/LAZ file"))?;
    let filter = match args.get(1).map(String::as_str) {
        Some("lowest") => GroundFilter::Lowest,
        Some("envelope") | Some("smrf_envelope") => GroundFilter::SmrfEnvelope,
        _ => GroundFilter::Smrf,
    };
    let mut s = SmrfSettings::default();
    let mut spacing_m = 4.0;
    let mut diag = false;
    let mut held_out = false;
    for kv in args.iter().skip(2) {
        let (k, v) = kv
            .split_once('=')
            .ok_or_else(|| anyhow::anyhow!("{kv}: key=value"))?;
        let v: f64 = v.parse()?;
        match k {
            "cell" => s.cell_m = v,
            "slope" => s.slope = v,
            "window" => s.window_m = v,
            "threshold" => s.threshold_m = v,
            "scaling" => s.scaling = v,
            "outlier" => s.low_outlier_m = v,
            "band" => s.band_m = v,
            "iterations" => s.envelope_iterations = v as usize,
            "spacing" => spacing_m = v,
            "diag" => diag = v != 0.0,
            "holdout" => held_out = v != 0.0,
            _ => anyhow::bail!("unknown key {k}"),
        }
    }
    let mut tile = Tile::open(path.as_ref())?;
    let mut pts: Vec<(f64, f64, f64, u8)> = Vec::new();
    tile.stream(|xs, ys, zs, cs| {
        for k in 0..xs.len() {
            pts.push((xs[k], ys[k], zs[k], cs[k]));
        }
    })?;
    // Noise (7, 18) never reaches the filter: ingest drops it upstream.
    let cloud: Vec<(f64, f64, f64)> = pts
        .iter()
        .filter(|p| p.3 != 7 && p.3 != 18)
        .map(|p| (p.0, p.1, p.2))
        .collect();
    let truth: Vec<(f64, f64, f64)> = pts
        .iter()
        .filter(|p| p.3 == 2)
        .map(|p| (p.0, p.1, p.2))
        .collect();
    let t0 = std::time::Instant::now();
    let mask = ground_mask(&cloud, filter, &s, 1.0);
    let filter_s = t0.elapsed().as_secs_f64();
    let found: Vec<(f64, f64, f64)> = cloud
        .iter()
        .zip(&mask)
        .filter(|(_, m)| **m)
        .map(|(p, _)| *p)
        .collect();
    let b = tile.bounds;
    let mut stations = Vec::new();
    let mut y = b[1] + spacing_m / 2.0;
    while y < b[3] {
        let mut x = b[0] + spacing_m / 2.0;
        while x < b[2] {
            stations.push((stations.len() as f64, x, y));
            x += spacing_m;
        }
        y += spacing_m;
    }
    let set = DrapeSettings::default();
    let a = drape(&stations, &truth, set);
    let f = drape(&stations, &found, set);
    let d: Vec<f64> = a
        .iter()
        .zip(&f)
        .filter(|(a, f)| a.support == Support::Fit && f.support == Support::Fit)
        .map(|(a, f)| f.z_m - a.z_m)
        .collect();
    for (name, st) in [("class 2", &a), ("filter", &f)] {
        let count = |r: Support| st.iter().filter(|s| s.support == r).count();
        println!(
            "{name}: fit {}, empty {}, sparse {}, one-sided {}, out of range {}",
            count(Support::Fit),
            count(Support::Empty),
            count(Support::Sparse),
            count(Support::OneSided),
            count(Support::OutOfRange)
        );
    }
    let idx: Vec<usize> = (0..pts.len())
        .filter(|&i| pts[i].3 != 7 && pts[i].3 != 18)
        .collect();
    let cm: Vec<(usize, bool)> = idx.iter().copied().zip(mask.iter().copied()).collect();
    if diag {
        diagnose(&stations, &a, &f, &pts, &cm, spacing_m, b);
    }
    if held_out {
        holdout(&pts, &cm);
    }
    let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
    let max = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let true_kept = cloud
        .iter()
        .zip(
            &pts.iter()
                .filter(|p| p.3 != 7 && p.3 != 18)
                .collect::<Vec<_>>(),
        )
        .zip(&mask)
        .filter(|((_, p), m)| p.3 == 2 && **m)
        .count();
    println!(
        "{path}: {} points ({} class 2), filter {:?} {:.3} s: {} ground ({} of them class 2); {} stations fitted both ways of {}: RMS {rms:.3} m, max {max:.3} m, mean {mean:+.3} m",
        cloud.len(),
        truth.len(),
        filter,
        filter_s,
        found.len(),
        true_kept,
        d.len(),
        stations.len()
    );
    Ok(())
}

/// Where the filter's drape departs from class 2's: RMS and mean by the
/// class-2 slope, the canopy share and class 2's density around each
/// station, and the heights of the points the two disagree on.
fn diagnose(
    stations: &[(f64, f64, f64)],
    a: &[Station],
    f: &[Station],
    pts: &[(f64, f64, f64, u8)],
    cloud_mask: &[(usize, bool)],
    spacing_m: f64,
    bounds: [f64; 4],
) {
    // Stations of one row share y: the first row's length is the grid's width.
    let nx = stations
        .iter()
        .take_while(|s| s.2 == stations[0].2)
        .count()
        .max(1);
    let cell = |x: f64, y: f64| -> Option<usize> {
        let i = ((x - bounds[0]) / spacing_m).floor();
        let j = ((y - bounds[1]) / spacing_m).floor();
        let k = j as i64 * nx as i64 + i as i64;
        (i >= 0.0 && j >= 0.0 && (i as usize) < nx && (k as usize) < stations.len())
            .then_some(k as usize)
    };
    // Per station: all points, those 2 m above class 2's drape, class-2 points.
    let n = stations.len();
    let (mut all, mut high, mut c2) = (vec![0usize; n], vec![0usize; n], vec![0usize; n]);
    let mut kept_extra = vec![0usize; 8];
    let mut lost = vec![0usize; 8];
    let edges = [-0.3, -0.1, 0.1, 0.3, 0.5, 1.0, 2.0];
    let bin = |h: f64| edges.iter().take_while(|&&e| h > e).count();
    for &(i, m) in cloud_mask {
        let p = pts[i];
        let Some(k) = cell(p.0, p.1) else { continue };
        if a[k].support != Support::Fit {
            continue;
        }
        let h = p.2 - a[k].z_m;
        all[k] += 1;
        if h > 2.0 {
            high[k] += 1;
        }
        if p.3 == 2 {
            c2[k] += 1;
            if !m {
                lost[bin(h)] += 1;
            }
        } else if m {
            kept_extra[bin(h)] += 1;
        }
    }
    println!("height above class 2's drape (m) bins {edges:?}");
    println!("  kept, not class 2: {kept_extra:?}");
    println!("  class 2, not kept: {lost:?}");
    // Slope of class 2's drape by central differences on the station grid.
    let slope = |k: usize| {
        let z = |k: usize| (a[k].support == Support::Fit).then_some(a[k].z_m);
        let dx = (!k.is_multiple_of(nx) && k % nx + 1 < nx)
            .then(|| Some((z(k + 1)? - z(k - 1)?) / (2.0 * spacing_m)))
            .flatten();
        let dy = (k >= nx && k + nx < n)
            .then(|| Some((z(k + nx)? - z(k - nx)?) / (2.0 * spacing_m)))
            .flatten();
        Some(dx?.hypot(dy?))
    };
    let both: Vec<usize> = (0..n)
        .filter(|&k| a[k].support == Support::Fit && f[k].support == Support::Fit)
        .collect();
    let table = |name: &str, value: &dyn Fn(usize) -> Option<f64>, cuts: &[f64]| {
        println!("by {name}:");
        for b in 0..=cuts.len() {
            let lo = if b == 0 {
                f64::NEG_INFINITY
            } else {
                cuts[b - 1]
            };
            let hi = cuts.get(b).copied().unwrap_or(f64::INFINITY);
            let d: Vec<f64> = both
                .iter()
                .filter(|&&k| value(k).is_some_and(|v| v >= lo && v < hi))
                .map(|&k| f[k].z_m - a[k].z_m)
                .collect();
            if d.is_empty() {
                continue;
            }
            let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            let big = d.iter().filter(|v| v.abs() > 0.3).count();
            println!(
                "  [{lo}, {hi}): {} stations, RMS {rms:.3} m, mean {mean:+.3} m, |d| > 0.3 m: {big}",
                d.len()
            );
        }
    };
    table("class-2 slope", &slope, &[0.1, 0.2, 0.4, 0.7, 1.0]);
    table(
        "canopy share (points > 2 m above class 2)",
        &|k| (all[k] > 0).then(|| high[k] as f64 / all[k] as f64),
        &[0.05, 0.2, 0.4, 0.6, 0.8],
    );
    table(
        "class-2 points per m2 in the station's cell",
        &|k| Some(c2[k] as f64 / (spacing_m * spacing_m)),
        &[0.1, 0.25, 0.5, 1.0, 2.0],
    );
}

/// The held-out check: a seeded fifth of class 2 set aside, and each of its
/// points predicted by the drape on the other four fifths and by the drape
/// on the filter's ground without the held-out points (so neither has seen
/// it): how well class 2 predicts its own ground, against the filter.
fn holdout(pts: &[(f64, f64, f64, u8)], cloud_mask: &[(usize, bool)]) {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(19);
    let held: Vec<bool> = pts
        .iter()
        .map(|p| p.3 == 2 && rng.random::<f64>() < 0.2)
        .collect();
    let xyz = |i: usize| (pts[i].0, pts[i].1, pts[i].2);
    let rest: Vec<(f64, f64, f64)> = (0..pts.len())
        .filter(|&i| pts[i].3 == 2 && !held[i])
        .map(xyz)
        .collect();
    let filtered: Vec<(f64, f64, f64)> = cloud_mask
        .iter()
        .filter(|&&(i, m)| m && !held[i])
        .map(|&(i, _)| xyz(i))
        .collect();
    let targets: Vec<usize> = (0..pts.len()).filter(|&i| held[i]).collect();
    let step = (targets.len() / 5000).max(1);
    let targets: Vec<usize> = targets.into_iter().step_by(step).collect();
    let stations: Vec<(f64, f64, f64)> = targets
        .iter()
        .enumerate()
        .map(|(k, &i)| (k as f64, pts[i].0, pts[i].1))
        .collect();
    let set = DrapeSettings::default();
    let a = drape(&stations, &rest, set);
    let f = drape(&stations, &filtered, set);
    let both: Vec<usize> = (0..targets.len())
        .filter(|&k| a[k].support == Support::Fit && f[k].support == Support::Fit)
        .collect();
    let stats = |st: &[Station]| {
        let d: Vec<f64> = both
            .iter()
            .map(|&k| st[k].z_m - pts[targets[k]].2)
            .collect();
        let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
        (rms, d.iter().sum::<f64>() / d.len() as f64)
    };
    let (ra, ma) = stats(&a);
    let (rf, mf) = stats(&f);
    println!(
        "held-out class 2: {} points predicted both ways: by the other class 2 RMS {ra:.3} m (mean {ma:+.3} m), by the filter RMS {rf:.3} m (mean {mf:+.3} m)",
        both.len()
    );
}
