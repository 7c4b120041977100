//! A logged run with gear shifts and driver variation, and what the plain
//! model's calibration makes of it (docs/VALIDATION.md, "Calibration from
//! telemetry"). Writes data/telemetry_example.csv (seed 18).
//!
//! ```sh
//! cargo run --release --example telemetry_driver
//! ```

use std::fmt::Write as _;

use evroute::calibrate::driver::{Driver, drive};
use evroute::calibrate::fit::Status;
use evroute::calibrate::telemetry::Sample;
use evroute::config::Config;
use evroute::track::{Finish, SectionTable};

fn csv(samples: &[Sample], seed: u64, what: &str) -> String {
    let mut text = format!(
        "# evroute data/telemetry_example.csv: a synthetic log of the paper's car on Appendix A ({what}),\n\
         # made by `cargo run --release --example telemetry_driver` (seed {seed}); 10 Hz, speed noise 0.1 m/s.\n\
         Time (s),Speed (km/h),Lateral acceleration (g),Elevation (m)\n"
    );
    for s in samples {
        let _ = writeln!(
            text,
            "{:.2},{:.3},{:.3},{:.2}",
            s.t_s.unwrap_or(0.0),
            s.v_ms * 3.6,
            s.lat_accel_ms2.unwrap_or(0.0) / evroute::vehicle::G,
            s.z_m.unwrap_or(0.0)
        );
    }
    text
}

fn report(
    label: &str,
    config: &Config,
    path: &std::path::Path,
    keys: Option<&[String]>,
) -> evroute::Result<()> {
    let out = evroute::calibrate::calibrate(config, path, None, keys)?;
    println!(
        "{label}: s = {:.3} m/s, RMS before {:.3} m/s",
        out.fit.residual_sd_ms, out.fit.rms_start_ms
    );
    for e in &out.fit.estimates {
        match (&e.status, e.sd) {
            (Status::NotIdentifiable(_), _) => {
                println!("  {:<32} not identifiable (kept {})", e.key, e.start)
            }
            (_, sd) => println!(
                "  {:<32} {:>10.5} ± {:<9.2e} truth {:>8.4}  bias {:+.2} %  ({:+.1} sd)",
                e.key,
                e.value,
                sd.unwrap_or(f64::NAN),
                e.start,
                100.0 * (e.value / e.start - 1.0),
                (e.value - e.start) / sd.unwrap_or(f64::NAN)
            ),
        }
    }
    for w in &out.warnings {
        println!("  warning: {w}");
    }
    Ok(())
}

fn main() -> evroute::Result<()> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut config = Config::default();
    config.project.out_dir = std::env::temp_dir().join("evroute-telemetry-driver");
    config.track.sections = root.join("data/appendix_a.csv");
    let table = SectionTable::read(
        &config.track.sections,
        Finish {
            x_m: config.track.finish_m,
            z_m: config.track.finish_z_m,
        },
    )?
    .table;
    let seed = 18;
    let human = Driver {
        grip_use: (0.85, 1.0),
        lift_s: 0.8,
        shift_speeds_ms: vec![70.0 / 3.6, 110.0 / 3.6, 150.0 / 3.6],
        shift_pause_s: 0.3,
        seed,
    };
    let cases = [
        ("the model's ideal driver", Driver::ideal(seed), "ideal"),
        (
            "grip use 85–100 % by section only",
            Driver {
                lift_s: 0.0,
                shift_speeds_ms: vec![],
                ..human.clone()
            },
            "grip",
        ),
        (
            "early lift (0.8 s) only",
            Driver {
                grip_use: (1.0, 1.0),
                shift_speeds_ms: vec![],
                ..human.clone()
            },
            "lift",
        ),
        (
            "shift pauses (0.3 s at 70, 110, 150 km/h) only",
            Driver {
                grip_use: (1.0, 1.0),
                lift_s: 0.0,
                ..human.clone()
            },
            "shift",
        ),
        (
            "all three: grip use, early lift, shift pauses",
            human.clone(),
            "human",
        ),
    ];
    std::fs::create_dir_all(&config.project.out_dir).ok();
    for (label, driver, tag) in cases {
        let samples = drive(&config, &table, &driver, 0.1, 0.1)?;
        let text = csv(&samples, seed, label);
        let path = if tag == "human" {
            root.join("data/telemetry_example.csv")
        } else {
            config.project.out_dir.join(format!("telemetry_{tag}.csv"))
        };
        evroute::io::atomic_write(&path, text.as_bytes())?;
        let t_end = samples.last().and_then(|s| s.t_s).unwrap_or(0.0);
        println!("\n{label}: {} samples, {t_end:.2} s", samples.len());
        report("default keys", &config, &path, None)?;
        let grip = [
            "track.mu_y".to_string(),
            "driving.max_braking_decel_ms2".to_string(),
        ];
        report("grip and brakes only", &config, &path, Some(&grip))?;
    }
    Ok(())
}
