//! The alignment's exports (GeoJSON, LandXML 1.2, OpenDRIVE) written and
//! read back: every station every metre within 1 cm of the original in
//! plan and 1 mm in z, on Table A1, on a road of lines, clothoids and arcs
//! turning both ways with an S-curve through an inflection, and on a
//! profile of vertical curves; the GeoJSON's chords within 1 cm of the curve.

use std::path::PathBuf;

use evroute::alignment::{
    Alignment, PlanElement, PlanKind, StartPose, VerticalElement, geojson, landxml, opendrive,
};
use evroute::config::Config;
use evroute::survey::crs::{Crs, WGS84};
use evroute::track::{Finish, SectionTable};

fn scratch(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("evroute-align-{}-{name}", std::process::id()))
}

/// Table A1 as lines and arcs, placed in UTM-sized coordinates.
fn table_a1() -> Alignment {
    let config = Config::default();
    let finish = Finish {
        x_m: config.track.finish_m,
        z_m: config.track.finish_z_m,
    };
    let table = SectionTable::read("data/appendix_a.csv".as_ref(), finish)
        .unwrap()
        .table;
    let start = StartPose {
        x_m: 440_123.25,
        y_m: 4_474_321.5,
        heading_rad: 0.4,
    };
    Alignment::from_table(&table, start).unwrap()
}

/// Plan elements from (length, κ₀, κ₁), contiguous from 0.
fn plan(parts: &[(f64, f64, f64)]) -> Vec<PlanElement> {
    let mut s = 0.0;
    parts
        .iter()
        .map(|&(length_m, k0, k1)| {
            let e = PlanElement {
                s_ini_m: s,
                length_m,
                curvature_ini_per_m: k0,
                curvature_final_per_m: k1,
            };
            s += length_m;
            e
        })
        .collect()
}

/// Vertical elements from (length, g₀, g₁) with continuous z from `z0`.
fn profile(z0: f64, parts: &[(f64, f64, f64)]) -> Vec<VerticalElement> {
    let (mut s, mut z) = (0.0, z0);
    parts
        .iter()
        .map(|&(length_m, g0, g1)| {
            let v = VerticalElement {
                s_ini_m: s,
                length_m,
                z_ini_m: z,
                grade_ini: g0,
                grade_final: g1,
            };
            s += length_m;
            z = v.z_final_m();
            v
        })
        .collect()
}

/// Line, clothoid, arc, clothoid, line to the left; the same to the right
/// ending in an S-curve through an inflection into a left arc; vertical
/// crest and sag curves, back-to-back curves and a grade break into a curve.
fn designed_road() -> Alignment {
    let plan = plan(&[
        (100.0, 0.0, 0.0),
        (60.0, 0.0, 1.0 / 200.0),
        (80.0, 1.0 / 200.0, 1.0 / 200.0),
        (60.0, 1.0 / 200.0, 0.0),
        (50.0, 0.0, 0.0),
        (50.0, 0.0, -1.0 / 150.0),
        (70.0, -1.0 / 150.0, -1.0 / 150.0),
        (90.0, -1.0 / 150.0, 1.0 / 120.0),
        (40.0, 1.0 / 120.0, 1.0 / 120.0),
        (40.0, 1.0 / 120.0, 0.0),
        (60.5, 0.0, 0.0),
    ]);
    let profile = profile(
        812.0,
        &[
            (150.0, 0.03, 0.03),
            (120.0, 0.03, -0.05),
            (100.0, -0.05, -0.05),
            (100.0, -0.05, 0.02),
            (80.0, 0.02, 0.06),
            (60.0, 0.06, 0.06),
            (90.0, -0.01, 0.04),
            (0.5, 0.04, 0.04),
        ],
    );
    Alignment::new(
        StartPose {
            x_m: 725_010.0,
            y_m: 4_372_880.0,
            heading_rad: -2.5,
        },
        plan,
        profile,
    )
    .unwrap()
}

/// The largest plan and z differences over stations every metre (and the end).
fn worst_difference(a: &Alignment, b: &Alignment) -> (f64, f64) {
    assert!(
        (a.length_m() - b.length_m()).abs() < 1e-6,
        "{} vs {} m",
        a.length_m(),
        b.length_m()
    );
    let n = a.length_m().floor() as usize;
    let stations = (0..=n).map(|i| i as f64).chain([a.length_m()]);
    stations.fold((0.0_f64, 0.0_f64), |(dp, dz), s| {
        let (p, q) = (a.pose_at(s), b.pose_at(s));
        (
            dp.max((p.0 - q.0).hypot(p.1 - q.1)),
            dz.max((a.z_at(s) - b.z_at(s)).abs()),
        )
    })
}

fn round_trip(name: &str, a: &Alignment) {
    let xml = scratch(&format!("{name}.xml"));
    landxml::write(&xml, a, name).unwrap();
    let from_xml = landxml::read(&xml).unwrap();
    let (dp, dz) = worst_difference(a, &from_xml);
    assert!(
        dp < 0.01 && dz < 0.001,
        "{name} LandXML: plan {dp:e} m, z {dz:e} m"
    );
    let xodr = scratch(&format!("{name}.xodr"));
    opendrive::write(&xodr, a, name).unwrap();
    let from_xodr = opendrive::read(&xodr).unwrap();
    let (dp2, dz2) = worst_difference(a, &from_xodr);
    assert!(
        dp2 < 0.01 && dz2 < 0.001,
        "{name} OpenDRIVE: plan {dp2:e} m, z {dz2:e} m"
    );
    // OpenDRIVE keeps the elements one for one, and each <geometry> states
    // its own start pose (viewers place each one there): those agree with
    // the chained road within a micrometre.
    assert_eq!(from_xodr.plan().len(), a.plan().len());
    let text = std::fs::read_to_string(&xodr).unwrap();
    let attr = |tag: &str, key: &str| -> f64 {
        let at = tag.find(&format!(" {key}=\"")).unwrap() + key.len() + 3;
        tag[at..at + tag[at..].find('"').unwrap()].parse().unwrap()
    };
    for (k, tag) in text.split("<geometry ").skip(1).enumerate() {
        let (x, y, h) = a.element_pose(k);
        let (dx, dy) = (attr(tag, "x") - x, attr(tag, "y") - y);
        assert!(
            dx.hypot(dy) < 1e-6 && (attr(tag, "hdg") - h).abs() < 1e-9,
            "{name} geometry {k}"
        );
    }
    eprintln!(
        "{name}: LandXML plan {dp:.1e} m z {dz:.1e} m; OpenDRIVE plan {dp2:.1e} m z {dz2:.1e} m"
    );
    std::fs::remove_file(xml).unwrap();
    std::fs::remove_file(xodr).unwrap();
}

#[test]
fn table_a1_round_trips_through_both_formats() {
    let a = table_a1();
    assert_eq!(a.plan().len(), 107);
    round_trip("table-a1", &a);
}

#[test]
fn designed_road_and_vertical_curves_round_trip() {
    let a = designed_road();
    round_trip("designed", &a);
    // LandXML splits the S-curve's clothoid at its inflection (one sense of
    // rotation per Spiral), the rest one for one.
    let xml = scratch("kinds.xml");
    landxml::write(&xml, &a, "kinds").unwrap();
    let back = landxml::read(&xml).unwrap();
    assert_eq!(back.plan().len(), a.plan().len() + 1);
    let text = std::fs::read_to_string(&xml).unwrap();
    assert_eq!(text.matches("<Spiral ").count(), 6);
    assert_eq!(text.matches("<Curve ").count(), 3);
    assert_eq!(text.matches("<ParaCurve ").count(), 4);
    assert!(text.contains("radiusStart=\"INF\""));
    std::fs::remove_file(xml).unwrap();
}

#[test]
fn readers_tolerate_comments_whitespace_and_attribute_order() {
    // Hand-written: a prefixed namespace, comments, attributes reordered,
    // spread over lines: 100 m east, then a left quarter circle of R = 50 m.
    let xml = r#"<?xml version="1.0"?>
<!-- written by hand -->
<lx:LandXML xmlns:lx="http://www.landxml.org/schema/LandXML-1.2" version="1.2" date="2026-01-01" time="00:00:00">
  <lx:Alignments>
    <lx:Alignment staStart="1000" length="178.5398" name="hand">
      <lx:CoordGeom>
        <lx:Line length="100" staStart="1000">
          <lx:Start>  0   0 </lx:Start>   <!-- northing easting -->
          <lx:End>0 100</lx:End>
        </lx:Line>
        <lx:Curve length="78.53981633974483" radius="50" rot="ccw">
          <lx:Start>0 100</lx:Start><lx:Center>50 100</lx:Center><lx:End>50 150</lx:End>
        </lx:Curve>
      </lx:CoordGeom>
      <lx:Profile><lx:ProfAlign>
        <lx:PVI>1000 10</lx:PVI>
        <lx:ParaCurve length="40">1100 12</lx:ParaCurve>
        <lx:PVI>1178.53981633974483 10.42920367320510</lx:PVI>
      </lx:ProfAlign></lx:Profile>
    </lx:Alignment>
  </lx:Alignments>
</lx:LandXML>"#;
    let path = scratch("hand.xml");
    std::fs::write(&path, xml).unwrap();
    let a = landxml::read(&path).unwrap();
    let kinds: Vec<_> = a.plan().iter().map(PlanElement::kind).collect();
    assert_eq!(kinds, [PlanKind::Line, PlanKind::Arc]);
    let end = a.pose_at(a.length_m());
    assert!(
        (end.0 - 150.0).abs() < 1e-9 && (end.1 - 50.0).abs() < 1e-9,
        "{end:?}"
    );
    // Grades 0.02 then −0.02 around a 40 m crest centred at 100 m.
    assert!((a.grade_at(50.0) - 0.02).abs() < 1e-12 && (a.grade_at(100.0)).abs() < 1e-12);
    assert!((a.z_at(100.0) - (12.0 - 0.04 * 40.0 / 8.0)).abs() < 1e-12);

    let xodr = r#"<OpenDRIVE><!-- c --><header revMinor="7" revMajor="1"/>
      <road junction="-1" id="7" length="150"><planView>
        <geometry length="100" hdg="0" y="5" x="1" s="0"> <line/> </geometry>
        <geometry hdg="0" length="50" s="100" x="101" y="5"><spiral curvEnd="0.02" curvStart="0"/></geometry>
      </planView>
      <elevationProfile><elevation c="0" b="0.01" a="3" s="0" d="0"/>
        <elevation s="100" a="4" b="0.01" c="0.0001"/></elevationProfile></road></OpenDRIVE>"#;
    let path2 = scratch("hand.xodr");
    std::fs::write(&path2, xodr).unwrap();
    let b = opendrive::read(&path2).unwrap();
    assert_eq!(b.plan()[1].kind(), PlanKind::Clothoid);
    assert!((b.pose_at(100.0).0 - 101.0).abs() < 1e-12);
    assert!((b.z_at(150.0) - (4.0 + 0.5 + 0.0001 * 2500.0)).abs() < 1e-12);
    std::fs::remove_file(path).unwrap();
    std::fs::remove_file(path2).unwrap();
}

#[test]
fn bad_files_are_errors_that_name_the_place() {
    let cases: [(&str, &str, &str); 7] = [
        (
            "t0.xml",
            "<LandXML><Alignment><CoordGeom><Line length=\"1x\"><Start>0 0</Start><End>0 1</End></Line></CoordGeom></Alignment></LandXML>",
            "`length` = \"1x\"",
        ),
        ("t1.xml", "<LandXML><Alignments><Alignment>", "line 1"),
        ("t2.xml", "<LandXML/>", "no <Alignment>"),
        (
            "t3.xml",
            "<LandXML><Alignment><CoordGeom><Curve rot=\"ccw\" length=\"10\"><Start>0 0</Start><Center>5 0</Center></Curve></CoordGeom></Alignment></LandXML>",
            "radius",
        ),
        (
            "t4.xml",
            "<LandXML><Alignment><CoordGeom><Line length=\"12\"><Start>0 0</Start><End>0 1</End></Line><Spiral spiType=\"bloss\" rot=\"cw\"/></CoordGeom></Alignment></LandXML>",
            "bloss",
        ),
        (
            "t5.xodr",
            "<OpenDRIVE><road><planView><geometry s=\"0\" x=\"0\" y=\"0\" hdg=\"0\" length=\"-3\"><line/></geometry></planView></road></OpenDRIVE>",
            "positive length",
        ),
        (
            "t6.xodr",
            "<OpenDRIVE><road><planView><geometry s=\"0\" x=\"0\" y=\"0\" hdg=\"NaN\" length=\"3\"><line/></geometry></planView></road></OpenDRIVE>",
            "hdg",
        ),
    ];
    for (name, text, expected) in cases {
        let path = scratch(name);
        std::fs::write(&path, text).unwrap();
        let result = if name.ends_with(".xml") {
            landxml::read(&path)
        } else {
            opendrive::read(&path)
        };
        let message = result.unwrap_err().to_string();
        assert!(
            message.contains(name) && message.contains(expected),
            "{name}: {message}"
        );
        std::fs::remove_file(path).unwrap();
    }
    assert!(landxml::read(&scratch("missing.xml")).is_err());
}

/// Distance from `p` to the polyline `line`.
fn to_polyline(p: (f64, f64), line: &[(f64, f64)]) -> f64 {
    line.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn geojson_chords_stay_within_a_centimetre_and_carry_the_elements() {
    let a = designed_road();
    let value = geojson::to_value(&a, None).unwrap();
    let features = value["features"].as_array().unwrap();
    assert_eq!(features.len(), a.plan().len());
    let mut worst = 0.0_f64;
    for (f, e) in features.iter().zip(a.plan()) {
        let props = &f["properties"];
        assert_eq!(props["element"], e.kind().name());
        assert_eq!(props["length_m"].as_f64(), Some(e.length_m));
        match e.kind() {
            PlanKind::Clothoid => {
                let expected =
                    (e.length_m / (e.curvature_final_per_m - e.curvature_ini_per_m).abs()).sqrt();
                assert!((props["clothoid_A_m"].as_f64().unwrap() - expected).abs() < 1e-9);
            }
            _ => assert!(props["clothoid_A_m"].is_null()),
        }
        assert!(!props["profile"].as_array().unwrap().is_empty());
        let line: Vec<(f64, f64)> = f["geometry"]["coordinates"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| (c[0].as_f64().unwrap(), c[1].as_f64().unwrap()))
            .collect();
        for i in 0..=(e.length_m * 4.0) as usize {
            let s = (e.s_ini_m + 0.25 * i as f64).min(e.s_final_m());
            let (x, y, _) = a.pose_at(s);
            worst = worst.max(to_polyline((x, y), &line));
        }
    }
    assert!(worst < 0.01, "chord error {worst} m");
    eprintln!("GeoJSON worst chord error {worst:.4} m");

    // With the working CRS named, WGS 84 as profile.geojson: back to the
    // frame, each element's first vertex is its start within 2 mm.
    let utm = Crs::from_epsg(25830).unwrap();
    let wgs = Crs::from_epsg(WGS84).unwrap();
    let path = scratch("alignment.geojson");
    geojson::write(&path, &a, Some(&utm)).unwrap();
    let value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    for (f, e) in value["features"].as_array().unwrap().iter().zip(a.plan()) {
        let c = &f["geometry"]["coordinates"][0];
        let mut p = [(c[0].as_f64().unwrap(), c[1].as_f64().unwrap())];
        assert!(
            p[0].0.abs() < 10.0 && p[0].1 > 35.0 && p[0].1 < 45.0,
            "{p:?} is not lon/lat in Spain"
        );
        wgs.transform(&utm, &mut p).unwrap();
        let (x, y, _) = a.pose_at(e.s_ini_m);
        assert!((p[0].0 - x).hypot(p[0].1 - y) < 0.002);
    }
    std::fs::remove_file(path).unwrap();
}

#[test]
fn corrupted_files_give_a_result_or_an_error_never_a_panic() {
    use rand::{RngExt, SeedableRng};
    let a = designed_road();
    let originals = [
        ("fuzz.xml", landxml::to_string(&a, "fuzz")),
        ("fuzz.xodr", opendrive::to_string(&a, "fuzz")),
    ];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2020);
    let junk = ["", "-", "1e400", "NaN", "<", "\"", "0", "INF", "&amp;", "é"];
    for (name, text) in originals {
        let path = scratch(name);
        let (mut ok, mut errors) = (0, 0);
        for _ in 0..150 {
            let mut t = text.clone().into_bytes();
            match rng.random_range(0..3) {
                0 => t.truncate(rng.random_range(0..t.len())),
                1 => {
                    let at = rng.random_range(0..t.len());
                    let n = rng.random_range(1..12).min(t.len() - at);
                    t.drain(at..at + n);
                }
                _ => {
                    let at = rng.random_range(0..t.len());
                    let j = junk[rng.random_range(0..junk.len())].as_bytes();
                    t.splice(at..at, j.iter().copied());
                }
            }
            std::fs::write(&path, &t).unwrap();
            let result = if name.ends_with(".xml") {
                landxml::read(&path)
            } else {
                opendrive::read(&path)
            };
            match result {
                Ok(_) => ok += 1,
                Err(e) => {
                    assert!(e.to_string().contains(name), "{e}");
                    errors += 1;
                }
            }
        }
        assert!(errors > 0, "{name}: {ok} read, {errors} errors");
        std::fs::remove_file(path).unwrap();
    }
}
