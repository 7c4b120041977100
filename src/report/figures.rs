//! The report's figures: the route, the profile against the reference,
//! the road relocated in the cloud, the chosen design's speed and regimes,
//! and the final front.

use plotters::style::RGBColor;

use super::plots::{self, Axes, Line, Marks, classed, lines, scatter};
use super::{Figure, Inputs};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::track::SectionTable;

pub(super) const BLUE: RGBColor = RGBColor(31, 119, 180);
pub(super) const ORANGE: RGBColor = RGBColor(255, 127, 14);
pub(super) const GREEN: RGBColor = RGBColor(44, 160, 44);
pub(super) const RED: RGBColor = RGBColor(214, 39, 40);
const GREY: RGBColor = RGBColor(150, 150, 150);
const LIGHT_BLUE: RGBColor = RGBColor(158, 202, 225);

/// Width of every plot (px): the page's text column.
pub(super) const WIDTH_PX: u32 = 900;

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
    if inp.table_only.is_some() {
        // A section table has no plan position to draw.
        return out;
    }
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
    let footprints = tile_footprints(config);
    out.push((
        "route",
        "The route in the working CRS by extracted section type, over the point-cloud tiles' footprints (one metre the same on both axes)".into(),
        classed(
            &Axes {
                title: "Route",
                x_desc: "easting (m)",
                y_desc: "northing (m)",
                size: (WIDTH_PX, 640),
            },
            &kinds,
            ("point-cloud tile", &footprints),
            true,
        ),
    ));
    out
}

/// The bounds [x0, y0, x1, y1] of every configured tile whose CRS is the
/// profile's metre frame (a geographic or foot tile is not drawn): what
/// the route figure shows of the tiles, and so part of the report's key.
pub fn tile_footprints(config: &Config) -> Vec<[f64; 4]> {
    let Ok(paths) = crate::survey::las::expand(&config.survey.point_clouds) else {
        return Vec::new();
    };
    paths
        .iter()
        .filter_map(|p| crate::survey::las::Tile::open(p).ok())
        .filter(|t| {
            t.crs
                .as_ref()
                .is_some_and(|c| !c.is_geographic() && c.to_meter() == 1.0)
                // A metre EPSG code whose file declares feet (mvk-thin.las)
                // is not in metres either.
                && t.declared.xy_unit.as_ref().is_none_or(|u| u.m_per_unit == 1.0)
        })
        .map(|t| t.bounds)
        .collect()
}

/// Elevation and curvature against the reference.
pub(super) fn profile_figures(inp: &Inputs) -> Vec<Figure> {
    let mut out: Vec<Figure> = Vec::new();
    let (profile, extracted, reference) = (&inp.profile, &inp.extracted, &inp.reference);
    let ref_steps = |f: &dyn Fn(&crate::track::Section) -> f64| {
        reference.as_ref().map_or(Vec::new(), |r| steps(r, f))
    };
    let z_ext: Vec<(f64, f64)> = profile[0]
        .iter()
        .zip(&profile[3])
        .map(|(&s, &z)| (s, z))
        .collect();
    // The stations the drape interpolated (profile.csv filled = 1).
    let filled: Vec<(f64, f64)> = z_ext
        .iter()
        .zip(&inp.drape.filled)
        .filter(|&(_, &f)| f)
        .map(|(&p, _)| p)
        .collect();
    let versus = if reference.is_some() {
        "against the reference table"
    } else {
        "(no reference table)"
    };
    out.push((
        "elevation",
        match inp.table_only {
            Some(_) => "Elevation of the section table the design was optimized on".into(),
            None => {
                format!("Elevation: the draped profile {versus}; interpolated stations circled")
            }
        },
        lines(
            &Axes {
                title: &format!("Elevation {versus}"),
                x_desc: "chainage (m)",
                y_desc: "z (m)",
                size: (WIDTH_PX, 360),
            },
            &[
                Line {
                    label: "reference sections",
                    points: ref_steps(&|s| s.z_ini_m).into_iter().step_by(2).collect(),
                    color: ORANGE,
                },
                Line {
                    label: if inp.table_only.is_some() {
                        "section table"
                    } else {
                        "draped profile"
                    },
                    points: z_ext,
                    color: BLUE,
                },
            ],
            (!filled.is_empty()).then_some(Marks {
                label: "interpolated station",
                points: &filled,
            }),
            false,
        ),
    ));
    let curv = |t: &SectionTable| steps(t, |s| s.radius_m.map_or(0.0, |r| 1.0 / r));
    out.push((
        "curvature",
        "Curvature 1/R of the extracted sections against the reference's (+ = left turn)".into(),
        lines(
            &Axes {
                title: &format!("Curvature {versus}"),
                x_desc: "chainage (m)",
                y_desc: "1/R (1/m)",
                size: (WIDTH_PX, 360),
            },
            // The reference below, so that the extracted line shows where
            // they agree.
            &[
                Line {
                    label: "reference",
                    points: ref_steps(&|s| s.radius_m.map_or(0.0, |r| 1.0 / r)),
                    color: ORANGE,
                },
                Line {
                    label: "extracted",
                    points: curv(extracted),
                    color: BLUE,
                },
            ],
            None,
            false,
        ),
    ));
    out
}

/// The relocated road along the given centerline's chainage: the axis's
/// offset with its ±2σ band and the stretches the cloud did not show,
/// and the carriageway's width (out/road.csv; none without it).
pub(super) fn road_figures(inp: &Inputs) -> Vec<Figure> {
    let Some(road) = &inp.road_csv else {
        return Vec::new();
    };
    let (s, offset, width, sd, seen) = (&road[0], &road[1], &road[2], &road[3], &road[4]);
    let along = |f: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        (0..s.len()).map(|i| (s[i], f(i))).collect()
    };
    let unseen: Vec<(f64, f64)> = (0..s.len())
        .filter(|&i| seen[i] == 0.0)
        .map(|i| (s[i], offset[i]))
        .collect();
    let offset_svg = lines(
        &Axes {
            title: "Relocated axis: offset from the given centerline",
            x_desc: "chainage (m)",
            y_desc: "offset (m, + = left)",
            size: (WIDTH_PX, 360),
        },
        &[
            Line {
                label: "±2σ",
                points: along(&|i| offset[i] + 2.0 * sd[i]),
                color: LIGHT_BLUE,
            },
            Line {
                label: "",
                points: along(&|i| offset[i] - 2.0 * sd[i]),
                color: LIGHT_BLUE,
            },
            Line {
                label: "axis offset",
                points: along(&|i| offset[i]),
                color: BLUE,
            },
        ],
        (!unseen.is_empty()).then_some(Marks {
            label: "not seen by the cloud",
            points: &unseen,
        }),
        false,
    );
    let width_svg = lines(
        &Axes {
            title: "Carriageway width found in the cloud",
            x_desc: "chainage (m)",
            y_desc: "width (m)",
            size: (WIDTH_PX, 320),
        },
        &[Line {
            label: "width",
            points: along(&|i| width[i]),
            color: GREEN,
        }],
        None,
        false,
    );
    vec![
        (
            "road_offset",
            "The road's axis found in the cloud, as an offset from the given centerline along its chainage, with its ±2σ band (road.csv lateral_sd_m); red circles where the cloud did not show the road and the axis falls back to the line".into(),
            offset_svg,
        ),
        (
            "road_width",
            "The carriageway's width between the edges found in the cloud (road.csv width_m)".into(),
            width_svg,
        ),
    ]
}

/// Speed of the chosen design, with its stops, and the first kilometre's regimes.
pub(super) fn speed_figures(config: &Config, inp: &Inputs) -> Vec<Figure> {
    let mut out: Vec<Figure> = Vec::new();
    let trace = &inp.trace;
    // Speed against distance for the chosen design (Fig. 8).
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
        if stops.is_empty() {
            "Speed of the chosen design along the road (the paper's Fig. 8)".into()
        } else {
            "Speed of the chosen design along the road (the paper's Fig. 8); its stops (track.stops) circled".into()
        },
        lines(
            &Axes {
                title: "Speed of the chosen design",
                x_desc: "distance (m)",
                y_desc: "v (km/h)",
                size: (WIDTH_PX, 360),
            },
            &[Line {
                label: "v",
                points: v,
                color: BLUE,
            }],
            (!stops.is_empty()).then_some(Marks {
                label: "stop",
                points: &stops,
            }),
            false,
        ),
    ));
    // The first kilometre with regimes (Fig. 9).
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
    let first = format!(
        "over the first {} m by regime (the paper's Fig. 9)",
        super::fmt::sig(detail, 4)
    );
    let detail_axes = |title: &'static str, y_desc: &'static str| Axes {
        title,
        x_desc: "distance (m)",
        y_desc,
        size: (WIDTH_PX, 340),
    };
    out.push((
        "regimes_accel",
        format!("Acceleration {first}"),
        classed(
            &detail_axes("Acceleration by regime", "a (m/s²)"),
            &acc,
            ("", &[]),
            false,
        ),
    ));
    out.push((
        "regimes_speed",
        format!("Speed {first}"),
        classed(
            &detail_axes("Speed by regime", "v (km/h)"),
            &spd,
            ("", &[]),
            false,
        ),
    ));
    out
}

/// The final front with the chosen design circled.
pub(super) fn pareto_figure(inp: &Inputs) -> Result<Figure> {
    let pareto_path = &inp.pareto_path;
    let trace = &inp.trace;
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
        "NSGA-II's final front: e_c against t_final of each member (pareto.csv); the chosen design circled".into(),
        scatter(
            &Axes {
                title: "Final front",
                x_desc: "e_c (kWh)",
                y_desc: "t_final (s)",
                size: (WIDTH_PX, 420),
            },
            &pts,
            Some((e_design, t_design)),
        ),
    ))
}
