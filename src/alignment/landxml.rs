//! `out/alignment.xml`: the alignment as LandXML 1.2, for road-design
//! software, and its reader.
//!
//! Written: `<LandXML>` (version, date, time) with metric `<Units>`
//! (radians), an `<Application>`, and `<Alignments><Alignment name length
//! staStart>` holding `<CoordGeom>` and `<Profile><ProfAlign>`:
//! * a line is `<Line staStart length>` with `<Start>`, `<End>`;
//! * an arc is `<Curve crvType="arc" rot radius length staStart>` with
//!   `<Start>`, `<Center>`, `<End>`;
//! * a clothoid is `<Spiral spiType="clothoid" rot radiusStart radiusEnd
//!   length staStart>` with `<Start>`, `<PI>`, `<End>`; a radius of a line
//!   end is `INF`. A Spiral has one sense of rotation, so a clothoid
//!   through an inflection is written as two Spirals meeting at κ = 0 (the
//!   same curve, so it reads back as the same road);
//! * the profile is a chain of `<PVI>` (station, elevation) with a
//!   `<ParaCurve length>` for each vertical curve, its PVI where the two
//!   tangents meet (the curve's middle: a symmetric parabola).
//!
//! Points are "northing easting" (y x), as LandXML orders them. `rot` is
//! `ccw` for a left turn (κ > 0). Numbers are written in Rust's shortest
//! exact form, so a reading gives back the same lengths and radii.
//! Element and attribute names follow the LandXML 1.2 schema.

use std::fmt::Write as _;
use std::path::Path;

use super::xmltree::{self, Element, bad, escape, number, parse_number};
use super::{Alignment, PlanElement, PlanKind, StartPose, VerticalElement};
use crate::error::{Error, Result};
use crate::io::atomic_write;

/// Writes `alignment` to `path` as LandXML 1.2, under `name`.
pub fn write(path: &Path, alignment: &Alignment, name: &str) -> Result<()> {
    atomic_write(path, to_string(alignment, name).as_bytes())
}

/// The LandXML document [`write`] writes.
pub fn to_string(alignment: &Alignment, name: &str) -> String {
    let (date, time) = xmltree::stamp();
    let name = escape(name);
    let mut out = String::new();
    let _ = write!(
        out,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <LandXML xmlns=\"http://www.landxml.org/schema/LandXML-1.2\" \
         xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" \
         xsi:schemaLocation=\"http://www.landxml.org/schema/LandXML-1.2 \
         http://www.landxml.org/schema/LandXML-1.2/LandXML-1.2.xsd\" \
         version=\"1.2\" date=\"{date}\" time=\"{time}\">\n\
         \x20 <Units>\n\
         \x20   <Metric areaUnit=\"squareMeter\" linearUnit=\"meter\" volumeUnit=\"cubicMeter\" \
         temperatureUnit=\"celsius\" pressureUnit=\"milliBars\" angularUnit=\"radians\" \
         directionUnit=\"radians\"/>\n\
         \x20 </Units>\n\
         \x20 <Application name=\"evroute\" version=\"{}\"/>\n\
         \x20 <Alignments name=\"{name}\">\n\
         \x20   <Alignment name=\"{name}\" length=\"{}\" staStart=\"0\">\n\
         \x20     <CoordGeom>\n",
        env!("CARGO_PKG_VERSION"),
        alignment.length_m(),
    );
    for (k, e) in alignment.plan().iter().enumerate() {
        for piece in split_at_inflection(e) {
            write_plan_element(&mut out, alignment, k, &piece);
        }
    }
    out.push_str("      </CoordGeom>\n");
    let _ = writeln!(out, "      <Profile name=\"{name}\">");
    let _ = writeln!(out, "        <ProfAlign name=\"{name}\">");
    for pvi in pvis(alignment.profile()) {
        match pvi.curve_length_m {
            Some(l) => {
                let _ = writeln!(
                    out,
                    "          <ParaCurve length=\"{l}\">{} {}</ParaCurve>",
                    pvi.s_m, pvi.z_m
                );
            }
            None => {
                let _ = writeln!(out, "          <PVI>{} {}</PVI>", pvi.s_m, pvi.z_m);
            }
        }
    }
    out.push_str(
        "        </ProfAlign>\n      </Profile>\n    </Alignment>\n  </Alignments>\n</LandXML>\n",
    );
    out
}

/// A clothoid whose curvature changes sign, as the two pieces either side
/// of κ = 0; any other element as it is.
fn split_at_inflection(e: &PlanElement) -> Vec<PlanElement> {
    let (k0, k1) = (e.curvature_ini_per_m, e.curvature_final_per_m);
    let u = e.length_m * k0 / (k0 - k1);
    // A piece under a micrometre is not worth a Spiral: its far end's
    // curvature is then negligible and is written as INF.
    if !(k0 * k1 < 0.0 && u > 1e-6 && e.length_m - u > 1e-6) {
        return vec![*e];
    }
    vec![
        PlanElement {
            length_m: u,
            curvature_final_per_m: 0.0,
            ..*e
        },
        PlanElement {
            s_ini_m: e.s_ini_m + u,
            length_m: e.length_m - u,
            curvature_ini_per_m: 0.0,
            curvature_final_per_m: k1,
        },
    ]
}

/// A LandXML point: "northing easting".
fn point(x: f64, y: f64) -> String {
    format!("{y} {x}")
}

fn radius(k: f64) -> String {
    if k == 0.0 {
        "INF".into()
    } else {
        format!("{}", 1.0 / k.abs())
    }
}

/// Appends one `<Line>`, `<Curve>` or `<Spiral>`; `k` is the element's
/// index in the plan (its start pose is chained from there).
fn write_plan_element(out: &mut String, a: &Alignment, k: usize, e: &PlanElement) {
    let start = a.pose_on_element(k, e.s_ini_m);
    let end = a.pose_on_element(k, e.s_final_m());
    let (p0, p1) = (point(start.0, start.1), point(end.0, end.1));
    let (s, l) = (e.s_ini_m, e.length_m);
    let rot = if e.curvature_ini_per_m + e.curvature_final_per_m > 0.0 {
        "ccw"
    } else {
        "cw"
    };
    match e.kind() {
        PlanKind::Line => {
            let _ = writeln!(
                out,
                "        <Line staStart=\"{s}\" length=\"{l}\"><Start>{p0}</Start><End>{p1}</End></Line>"
            );
        }
        PlanKind::Arc => {
            let r = 1.0 / e.curvature_ini_per_m;
            let (sin, cos) = start.2.sin_cos();
            let centre = point(start.0 - r * sin, start.1 + r * cos);
            let _ = writeln!(
                out,
                "        <Curve crvType=\"arc\" rot=\"{rot}\" radius=\"{}\" length=\"{l}\" staStart=\"{s}\"><Start>{p0}</Start><Center>{centre}</Center><End>{p1}</End></Curve>",
                r.abs()
            );
        }
        PlanKind::Clothoid => {
            let pi = tangent_intersection(start, end);
            let _ = writeln!(
                out,
                "        <Spiral spiType=\"clothoid\" rot=\"{rot}\" radiusStart=\"{}\" radiusEnd=\"{}\" length=\"{l}\" staStart=\"{s}\"><Start>{p0}</Start><PI>{}</PI><End>{p1}</End></Spiral>",
                radius(e.curvature_ini_per_m),
                radius(e.curvature_final_per_m),
                point(pi.0, pi.1)
            );
        }
    }
}

/// Where the start and end tangents meet (the spiral's PI): P₀ + t·d₀ =
/// P₁ − u·d₁ solved by Cramer's rule; the chord's midpoint when the
/// tangents are parallel (no turn).
fn tangent_intersection(p0: (f64, f64, f64), p1: (f64, f64, f64)) -> (f64, f64) {
    let (d0, d1) = (p0.2.sin_cos(), p1.2.sin_cos());
    let (d0, d1) = ((d0.1, d0.0), (d1.1, d1.0));
    let det = d0.0 * d1.1 - d0.1 * d1.0;
    if det.abs() < 1e-9 {
        return (0.5 * (p0.0 + p1.0), 0.5 * (p0.1 + p1.1));
    }
    let (rx, ry) = (p1.0 - p0.0, p1.1 - p0.1);
    let t = (rx * d1.1 - ry * d1.0) / det;
    (p0.0 + t * d0.0, p0.1 + t * d0.1)
}

/// A vertical point of intersection, with the length of its parabolic
/// curve if it has one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pvi {
    /// Chainage (m).
    pub s_m: f64,
    /// Elevation of the tangents' intersection (m).
    pub z_m: f64,
    /// Length of the symmetric parabola centred here (m), if any.
    pub curve_length_m: Option<f64>,
}

/// The profile as PVIs: its ends; a PVI at each joint where the grade
/// breaks or both sides are constant grades; each vertical curve's PVI at
/// its middle, on its entry tangent (z₀ + g₀L/2).
pub fn pvis(profile: &[VerticalElement]) -> Vec<Pvi> {
    let mut out = Vec::new();
    let corner = |s_m, z_m| Pvi {
        s_m,
        z_m,
        curve_length_m: None,
    };
    let first = &profile[0];
    out.push(corner(first.s_ini_m, first.z_ini_m));
    for (k, v) in profile.iter().enumerate() {
        if v.is_vertical_curve() {
            out.push(Pvi {
                s_m: v.s_ini_m + 0.5 * v.length_m,
                z_m: v.z_ini_m + 0.5 * v.grade_ini * v.length_m,
                curve_length_m: Some(v.length_m),
            });
        }
        let Some(next) = profile.get(k + 1) else {
            out.push(corner(v.s_final_m(), v.z_final_m()));
            break;
        };
        let smooth = v.grade_final == next.grade_ini;
        if !smooth || !(v.is_vertical_curve() || next.is_vertical_curve()) {
            out.push(corner(next.s_ini_m, next.z_ini_m));
        }
    }
    out
}

/// The profile a chain of PVIs describes: tangents between them, each
/// curve from s − L/2 to s + L/2 between the grades either side. Tangents
/// shorter than 1 µm (a curve meeting its neighbour) are dropped.
pub fn profile_from_pvis(pvis: &[Pvi]) -> std::result::Result<Vec<VerticalElement>, String> {
    if pvis.len() < 2 {
        return Err("the profile needs at least two PVIs".into());
    }
    let grade = |i: usize| (pvis[i + 1].z_m - pvis[i].z_m) / (pvis[i + 1].s_m - pvis[i].s_m);
    let mut out = Vec::new();
    let mut s = pvis[0].s_m;
    let tangent = |out: &mut Vec<VerticalElement>, from: f64, to: f64, i: usize| {
        if to - from > 1e-6 {
            let g = grade(i);
            out.push(VerticalElement {
                s_ini_m: from,
                length_m: to - from,
                z_ini_m: pvis[i].z_m + g * (from - pvis[i].s_m),
                grade_ini: g,
                grade_final: g,
            });
        }
    };
    for i in 1..pvis.len() {
        if !(pvis[i].s_m > pvis[i - 1].s_m) {
            return Err(format!("PVI {} is not after PVI {} in station", i + 1, i));
        }
        let half = pvis[i].curve_length_m.map_or(0.0, |l| 0.5 * l);
        if half > 0.0 && i + 1 == pvis.len() {
            return Err("the last PVI has a curve: the profile must end on a tangent".into());
        }
        if pvis[i].s_m - half < s - 1e-6 {
            return Err(format!(
                "the curve at PVI {} overlaps the one before it",
                i + 1
            ));
        }
        tangent(&mut out, s, pvis[i].s_m - half, i - 1);
        if half > 0.0 {
            let (g0, g1) = (grade(i - 1), grade(i));
            out.push(VerticalElement {
                s_ini_m: pvis[i].s_m - half,
                length_m: 2.0 * half,
                z_ini_m: pvis[i].z_m - g0 * half,
                grade_ini: g0,
                grade_final: g1,
            });
        }
        s = pvis[i].s_m + half;
    }
    Ok(out)
}

/// Reads the first alignment of a LandXML file (plan and profile; a file
/// with no profile reads as level at z = 0).
pub fn read(path: &Path) -> Result<Alignment> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let root = xmltree::parse(path, &bytes)?;
    let Some(alignment) = root.find("Alignment") else {
        return Err(bad(
            path,
            &root,
            "no <Alignment> element: expected LandXML 1.2 with <Alignments><Alignment>".into(),
        ));
    };
    let sta0 = alignment
        .attr("staStart")
        .and_then(parse_number)
        .unwrap_or(0.0);
    let Some(geom) = alignment.child("CoordGeom") else {
        return Err(bad(
            path,
            alignment,
            "no <CoordGeom>: the alignment has no plan".into(),
        ));
    };
    let (start, plan) = read_plan(path, geom)?;
    let profile = match alignment.find("ProfAlign") {
        Some(prof) => Some(read_profile(path, prof, sta0)?),
        None => None,
    };
    xmltree::assemble(path, start, plan, profile, "alignment")
}

fn read_plan(path: &Path, geom: &Element) -> Result<(StartPose, Vec<PlanElement>)> {
    let mut plan: Vec<PlanElement> = Vec::new();
    let mut start = None;
    for e in &geom.children {
        if let Some(kind) = e.attr("spiType").filter(|t| *t != "clothoid") {
            return Err(bad(
                path,
                e,
                format!("spiType \"{kind}\": only clothoids are read"),
            ));
        }
        let p0 = read_point(path, e, "Start")?;
        let sense = match e.attr("rot") {
            Some("ccw") => 1.0,
            Some("cw") => -1.0,
            _ if e.name == "Line" => 0.0,
            other => {
                return Err(bad(
                    path,
                    e,
                    format!("rot = {other:?}: expected \"cw\" or \"ccw\""),
                ));
            }
        };
        let (length_m, k0, k1, heading) = match e.name.as_str() {
            "Line" => {
                let p1 = read_point(path, e, "End")?;
                let length = match e.attr("length") {
                    Some(_) => number(path, e, "length")?,
                    None => (p1.0 - p0.0).hypot(p1.1 - p0.1),
                };
                (length, 0.0, 0.0, (p1.1 - p0.1).atan2(p1.0 - p0.0))
            }
            "Curve" => {
                let r = number(path, e, "radius")?;
                let c = read_point(path, e, "Center")?;
                let k = sense / r;
                let heading = (p0.1 - c.1).atan2(p0.0 - c.0) + sense * std::f64::consts::FRAC_PI_2;
                (number(path, e, "length")?, k, k, heading)
            }
            "Spiral" => {
                let pi = read_point(path, e, "PI")?;
                let k = |key: &str| -> Result<f64> {
                    match e.attr(key) {
                        Some(v)
                            if v.eq_ignore_ascii_case("INF")
                                || v.eq_ignore_ascii_case("infinity") =>
                        {
                            Ok(0.0)
                        }
                        _ => Ok(sense / number(path, e, key)?),
                    }
                };
                (
                    number(path, e, "length")?,
                    k("radiusStart")?,
                    k("radiusEnd")?,
                    (pi.1 - p0.1).atan2(pi.0 - p0.0),
                )
            }
            other => {
                return Err(bad(
                    path,
                    e,
                    format!("<{other}> is not read: expected <Line>, <Curve> or <Spiral>"),
                ));
            }
        };
        if !(length_m > 0.0) {
            return Err(bad(
                path,
                e,
                format!("length {length_m} m: expected a positive length"),
            ));
        }
        start.get_or_insert(StartPose {
            x_m: p0.0,
            y_m: p0.1,
            heading_rad: heading,
        });
        let s_ini_m = plan.last().map_or(0.0, PlanElement::s_final_m);
        plan.push(PlanElement {
            s_ini_m,
            length_m,
            curvature_ini_per_m: k0,
            curvature_final_per_m: k1,
        });
    }
    let start = start.ok_or_else(|| bad(path, geom, "<CoordGeom> holds no element".into()))?;
    Ok((start, plan))
}

/// (x, y) of child `name`, written "northing easting".
fn read_point(path: &Path, e: &Element, name: &str) -> Result<(f64, f64)> {
    let p = e
        .child(name)
        .ok_or_else(|| bad(path, e, format!("no <{name}> point")))?;
    let v: Vec<f64> = p.text.split_whitespace().filter_map(parse_number).collect();
    if v.len() < 2 {
        return Err(bad(
            path,
            p,
            format!("\"{}\": expected \"northing easting\"", p.text),
        ));
    }
    Ok((v[1], v[0]))
}

fn read_profile(path: &Path, prof: &Element, sta0: f64) -> Result<Vec<VerticalElement>> {
    let mut pvis = Vec::new();
    for e in &prof.children {
        let curve_length_m = match e.name.as_str() {
            "PVI" => None,
            "ParaCurve" => Some(number(path, e, "length")?),
            other => {
                return Err(bad(
                    path,
                    e,
                    format!("<{other}> is not read: expected <PVI> or <ParaCurve>"),
                ));
            }
        };
        let v: Vec<f64> = e.text.split_whitespace().filter_map(parse_number).collect();
        if v.len() < 2 {
            return Err(bad(
                path,
                e,
                format!("\"{}\": expected \"station elevation\"", e.text),
            ));
        }
        pvis.push(Pvi {
            s_m: v[0] - sta0,
            z_m: v[1],
            curve_length_m,
        });
    }
    profile_from_pvis(&pvis).map_err(|m| bad(path, prof, m))
}
