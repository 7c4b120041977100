//! The relocated road against the synthetic truth: axis planar RMSE and
//! worst error, median width error, over the stations 20 m clear of the
//! ends (all stations, and the seen ones).
//!
//! `cargo run --release --example road_figures -- out/road.csv data/survey/truth_road.csv`
//! (docs/VALIDATION.md "Relocating the road").

use std::error::Error;

fn read(path: &str) -> Result<Vec<Vec<String>>, Box<dyn Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    Ok(text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect())
}

fn num(row: &[String], i: usize) -> f64 {
    row.get(i).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN)
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [road, truth] = args.as_slice() else {
        return Err("usage: road_figures ROAD_CSV TRUTH_ROAD_CSV".into());
    };
    // truth_road.csv: s_m,x,y,width_m,... every 0.5 m.
    let truth: Vec<(f64, f64, f64, f64)> = read(truth)?
        .iter()
        .map(|r| (num(r, 0), num(r, 1), num(r, 2), num(r, 3)))
        .collect();
    let end = truth.last().map_or(0.0, |t| t.0);
    let (mut all, mut seen, mut width) = (Vec::new(), Vec::new(), Vec::new());
    for r in read(road)? {
        let (x, y, w, is_seen) = (
            num(&r, 1),
            num(&r, 2),
            num(&r, 4),
            r.get(10).is_some_and(|v| v == "1"),
        );
        let (i, _, dist) = evroute::geom::nearest_on_polyline((x, y), 0..truth.len() - 1, |i| {
            (truth[i].1, truth[i].2)
        })
        .ok_or("empty truth")?;
        if truth[i].0 < 20.0 || truth[i].0 > end - 20.0 {
            continue;
        }
        all.push(dist);
        if is_seen {
            seen.push(dist);
            width.push((w - truth[i].3).abs());
        }
    }
    let rmse = |v: &[f64]| (v.iter().map(|e| e * e).sum::<f64>() / v.len().max(1) as f64).sqrt();
    let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    println!(
        "stations {}: axis RMSE {:.3} m (worst {:.2} m); seen {} ({:.1} %): RMSE {:.3} m (worst {:.2} m); width median error {:.3} m",
        all.len(),
        rmse(&all),
        max(&all),
        seen.len(),
        100.0 * seen.len() as f64 / all.len().max(1) as f64,
        rmse(&seen),
        max(&seen),
        if width.is_empty() {
            f64::NAN
        } else {
            evroute::stats::median(width)
        }
    );
    Ok(())
}
