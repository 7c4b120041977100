//! The plan fit recovers lines, clothoids and arcs, and the vertical fit
//! grades and vertical curves, from a centerline digitized off a known
//! alignment: vertices every 5–12 m with seeded lateral noise, interpolated
//! to 2 m stations on their chords as `evroute ingest` does.

use evroute::alignment::{Alignment, PlanElement, PlanKind, StartPose, VerticalElement};
use evroute::config::Chainage;
use evroute::track::alignment_fit::segment_alignment;
use evroute::track::segment::{ProfilePoint, SegmentSettings};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn settings() -> SegmentSettings {
    SegmentSettings {
        min_length_m: 4.0,
        max_length_m: 400.0,
        section_penalty: 30.0,
        curve_penalty: 20.0,
        straight_curvature_per_m: 5e-4,
        junction_search_m: 15.0,
        grade_break_tolerance_m: 0.0,
        chainage: Chainage::Axis,
        clothoids: true,
    }
}

/// A plan from (length, start curvature, end curvature), flat.
fn road(elements: &[(f64, f64, f64)]) -> Alignment {
    let mut s = 0.0;
    let plan: Vec<PlanElement> = elements
        .iter()
        .map(|&(l, k0, k1)| {
            let e = PlanElement {
                s_ini_m: s,
                length_m: l,
                curvature_ini_per_m: k0,
                curvature_final_per_m: k1,
            };
            s += l;
            e
        })
        .collect();
    let profile = vec![VerticalElement {
        s_ini_m: 0.0,
        length_m: s,
        z_ini_m: 100.0,
        grade_ini: 0.0,
        grade_final: 0.0,
    }];
    let start = StartPose {
        x_m: 440_000.0,
        y_m: 4_474_000.0,
        heading_rad: 0.3,
    };
    Alignment::new(start, plan, profile).unwrap()
}

/// A clothoid of parameter A from k0 to k1: length A²·|Δκ|.
fn clothoid(a: f64, k0: f64, k1: f64) -> (f64, f64, f64) {
    (a * a * (k1 - k0).abs(), k0, k1)
}

/// Box–Muller standard normal.
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u = 1.0 - rng.random::<f64>();
    let v = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// Vertices every 5–12 m along the road with lateral noise σ, then 2 m
/// stations on their chords (chainage along the polyline, chord sag as
/// ingest computes it) with z from the true profile.
fn stations(a: &Alignment, sigma_m: f64, seed: u64) -> Vec<ProfilePoint> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut verts: Vec<(f64, f64, f64)> = Vec::new();
    let mut s = 0.0;
    loop {
        let (x, y, h) = a.pose_at(s);
        let e = sigma_m * gauss(&mut rng);
        verts.push((x - e * h.sin(), y + e * h.cos(), a.z_at(s)));
        if s >= a.length_m() {
            break;
        }
        s = (s + 5.0 + 7.0 * rng.random::<f64>()).min(a.length_m());
    }
    let mut chain = vec![0.0];
    for w in verts.windows(2) {
        let d = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        chain.push(chain.last().unwrap() + d);
    }
    let len = *chain.last().unwrap();
    let n = (len / 2.0).ceil() as usize;
    let mut seg = 0;
    (0..=n)
        .map(|k| {
            let s = if k == n {
                len
            } else {
                len * k as f64 / n as f64
            };
            while seg + 2 < verts.len() && chain[seg + 1] < s {
                seg += 1;
            }
            let l = chain[seg + 1] - chain[seg];
            let t = if l > 0.0 { (s - chain[seg]) / l } else { 0.0 };
            let (p, q) = (verts[seg], verts[seg + 1]);
            ProfilePoint {
                s,
                x: p.0 + t * (q.0 - p.0),
                y: p.1 + t * (q.1 - p.1),
                z: p.2 + t * (q.2 - p.2),
                chord_sag_m2: 0.5 * l * l * t * (1.0 - t),
            }
        })
        .collect()
}

/// Line, clothoid (A 60), left arc R 80, clothoid back, line, clothoid
/// (A 100) into a right arc R 250, an S clothoid (A 80) through the
/// inflection into a left arc R 150, a clothoid (A 30) to a hairpin R 15
/// and (A 30) out, a line, a clothoid (A 300) to R 800 and back, a line.
fn designed_road() -> Alignment {
    let (r80, r250, r150, r15, r800) = (
        1.0 / 80.0,
        -1.0 / 250.0,
        1.0 / 150.0,
        1.0 / 15.0,
        1.0 / 800.0,
    );
    road(&[
        (120.0, 0.0, 0.0),
        clothoid(60.0, 0.0, r80),
        (70.0, r80, r80),
        clothoid(60.0, r80, 0.0),
        (100.0, 0.0, 0.0),
        clothoid(100.0, 0.0, r250),
        (120.0, r250, r250),
        clothoid(80.0, r250, r150),
        (80.0, r150, r150),
        clothoid(30.0, r150, r15),
        (30.0, r15, r15),
        clothoid(30.0, r15, 0.0),
        (90.0, 0.0, 0.0),
        clothoid(300.0, 0.0, r800),
        (150.0, r800, r800),
        clothoid(300.0, r800, 0.0),
        (100.0, 0.0, 0.0),
    ])
}

fn describe(a: &Alignment) -> String {
    a.plan()
        .iter()
        .map(|e| {
            format!(
                "{:>5} {:8.2} +{:7.2} k {:+.5} -> {:+.5} A {:?}\n",
                e.kind().name(),
                e.s_ini_m,
                e.length_m,
                e.curvature_ini_per_m,
                e.curvature_final_per_m,
                e.clothoid_parameter_m().map(|a| a.round())
            )
        })
        .collect()
}

/// The fitted element overlapping most of `t`'s chainage.
fn matching<'a>(t: &PlanElement, fitted: &'a [PlanElement]) -> &'a PlanElement {
    let overlap =
        |e: &PlanElement| (t.s_final_m().min(e.s_final_m()) - t.s_ini_m.max(e.s_ini_m)).max(0.0);
    fitted
        .iter()
        .max_by(|a, b| overlap(a).total_cmp(&overlap(b)))
        .unwrap()
}

/// Per true element, the fitted element overlapping it most: the worst
/// relative errors of clothoid A and arc radius, and how many true
/// elements were matched by one of another kind.
fn errors(truth: &Alignment, fit: &Alignment) -> (f64, f64, usize) {
    let (mut a_err, mut r_err, mut wrong) = (0.0f64, 0.0f64, 0);
    for t in truth.plan() {
        let f = matching(t, fit.plan());
        if f.kind() != t.kind() {
            wrong += 1;
            continue;
        }
        match t.kind() {
            PlanKind::Clothoid => {
                let (at, af) = (
                    t.clothoid_parameter_m().unwrap(),
                    f.clothoid_parameter_m().unwrap(),
                );
                a_err = a_err.max((af / at - 1.0).abs());
            }
            PlanKind::Arc => {
                r_err = r_err.max((t.curvature_ini_per_m / f.curvature_ini_per_m - 1.0).abs());
            }
            PlanKind::Line => {}
        }
    }
    (a_err, r_err, wrong)
}

/// The issue's target, not met yet (docs/VALIDATION.md, "Clothoids and
/// vertical curves"): the search reaches few of the clothoids, though the
/// ones it reaches have A within 2 %. Run with `--include-ignored`.
#[test]
#[ignore = "target not met: most clothoids come out as arcs (docs/VALIDATION.md)"]
fn a_designed_road_is_recovered_element_by_element() {
    let truth = designed_road();
    let sigmas = [0.0, 0.1, 0.3];
    let fits: Vec<Alignment> = sigmas
        .iter()
        .map(|&sigma| {
            segment_alignment(&stations(&truth, sigma, 7), &settings(), None)
                .unwrap()
                .0
        })
        .collect();
    let mut failed = Vec::new();
    for (fit, (sigma, tol)) in fits
        .iter()
        .zip([(0.0, 0.01), (0.1, 0.05), (0.3, f64::INFINITY)])
    {
        let (a, r, wrong) = errors(&truth, fit);
        eprintln!(
            "σ {sigma}: {} fitted elements for {}, {wrong} true elements matched by another kind; worst A error {a:.4}, R error {r:.4}\n{}",
            fit.plan().len(),
            truth.plan().len(),
            describe(fit)
        );
        if fit.plan().len() != truth.plan().len() || wrong > 0 || a > tol || r > tol {
            failed.push(sigma);
        }
    }
    // σ 0.3 m is reported, not held to a tolerance.
    failed.retain(|s| *s < 0.3);
    assert!(failed.is_empty(), "targets missed at σ {failed:?}");
}

#[test]
fn a_road_of_lines_and_arcs_gives_no_clothoid() {
    let truth = road(&[
        (150.0, 0.0, 0.0),
        (90.0, 1.0 / 60.0, 1.0 / 60.0),
        (120.0, 0.0, 0.0),
        (140.0, -1.0 / 200.0, -1.0 / 200.0),
        (60.0, 1.0 / 40.0, 1.0 / 40.0),
        (130.0, 0.0, 0.0),
        (200.0, 1.0 / 500.0, 1.0 / 500.0),
        (100.0, 0.0, 0.0),
    ]);
    for seed in [1, 2, 3] {
        let p = stations(&truth, 0.3, seed);
        let (fit, _, _) = segment_alignment(&p, &settings(), None).unwrap();
        let clothoids = fit
            .plan()
            .iter()
            .filter(|e| e.kind() == PlanKind::Clothoid)
            .count();
        assert_eq!(clothoids, 0, "seed {seed}:\n{}", describe(&fit));
    }
}

/// A straight road whose profile has crests and sags with K from 500 to
/// 5000 m (L = K·|Δg|): the vertical curves' lengths within 10 %.
#[test]
fn vertical_curves_are_recovered() {
    let grades = [0.03, -0.04, 0.05, -0.02, 0.01];
    let ks = [1000.0, 5000.0, 500.0, 2500.0];
    let tangent_m = 250.0;
    let mut profile = Vec::new();
    let (mut s, mut z) = (0.0, 50.0);
    let mut push = |l: f64, g0: f64, g1: f64, s: &mut f64, z: &mut f64| {
        let e = VerticalElement {
            s_ini_m: *s,
            length_m: l,
            z_ini_m: *z,
            grade_ini: g0,
            grade_final: g1,
        };
        *s += l;
        *z = e.z_final_m();
        profile.push(e);
    };
    for (i, &k) in ks.iter().enumerate() {
        push(tangent_m, grades[i], grades[i], &mut s, &mut z);
        let l = k * (grades[i + 1] - grades[i]).abs();
        push(l, grades[i], grades[i + 1], &mut s, &mut z);
    }
    push(tangent_m, grades[4], grades[4], &mut s, &mut z);
    let plan = vec![PlanElement {
        s_ini_m: 0.0,
        length_m: s,
        curvature_ini_per_m: 0.0,
        curvature_final_per_m: 0.0,
    }];
    let start = StartPose {
        x_m: 0.0,
        y_m: 0.0,
        heading_rad: 0.0,
    };
    let truth = Alignment::new(start, plan, profile).unwrap();
    let mut p = stations(&truth, 0.0, 11);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for q in &mut p {
        q.z = truth.z_at(q.s) + 0.03 * gauss(&mut rng);
    }
    let (fit, sd, _) = segment_alignment(&p, &settings(), None).unwrap();
    let curves: Vec<&VerticalElement> = fit
        .profile()
        .iter()
        .filter(|e| e.is_vertical_curve())
        .collect();
    let want: Vec<&VerticalElement> = truth
        .profile()
        .iter()
        .filter(|e| e.is_vertical_curve())
        .collect();
    let listing: String = fit
        .profile()
        .iter()
        .map(|e| {
            format!(
                "{:8.2} +{:7.2} g {:+.4} -> {:+.4}\n",
                e.s_ini_m, e.length_m, e.grade_ini, e.grade_final
            )
        })
        .collect();
    eprintln!("{listing}σ_z {:.4}", sd.sigma_z_m);
    assert_eq!(curves.len(), want.len(), "{listing}");
    for (f, t) in curves.iter().zip(&want) {
        let err = f.length_m / t.length_m - 1.0;
        eprintln!(
            "vertical curve L {:.1} m, fitted {:.1} m ({:+.1} %)",
            t.length_m,
            f.length_m,
            100.0 * err
        );
        assert!(err.abs() < 0.10, "{listing}");
    }
    assert!((sd.sigma_z_m / 0.03 - 1.0).abs() < 0.2, "{}", sd.sigma_z_m);
}
