//! The ground filters of unclassified clouds: `smrf_envelope` (SMRF
//! narrowed to the lower envelope of its ground) against the known surface
//! of seeded synthetic terrain with understory, and against the real Norway
//! strip's class 2 (tests/data/real-las); degenerate inputs never panic.

mod common;

use evroute::config::GroundFilter;
use evroute::survey::drape::{DrapeSettings, drape};
use evroute::survey::ground::{SmrfSettings, ground_mask, smrf, smrf_envelope};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

type P = (f64, f64, f64);

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    (-2.0 * rng.random::<f64>().max(1e-300).ln()).sqrt()
        * (std::f64::consts::TAU * rng.random::<f64>()).cos()
}

fn truth(x: f64, y: f64) -> f64 {
    100.0 + 0.08 * x + 3.0 * (y / 20.0).sin() + if y > 8.0 { 4.0 } else { 0.0 }
}

/// What a synthetic point is.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Kind {
    Ground,
    Roof,
    Tree,
    Understory,
    LowOutlier,
}

/// 600 m × 60 m at 2 points/m² (σ = 5 cm): slopes of 8 % and of the sine,
/// a 4 m cliff 8 m beside the road (y = 0), 15 m × 14 m buildings 8 m high
/// with no ground under them, 20 % trees 2–15 m high, 25 % understory
/// 0.25–1 m above the ground (what SMRF's 0.5 m threshold keeps) and low
/// outliers 8 m under the ground.
fn scene(seed: u64) -> (Vec<P>, Vec<Kind>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let building =
        |x: f64, y: f64| (30.0..45.0).contains(&x.rem_euclid(80.0)) && (-26.0..-12.0).contains(&y);
    let (mut pts, mut kind) = (Vec::new(), Vec::new());
    for _ in 0..(600 * 60 * 2) {
        let x = 600.0 * rng.random::<f64>();
        let y = -30.0 + 60.0 * rng.random::<f64>();
        let g = truth(x, y);
        let u = rng.random::<f64>();
        let (z, k) = if building(x, y) {
            (g + 8.0, Kind::Roof)
        } else if u < 0.2 {
            (g + 2.0 + 13.0 * rng.random::<f64>(), Kind::Tree)
        } else if u < 0.45 {
            (g + 0.25 + 0.75 * rng.random::<f64>(), Kind::Understory)
        } else if u < 0.452 {
            (g - 8.0, Kind::LowOutlier)
        } else {
            (g + 0.05 * gauss(&mut rng), Kind::Ground)
        };
        pts.push((x, y, z));
        kind.push(k);
    }
    (pts, kind)
}

/// RMS and max |error| of the drape on the mask's points along the road
/// (y = 0, every 2 m) against the known surface; the drape must fit them all.
fn drape_error(pts: &[P], mask: &[bool]) -> (f64, f64) {
    let ground: Vec<P> = pts
        .iter()
        .zip(mask)
        .filter(|(_, m)| **m)
        .map(|(p, _)| *p)
        .collect();
    let stations: Vec<P> = (0..=295)
        .map(|k| (2.0 * k as f64, 5.0 + 2.0 * k as f64, 0.0))
        .collect();
    let st = drape(&stations, &ground, DrapeSettings::default());
    assert!(st.iter().all(|s| !s.filled));
    let err: Vec<f64> = st.iter().map(|s| s.z_m - truth(s.x, s.y)).collect();
    let rms = (err.iter().map(|e| e * e).sum::<f64>() / err.len() as f64).sqrt();
    (rms, err.iter().fold(0.0f64, |m, e| m.max(e.abs())))
}

/// The envelope keeps the ground and drops the understory SMRF keeps; no
/// roof or low outlier; its drape within 3 cm RMS (max 0.15 m) of the truth
/// and closer than SMRF's.
#[test]
fn smrf_envelope_drops_understory_and_keeps_the_ground() {
    let (pts, kind) = scene(1998);
    let s = SmrfSettings::default();
    let env = smrf_envelope(&pts, &s);
    let plain = smrf(&pts, &s);
    let count = |m: &[bool], k: Kind| (0..pts.len()).filter(|&i| kind[i] == k && m[i]).count();
    let total = |k: Kind| kind.iter().filter(|&&c| c == k).count();
    assert_eq!(count(&env, Kind::Roof), 0, "roof points taken as ground");
    assert_eq!(count(&env, Kind::LowOutlier), 0, "low outliers taken");
    assert!(
        count(&env, Kind::Tree) * 500 < total(Kind::Tree),
        "trees kept"
    );
    let under = count(&env, Kind::Understory) as f64 / total(Kind::Understory) as f64;
    let under_smrf = count(&plain, Kind::Understory) as f64 / total(Kind::Understory) as f64;
    assert!(
        under < 0.05,
        "understory kept: {under:.3} (SMRF {under_smrf:.3})"
    );
    let ground = count(&env, Kind::Ground) as f64 / total(Kind::Ground) as f64;
    assert!(ground > 0.9, "ground kept: {ground:.3}");
    let (rms, max) = drape_error(&pts, &env);
    let (rms_smrf, _) = drape_error(&pts, &plain);
    eprintln!(
        "envelope: RMS {rms:.4} m, max {max:.4} m, understory kept {under:.4}, ground kept {ground:.4}; SMRF: RMS {rms_smrf:.4} m, understory kept {under_smrf:.4}"
    );
    // Measured 0.0095 m RMS, max 0.047 m (SMRF 0.081 m, 47 % of the understory kept).
    assert!(
        rms < 0.03 && max < 0.15,
        "envelope RMS {rms} m, max {max} m"
    );
    assert!(rms < rms_smrf, "envelope {rms} m vs SMRF {rms_smrf} m");
}

/// On the real Norway strip, classes stripped (noise 7 dropped, as ingest
/// does): the drape on the envelope's ground against the drape on class 2
/// at the stations both fit (measured 0.125 m RMS over 140 stations).
#[test]
fn smrf_envelope_on_the_norway_strip_matches_its_class_2_drape() {
    let (pts, b) = common::norway_strip();
    let stations = common::grid_stations(b, 2.0);
    let xyz = |p: &(f64, f64, f64, u8)| (p.0, p.1, p.2);
    let class2: Vec<P> = pts.iter().filter(|p| p.3 == 2).map(xyz).collect();
    let cloud: Vec<P> = pts
        .iter()
        .filter(|p| p.3 != 7 && p.3 != 18)
        .map(xyz)
        .collect();
    let mask = smrf_envelope(&cloud, &SmrfSettings::default());
    let found: Vec<P> = cloud
        .iter()
        .zip(&mask)
        .filter(|(_, m)| **m)
        .map(|(p, _)| *p)
        .collect();
    let set = DrapeSettings::default();
    let (a, f) = (
        drape(&stations, &class2, set),
        drape(&stations, &found, set),
    );
    let d: Vec<f64> = a
        .iter()
        .zip(&f)
        .filter(|(a, f)| !a.filled && !f.filled)
        .map(|(a, f)| f.z_m - a.z_m)
        .collect();
    let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
    eprintln!("Norway: envelope RMS {rms:.4} m over {} stations", d.len());
    assert!(d.len() >= 100, "{} stations compared", d.len());
    assert!(rms < 0.15, "envelope RMS {rms} m over {} stations", d.len());
}

/// Empty, one point, all at one z, NaN and infinite coordinates: every
/// filter answers a mask of the input's length, non-finite points never
/// ground, and nothing panics.
#[test]
fn degenerate_clouds_do_not_panic() {
    let s = SmrfSettings::default();
    let flat: Vec<P> = (0..400)
        .map(|k| ((k % 20) as f64, (k / 20) as f64, 7.0))
        .collect();
    let stacked = vec![(3.0, 4.0, 5.0); 50];
    let mut broken = flat.clone();
    broken[3] = (f64::NAN, 1.0, 7.0);
    broken[5] = (2.0, f64::INFINITY, 7.0);
    broken[8] = (2.0, 3.0, f64::NAN);
    let all_nan = vec![(f64::NAN, f64::NAN, f64::NAN); 5];
    for filter in [
        GroundFilter::Smrf,
        GroundFilter::SmrfEnvelope,
        GroundFilter::Lowest,
    ] {
        assert!(ground_mask(&[], filter, &s, 1.0).is_empty());
        assert_eq!(ground_mask(&[(1.0, 2.0, 3.0)], filter, &s, 1.0).len(), 1);
        let m = ground_mask(&flat, filter, &s, 1.0);
        assert!(
            m.iter().all(|&g| g),
            "{filter:?}: a flat cloud is all ground"
        );
        assert_eq!(ground_mask(&stacked, filter, &s, 1.0).len(), 50);
        assert_eq!(ground_mask(&all_nan, filter, &s, 1.0).len(), 5);
        let m = ground_mask(&broken, filter, &s, 1.0);
        if filter != GroundFilter::Lowest {
            assert!(
                !m[3] && !m[5] && !m[8],
                "{filter:?}: a non-finite point is ground"
            );
            assert!(m.iter().filter(|&&g| g).count() >= 390, "{filter:?}");
        }
    }
}

/// The envelope's keys are refused by name when out of range.
#[test]
fn envelope_keys_are_checked_by_name() {
    use evroute::config::Config;
    for (key, bad) in [
        ("survey.ground_filter_band_m", "0"),
        ("survey.ground_filter_band_m", "nan"),
        ("survey.ground_filter_envelope_iterations", "0"),
        ("survey.ground_filter_envelope_iterations", "500"),
    ] {
        common::assert_key_refused(key, bad);
    }
    let c = Config::from_toml_str(
        "",
        "p.toml".as_ref(),
        &["survey.ground_filter=\"smrf_envelope\"".to_string()],
    )
    .unwrap();
    assert_eq!(c.survey.ground_filter, GroundFilter::SmrfEnvelope);
}
