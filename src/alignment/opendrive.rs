//! `out/road.xodr`: the alignment as one ASAM OpenDRIVE 1.7 road, for
//! driving simulators and viewers, and its reader.
//!
//! Written: `<OpenDRIVE>` with a `<header revMajor="1" revMinor="7">` and
//! one `<road>` whose `<planView>` holds a `<geometry s x y hdg length>` per
//! plan element with `<line/>`, `<arc curvature/>` or
//! `<spiral curvStart curvEnd/>` (OpenDRIVE's spiral is a clothoid with
//! signed curvatures, + = left, so one element holds an inflection too);
//! an `<elevationProfile>` of `<elevation s a b c d/>` (a grade that
//! continues the one before is not repeated), the cubic
//! a + b·ds + c·ds² + d·ds³ in ds from each element's start: a constant
//! grade or a vertical curve is exact with a = z₀, b = g₀,
//! c = (g₁ − g₀)/(2L), d = 0; and a minimal lane section, one 3.5 m driving
//! lane each side of the centre lane, so viewers open it.
//! Numbers are written in Rust's shortest exact form.

use std::fmt::Write as _;
use std::path::Path;

use super::xmltree::{self, Element, bad, escape, number};
use super::{Alignment, PlanElement, PlanKind, StartPose, VerticalElement};
use crate::error::{Error, Result};
use crate::io::atomic_write;

/// Width of each driving lane (m) until the road model gives one.
pub const LANE_WIDTH_M: f64 = 3.5;

/// Writes `alignment` to `path` as an OpenDRIVE road named `name`.
pub fn write(path: &Path, alignment: &Alignment, name: &str) -> Result<()> {
    atomic_write(path, to_string(alignment, name).as_bytes())
}

/// The OpenDRIVE document [`write`] writes.
pub fn to_string(alignment: &Alignment, name: &str) -> String {
    let (date, time) = xmltree::stamp();
    let name = escape(name);
    let length = alignment.length_m();
    let mut out = String::new();
    let _ = write!(
        out,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <OpenDRIVE>\n\
         \x20 <header revMajor=\"1\" revMinor=\"7\" name=\"{name}\" version=\"1\" \
         date=\"{date}T{time}\" vendor=\"evroute {}\"/>\n\
         \x20 <road name=\"{name}\" length=\"{length}\" id=\"1\" junction=\"-1\">\n\
         \x20   <link/>\n\
         \x20   <type s=\"0\" type=\"rural\"/>\n\
         \x20   <planView>\n",
        env!("CARGO_PKG_VERSION"),
    );
    for (k, e) in alignment.plan().iter().enumerate() {
        let (x, y, hdg) = alignment.element_pose(k);
        let _ = write!(
            out,
            "      <geometry s=\"{}\" x=\"{x}\" y=\"{y}\" hdg=\"{hdg}\" length=\"{}\">",
            e.s_ini_m, e.length_m
        );
        let _ = match e.kind() {
            PlanKind::Line => write!(out, "<line/>"),
            PlanKind::Arc => write!(out, "<arc curvature=\"{}\"/>", e.curvature_ini_per_m),
            PlanKind::Clothoid => write!(
                out,
                "<spiral curvStart=\"{}\" curvEnd=\"{}\"/>",
                e.curvature_ini_per_m, e.curvature_final_per_m
            ),
        };
        out.push_str("</geometry>\n");
    }
    out.push_str("    </planView>\n    <elevationProfile>\n");
    // The last record written while it is a constant grade: (s, a, b).
    let mut grade_record: Option<(f64, f64, f64)> = None;
    for v in alignment.profile() {
        // A grade continuing the one written before (Table A1 repeats some,
        // equal to its heights' rounding) would be a redundant record, which
        // checkers flag: extend that record while it stays within 10 µm.
        let continues = !v.is_vertical_curve()
            && grade_record.is_some_and(|(s, a, b)| {
                (b - v.grade_ini).abs() < 1e-6
                    && (a + b * (v.s_final_m() - s) - v.z_final_m()).abs() < 1e-5
            });
        if continues {
            continue;
        }
        grade_record = (!v.is_vertical_curve()).then_some((v.s_ini_m, v.z_ini_m, v.grade_ini));
        let c = (v.grade_final - v.grade_ini) / (2.0 * v.length_m);
        let _ = writeln!(
            out,
            "      <elevation s=\"{}\" a=\"{}\" b=\"{}\" c=\"{c}\" d=\"0\"/>",
            v.s_ini_m, v.z_ini_m, v.grade_ini
        );
    }
    out.push_str("    </elevationProfile>\n    <lateralProfile/>\n");
    out.push_str(&lanes());
    out.push_str("  </road>\n</OpenDRIVE>\n");
    out
}

/// One lane section: a driving lane each side of the centre line.
fn lanes() -> String {
    let lane = |id: i32| {
        format!(
            "          <lane id=\"{id}\" type=\"driving\" level=\"false\"><link/>\
             <width sOffset=\"0\" a=\"{LANE_WIDTH_M}\" b=\"0\" c=\"0\" d=\"0\"/>\
             <roadMark sOffset=\"0\" type=\"solid\" weight=\"standard\" color=\"standard\" width=\"0.12\"/></lane>\n"
        )
    };
    format!(
        "    <lanes>\n      <laneSection s=\"0\">\n\
         \x20       <left>\n{}        </left>\n\
         \x20       <center>\n          <lane id=\"0\" type=\"none\" level=\"false\"><link/>\
         <roadMark sOffset=\"0\" type=\"broken\" weight=\"standard\" color=\"standard\" width=\"0.12\"/></lane>\n\
         \x20       </center>\n\
         \x20       <right>\n{}        </right>\n\
         \x20     </laneSection>\n    </lanes>\n",
        lane(1),
        lane(-1)
    )
}

/// Reads the first road of an OpenDRIVE file: its plan view (line, arc,
/// spiral) and elevation profile (cubics with d = 0, or d so small it moves
/// no point by 0.1 mm; no profile reads as level at z = 0).
pub fn read(path: &Path) -> Result<Alignment> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let root = xmltree::parse(path, &bytes)?;
    let road = root
        .find("road")
        .ok_or_else(|| bad(path, &root, "no <road> element: expected OpenDRIVE".into()))?;
    let plan_view = road
        .child("planView")
        .ok_or_else(|| bad(path, road, "no <planView>: the road has no plan".into()))?;
    let (start, plan) = read_plan(path, plan_view)?;
    let length_m = plan.last().map_or(0.0, PlanElement::s_final_m);
    let profile = match road.child("elevationProfile") {
        Some(p) if p.child("elevation").is_some() => {
            Some(read_profile(path, p, plan[0].s_ini_m, length_m)?)
        }
        _ => None,
    };
    xmltree::assemble(path, start, plan, profile, "road")
}

/// The plan from `<geometry>` records, chained from the first one's pose
/// (chainage from its `s`, so a road whose s starts elsewhere reads from 0).
fn read_plan(path: &Path, plan_view: &Element) -> Result<(StartPose, Vec<PlanElement>)> {
    let mut plan: Vec<PlanElement> = Vec::new();
    let mut start = None;
    for g in plan_view.children_named("geometry") {
        let length_m = number(path, g, "length")?;
        if !(length_m > 0.0) {
            return Err(bad(
                path,
                g,
                format!("length {length_m} m: expected a positive length"),
            ));
        }
        let shape = g.children.first().ok_or_else(|| {
            bad(
                path,
                g,
                "empty <geometry>: expected <line/>, <arc/> or <spiral/>".into(),
            )
        })?;
        let (k0, k1) = match shape.name.as_str() {
            "line" => (0.0, 0.0),
            "arc" => {
                let k = number(path, shape, "curvature")?;
                (k, k)
            }
            "spiral" => (
                number(path, shape, "curvStart")?,
                number(path, shape, "curvEnd")?,
            ),
            other => {
                return Err(bad(
                    path,
                    shape,
                    format!("<{other}> is not read: expected <line/>, <arc/> or <spiral/>"),
                ));
            }
        };
        if start.is_none() {
            start = Some(StartPose {
                x_m: number(path, g, "x")?,
                y_m: number(path, g, "y")?,
                heading_rad: number(path, g, "hdg")?,
            });
        }
        let s_ini_m = plan.last().map_or(0.0, PlanElement::s_final_m);
        plan.push(PlanElement {
            s_ini_m,
            length_m,
            curvature_ini_per_m: k0,
            curvature_final_per_m: k1,
        });
    }
    let start =
        start.ok_or_else(|| bad(path, plan_view, "<planView> holds no <geometry>".into()))?;
    Ok((start, plan))
}

/// The profile from `<elevation>` records: each holds until the next one's
/// `s` (the last to the road's end), its grade linear (a parabola).
fn read_profile(path: &Path, p: &Element, s0: f64, length_m: f64) -> Result<Vec<VerticalElement>> {
    let records: Vec<&Element> = p.children_named("elevation").collect();
    let mut out = Vec::with_capacity(records.len());
    let mut s_first = None;
    for (i, e) in records.iter().enumerate() {
        let s = number(path, e, "s")?;
        let first = *s_first.get_or_insert(s);
        let s_rel = s - first + s0;
        let end = match records.get(i + 1) {
            Some(next) => number(path, next, "s")? - first + s0,
            None => length_m,
        };
        let l = end - s_rel;
        if !(l > 0.0) {
            return Err(bad(
                path,
                e,
                format!(
                    "s = {s}: expected each <elevation> after the one before and before the road's end"
                ),
            ));
        }
        let (a, b, c) = (
            number(path, e, "a")?,
            number(path, e, "b")?,
            number(path, e, "c")?,
        );
        let d = e.attr("d").map_or(Ok(0.0), |_| number(path, e, "d"))?;
        if (d * l * l * l).abs() > 1e-4 {
            return Err(bad(
                path,
                e,
                format!(
                    "d = {d}: a cubic elevation is not read (expected d = 0: grades and parabolic vertical curves)"
                ),
            ));
        }
        out.push(VerticalElement {
            s_ini_m: s_rel,
            length_m: l,
            z_ini_m: a,
            grade_ini: b,
            grade_final: b + 2.0 * c * l,
        });
    }
    Ok(out)
}
