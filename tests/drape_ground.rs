//! The drape never invents ground, its z_std is the plane's prediction
//! error, and SMRF finds the ground of unclassified clouds: on synthetic
//! terrain (seeded) and on the real Norway strip (tests/data/real-las).

mod common;

use evroute::survey::drape::{DrapeSettings, Station, Support, drape};
use evroute::survey::ground::{SmrfSettings, lowest_in_cell, smrf};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

type P = (f64, f64, f64);
/// A point with its class.
type Classed = (f64, f64, f64, u8);

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    (-2.0 * rng.random::<f64>().max(1e-300).ln()).sqrt()
        * (std::f64::consts::TAU * rng.random::<f64>()).cos()
}

/// Points uniform over [x0, x1] × [y0, y1] at `density` per m², z = f + noise.
fn scatter(
    rng: &mut ChaCha8Rng,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
    density: f64,
    f: impl Fn(f64, f64) -> f64,
    sigma: f64,
) -> Vec<P> {
    let n = ((x1 - x0) * (y1 - y0) * density) as usize;
    (0..n)
        .map(|_| {
            let x = x0 + (x1 - x0) * rng.random::<f64>();
            let y = y0 + (y1 - y0) * rng.random::<f64>();
            (x, y, f(x, y) + sigma * gauss(rng))
        })
        .collect()
}

/// Stations every `step` m along y = 0 from x0 to x1.
fn line(x0: f64, x1: f64, step: f64) -> Vec<P> {
    let n = ((x1 - x0) / step) as usize;
    (0..=n)
        .map(|k| (k as f64 * step, x0 + k as f64 * step, 0.0))
        .collect()
}

/// The invariant: no unflagged station outside the elevation range of the
/// ground within its search radius (brute force over all points).
fn assert_within_range(st: &[Station], ground: &[P], what: &str) {
    for s in st.iter().filter(|s| !s.filled) {
        let r2 = s.radius_m * s.radius_m;
        let (lo, hi) = ground
            .iter()
            .filter(|g| (g.0 - s.x).powi(2) + (g.1 - s.y).powi(2) <= r2)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), g| {
                (lo.min(g.2), hi.max(g.2))
            });
        assert!(
            (lo..=hi).contains(&s.z_m),
            "{what}: station at s = {} has z {} outside its points' {lo}..{hi}",
            s.s_m,
            s.z_m
        );
    }
}

/// Filled stations lie between the supported stations around them (never
/// extrapolated) and carry a reason.
fn assert_fills_interpolate(st: &[Station], what: &str) {
    let fits: Vec<usize> = (0..st.len()).filter(|&i| !st[i].filled).collect();
    for (i, s) in st.iter().enumerate().filter(|(_, s)| s.filled) {
        assert_ne!(s.support, Support::Fit, "{what}");
        let k = fits.partition_point(|&f| f < i);
        let around: Vec<f64> = [k.checked_sub(1), Some(k)]
            .into_iter()
            .flatten()
            .filter_map(|k| fits.get(k))
            .map(|&f| st[f].z_m)
            .collect();
        let lo = around.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = around.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(
            s.z_m >= lo - 1e-9 && s.z_m <= hi + 1e-9,
            "{what}: filled station at s = {} has z {} outside its neighbours' {lo}..{hi}",
            s.s_m,
            s.z_m
        );
    }
}

#[test]
fn relief_and_a_cliff_beside_the_road_stay_within_range() {
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    let relief = |x: f64, y: f64| 100.0 + 8.0 * (x / 15.0).sin() + 5.0 * (y / 11.0).cos();
    let g = scatter(&mut rng, (-20.0, 420.0, -30.0, 30.0), 0.5, relief, 0.1);
    let st = drape(&line(0.0, 400.0, 2.0), &g, DrapeSettings::default());
    assert_within_range(&st, &g, "relief");
    assert_fills_interpolate(&st, "relief");
    assert!(st.iter().filter(|s| !s.filled).count() > 180);
    // A 12 m cliff 4 m beside the road.
    let cliff = |_x: f64, y: f64| if y > 4.0 { 112.0 } else { 100.0 };
    let g = scatter(&mut rng, (-20.0, 420.0, -30.0, 30.0), 0.5, cliff, 0.1);
    let st = drape(&line(0.0, 400.0, 2.0), &g, DrapeSettings::default());
    assert_within_range(&st, &g, "cliff");
    assert_fills_interpolate(&st, "cliff");
}

/// The lake side: ground on one side only, rising away from the
/// road. The plane's intercept would lie metres below every point; the
/// stations are flagged instead, and filled from the supported ones.
#[test]
fn a_one_sided_neighbourhood_and_an_empty_area_are_filled_and_flagged() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let f = |x: f64, y: f64| 800.0 + 0.02 * x + 0.5 * y.max(0.0);
    let mut g = Vec::new();
    // Both sides of the road outside 100–200 m; beyond it only y > 2.5.
    g.extend(scatter(&mut rng, (-20.0, 100.0, -15.0, 15.0), 1.0, f, 0.05));
    g.extend(scatter(&mut rng, (200.0, 420.0, -15.0, 15.0), 1.0, f, 0.05));
    g.extend(scatter(&mut rng, (100.0, 200.0, 2.5, 15.0), 1.0, f, 0.05));
    // An empty area 300–340 m (a lake): no points at all within 15 m.
    g.retain(|p| !(p.0 > 285.0 && p.0 < 355.0));
    let stations = line(0.0, 400.0, 2.0);
    let st = drape(&stations, &g, DrapeSettings::default());
    assert_within_range(&st, &g, "one-sided");
    assert_fills_interpolate(&st, "one-sided");
    let at = |x: f64| st.iter().find(|s| (s.x - x).abs() < 1e-9).unwrap();
    for x in [120.0, 150.0, 180.0] {
        assert!(at(x).filled, "{x}: {:?}", at(x));
        assert!(
            matches!(at(x).support, Support::OneSided | Support::OutOfRange),
            "{:?}",
            at(x)
        );
    }
    for x in [310.0, 320.0, 330.0] {
        assert!(at(x).filled);
        assert_eq!(at(x).support, Support::Empty);
    }
    for x in [50.0, 250.0, 380.0] {
        assert_eq!(at(x).support, Support::Fit);
    }
    // Without the checks (any gap trusted) the one-sided plane does invent
    // ground: the same stations' intercepts fall below all their points.
    let loose = DrapeSettings {
        max_gap_deg: 360.0,
        ..DrapeSettings::default()
    };
    let raw = drape(&stations, &g, loose);
    let s150 = raw.iter().find(|s| (s.x - 150.0).abs() < 1e-9).unwrap();
    assert!(s150.support == Support::OutOfRange || s150.z_m < f(150.0, 2.5));
}

/// z_std is the textbook prediction error of a least-squares plane at the
/// station: σ √(1/n + d̄ᵀS⁻¹d̄) (d̄ the points' mean offset from the station,
/// S their centred scatter), here with σ known. Over 300 independent
/// stations the ratio of z_std to it averages 1 (each ratio is s/σ, whose
/// sd is ≈ 1/√(2(n−3)) = 0.13), and the standardized errors have an RMS of
/// ≈ 1 (a t with n − 3 degrees of freedom: 1.04).
#[test]
fn z_std_is_the_planes_prediction_error_with_its_leverage() {
    let sigma = 0.15;
    let truth = |x: f64, y: f64| 50.0 + 0.1 * x - 0.2 * y;
    // Any bearing gap trusted: the second case puts the station near the
    // edge of its points, where the leverage is large.
    let set = DrapeSettings {
        max_gap_deg: 360.0,
        ..DrapeSettings::default()
    };
    for (centre, radius, min_leverage) in [(0.4, 2.5, 1.0), (1.2, 1.7, 1.5)] {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut ratio, mut z2, mut lev, mut count) = (0.0, 0.0, 0.0, 0.0);
        for k in 0..300 {
            let sx = k as f64 * 100.0;
            // 30 points in a disc offset `centre` m east of the station.
            let pts: Vec<P> = (0..30)
                .map(|_| {
                    let (r, a) = (
                        radius * rng.random::<f64>().sqrt(),
                        std::f64::consts::TAU * rng.random::<f64>(),
                    );
                    let (x, y) = (sx + centre + r * a.cos(), r * a.sin());
                    (x, y, truth(x, y) + sigma * gauss(&mut rng))
                })
                .collect();
            let st = drape(&[(0.0, sx, 0.0)], &pts, set);
            let s = st[0];
            if s.filled || s.n_points != 30 {
                continue; // a one-sided draw or a rejected point: other leverage
            }
            let h = leverage(&pts, sx, 0.0);
            ratio += s.z_std_m / (sigma * h.sqrt());
            z2 += ((s.z_m - truth(sx, 0.0)) / s.z_std_m).powi(2);
            lev += h * 30.0;
            count += 1.0;
        }
        assert!(count > 200.0, "{count} stations fitted");
        let (ratio, rms, lev) = (ratio / count, (z2 / count).sqrt(), lev / count);
        assert!((ratio - 1.0).abs() < 0.04, "mean z_std / textbook {ratio}");
        assert!(
            (0.9..1.2).contains(&rms),
            "RMS of standardized errors {rms}"
        );
        assert!(lev >= min_leverage, "n × leverage {lev}");
    }
}

/// x₀ᵀ(AᵀA)⁻¹x₀ at the station (x, y) by the centred form 1/n + d̄ᵀS⁻¹d̄.
fn leverage(p: &[P], x: f64, y: f64) -> f64 {
    let n = p.len() as f64;
    let mx = p.iter().map(|q| q.0 - x).sum::<f64>() / n;
    let my = p.iter().map(|q| q.1 - y).sum::<f64>() / n;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for q in p {
        let (dx, dy) = (q.0 - x - mx, q.1 - y - my);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    let det = sxx * syy - sxy * sxy;
    1.0 / n + (syy * mx * mx - 2.0 * sxy * mx * my + sxx * my * my) / det
}

fn ground_of(pts: &[Classed], keep: impl Fn(usize) -> bool) -> Vec<P> {
    (0..pts.len())
        .filter(|&i| keep(i))
        .map(|i| (pts[i].0, pts[i].1, pts[i].2))
        .collect()
}

#[test]
fn norway_strip_drape_stays_within_its_ground() {
    let (pts, b) = common::norway_strip();
    let ground = ground_of(&pts, |i| pts[i].3 == 2);
    let st = drape(
        &common::grid_stations(b, 2.0),
        &ground,
        DrapeSettings::default(),
    );
    assert!(st.iter().filter(|s| !s.filled).count() > 100);
    assert_within_range(&st, &ground, "Norway class 2");
}

/// SMRF on the Norway strip with its classes stripped (noise 7 dropped, as
/// ingest does): the drape on its ground against the drape on class 2 at the
/// stations both fit (measured RMS 0.117 m, max 0.53 m over 142 stations; the
/// lowest-in-cell filter 0.61 m RMS).
#[test]
fn smrf_on_the_norway_strip_matches_its_class_2_drape() {
    let (pts, b) = common::norway_strip();
    let truth = ground_of(&pts, |i| pts[i].3 == 2);
    let cloud = ground_of(&pts, |i| pts[i].3 != 7 && pts[i].3 != 18);
    let stations = common::grid_stations(b, 2.0);
    let set = DrapeSettings::default();
    let reference = drape(&stations, &truth, set);
    let rms_of = |mask: Vec<bool>| {
        let found: Vec<P> = cloud
            .iter()
            .zip(&mask)
            .filter(|(_, m)| **m)
            .map(|(p, _)| *p)
            .collect();
        let st = drape(&stations, &found, set);
        let d: Vec<f64> = reference
            .iter()
            .zip(&st)
            .filter(|(a, f)| !a.filled && !f.filled)
            .map(|(a, f)| f.z_m - a.z_m)
            .collect();
        let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
        (rms, d.len())
    };
    let (smrf_rms, n) = rms_of(smrf(&cloud, &SmrfSettings::default()));
    let (lowest_rms, _) = rms_of(lowest_in_cell(&cloud, 2.0, 1.0));
    assert!(n >= 100, "{n} stations compared");
    assert!(smrf_rms < 0.15, "SMRF RMS {smrf_rms} m");
    assert!(
        smrf_rms < lowest_rms,
        "SMRF {smrf_rms} vs lowest {lowest_rms}"
    );
}

/// Synthetic terrain with known ground (seeded): slopes, a 4 m cliff 8 m
/// beside the road, 15 m × 14 m buildings with no ground under them (inside
/// the data: one cut by its edge can survive, docs/SURVEY.md), 20 % vegetation
/// 2–15 m high, and low outliers 8 m under the ground (deeper than the cliff:
/// one on its top 4 m under would be the foot's level, ground by any rule);
/// 600 m long, so the
/// filter's blocks meet inside it.
#[test]
fn smrf_finds_synthetic_ground_under_buildings_trees_and_outliers() {
    let mut rng = ChaCha8Rng::seed_from_u64(2013);
    let truth = |x: f64, y: f64| {
        100.0 + 0.08 * x + 3.0 * (y / 20.0).sin() + if y > 8.0 { 4.0 } else { 0.0 }
    };
    let building = |x: f64, y: f64| {
        let bx = x.rem_euclid(80.0);
        (30.0..45.0).contains(&bx) && (-26.0..-12.0).contains(&y)
    };
    let mut pts = Vec::new();
    let mut kind = Vec::new(); // 0 ground, 1 roof, 2 vegetation, 3 low outlier
    for p in scatter(&mut rng, (0.0, 600.0, -30.0, 30.0), 2.0, truth, 0.05) {
        let (x, y) = (p.0, p.1);
        let (z, k) = if building(x, y) {
            (truth(x, y) + 8.0, 1)
        } else if rng.random::<f64>() < 0.2 {
            (truth(x, y) + 2.0 + 13.0 * rng.random::<f64>(), 2)
        } else if rng.random::<f64>() < 0.002 {
            (truth(x, y) - 8.0, 3)
        } else {
            (p.2, 0)
        };
        pts.push((x, y, z));
        kind.push(k);
    }
    let mask = smrf(&pts, &SmrfSettings::default());
    let wrong = |k: u8| (0..pts.len()).filter(|&i| kind[i] == k && mask[i]).count();
    assert_eq!(wrong(1), 0, "roof points taken as ground");
    assert_eq!(wrong(3), 0, "low outliers taken as ground");
    assert!(
        wrong(2) * 200 < kind.iter().filter(|k| **k == 2).count(),
        "vegetation kept"
    );
    let ground: Vec<P> = pts
        .iter()
        .zip(&mask)
        .filter(|(_, m)| **m)
        .map(|(p, _)| *p)
        .collect();
    let st = drape(&line(5.0, 595.0, 2.0), &ground, DrapeSettings::default());
    assert_within_range(&st, &ground, "SMRF ground");
    let err: Vec<f64> = st.iter().map(|s| s.z_m - truth(s.x, s.y)).collect();
    let rms = (err.iter().map(|e| e * e).sum::<f64>() / err.len() as f64).sqrt();
    let max = err.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    assert!(st.iter().all(|s| !s.filled));
    assert!(rms < 0.1 && max < 0.4, "RMS {rms} m, max {max} m");
}

/// Each new key's bad value is refused naming the key.
#[test]
fn drape_and_ground_filter_keys_are_checked_by_name() {
    for (key, bad) in [
        ("survey.drape_max_gap_deg", "0"),
        ("survey.drape_max_gap_deg", "400"),
        ("survey.ground_filter_slope", "-1"),
        ("survey.ground_filter_window_m", "0"),
        ("survey.ground_filter_threshold_m", "nan"),
        ("survey.ground_filter_scaling", "-0.5"),
        ("survey.ground_filter_low_outlier_m", "0"),
        ("survey.ground_filter_window_m", "1e9"),
        ("survey.ground_filter", "\"csf\""),
    ] {
        common::assert_key_refused(key, bad);
    }
}
