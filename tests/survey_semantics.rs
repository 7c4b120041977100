//! Survey semantics a surveyor would trust: units from the CRS (PDAL's
//! mvk-thin.las in US survey feet against PROJ; compound WKT1/WKT2 files
//! written here, in feet and metres), LAS flags and classes (withheld, noise,
//! overlap, bridge deck), and errors that say what to do (grid datums,
//! legacy GeoJSON crs members, mislabelled geographic CRSs).

mod common;

use std::path::{Path, PathBuf};

use common::{evroute, temp_dir};
use evroute::config::SurveyConfig;
use evroute::survey::crs::Crs;
use evroute::survey::frame;
use evroute::survey::las::Tile;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

#[test]
fn mvk_thin_in_us_feet_lands_where_proj_puts_it() {
    let tile = Tile::open(&data("real-las/PDAL__mvk-thin.las")).unwrap();
    let tiles = vec![tile];
    let f = frame::resolve(&SurveyConfig::default(), &tiles).unwrap();
    assert_eq!(f.cloud.epsg, 26995);
    assert_eq!(f.tiles[0].xy.name, "US survey foot");
    assert_eq!(f.tiles[0].z.name, "US survey foot");
    let text = std::fs::read_to_string(data("mvk_thin_reference.csv")).unwrap();
    let nad83 = Crs::from_epsg(4269).unwrap();
    let mut checked = 0;
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        let mut p = [(v[1], v[2])];
        f.tile_to_work(0, &mut p).unwrap();
        f.cloud.transform(&nad83, &mut p).unwrap();
        // 1 mm is under 1.1e-8 degrees of latitude and of longitude at 33° N.
        let (dx, dy) = ((p[0].0 - v[4]).abs(), (p[0].1 - v[5]).abs());
        assert!(dx < 1.1e-8 && dy < 1e-8, "{line}: off by ({dx}°, {dy}°)");
        let z_m = v[3] * f.tiles[0].z.m_per_unit;
        assert!((z_m - v[6]).abs() < 1e-9, "{line}: z {z_m}");
        checked += 1;
    }
    assert_eq!(checked, 10);
}

/// A LAS 1.4 file of a tilted plane, written in file units: x, y in
/// `xy_m` metres per unit, z in `z_m` metres per unit.
struct Plane {
    x0_m: f64,
    y0_m: f64,
    z0_m: f64,
    grade: f64,
}

impl Plane {
    fn z(&self, x_m: f64) -> f64 {
        self.z0_m + self.grade * (x_m - self.x0_m)
    }
}

/// (x_m, y_m, z_m, class, withheld, overlap) points of a 200 m × 20 m strip
/// every 0.5 m.
fn strip(p: &Plane, class: u8) -> Vec<(f64, f64, f64, u8, bool, bool)> {
    let mut out = Vec::new();
    for i in 0..400 {
        for j in 0..40 {
            let (x, y) = (
                p.x0_m + 0.5 * f64::from(i),
                p.y0_m - 10.0 + 0.5 * f64::from(j),
            );
            out.push((x, y, p.z(x), class, false, false));
        }
    }
    out
}

fn write_las(
    path: &Path,
    wkt: Option<&str>,
    format: u8,
    xy_m: f64,
    z_m: f64,
    pts: &[(f64, f64, f64, u8, bool, bool)],
) {
    let version = if wkt.is_some() || format >= 6 {
        (1, 4)
    } else {
        (1, 2)
    };
    let mut b = las::Builder::from(las::Version::new(version.0, version.1));
    b.point_format = las::point::Format::new(format).unwrap();
    let t = |offset: f64| las::Transform {
        scale: 0.001,
        offset,
    };
    b.transforms = las::Vector {
        x: t((pts[0].0 / xy_m).floor()),
        y: t((pts[0].1 / xy_m).floor()),
        z: t(0.0),
    };
    let mut header = b.into_header().unwrap();
    if let Some(w) = wkt {
        header.set_wkt_crs(w.as_bytes().to_vec()).unwrap();
    }
    let mut w = las::Writer::from_path(path, header).unwrap();
    for &(x, y, z, c, withheld, overlap) in pts {
        w.write_point(las::Point {
            x: x / xy_m,
            y: y / xy_m,
            z: z / z_m,
            return_number: 1,
            number_of_returns: 1,
            classification: las::point::Classification::new(c).unwrap(),
            is_withheld: withheld,
            is_overlap: overlap,
            gps_time: (format >= 6 || format == 1).then_some(0.0),
            ..Default::default()
        })
        .unwrap();
    }
    w.close().unwrap();
}

fn ingest(dir: &Path, cloud: &Path, centerline: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "ingest".to_string(),
        "--json".to_string(),
        "--set".into(),
        format!("survey.point_clouds=[\"{}\"]", cloud.display()),
        "--set".into(),
        format!("centerline.path=\"{}\"", centerline.display()),
        "--set".into(),
        "centerline.station_spacing_m=10".into(),
    ];
    for e in extra {
        args.push("--set".into());
        args.push(e.to_string());
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    evroute(dir, &refs, None)
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// (x, y, z) of profile.csv.
fn profile(dir: &Path) -> Vec<(f64, f64, f64)> {
    let text = std::fs::read_to_string(dir.join("profile.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').take(4).map(|s| s.parse().unwrap()).collect();
            (f[1], f[2], f[3])
        })
        .collect()
}

const US_FT: f64 = 1200.0 / 3937.0;

#[test]
fn compound_wkts_in_feet_and_metres_give_z_in_metres() {
    let dir = temp_dir("sem-compound");
    // (label, WKT, CRS metres per unit, file x/y metres per unit, file z metres per unit)
    let cases = [
        (
            "wkt1-ft-usft",
            r#"COMPD_CS["NAD83 / Oregon GIC Lambert (ft) + NAVD88 height (ftUS)",PROJCS["NAD83 / Oregon GIC Lambert (ft)",GEOGCS["NAD83",UNIT["degree",0.0174532925199433]],UNIT["foot",0.3048,AUTHORITY["EPSG","9002"]],AUTHORITY["EPSG","2992"]],VERT_CS["NAVD88 height (ftUS)",VERT_DATUM["North American Vertical Datum 1988",2005],UNIT["US survey foot",0.304800609601219,AUTHORITY["EPSG","9003"]],AXIS["Gravity-related height",UP],AUTHORITY["EPSG","6360"]]]"#,
            0.3048,
            0.3048,
            US_FT,
        ),
        (
            "wkt2-m-ft",
            r#"COMPOUNDCRS["ETRS89 / UTM zone 30N + height in ft",PROJCRS["ETRS89 / UTM zone 30N",BASEGEOGCRS["ETRS89",ID["EPSG",4258]],CONVERSION["UTM zone 30N",PARAMETER["False easting",500000,LENGTHUNIT["metre",1]]],CS[Cartesian,2],AXIS["easting (E)",east,ORDER[1],LENGTHUNIT["metre",1]],AXIS["northing (N)",north,ORDER[2],LENGTHUNIT["metre",1]],ID["EPSG",25830]],VERTCRS["some height (ft)",VDATUM["some datum"],CS[vertical,1],AXIS["gravity-related height (H)",up,LENGTHUNIT["foot",0.3048]]]]"#,
            1.0,
            1.0,
            0.3048,
        ),
        (
            // A PROJCS whose UNIT overrides its EPSG code's metres (as
            // mvk-thin's GeoTIFF keys do), found by name, no authority.
            "wkt1-unit-override",
            r#"COMPD_CS["x",PROJCS["NAD83 / Mississippi West",GEOGCS["NAD83"],UNIT["US survey foot",0.3048006096012192]],VERT_CS["NAVD88 height",UNIT["metre",1]]]"#,
            1.0,
            US_FT,
            1.0,
        ),
    ];
    for (label, wkt, crs_m, xy_m, z_m) in cases {
        let (x0, y0) = match label {
            "wkt1-ft-usft" => (7_600_000.0 * 0.3048, 680_000.0 * 0.3048),
            "wkt2-m-ft" => (440_000.0, 4_474_000.0),
            _ => (623_000.0, 387_000.0),
        };
        let plane = Plane {
            x0_m: x0,
            y0_m: y0,
            z0_m: 120.0,
            grade: 0.04,
        };
        let las = dir.join(format!("{label}.las"));
        write_las(&las, Some(wkt), 6, xy_m, z_m, &strip(&plane, 2));
        // The centerline in the CRS's own units, along the strip's middle.
        let cl = dir.join(format!("{label}.csv"));
        std::fs::write(
            &cl,
            format!(
                "x,y\n{},{}\n{},{}\n",
                (x0 + 20.0) / crs_m,
                y0 / crs_m,
                (x0 + 180.0) / crs_m,
                y0 / crs_m
            ),
        )
        .unwrap();
        let epsg = match label {
            "wkt1-ft-usft" => 2992,
            "wkt2-m-ft" => 25830,
            _ => 26995,
        };
        let out_dir = dir.join(label);
        let v = json(&ingest(
            &dir,
            &las,
            &cl,
            &[
                &format!("centerline.crs=\"EPSG:{epsg}\""),
                &format!("project.out_dir=\"{}\"", out_dir.display()),
            ],
        ));
        assert!(
            (v["length_m"].as_f64().unwrap() - 160.0).abs() < 1e-6,
            "{label}: {v}"
        );
        assert!(
            (v["vertical_factor"].as_f64().unwrap() - z_m).abs() < 1e-12,
            "{label}: {v}"
        );
        assert!(
            (v["horizontal_factor"].as_f64().unwrap() - xy_m).abs() < 1e-12,
            "{label}: {v}"
        );
        assert!(
            v["vertical_unit"]
                .as_str()
                .unwrap()
                .contains("declared by the file")
        );
        let rows = profile(&out_dir);
        assert_eq!(rows.len(), 17, "{label}");
        for (x, y, z) in rows {
            assert!((y - y0).abs() < 1e-3, "{label}: y {y}");
            // The plane's z at the station, in metres (exact data, 1 mm grid).
            assert!(
                (z - plane.z(x)).abs() < 0.01,
                "{label}: z {z} at x {x}, expected {}",
                plane.z(x)
            );
        }
        // survey.z_unit overrides: "m" reads the feet as metres.
        if z_m != 1.0 {
            let v = json(&ingest(
                &dir,
                &las,
                &cl,
                &[
                    &format!("centerline.crs=\"EPSG:{epsg}\""),
                    &format!("project.out_dir=\"{}\"", out_dir.display()),
                    "survey.z_unit=\"m\"",
                ],
            ));
            assert_eq!(v["vertical_factor"], 1.0);
            let (x, _, z) = profile(&out_dir)[0];
            assert!((z - plane.z(x) / z_m).abs() < 0.01, "{label}: {z}");
        }
    }
}

const UTM30: &str = r#"PROJCS["ETRS89 / UTM zone 30N",AUTHORITY["EPSG","25830"]]"#;

#[test]
fn withheld_noise_overlap_and_bridge_points() {
    let dir = temp_dir("sem-flags");
    let plane = Plane {
        x0_m: 440_000.0,
        y0_m: 4_474_000.0,
        z0_m: 600.0,
        grade: -0.03,
    };
    let mut pts = strip(&plane, 2);
    let n = pts.len();
    // Withheld "ground" 30 m up, overlap-flagged ground, bridge decks, noise.
    for k in 0..n / 10 {
        let (x, y, z, ..) = pts[k * 10];
        pts.push((x + 0.1, y, z + 30.0, 2, true, false));
    }
    for p in pts.iter_mut().take(n).skip(1).step_by(7) {
        p.5 = true;
    }
    let overlap = (1..n).step_by(7).count() as u64;
    for k in 0..50 {
        pts.push((
            plane.x0_m + f64::from(k),
            plane.y0_m,
            700.0,
            17,
            false,
            false,
        ));
        pts.push((
            plane.x0_m + f64::from(k) + 0.2,
            plane.y0_m,
            500.0,
            7,
            false,
            false,
        ));
        pts.push((
            plane.x0_m + f64::from(k) + 0.3,
            plane.y0_m,
            900.0,
            18,
            false,
            false,
        ));
    }
    let las = dir.join("flags.las");
    write_las(&las, Some(UTM30), 6, 1.0, 1.0, &pts);
    let cl = dir.join("cl.csv");
    std::fs::write(&cl, "x,y\n440010,4474000\n440190,4474000\n").unwrap();
    let base = ["centerline.crs=\"EPSG:25830\""];
    let v = json(&ingest(&dir, &las, &cl, &base));
    assert_eq!(v["withheld_dropped"], (n / 10) as u64);
    assert_eq!(v["overlap_points"], overlap);
    assert_eq!(v["overlap_dropped"], 0);
    assert_eq!(v["bridge_deck_points"], 50);
    assert_eq!(v["noise_points"], 100);
    for (x, _, z) in profile(&dir) {
        assert!(
            (z - plane.z(x)).abs() < 0.01,
            "z {z} at {x}: withheld points used"
        );
    }
    let kept = v["points_kept"].as_u64().unwrap();
    let v = json(&ingest(
        &dir,
        &las,
        &cl,
        &[base[0], "survey.drop_overlap=true"],
    ));
    assert_eq!(v["overlap_dropped"], overlap);
    assert!(v["points_kept"].as_u64().unwrap() < kept);

    // Unclassified (class 1) with low noise: the ground filter never sees it.
    let mut pts = strip(&plane, 1);
    for k in 0..40 {
        pts.push((
            plane.x0_m + 5.0 * f64::from(k),
            plane.y0_m,
            580.0,
            7,
            false,
            false,
        ));
    }
    let las = dir.join("unclassified.las");
    write_las(&las, Some(UTM30), 6, 1.0, 1.0, &pts);
    let v = json(&ingest(&dir, &las, &cl, &base));
    assert_eq!(v["noise_points"], 40);
    for (x, _, z) in profile(&dir) {
        assert!(
            (z - plane.z(x)).abs() < 0.1,
            "z {z} at {x}: noise taken as ground"
        );
    }

    // Formats 0-5: class 12 is overlap (the las crate writes the overlap
    // flag as class 12 there); survey.crs forced on a CRS-less file.
    let mut pts = strip(&plane, 2);
    for p in pts.iter_mut().step_by(5) {
        p.5 = true;
    }
    let las = dir.join("pf1.las");
    write_las(&las, None, 1, 1.0, 1.0, &pts);
    let v = json(&ingest(
        &dir,
        &las,
        &cl,
        &[base[0], "survey.crs=\"EPSG:25830\""],
    ));
    assert_eq!(v["overlap_points"], pts.len().div_ceil(5) as u64);
    // Noise can never be made ground.
    let out = ingest(&dir, &las, &cl, &[base[0], "survey.ground_classes=[2,7]"]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && e.contains("survey.ground_classes") && e.contains("noise"),
        "{e}"
    );
}

/// A LAS 1.2 file with GeoTIFF keys for `epsg` (ProjectedCSTypeGeoKey).
fn write_geotiff_las(path: &Path, epsg: u16, pts: &[(f64, f64, f64, u8, bool, bool)]) {
    let mut b = las::Builder::from(las::Version::new(1, 2));
    b.point_format = las::point::Format::new(0).unwrap();
    let t = |offset: f64| las::Transform {
        scale: 0.01,
        offset,
    };
    b.transforms = las::Vector {
        x: t(pts[0].0.floor()),
        y: t(pts[0].1.floor()),
        z: t(0.0),
    };
    let keys: Vec<u8> = [1u16, 1, 0, 1, 3072, 0, 1, epsg]
        .iter()
        .flat_map(|k| k.to_le_bytes())
        .collect();
    b.vlrs.push(las::Vlr {
        user_id: "LASF_Projection".into(),
        record_id: 34735,
        description: String::new(),
        data: keys,
    });
    let header = b.into_header().unwrap();
    let mut w = las::Writer::from_path(path, header).unwrap();
    for &(x, y, z, c, ..) in pts {
        w.write_point(las::Point {
            x,
            y,
            z,
            classification: las::point::Classification::new(c).unwrap(),
            ..Default::default()
        })
        .unwrap();
    }
    w.close().unwrap();
}

#[test]
fn errors_say_what_to_do() {
    let dir = temp_dir("sem-messages");
    // NAD27 / UTM zone 15N: refused as a grid datum, from the file and from survey.crs.
    let plane = Plane {
        x0_m: 500_000.0,
        y0_m: 3_400_000.0,
        z0_m: 50.0,
        grade: 0.0,
    };
    let las = dir.join("nad27.las");
    write_geotiff_las(&las, 26715, &strip(&plane, 2));
    let cl = dir.join("cl.csv");
    std::fs::write(&cl, "x,y\n500010,3400000\n500100,3400000\n").unwrap();
    for extra in [&[][..], &["survey.crs=\"EPSG:26715\""][..]] {
        let mut set = vec!["centerline.crs=\"EPSG:26715\""];
        set.extend_from_slice(extra);
        let out = ingest(&dir, &las, &cl, &set);
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{e}");
        assert!(
            e.contains("NAD27")
                && e.contains("grid")
                && e.contains("NAD83")
                && !e.contains("declares no CRS"),
            "{e}"
        );
    }
    // A GeoJSON with QGIS's legacy crs member in UTM 30N metres is honoured.
    let plane = Plane {
        x0_m: 440_000.0,
        y0_m: 4_474_000.0,
        z0_m: 600.0,
        grade: 0.02,
    };
    let las = dir.join("utm.las");
    write_las(&las, Some(UTM30), 6, 1.0, 1.0, &strip(&plane, 2));
    let line = r#"{"type":"LineString","coordinates":[[440010,4474000],[440110,4474000]]}"#;
    let gj = dir.join("qgis.geojson");
    std::fs::write(
        &gj,
        format!(
            r#"{{"type":"FeatureCollection","crs":{{"type":"name","properties":{{"name":"urn:ogc:def:crs:EPSG::25830"}}}},"features":[{{"type":"Feature","properties":{{}},"geometry":{line}}}]}}"#
        ),
    )
    .unwrap();
    let v = json(&ingest(&dir, &las, &gj, &[]));
    assert!(
        (v["length_m"].as_f64().unwrap() - 100.0).abs() < 1e-6,
        "{v}"
    );
    // The same numbers without the member claim WGS 84: a mislabelled CRS.
    let bare = dir.join("bare.geojson");
    std::fs::write(&bare, line).unwrap();
    let out = ingest(&dir, &las, &bare, &[]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success()
            && e.contains("mislabelled")
            && e.contains("centerline.crs")
            && e.contains("bare.geojson"),
        "{e}"
    );
}
