//! The report's figures: the route, the profile against the reference,
//! the chosen design's speed and regimes, and the final front.

use plotters::style::RGBColor;

use super::plots::{self, Line, classed, lines, lines_marked, scatter};
use super::{Figure, Inputs};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::track::SectionTable;

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const RED: RGBColor = RGBColor(214, 39, 40);
const GREY: RGBColor = RGBColor(150, 150, 150);

/// Step function of a section table: (s, value) at both ends of each section.
fn steps(t: &SectionTable, f: impl Fn(&crate::track::Section) -> f64) -> Vec<(f64, f64)> {
    let s0 = t.sections[0].x_ini_m;
    t.sections
        .iter()
        .flat_map(|s| [(s.x_ini_m - s0, f(s)), (s.x_final_m - s0, f(s))])
        .collect()
}

/// The route by section type over the tiles' footprints.
pub(super) fn route_figures(config: &Config, inp: &Inputs) -> Vec<Figure> {
    let mut out: Vec<Figure> = Vec::new();
    let (profile, extracted) = (&inp.profile, &inp.extracted);
    // 1. The route, coloured by section type.
    let mut kinds: Vec<plots::Class> = vec![
        ("straight", GREY, Vec::new()),
        ("left curve", BLUE, Vec::new()),
        ("right curve", RED, Vec::new()),
    ];
    for (i, &s) in profile[0].iter().enumerate() {
        let k = extracted
            .sections
            .iter()
            .find(|x| s >= x.x_ini_m && s <= x.x_final_m)
            .map_or(0, |x| match x.radius_m {
                None => 0,
                Some(r) if r > 0.0 => 1,
                _ => 2,
            });
        kinds[k].2.push((profile[1][i], profile[2][i]));
    }
    // The point-cloud footprint: tile bounds, when the tiles are in metres
    // (their CRS is then the working frame of the profile).
    let mut footprint = Vec::new();
    if let Ok(paths) = crate::survey::las::expand(&config.survey.point_clouds) {
        for p in paths {
            if let Ok(t) = crate::survey::las::Tile::open(&p)
                && t.crs
                    .as_ref()
                    .is_some_and(|c| !c.is_geographic() && c.to_meter() == 1.0)
                // A metre EPSG code whose file declares feet (mvk-thin.las)
                // is not in metres either.
                && t.declared.xy_unit.as_ref().is_none_or(|u| u.m_per_unit == 1.0)
            {
                let b = t.bounds;
                // Dense outline points so the class plot draws the rectangle.
                for k in 0..=40 {
                    let f = f64::from(k) / 40.0;
                    footprint.push((b[0] + f * (b[2] - b[0]), b[1]));
                    footprint.push((b[0] + f * (b[2] - b[0]), b[3]));
                    footprint.push((b[0], b[1] + f * (b[3] - b[1])));
                    footprint.push((b[2], b[1] + f * (b[3] - b[1])));
                }
            }
        }
    }
    if !footprint.is_empty() {
        kinds.insert(0, ("point-cloud tiles", RGBColor(200, 200, 200), footprint));
    }
    out.push((
        "route",
        "The route (working CRS, m) by extracted section type, over the point-cloud tile footprints",
        classed("Route", "easting (m)", "northing (m)", &kinds, (760, 560)),
    ));
    out
}

/// Elevation and curvature against the reference.
pub(super) fn profile_figures(inp: &Inputs) -> Vec<Figure> {
    let mut out: Vec<Figure> = Vec::new();
    let (profile, extracted, reference) = (&inp.profile, &inp.extracted, &inp.reference);
    let ref_steps = |f: &dyn Fn(&crate::track::Section) -> f64| {
        reference.as_ref().map_or(Vec::new(), |r| steps(r, f))
    };
    // 2. Elevation and curvature against chainage.
    let z_ext: Vec<(f64, f64)> = profile[0]
        .iter()
        .zip(&profile[3])
        .map(|(&s, &z)| (s, z))
        .collect();
    out.push((
        "elevation",
        "Elevation: draped profile against the reference table",
        lines(
            "Elevation",
            "chainage (m)",
            "z (m)",
            &[
                Line {
                    label: "draped profile",
                    points: z_ext,
                    color: BLUE,
                },
                Line {
                    label: "reference sections",
                    points: ref_steps(&|s| s.z_ini_m).into_iter().step_by(2).collect(),
                    color: ORANGE,
                },
            ],
            (760, 320),
            false,
        ),
    ));
    let curv = |t: &SectionTable| steps(t, |s| s.radius_m.map_or(0.0, |r| 1.0 / r));
    out.push((
        "curvature",
        "Curvature 1/R: extracted against reference (+ = left)",
        lines(
            "Curvature",
            "chainage (m)",
            "1/R (1/m)",
            &[
                Line {
                    label: "extracted",
                    points: curv(extracted),
                    color: BLUE,
                },
                Line {
                    label: "reference",
                    points: ref_steps(&|s| s.radius_m.map_or(0.0, |r| 1.0 / r)),
                    color: ORANGE,
                },
            ],
            (760, 320),
            false,
        ),
    ));
    out
}

/// Speed of the chosen design, with its stops, and the first kilometre's regimes.
pub(super) fn speed_figures(config: &Config, inp: &Inputs) -> Vec<Figure> {
    let mut out: Vec<Figure> = Vec::new();
    let trace = &inp.trace;
    // 3. Speed against distance for the chosen design (Fig. 8).
    let v: Vec<(f64, f64)> = trace[0]
        .iter()
        .zip(&trace[2])
        .map(|(&s, &v)| (s, v * 3.6))
        .collect();
    // The stops (`track.stops`): the trace's rows at rest (regime 0), one
    // mark per stop.
    let mut stops: Vec<(f64, f64)> = trace[0]
        .iter()
        .zip(&trace[4])
        .filter(|&(_, &r)| r == 0.0)
        .map(|(&s, _)| (s, 0.0))
        .collect();
    stops.dedup();
    out.push((
        "speed",
        "Speed of the chosen design (the paper's Fig. 8)",
        lines_marked(
            "Speed",
            "distance (m)",
            "v (km/h)",
            &[Line {
                label: "v",
                points: v,
                color: BLUE,
            }],
            (!stops.is_empty()).then_some(("stops", stops.as_slice())),
            (760, 320),
            false,
        ),
    ));
    // 4. The first kilometre with regimes (Fig. 9).
    let detail = config.report.detail_length_m;
    let names = [
        "1 force-limited",
        "2 power-limited",
        "3 constant speed",
        "4 braking",
    ];
    let colors = [BLUE, GREEN, GREY, RED];
    let mut acc: Vec<plots::Class> = names
        .iter()
        .zip(colors)
        .map(|(n, c)| (*n, c, Vec::new()))
        .collect();
    let mut spd = acc.clone();
    for (i, &s) in trace[0].iter().enumerate() {
        let r = trace[4][i] as usize;
        if s <= detail && (1..=4).contains(&r) {
            acc[r - 1].2.push((s, trace[3][i]));
            spd[r - 1].2.push((s, trace[2][i] * 3.6));
        }
    }
    out.push((
        "regimes_accel",
        "Acceleration over the first kilometre by regime (Fig. 9)",
        classed("Acceleration", "distance (m)", "a (m/s²)", &acc, (760, 300)),
    ));
    out.push((
        "regimes_speed",
        "Speed over the first kilometre by regime (Fig. 9)",
        classed("Speed", "distance (m)", "v (km/h)", &spd, (760, 300)),
    ));
    out
}

/// The final front with the chosen design circled.
pub(super) fn pareto_figure(inp: &Inputs) -> Result<Figure> {
    let pareto_path = &inp.pareto_path;
    let trace = &inp.trace;
    // 5. The Pareto front.
    let pareto_text =
        std::fs::read_to_string(pareto_path).map_err(|e| Error::io(pareto_path, e))?;
    let header: Vec<String> = pareto_text
        .lines()
        .next()
        .unwrap_or("")
        .split(',')
        .map(String::from)
        .collect();
    let col = |name: &str| header.iter().position(|h| h == name);
    let (cx, cy) = (col("e_c_kwh").unwrap_or(0), col("t_final_s").unwrap_or(1));
    let pts: Vec<(f64, f64)> = pareto_text
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<f64> = l
                .split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect();
            Some((*f.get(cx)?, *f.get(cy)?))
        })
        .collect();
    let t_design = trace[1].last().copied().unwrap_or(f64::NAN);
    let e_design = trace[5].last().copied().unwrap_or(f64::NAN) / 3.6e6;
    Ok((
        "pareto",
        "Final front: e_c against t_final; the chosen design circled",
        scatter(
            "Pareto front",
            "e_c (kWh)",
            "t_final (s)",
            &pts,
            Some((e_design, t_design)),
            (760, 400),
        ),
    ))
}
