//! The road relocated in seeded synthetic clouds (0.5 pts/m², 0.2 m z noise,
//! the cross-section model of `road::cross_section`): straights, arcs, a
//! hairpin, centerlines off by metres, a second road, no intensity, canopy,
//! a gap, a narrow road. Every tolerance is stated where it is asserted.
//! `cargo test --profile fast --test road_relocate -- --nocapture figures`
//! prints the figures of docs/VALIDATION.md.

use evroute::road::cross_section::{AxisSample, CloudSpec, SynthRoad, axis_from_pieces, generate};
use evroute::road::{Relocation, RoadPoint, Settings, relocate};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const STEP_M: f64 = 0.5;
/// Stations this close to either end are not scored: the cloud stops there.
const END_M: f64 = 20.0;

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * rng.random::<f64>()).cos()
}

fn axis(pieces: &[(f64, f64)]) -> Vec<AxisSample> {
    axis_from_pieces((1000.0, 2000.0, 300.0, 0.3), pieces, 0.04, STEP_M)
}

/// 2 km of straights and arcs of R = 150, 80 and 300 m, both ways.
fn mixed() -> Vec<AxisSample> {
    axis(&[
        (300.0, 0.0),
        (200.0, 1.0 / 150.0),
        (150.0, 0.0),
        (150.0, -1.0 / 80.0),
        (200.0, 0.0),
        (300.0, 1.0 / 300.0),
        (200.0, 0.0),
        (250.0, -1.0 / 200.0),
        (250.0, 0.0),
    ])
}

fn point_at(ax: &[AxisSample], s: f64) -> AxisSample {
    ax[((s / STEP_M).round() as usize).min(ax.len() - 1)]
}

fn along_normal(a: AxisSample, d: f64) -> (f64, f64) {
    (a.x - d * a.heading_rad.sin(), a.y + d * a.heading_rad.cos())
}

/// Digitized: a vertex every 5–12 m with lateral σ.
fn digitized(ax: &[AxisSample], sigma_m: f64, seed: u64) -> Vec<(f64, f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let end = ax.last().unwrap().s_m;
    let mut s = 0.0;
    let mut out = Vec::new();
    while s <= end {
        out.push(along_normal(point_at(ax, s), sigma_m * gauss(&mut rng)));
        s += 5.0 + 7.0 * rng.random::<f64>();
    }
    out
}

/// GPS and OSM grades: the synthetic survey's own generators.
use evroute::synth::centerline_model::{gps, osm};

fn cloud(roads: &[SynthRoad], spec: &CloudSpec) -> Vec<RoadPoint> {
    generate(roads, spec)
}

/// Planar error of each scored station to the true axis, and its width error.
struct Scores {
    planar_m: Vec<f64>,
    width_m: Vec<f64>,
}

impl Scores {
    fn rmse(&self) -> f64 {
        (self.planar_m.iter().map(|e| e * e).sum::<f64>() / self.planar_m.len() as f64).sqrt()
    }
    fn max(&self) -> f64 {
        self.planar_m.iter().cloned().fold(0.0, f64::max)
    }
    fn width_median(&self) -> f64 {
        evroute::stats::median(self.width_m.clone())
    }
}

/// Scores the stations `keep` accepts against `road`'s truth.
fn score(rel: &Relocation, road: &SynthRoad, keep: impl Fn(f64) -> bool) -> Scores {
    let ax = road.axis;
    let end = ax.last().unwrap().s_m;
    let (mut planar_m, mut width_m) = (Vec::new(), Vec::new());
    for st in &rel.stations {
        let (i, t, dist) = evroute::geom::nearest_on_polyline((st.x, st.y), 0..ax.len() - 1, |i| {
            (ax[i].x, ax[i].y)
        })
        .unwrap();
        let s = ax[i].s_m + t * STEP_M;
        if s < END_M || s > end - END_M || !keep(s) {
            continue;
        }
        planar_m.push(dist);
        width_m.push((st.width_m - road.section_at(s, ax[i].curvature_per_m).width_m).abs());
    }
    assert!(!planar_m.is_empty(), "no station scored");
    Scores { planar_m, width_m }
}

fn road(ax: &[AxisSample]) -> SynthRoad<'_> {
    SynthRoad {
        axis: ax,
        width_m: 6.5,
        width_wave_m: 0.4,
    }
}

fn run(points: &[RoadPoint], line: &[(f64, f64)], sigma_m: f64, settings: &Settings) -> Relocation {
    relocate(points, line, sigma_m, settings).expect("relocation")
}

fn spec(seed: u64) -> CloudSpec {
    CloudSpec {
        seed,
        ..CloudSpec::default()
    }
}

#[test]
fn a_straight_and_arcs_from_a_digitized_centerline() {
    let ax = mixed();
    let r = road(&ax);
    let pts = cloud(&[road(&ax)], &spec(11));
    let rel = run(&pts, &digitized(&ax, 0.3, 12), 0.3, &Settings::default());
    let sc = score(&rel, &r, |_| true);
    // Issue 15's targets: 0.10 m RMSE and 0.3 m median width error (since
    // dim paint counts as paint, the `figures` test's roads give 0.061-0.077 m
    // and 0.037-0.048 m; 0.16-0.21 m and 0.29-0.41 m before).
    assert!(sc.rmse() <= 0.10, "axis RMSE {:.3} m", sc.rmse());
    assert!(
        sc.width_median() <= 0.3,
        "width median error {:.3} m",
        sc.width_median()
    );
    assert!(rel.seen_fraction() > 0.99, "seen {}", rel.seen_fraction());
    // The reported σ is of the size of the errors (within a factor 3).
    let sd = evroute::stats::median(rel.stations.iter().map(|s| s.lateral_sd_m).collect());
    assert!(
        sd > sc.rmse() / 3.0 && sd < 3.0 * sc.rmse(),
        "sd {sd:.3} vs RMSE {:.3}",
        sc.rmse()
    );
}

#[test]
fn a_hairpin() {
    // R = 20 m through 180°, between two straights.
    let ax = axis(&[
        (150.0, 0.0),
        (std::f64::consts::PI * 20.0, 1.0 / 20.0),
        (150.0, 0.0),
    ]);
    let r = road(&ax);
    let pts = cloud(&[road(&ax)], &spec(21));
    let rel = run(&pts, &digitized(&ax, 0.3, 22), 0.3, &Settings::default());
    let sc = score(&rel, &r, |_| true);
    // Tolerance: 0.25 m RMSE (the 5 m knots follow the hairpin's offset from
    // the smoothed centerline less closely), worst station 1 m.
    assert!(sc.rmse() <= 0.25, "hairpin RMSE {:.3} m", sc.rmse());
    assert!(sc.max() <= 1.0, "hairpin worst {:.3} m", sc.max());
}

fn shifted(line: &[(f64, f64)], ax: &[AxisSample], d_m: f64) -> Vec<(f64, f64)> {
    // Every vertex moved d_m to the left of the road's heading.
    let h = ax[0].heading_rad;
    line.iter()
        .map(|&(x, y)| (x - d_m * h.sin(), y + d_m * h.cos()))
        .collect()
}

#[test]
fn a_centerline_5_m_off() {
    let ax = axis(&[(600.0, 0.0)]);
    let r = road(&ax);
    let pts = cloud(&[road(&ax)], &spec(31));
    let line = shifted(&digitized(&ax, 0.3, 32), &ax, 5.0);
    // The vertices are told to be 5 m off (σ = 5 m): their pull is weak.
    let rel = run(&pts, &line, 5.0, &Settings::default());
    let sc = score(&rel, &r, |_| true);
    // Tolerance 0.25 m RMSE (20x better than the line): the cloud alone fixes the axis.
    assert!(sc.rmse() <= 0.25, "RMSE {:.3} m", sc.rmse());
}

#[test]
fn a_second_road_15_m_away_does_not_capture_the_axis() {
    let ax = axis(&[(600.0, 0.0)]);
    let h = ax[0].heading_rad;
    let other: Vec<AxisSample> = ax
        .iter()
        .map(|a| AxisSample {
            x: a.x - 15.0 * h.sin(),
            y: a.y + 15.0 * h.cos(),
            z_m: a.z_m - 1.0,
            ..*a
        })
        .collect();
    let pts = cloud(&[road(&ax), road(&other)], &spec(41));
    // The centerline 5 m off toward the other road, searched ±6 m (the
    // default; with ±15 m the axis does jump today: see docs/ROAD.md).
    let line = shifted(&digitized(&ax, 0.3, 42), &ax, 5.0);
    let settings = Settings::default();
    let rel = run(&pts, &line, 5.0, &settings);
    let sc = score(&rel, &road(&ax), |_| true);
    // Tolerance: no station nearer the other road (worst ≤ 1 m), RMSE 0.3 m.
    assert!(sc.max() <= 1.0, "worst {:.3} m", sc.max());
    assert!(sc.rmse() <= 0.3, "RMSE {:.3} m", sc.rmse());
}

#[test]
fn without_intensity_the_geometry_alone_finds_the_road() {
    let ax = mixed();
    let r = road(&ax);
    let pts = cloud(
        &[road(&ax)],
        &CloudSpec {
            intensity: false,
            ..spec(51)
        },
    );
    assert!(pts.iter().all(|p| p.intensity == 0));
    let rel = run(&pts, &digitized(&ax, 0.3, 52), 0.3, &Settings::default());
    assert!(!rel.intensity_available);
    let sc = score(&rel, &r, |_| true);
    // Breaklines only: today worse than the digitized line itself (0.27-0.78 m
    // RMSE over five seeds, widths 1.5 m too wide; docs/VALIDATION.md).
    // Tolerance: the axis stays on the carriageway, RMSE ≤ 1.0 m, width ≤ 2.5 m.
    assert!(sc.rmse() <= 1.0, "RMSE {:.3} m", sc.rmse());
    assert!(sc.width_median() <= 2.5, "width {:.3} m", sc.width_median());
    assert!(
        rel.stations
            .iter()
            .all(|s| s.cues.0 & evroute::road::Cues::INTENSITY == 0)
    );
}

fn hidden_stretch(spec: CloudSpec) {
    let ax = axis(&[(800.0, 0.0)]);
    let r = road(&ax);
    let pts = cloud(&[road(&ax)], &spec);
    let line = digitized(&ax, 0.3, 62);
    let rel = run(&pts, &line, 0.3, &Settings::default());
    // Stations inside 300–400 m are flagged, those 30 m clear of it are not.
    for st in &rel.stations {
        if st.s_m > 305.0 && st.s_m < 395.0 {
            assert!(!st.seen, "station {:.0} m should be flagged", st.s_m);
        }
        if (st.s_m < 270.0 || st.s_m > 430.0) && st.s_m > END_M && st.s_m < 800.0 - END_M {
            assert!(st.seen, "station {:.0} m should be seen", st.s_m);
        }
    }
    // Where the road is hidden the axis falls back to the centerline: its
    // error is the vertices' (σ 0.3 m: RMSE ≤ 0.4 m); elsewhere ≤ 0.20 m.
    let inside = score(&rel, &r, |s| s > 310.0 && s < 390.0);
    let outside = score(&rel, &r, |s| !(250.0..=450.0).contains(&s));
    assert!(inside.rmse() <= 0.4, "hidden RMSE {:.3} m", inside.rmse());
    assert!(outside.rmse() <= 0.20, "seen RMSE {:.3} m", outside.rmse());
    let ranges = rel.unseen_ranges();
    assert!(
        ranges.iter().any(|r| r.0 < 320.0 && r.1 > 380.0),
        "{ranges:?}"
    );
}

#[test]
fn under_canopy_the_centerline_is_kept_and_flagged() {
    hidden_stretch(CloudSpec {
        canopy: vec![(300.0, 400.0)],
        ..spec(61)
    });
}

#[test]
fn in_a_data_gap_the_centerline_is_kept_and_flagged() {
    hidden_stretch(CloudSpec {
        gaps: vec![(300.0, 400.0)],
        ..spec(71)
    });
}

#[test]
fn a_road_narrower_than_the_search_window() {
    let ax = axis(&[(300.0, 0.0), (200.0, 1.0 / 120.0), (300.0, 0.0)]);
    let r = SynthRoad {
        axis: &ax,
        width_m: 3.5,
        width_wave_m: 0.0,
    };
    let pts = cloud(
        &[SynthRoad {
            axis: &ax,
            width_m: 3.5,
            width_wave_m: 0.0,
        }],
        &spec(81),
    );
    let rel = run(&pts, &digitized(&ax, 0.3, 82), 0.3, &Settings::default());
    let sc = score(&rel, &r, |_| true);
    // Tolerance: 0.15 m RMSE (0.129 m since the second pass and the
    // per-bin grade, 0.12 m held before), 0.3 m median width error on a
    // 3.5 m lane.
    assert!(sc.rmse() <= 0.15, "RMSE {:.3} m", sc.rmse());
    assert!(sc.width_median() <= 0.3, "width {:.3} m", sc.width_median());
}

#[test]
fn the_same_seed_gives_the_same_road_and_bad_inputs_are_errors() {
    let ax = axis(&[(200.0, 0.0)]);
    let pts = cloud(&[road(&ax)], &spec(91));
    let line = digitized(&ax, 0.3, 92);
    let a = run(&pts, &line, 0.3, &Settings::default());
    let b = run(&pts, &line, 0.3, &Settings::default());
    assert_eq!(a, b);
    assert!(relocate(&pts, &line[..1], 0.3, &Settings::default()).is_err());
    assert!(
        relocate(
            &pts,
            &[(0.0, 0.0), (f64::NAN, 1.0)],
            0.3,
            &Settings::default()
        )
        .is_err()
    );
    assert!(relocate(&pts, &line, -1.0, &Settings::default()).is_err());
    // No points at all: every station falls back and is flagged, no panic.
    let empty = run(&[], &line, 0.3, &Settings::default());
    assert!(empty.stations.iter().all(|s| !s.seen));
    let mut cloud_only = Settings::default();
    cloud_only.road.plan_source = evroute::config::PlanSource::Cloud;
    let err = relocate(&[], &line, 0.3, &cloud_only)
        .unwrap_err()
        .to_string();
    assert!(err.contains("plan_source"), "{err}");
}

#[test]
fn road_csv_and_geojson_are_written_atomically() {
    let ax = axis(&[(200.0, 0.0)]);
    let pts = cloud(&[road(&ax)], &spec(93));
    let rel = run(&pts, &digitized(&ax, 0.3, 94), 0.3, &Settings::default());
    let dir = std::env::temp_dir().join(format!("evroute-road-{}", std::process::id()));
    let [csv, geo] = evroute::road::output::write(&rel, &dir, None).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().next(), Some(evroute::road::output::CSV_HEADER));
    assert_eq!(text.lines().count(), rel.stations.len() + 1);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&geo).unwrap()).unwrap();
    let features = json["features"].as_array().unwrap();
    assert_eq!(features.len(), 3);
    for f in features {
        assert_eq!(
            f["geometry"]["coordinates"].as_array().unwrap().len(),
            rel.stations.len()
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The figures of docs/VALIDATION.md: the 2 km mixed road, four seeds, each
/// centerline grade, with and without intensity.
#[test]
fn figures() {
    let ax = mixed();
    let r = road(&ax);
    let mut ratios = Vec::new();
    println!(
        "case                 seed  axis RMSE m  worst m  width median err m  median sd m  line RMSE m"
    );
    for seed in [1u64, 2, 3, 4] {
        for intensity in [true, false] {
            let pts = cloud(
                &[road(&ax)],
                &CloudSpec {
                    intensity,
                    ..spec(100 + seed)
                },
            );
            let lines = [
                ("digitized", digitized(&ax, 0.3, seed), 0.3),
                ("gps", gps(&ax, seed), 1.5),
                ("osm", osm(&ax, seed), 3.0),
            ];
            for (name, line, sigma) in lines {
                let rel = run(&pts, &line, sigma, &Settings::default());
                let sc = score(&rel, &r, |_| true);
                let line_rmse = line_error(&line, &ax);
                let sd =
                    evroute::stats::median(rel.stations.iter().map(|s| s.lateral_sd_m).collect());
                let label = format!("{name}{}", if intensity { "" } else { " no-int" });
                println!(
                    "{label:<20} {seed:>4}  {:>11.3}  {:>7.3}  {:>18.3}  {sd:>11.3}  {line_rmse:>11.3}",
                    sc.rmse(),
                    sc.max(),
                    sc.width_median()
                );
                if intensity {
                    ratios.push((name, sc.rmse(), line_rmse));
                }
            }
        }
    }
    // With intensity, on every seed: the digitized grade within the issue's
    // 0.10 m (0.067-0.076 m measured), and GPS and OSM grades within 0.10 m
    // too and at least 10x better than their lines (0.061-0.077 m from lines
    // 0.97-1.98 m off).
    for &(name, rmse, line) in &ratios {
        let ok = if name == "digitized" {
            rmse <= 0.10
        } else {
            rmse <= 0.10 && rmse <= 0.1 * line
        };
        assert!(ok, "{name}: RMSE {rmse:.3} m, line {line:.3} m");
    }
}

/// RMSE of the centerline's vertices to the true axis.
fn line_error(line: &[(f64, f64)], ax: &[AxisSample]) -> f64 {
    let e: Vec<f64> = line
        .iter()
        .map(|&q| {
            evroute::geom::nearest_on_polyline(q, 0..ax.len() - 1, |i| (ax[i].x, ax[i].y))
                .unwrap()
                .2
        })
        .collect();
    (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt()
}
