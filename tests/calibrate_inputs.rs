//! Telemetry input: logger layouts, GPX, and bad files that must end in an
//! error naming the file, row and column (never a panic).

mod common;

use evroute::Error;
use evroute::calibrate::telemetry::{Axis, Telemetry};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = common::temp_dir(&format!("calib-in-{name}"));
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn read_err(name: &str, text: &str) -> String {
    match Telemetry::read(&file(name, text)) {
        Ok(t) => panic!("{name} read: {:?}", t.samples.len()),
        Err(e) => {
            assert!(matches!(e, Error::Table { .. }), "{e:?}");
            e.to_string()
        }
    }
}

#[test]
fn motec_and_aim_style_exports_with_metadata_and_a_units_row() {
    // MoTeC-style: metadata lines, a header, then the units row.
    let motec = "\"Format\",\"MoTeC CSV File\"\n\"Venue\",\"Hill\"\n\n\"Time\",\"Distance\",\"Ground Speed\",\"G Force Lat\"\n\"s\",\"m\",\"km/h\",\"G\"\n0.0,0.0,0.0,0.0\n0.5,2.5,36.0,0.1\n1.0,10.0,72.0,0.5\n";
    let t = Telemetry::read(&file("motec.csv", motec)).unwrap();
    assert_eq!(t.axis, Axis::Distance);
    assert_eq!(t.samples.len(), 3);
    assert!((t.samples[2].v_ms - 20.0).abs() < 1e-12);
    assert!((t.samples[2].lat_accel_ms2.unwrap() - 0.5 * evroute::vehicle::G).abs() < 1e-12);
    // Semicolons and decimal commas, units in brackets, a time-only log.
    let semi = "Time [s];GPS Speed [mph];Altitude [ft]\n0,0;10,0;100\n1,0;10,0;101\n2,0;20,0;102\n";
    let t = Telemetry::read(&file("aim.csv", semi)).unwrap();
    assert_eq!(t.axis, Axis::Time);
    // 10 mph for 1 s, then the trapezoid of 10 and 20 mph.
    let mph = 0.447_04;
    assert!((t.samples[1].s_m - 10.0 * mph).abs() < 1e-12);
    assert!((t.samples[2].s_m - 25.0 * mph).abs() < 1e-12);
    assert!((t.samples[2].z_m.unwrap() - 102.0 * 0.3048).abs() < 1e-12);
    // RaceChrono-style: a names row, a units row and a sources row.
    let rc = "This file is created using RaceChrono\n\ntimestamp,distance_traveled,speed,lateral_acc\nunix time,m,km/h,G\n,calc,gps,acc\n1700000000.0,0.0,0.0,0.0\n1700000000.5,3.0,36.0,0.2\n1700000001.0,10.0,54.0,0.4\n";
    let t = Telemetry::read(&file("racechrono.csv", rc)).unwrap();
    assert_eq!(t.samples.len(), 3);
    assert_eq!(t.samples[2].t_s, Some(1.0));
    assert!((t.samples[2].v_ms - 15.0).abs() < 1e-12);
    // evroute's own out/trace.csv reads as a log.
    let trace = "s_m,t_s,v_ms,a_ms2,regime\n0.0,0.0,0.0,5.0,1\n1.0,0.6,3.1,5.0,1\n";
    assert_eq!(
        Telemetry::read(&file("trace.csv", trace)).unwrap().axis,
        Axis::Distance
    );
}

#[test]
fn gpx_with_speed_or_without() {
    // Points 0.001° of longitude apart on the equator: 111.195 m.
    let pt = |i: usize, speed: Option<f64>| {
        let ext = speed.map_or(String::new(), |v| {
            format!("<extensions><gpxtpx:TrackPointExtension><gpxtpx:speed>{v}</gpxtpx:speed></gpxtpx:TrackPointExtension></extensions>")
        });
        format!(
            "<trkpt lat=\"0\" lon=\"{}\"><ele>10</ele><time>2026-05-01T10:00:{:02}Z</time>{ext}</trkpt>",
            i as f64 * 0.001,
            i * 5
        )
    };
    let doc = |speed: bool| {
        let pts: String = (0..4).map(|i| pt(i, speed.then_some(22.0))).collect();
        format!(
            "<?xml version=\"1.0\"?><gpx version=\"1.1\" xmlns:gpxtpx=\"http://www.garmin.com/xmlschemas/TrackPointExtension/v1\"><trk><trkseg>{pts}</trkseg></trk></gpx>"
        )
    };
    let step = 6_371_008.8 * 0.001f64.to_radians();
    let t = Telemetry::read(&file("speed.gpx", &doc(true))).unwrap();
    assert_eq!(t.axis, Axis::Positions);
    assert!((t.samples[3].s_m - 3.0 * step).abs() < 1e-6);
    assert_eq!(t.samples[1].v_ms, 22.0);
    let t = Telemetry::read(&file("derived.gpx", &doc(false))).unwrap();
    assert!(
        (t.samples[1].v_ms - step / 5.0).abs() < 1e-9,
        "{}",
        t.samples[1].v_ms
    );
}

#[test]
fn bad_logs_name_the_row_column_and_fix() {
    let cases = [
        (
            "nounit.csv",
            "Distance,Speed (km/h)\n0,1\n1,2\n",
            &["row 1", "column 1", "no unit", "Distance (m)"][..],
        ),
        (
            "badunit.csv",
            "Distance (m),Speed (furlongs)\n0,1\n1,2\n",
            &["column 2", "furlongs", "km/h"][..],
        ),
        (
            "text.csv",
            "Distance (m),Speed (km/h)\n0,1\n1,fast\n",
            &["row 3", "column 2", "`Speed (km/h)`", "fast"][..],
        ),
        (
            "negative.csv",
            "Distance (m),Speed (m/s)\n0,1\n1,-2\n",
            &["row 3", "negative"][..],
        ),
        (
            "back.csv",
            "Distance (m),Speed (m/s)\n0,1\n5,2\n4,2\n",
            &["row 4", "backwards"][..],
        ),
        (
            "nan.csv",
            "Distance (m),Speed (m/s)\n0,1\n1,NaN\n",
            &["row 3", "finite"][..],
        ),
        (
            "noheader.csv",
            "a,b\n1,2\n",
            &["no header row", "Speed (km/h)"][..],
        ),
        (
            "short.csv",
            "Time (s),Speed (m/s)\n0,1\n",
            &["1 usable rows"][..],
        ),
        (
            "stuck.csv",
            "Time (s),Speed (m/s)\n0,1\n0,1\n",
            &["row 3", "increasing times"][..],
        ),
        (
            "lat.gpx",
            "<gpx><trk><trkseg><trkpt lat=\"95\" lon=\"0\"/></trkseg></trk></gpx>",
            &["line 1", "lat", "±90"][..],
        ),
        (
            "notime.gpx",
            "<gpx><trk><trkseg><trkpt lat=\"0\" lon=\"0\"/><trkpt lat=\"0\" lon=\"0.1\"/></trkseg></trk></gpx>",
            &["<speed> or <time>"][..],
        ),
        (
            "broken.gpx",
            "<gpx><trk><trkpt lat=\"0\"",
            &["not well-formed XML"][..],
        ),
    ];
    for (name, text, needles) in cases {
        let msg = read_err(name, text);
        assert!(msg.contains(name), "{name}: {msg}");
        for n in needles {
            assert!(msg.contains(n), "{name}: `{n}` missing from: {msg}");
        }
    }
}

#[test]
fn mutated_logs_never_panic() {
    let csv = "# a comment\nTime (s),Distance (km),Speed (km/h),Lateral acceleration (g),Elevation (m)\n0,0,0,0,100\n0.5,0.002,18,0.1,100.1\n1.0,0.008,36,0.2,100.2\n1.5,0.018,54,0.3,100.3\n";
    let gpx = "<?xml version=\"1.0\"?><gpx><trk><trkseg><trkpt lat=\"1\" lon=\"2\"><ele>3</ele><time>2026-01-01T00:00:00Z</time><speed>4</speed></trkpt><trkpt lat=\"1\" lon=\"2.001\"><time>2026-01-01T00:00:10Z</time><speed>5</speed></trkpt></trkseg></trk></gpx>";
    let alphabet = b"0123456789.,;-+eE \n\t\"#<>/=abcdgkmsTZ:()[]\xff";
    let mut rng = ChaCha8Rng::seed_from_u64(18);
    let dir = common::temp_dir("calib-fuzz");
    for (k, base) in [csv, gpx].iter().enumerate() {
        for i in 0..400 {
            let mut bytes = base.as_bytes().to_vec();
            for _ in 0..rng.random_range(1..6) {
                let at = rng.random_range(0..bytes.len());
                match rng.random_range(0..3) {
                    0 => bytes[at] = alphabet[rng.random_range(0..alphabet.len())],
                    1 => {
                        bytes.remove(at);
                    }
                    _ => bytes.insert(at, alphabet[rng.random_range(0..alphabet.len())]),
                }
            }
            let p = dir.join(format!("m{k}_{i}.{}", if k == 0 { "csv" } else { "gpx" }));
            std::fs::write(&p, &bytes).unwrap();
            if let Ok(t) = Telemetry::read(&p) {
                assert!(
                    t.samples
                        .iter()
                        .all(|s| s.s_m.is_finite() && s.v_ms.is_finite() && s.v_ms >= 0.0)
                );
            }
        }
    }
}
