//! The ingest stage on GeoTIFF DTMs (issue 17 item 5): `evroute synth`'s
//! terrain written as a DTM and draped alone, a point cloud with a hole
//! filled from the DTM, a whole run on a DTM alone, and a DTM in US survey
//! feet.

use std::path::{Path, PathBuf};

use evroute::config::Config;
use evroute::survey::dem::geotiff::RasterType;
use evroute::survey::dem::write::{GeoTiffSpec, Layout, Samples, write};
use evroute::survey::units::US_SURVEY_FOOT_M;

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("dem-ingest")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A 1 km road (the table of tests/synth.rs) synthesized into `dir/survey`
/// with its terrain as a 1 m DTM; the config reads it from there.
fn synth(dir: &Path) -> Config {
    let table = dir.join("t.csv");
    std::fs::write(
        &table,
        "id,x_ini_m,x_final_m,z_ini_m,z_final_m,radius_m,mu_x,mu_y,v_posted_kmh\n\
         1,0,300,100,115,,,,\n2,300,420,115,121,60,,,\n3,420,700,121,130,,,,\n4,700,760,130,132,-25,,,\n5,760,1000,132,140,,,,\n",
    )
    .unwrap();
    let mut c = Config::default();
    c.synth.sections = table;
    c.synth.out_dir = dir.join("survey");
    c.synth.seed = 11;
    c.synth.dem_cell_m = 1.0;
    c.survey.point_clouds = vec![format!("{}/survey/*.laz", dir.display())];
    c.centerline.path = dir.join("survey/centerline.geojson");
    c.project.out_dir = dir.join("out");
    c.validate().unwrap();
    evroute::synth::run(&c, None).unwrap();
    c
}

/// profile.csv as (x, y, z_m, z_std_m, filled, drape).
fn profile(out: &Path) -> Vec<(f64, f64, f64, f64, bool, String)> {
    std::fs::read_to_string(out.join("profile.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            let f = |i: usize| v[i].parse::<f64>().unwrap_or(f64::NAN);
            (f(1), f(2), f(3), f(4), v[6] == "1", v[8].to_string())
        })
        .collect()
}

/// RMSE of profile z against the truth axis at the nearest axis point.
fn z_rmse(dir: &Path, rows: &[(f64, f64, f64, f64, bool, String)]) -> f64 {
    let axis: Vec<(f64, f64, f64)> = std::fs::read_to_string(dir.join("survey/truth_axis.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[1], v[2], v[3])
        })
        .collect();
    let se: f64 = rows
        .iter()
        .map(|r| {
            let near = axis
                .iter()
                .min_by(|a, b| {
                    (a.0 - r.0)
                        .hypot(a.1 - r.1)
                        .total_cmp(&(b.0 - r.0).hypot(b.1 - r.1))
                })
                .unwrap();
            (r.2 - near.2).powi(2)
        })
        .sum();
    (se / rows.len() as f64).sqrt()
}

#[test]
fn the_synthetic_terrain_as_a_dtm_drapes_alone_to_the_truth() {
    let dir = scratch("alone");
    let mut c = synth(&dir);
    assert!(dir.join("survey/dtm.tif").exists());
    c.survey.point_clouds = Vec::new();
    c.survey.dem = vec![format!("{}/survey/*.tif", dir.display())];
    let out = evroute::survey::stage::run(&c, |_| {}).unwrap();
    let s = &out.summary;
    let d = s.dem.expect("the DTM summary");
    assert_eq!((s.tiles_read, s.points_read), (0, 0));
    assert_eq!(
        (d.files, d.stations_dem, d.stations_cloud),
        (1, s.stations, 0)
    );
    assert_eq!(s.filled_stations, 0);
    assert_eq!(s.crs, "EPSG:25830");
    let rows = profile(&c.project.out_dir);
    assert!(
        rows.iter()
            .all(|r| r.5 == "dem" && !r.4 && r.3 >= c.survey.dem_accuracy_m)
    );
    // The 1 m DTM of the truth ground: the error is the bilinear
    // interpolation of a terrain whose road z steps every 0.5 m of axis
    // (synth takes the nearest axis sample) — about a centimetre.
    let rmse = z_rmse(&dir, &rows);
    assert!(rmse < 0.02, "z RMSE {rmse} m");
    let meta: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(c.project.out_dir.join("ingest.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        meta["dem"]["stations_dem"].as_u64(),
        Some(s.stations as u64),
        "{meta}"
    );
    eprintln!(
        "DTM alone: {} stations, z RMSE {rmse:.4} m against the truth",
        s.stations
    );
}

#[test]
fn a_cloud_with_a_missing_tile_takes_the_dtm_where_it_has_no_ground() {
    let dir = scratch("mixed");
    let mut c = synth(&dir);
    // The road's first 300 m run along y = 4 474 000, a tile edge: without
    // the southern tiles the cloud is one-sided there.
    let mut removed = 0;
    for e in std::fs::read_dir(dir.join("survey")).unwrap() {
        let p = e.unwrap().path();
        if p.to_string_lossy().ends_with("_4473000.laz") {
            std::fs::remove_file(p).unwrap();
            removed += 1;
        }
    }
    assert!(removed > 0);
    c.survey.dem = vec![dir.join("survey/dtm.tif").display().to_string()];
    let out = evroute::survey::stage::run(&c, |_| {}).unwrap();
    let s = &out.summary;
    let d = s.dem.unwrap();
    assert!(d.stations_cloud > 100 && d.stations_dem > 20, "{d:?}");
    assert_eq!(
        d.stations_cloud + d.stations_dem + s.filled_stations,
        s.stations
    );
    let rows = profile(&c.project.out_dir);
    let dem_rows = rows.iter().filter(|r| r.5 == "dem").count();
    let fit_rows = rows.iter().filter(|r| r.5 == "fit").count();
    assert_eq!((fit_rows, dem_rows), (d.stations_cloud, d.stations_dem));
    let rmse = z_rmse(&dir, &rows);
    assert!(rmse < 0.15, "z RMSE {rmse} m");
    eprintln!(
        "cloud {} + DTM {} stations, z RMSE {rmse:.4} m",
        d.stations_cloud, d.stations_dem
    );
    // Without the DTM those stations are filled (or the stage fails).
    c.survey.dem.clear();
    if let Ok(o) = evroute::survey::stage::run(&c, |_| {}) {
        assert!(
            o.summary.filled_stations >= d.stations_dem,
            "{:?}",
            o.summary
        );
    }
}

#[test]
fn a_whole_run_on_a_dtm_alone_reaches_the_report() {
    let dir = scratch("run");
    let mut c = synth(&dir);
    c.survey.point_clouds = Vec::new();
    c.survey.dem = vec![dir.join("survey/dtm.tif").display().to_string()];
    c.sections.reference = dir.join("survey/truth_sections.csv");
    c.driving.reference_time_s = 60.0;
    c.optimization.population = 12;
    c.optimization.max_generations = 5;
    let lines = evroute::pipeline::run(&c, true, &mut evroute::pipeline::Quiet).unwrap();
    let ingest = lines.iter().find(|l| l.stage == "ingest").unwrap();
    assert!(ingest.summary.contains("on the DTM"), "{}", ingest.summary);
    assert!(lines.iter().any(|l| l.stage == "validate" && !l.skipped));
    assert!(c.project.out_dir.join("report.html").exists());
}

#[test]
fn a_dtm_in_us_survey_feet_is_converted_to_metres() {
    // NAD83 / California zone 3 (ftUS): x, y and z in US survey feet
    // (ProjLinearUnits and VerticalUnits 9003); z = 120 + 0.05 dx + 0.02 dy ft.
    let dir = scratch("feet");
    let (x0, y0, cell) = (6_010_000.0, 2_110_000.0, 3.0);
    let (w, h) = (200u32, 120u32);
    let plane = |x: f64, y: f64| 120.0 + 0.05 * (x - x0) + 0.02 * (y - y0);
    let z: Vec<f32> = (0..h)
        .flat_map(|r| (0..w).map(move |c| (c, r)))
        .map(|(c, r)| plane(x0 + f64::from(c) * cell, y0 - f64::from(r) * cell) as f32)
        .collect();
    let spec = GeoTiffSpec {
        width: w,
        height: h,
        x0,
        y0,
        dx: cell,
        dy: -cell,
        raster_type: RasterType::PixelIsArea,
        epsg: Some(2227),
        geographic: false,
        xy_unit: Some(9003),
        z_unit: Some(9003),
        nodata: Some("-32767".into()),
        layout: Layout::Tiles(64, 64),
        transformation: false,
    };
    let tif = dir.join("dtm_ft.tif");
    write(&tif, &spec, &Samples::F32(z)).unwrap();
    let line = dir.join("line.csv");
    std::fs::write(
        &line,
        format!(
            "x,y\n{},{}\n{},{}\n",
            x0 + 30.0,
            y0 - 40.0,
            x0 + 450.0,
            y0 - 200.0
        ),
    )
    .unwrap();
    let mut c = Config::default();
    c.survey.point_clouds = Vec::new();
    c.survey.dem = vec![tif.display().to_string()];
    c.centerline.path = line;
    c.centerline.crs = "EPSG:2227".into();
    c.project.out_dir = dir.join("out");
    let s = evroute::survey::stage::run(&c, |_| {}).unwrap().summary;
    assert_eq!(s.horizontal_unit, "US survey foot");
    assert_eq!(s.vertical_factor, US_SURVEY_FOOT_M);
    assert!(
        s.vertical_unit.contains("declared by the file"),
        "{}",
        s.vertical_unit
    );
    let rows = profile(&c.project.out_dir);
    assert_eq!(rows.len(), s.stations);
    // The line is 449 ftUS (137 m) long: stations every 2 m.
    let expect_len = 420.0_f64.hypot(160.0) * US_SURVEY_FOOT_M;
    assert!(
        (s.length_m - expect_len).abs() < 1e-6,
        "{} {expect_len}",
        s.length_m
    );
    for r in &rows {
        let (xf, yf) = (r.0 / US_SURVEY_FOOT_M, r.1 / US_SURVEY_FOOT_M);
        let expect_m = plane(xf, yf) * US_SURVEY_FOOT_M;
        // profile.csv rounds x, y to 1 mm and z to 0.1 mm; f32 samples.
        assert!((r.2 - expect_m).abs() < 1e-3, "{r:?}: expected {expect_m}");
        assert_eq!(r.5, "dem");
    }
}

#[test]
fn a_geographic_dtm_drapes_in_the_utm_zone_of_its_centre() {
    // WGS 84 degrees near Madrid, 0.0001° cells (about 8.5 m × 11 m);
    // z = 600 + 900 (lon − lon0) + 1500 (lat − lat0), a plane in degrees.
    let dir = scratch("geographic");
    let (lon0, lat0, cell) = (-3.71, 40.42, 1e-4);
    let (w, h) = (120u32, 100u32);
    let plane = |lon: f64, lat: f64| 600.0 + 900.0 * (lon - lon0) + 1500.0 * (lat - lat0);
    let z: Vec<f64> = (0..h)
        .flat_map(|r| (0..w).map(move |c| (c, r)))
        .map(|(c, r)| plane(lon0 + f64::from(c) * cell, lat0 - f64::from(r) * cell))
        .collect();
    let spec = GeoTiffSpec {
        width: w,
        height: h,
        x0: lon0,
        y0: lat0,
        dx: cell,
        dy: -cell,
        raster_type: RasterType::PixelIsArea,
        epsg: Some(4326),
        geographic: true,
        xy_unit: None,
        z_unit: Some(9001),
        nodata: None,
        layout: Layout::Strips(8),
        transformation: false,
    };
    let tif = dir.join("dtm_wgs84.tif");
    write(&tif, &spec, &Samples::F64(z)).unwrap();
    let line = dir.join("line.geojson");
    let (a, b) = ((lon0 + 0.001, lat0 - 0.001), (lon0 + 0.009, lat0 - 0.007));
    std::fs::write(
        &line,
        format!(
            r#"{{"type":"LineString","coordinates":[[{},{}],[{},{}]]}}"#,
            a.0, a.1, b.0, b.1
        ),
    )
    .unwrap();
    let mut c = Config::default();
    c.survey.point_clouds = Vec::new();
    c.survey.dem = vec![tif.display().to_string()];
    c.centerline.path = line;
    c.project.out_dir = dir.join("out");
    let s = evroute::survey::stage::run(&c, |_| {}).unwrap().summary;
    assert_eq!(s.crs, "EPSG:32630", "{s:?}");
    assert_eq!(s.dem.unwrap().stations_dem, s.stations);
    // profile.geojson: (lon, lat) to 1e-8° and z to 1 mm.
    let g: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(c.project.out_dir.join("profile.geojson")).unwrap(),
    )
    .unwrap();
    let coords = g["features"][0]["geometry"]["coordinates"]
        .as_array()
        .unwrap();
    assert_eq!(coords.len(), s.stations);
    for p in coords {
        let (lon, lat, z) = (
            p[0].as_f64().unwrap(),
            p[1].as_f64().unwrap(),
            p[2].as_f64().unwrap(),
        );
        assert!(
            (z - plane(lon, lat)).abs() < 2e-3,
            "({lon}, {lat}): {z} against {}",
            plane(lon, lat)
        );
    }
}
