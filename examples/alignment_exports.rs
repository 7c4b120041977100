//! Writes the alignment exports of Table A1 and of a designed road (lines,
//! clothoids, arcs, an S-curve and vertical curves) to a directory, for
//! outside checkers (docs/ALIGNMENT.md):
//!
//! ```sh
//! cargo run --release --example alignment_exports -- /tmp/exports
//! ```

use evroute::alignment::{
    Alignment, PlanElement, StartPose, VerticalElement, geojson, landxml, opendrive,
};
use evroute::config::Config;
use evroute::track::{Finish, SectionTable};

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

fn main() -> evroute::Result<()> {
    let dir = std::path::PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "out/exports".into()),
    );
    let config = Config::default();
    let finish = Finish {
        x_m: config.track.finish_m,
        z_m: config.track.finish_z_m,
    };
    let table = SectionTable::read("data/appendix_a.csv".as_ref(), finish)?.table;
    let start = StartPose {
        x_m: 440_123.25,
        y_m: 4_474_321.5,
        heading_rad: 0.4,
    };
    let roads = [
        ("table_a1", Alignment::from_table(&table, start)?),
        ("designed", designed_road()),
    ];
    for (name, road) in &roads {
        landxml::write(&dir.join(format!("{name}.xml")), road, name)?;
        opendrive::write(&dir.join(format!("{name}.xodr")), road, name)?;
        geojson::write(&dir.join(format!("{name}.geojson")), road, None)?;
        println!(
            "{name}: {} plan elements, {:.1} m, written to {}",
            road.plan().len(),
            road.length_m(),
            dir.display()
        );
    }
    Ok(())
}
