//! The ground filter against a file's own ground class: strips the classes,
//! filters, drapes a grid of stations both ways and prints the RMS and max
//! difference of z (docs/SURVEY.md's figures).
//!
//! `cargo run --profile fast --example ground_filter_check -- FILE [smrf|lowest] [key=value…]`
//! with keys cell, slope, window, threshold, scaling, outlier, spacing (m).

use evroute::survey::drape::{DrapeSettings, Support, drape};
use evroute::survey::ground::{GroundFilter, SmrfSettings, ground_mask};
use evroute::survey::las::Tile;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .ok_or_else(|| anyhow::anyhow!("give a LAS/LAZ file"))?;
    let filter = match args.get(1).map(String::as_str) {
        Some("lowest") => GroundFilter::Lowest,
        _ => GroundFilter::Smrf,
    };
    let mut s = SmrfSettings::default();
    let mut spacing_m = 4.0;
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
            "spacing" => spacing_m = v,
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
