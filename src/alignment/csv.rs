//! `alignment.csv`: an [`Alignment`] as one table, written and read back.
//!
//! Layout (DESIGN.md "Alignment"):
//!
//! ```text
//! # evroute alignment v1: start_x_m=440000,start_y_m=4474000,start_heading_rad=0
//! element,s_ini_m,length_m,curvature_ini_1pm,curvature_final_1pm,grade_ini,grade_final,
//!   s_ini_m_sd,length_m_sd,curvature_ini_1pm_sd,curvature_final_1pm_sd,grade_ini_sd,
//!   grade_final_sd,plan_element,profile_element,z_ini_m
//! ```
//!
//! One row per piece of the union of the plan's and the profile's
//! breakpoints, so that within a row both curvature and grade are linear in
//! chainage. `element` is the kind of the plan element the piece lies in.
//! `plan_element` and `profile_element` (1-based) say which elements a
//! piece belongs to, so the reader joins the pieces of one element back
//! into it; `z_ini_m` is the elevation at the piece's start. The first line,
//! a `#` comment, holds the start pose. Numbers are written in Rust's
//! shortest round-trip form, so reading gives back every start, curvature,
//! grade and elevation bit for bit; an element split into pieces gets its
//! length back as a sum, exact to rounding (≈ 1e-13 m on a 10 km road).
//! The `*_sd` columns are empty where the standard deviation is unknown
//! (every truth file).

use std::fmt::Write as _;
use std::path::Path;

use super::{Alignment, PlanElement, StartPose, VerticalElement};
use crate::error::{Error, Result};
use crate::io::atomic_write;

/// The column names, in order.
pub const COLUMNS: [&str; 16] = [
    "element",
    "s_ini_m",
    "length_m",
    "curvature_ini_1pm",
    "curvature_final_1pm",
    "grade_ini",
    "grade_final",
    "s_ini_m_sd",
    "length_m_sd",
    "curvature_ini_1pm_sd",
    "curvature_final_1pm_sd",
    "grade_ini_sd",
    "grade_final_sd",
    "plan_element",
    "profile_element",
    "z_ini_m",
];

/// The first line's prefix.
const HEADER_PREFIX: &str = "# evroute alignment v1: ";

/// Standard deviations of one plan element (`None`: unknown).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlanSd {
    /// Of the start chainage (m).
    pub s_ini_m: Option<f64>,
    /// Of the length (m).
    pub length_m: Option<f64>,
    /// Of the start curvature (1/m).
    pub curvature_ini_per_m: Option<f64>,
    /// Of the end curvature (1/m).
    pub curvature_final_per_m: Option<f64>,
}

/// Standard deviations of one profile element (`None`: unknown).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VerticalSd {
    /// Of the start grade.
    pub grade_ini: Option<f64>,
    /// Of the end grade.
    pub grade_final: Option<f64>,
}

/// Standard deviations of every element, index for index with the plan and
/// the profile; empty vectors mean all unknown.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AlignmentSd {
    /// One per plan element.
    pub plan: Vec<PlanSd>,
    /// One per profile element.
    pub profile: Vec<VerticalSd>,
}

/// One row: a piece where both plan and profile elements are single.
struct Piece {
    plan: usize,
    profile: usize,
    s_ini_m: f64,
    s_final_m: f64,
    /// The piece starts its plan / profile element.
    first: [bool; 2],
    /// The piece ends its plan / profile element.
    last: [bool; 2],
}

/// The pieces of the union of plan and profile breakpoints, in order.
fn pieces(a: &Alignment) -> Vec<Piece> {
    let (plan, profile) = (a.plan(), a.profile());
    let (mut i, mut j) = (0, 0);
    let mut first = [true, true];
    let mut out = Vec::new();
    while i < plan.len() && j < profile.len() {
        let (pe, ve) = (plan[i].s_final_m(), profile[j].s_final_m());
        let end = pe.min(ve);
        // Ends closer than the constructor's join tolerance are one breakpoint.
        let tie = 1e-9 * (1.0 + end.abs());
        let last = [pe <= end + tie, ve <= end + tie];
        // A new plan element's start wins, so that it reads back bit for bit.
        let s_ini_m = if first[0] {
            plan[i].s_ini_m
        } else {
            profile[j].s_ini_m
        };
        out.push(Piece {
            plan: i,
            profile: j,
            s_ini_m,
            s_final_m: if last[0] { pe } else { ve },
            first,
            last,
        });
        i += usize::from(last[0]);
        j += usize::from(last[1]);
        first = last;
    }
    out
}

/// The CSV text of `a` (with `sd` where known).
pub fn to_csv(a: &Alignment, sd: &AlignmentSd) -> String {
    let st = a.start();
    let mut out = format!(
        "{HEADER_PREFIX}start_x_m={},start_y_m={},start_heading_rad={}\n{}\n",
        st.x_m,
        st.y_m,
        st.heading_rad,
        COLUMNS.join(",")
    );
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    for p in pieces(a) {
        let e = &a.plan()[p.plan];
        let v = &a.profile()[p.profile];
        let (u0, u1) = (p.s_ini_m - e.s_ini_m, p.s_final_m - e.s_ini_m);
        let (w0, w1) = (p.s_ini_m - v.s_ini_m, p.s_final_m - v.s_ini_m);
        // The element's own end values where the piece reaches its ends, so
        // that they read back bit for bit.
        let [first_plan, first_v] = p.first;
        let [last_plan, last_v] = p.last;
        let k0 = if first_plan {
            e.curvature_ini_per_m
        } else {
            e.curvature_at(u0)
        };
        let k1 = if last_plan {
            e.curvature_final_per_m
        } else {
            e.curvature_at(u1)
        };
        let g0 = if first_v { v.grade_ini } else { v.grade_at(w0) };
        let g1 = if last_v {
            v.grade_final
        } else {
            v.grade_at(w1)
        };
        let z0 = if first_v { v.z_ini_m } else { v.z_at(w0) };
        let ps = sd.plan.get(p.plan).copied().unwrap_or_default();
        let vs = sd.profile.get(p.profile).copied().unwrap_or_default();
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            e.kind().name(),
            p.s_ini_m,
            p.s_final_m - p.s_ini_m,
            k0,
            k1,
            g0,
            g1,
            opt(first_plan.then_some(ps.s_ini_m).flatten()),
            opt(ps.length_m),
            opt(ps.curvature_ini_per_m),
            opt(ps.curvature_final_per_m),
            opt(vs.grade_ini),
            opt(vs.grade_final),
            p.plan + 1,
            p.profile + 1,
            z0
        );
    }
    out
}

/// Writes `a` to `path` atomically.
pub fn write(path: &Path, a: &Alignment, sd: &AlignmentSd) -> Result<()> {
    atomic_write(path, to_csv(a, sd).as_bytes())
}

/// Reads an `alignment.csv` back into its alignment and standard deviations.
pub fn read(path: &Path) -> Result<(Alignment, AlignmentSd)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(path, &text)
}

/// Parses the text of an `alignment.csv` (`path` names it in errors).
pub fn parse(path: &Path, text: &str) -> Result<(Alignment, AlignmentSd)> {
    let err = |location: String, message: String| Error::Table {
        path: path.to_path_buf(),
        location,
        message,
    };
    let mut lines = text.lines();
    let start = parse_start(lines.next().unwrap_or("")).map_err(|m| err(String::new(), m))?;
    let header = lines.next().unwrap_or("").trim();
    if header.split(',').map(str::trim).ne(COLUMNS.iter().copied()) {
        return Err(err(
            "row 2: ".into(),
            format!("expected the header `{}`", COLUMNS.join(",")),
        ));
    }
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let row = k + 3;
        if line.trim().is_empty() {
            continue;
        }
        rows.push(
            parse_row(line).map_err(|(col, m)| err(format!("row {row}, column {col}: "), m))?,
        );
    }
    if rows.is_empty() {
        return Err(err(
            String::new(),
            "no element rows after the header".into(),
        ));
    }
    let (plan, psd) = join_plan(&rows).map_err(|(r, m)| err(format!("row {}: ", r + 3), m))?;
    let (profile, vsd) =
        join_profile(&rows).map_err(|(r, m)| err(format!("row {}: ", r + 3), m))?;
    let a = Alignment::new(start, plan, profile).map_err(|e| err(String::new(), e.to_string()))?;
    Ok((
        a,
        AlignmentSd {
            plan: psd,
            profile: vsd,
        },
    ))
}

/// The start pose from the first line.
fn parse_start(line: &str) -> std::result::Result<StartPose, String> {
    let bad = || {
        format!(
            "row 1: expected `{HEADER_PREFIX}start_x_m=…,start_y_m=…,start_heading_rad=…`, found `{line}`"
        )
    };
    let rest = line.strip_prefix(HEADER_PREFIX).ok_or_else(bad)?;
    let mut vals = [f64::NAN; 3];
    for (slot, key) in vals
        .iter_mut()
        .zip(["start_x_m", "start_y_m", "start_heading_rad"])
    {
        let field = rest
            .split(',')
            .find_map(|f| f.trim().strip_prefix(key)?.strip_prefix('='))
            .ok_or_else(bad)?;
        *slot = field
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(bad)?;
    }
    Ok(StartPose {
        x_m: vals[0],
        y_m: vals[1],
        heading_rad: vals[2],
    })
}

/// One parsed row.
struct Row {
    s_ini_m: f64,
    length_m: f64,
    k: [f64; 2],
    g: [f64; 2],
    sd: [Option<f64>; 6],
    plan: usize,
    profile: usize,
    z_ini_m: f64,
}

/// Parses one data row; the error names the column.
fn parse_row(line: &str) -> std::result::Result<Row, (&'static str, String)> {
    let cells: Vec<&str> = line.split(',').map(str::trim).collect();
    if cells.len() != COLUMNS.len() {
        return Err((
            "element",
            format!("{} cells, expected {}", cells.len(), COLUMNS.len()),
        ));
    }
    if !["line", "clothoid", "arc"].contains(&cells[0]) {
        return Err((
            "element",
            format!("`{}`: expected line, clothoid or arc", cells[0]),
        ));
    }
    let num = |i: usize| -> std::result::Result<f64, (&'static str, String)> {
        cells[i]
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or((
                COLUMNS[i],
                format!("`{}`: expected a finite number", cells[i]),
            ))
    };
    let opt = |i: usize| -> std::result::Result<Option<f64>, (&'static str, String)> {
        if cells[i].is_empty() {
            return Ok(None);
        }
        let v = num(i)?;
        if v < 0.0 {
            return Err((COLUMNS[i], format!("{v}: a standard deviation is ≥ 0")));
        }
        Ok(Some(v))
    };
    let id = |i: usize| -> std::result::Result<usize, (&'static str, String)> {
        cells[i].parse::<usize>().ok().filter(|&v| v >= 1).ok_or((
            COLUMNS[i],
            format!("`{}`: expected an element number ≥ 1", cells[i]),
        ))
    };
    let length_m = num(2)?;
    if length_m <= 0.0 {
        return Err(("length_m", format!("{length_m}: expected a length > 0")));
    }
    Ok(Row {
        s_ini_m: num(1)?,
        length_m,
        k: [num(3)?, num(4)?],
        g: [num(5)?, num(6)?],
        sd: [opt(7)?, opt(8)?, opt(9)?, opt(10)?, opt(11)?, opt(12)?],
        plan: id(13)?,
        profile: id(14)?,
        z_ini_m: num(15)?,
    })
}

/// Runs of rows sharing an element id: (first row, last row), checked to
/// count 1, 2, 3… in order.
fn runs(
    rows: &[Row],
    id: impl Fn(&Row) -> usize,
    what: &str,
) -> std::result::Result<Vec<(usize, usize)>, (usize, String)> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    for (r, row) in rows.iter().enumerate() {
        match out.last_mut() {
            Some(last) if id(&rows[last.0]) == id(row) => last.1 = r,
            _ => {
                if id(row) != out.len() + 1 {
                    return Err((
                        r,
                        format!(
                            "{what} {} follows {what} {}: expected {}",
                            id(row),
                            out.len(),
                            out.len() + 1
                        ),
                    ));
                }
                out.push((r, r));
            }
        }
    }
    Ok(out)
}

fn join_plan(
    rows: &[Row],
) -> std::result::Result<(Vec<PlanElement>, Vec<PlanSd>), (usize, String)> {
    let mut plan = Vec::new();
    let mut sd = Vec::new();
    for (a, b) in runs(rows, |r| r.plan, "plan_element")? {
        let (first, last) = (&rows[a], &rows[b]);
        plan.push(PlanElement {
            s_ini_m: first.s_ini_m,
            length_m: last.s_ini_m + last.length_m - first.s_ini_m,
            curvature_ini_per_m: first.k[0],
            curvature_final_per_m: last.k[1],
        });
        sd.push(PlanSd {
            s_ini_m: first.sd[0],
            length_m: first.sd[1],
            curvature_ini_per_m: first.sd[2],
            curvature_final_per_m: first.sd[3],
        });
    }
    Ok((plan, sd))
}

fn join_profile(
    rows: &[Row],
) -> std::result::Result<(Vec<VerticalElement>, Vec<VerticalSd>), (usize, String)> {
    let mut profile = Vec::new();
    let mut sd = Vec::new();
    for (a, b) in runs(rows, |r| r.profile, "profile_element")? {
        let (first, last) = (&rows[a], &rows[b]);
        profile.push(VerticalElement {
            s_ini_m: first.s_ini_m,
            length_m: last.s_ini_m + last.length_m - first.s_ini_m,
            z_ini_m: first.z_ini_m,
            grade_ini: first.g[0],
            grade_final: last.g[1],
        });
        sd.push(VerticalSd {
            grade_ini: first.sd[4],
            grade_final: first.sd[5],
        });
    }
    Ok((profile, sd))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Alignment {
        let pe = |s: f64, l: f64, k0: f64, k1: f64| PlanElement {
            s_ini_m: s,
            length_m: l,
            curvature_ini_per_m: k0,
            curvature_final_per_m: k1,
        };
        let ve = |s: f64, l: f64, z: f64, g0: f64, g1: f64| VerticalElement {
            s_ini_m: s,
            length_m: l,
            z_ini_m: z,
            grade_ini: g0,
            grade_final: g1,
        };
        let v2 = ve(0.0, 130.3, 812.25, 0.031, 0.031);
        let v3 = ve(130.3, 60.0, v2.z_final_m(), 0.031, -0.017);
        let v4 = ve(190.3, 39.7, v3.z_final_m(), -0.017, -0.017);
        Alignment::new(
            StartPose {
                x_m: 440_000.125,
                y_m: 4_474_000.5,
                heading_rad: 0.3,
            },
            vec![
                pe(0.0, 100.1, 0.0, 0.0),
                pe(100.1, 49.9, 0.0, 1.0 / 70.0),
                pe(150.0, 80.0, 1.0 / 70.0, 1.0 / 70.0),
            ],
            vec![v2, v3, v4],
        )
        .unwrap()
    }

    #[test]
    fn round_trip_keeps_every_element() {
        let a = sample();
        let sd = AlignmentSd {
            plan: vec![
                PlanSd::default(),
                PlanSd {
                    s_ini_m: Some(0.4),
                    length_m: Some(0.9),
                    curvature_ini_per_m: None,
                    curvature_final_per_m: Some(1e-4),
                },
                PlanSd::default(),
            ],
            profile: vec![VerticalSd::default(); 3],
        };
        let text = to_csv(&a, &sd);
        // Breakpoints 100.1, 130.3, 150, 190.3: five pieces.
        assert_eq!(text.lines().count(), 2 + 5, "{text}");
        let (b, sd2) = parse(Path::new("a.csv"), &text).unwrap();
        assert_eq!(b.start(), a.start());
        assert_eq!(sd2, sd);
        for (x, y) in a.plan().iter().zip(b.plan()) {
            assert_eq!(x.s_ini_m, y.s_ini_m);
            assert_eq!(x.curvature_ini_per_m, y.curvature_ini_per_m);
            assert_eq!(x.curvature_final_per_m, y.curvature_final_per_m);
            assert!((x.length_m - y.length_m).abs() < 1e-12, "{x:?} {y:?}");
        }
        for (x, y) in a.profile().iter().zip(b.profile()) {
            assert_eq!((x.s_ini_m, x.z_ini_m), (y.s_ini_m, y.z_ini_m));
            assert_eq!((x.grade_ini, x.grade_final), (y.grade_ini, y.grade_final));
            assert!((x.length_m - y.length_m).abs() < 1e-12);
        }
        assert_eq!(a.plan().len(), b.plan().len());
        assert_eq!(a.profile().len(), b.profile().len());
        let (p, q) = (a.pose_at(229.0), b.pose_at(229.0));
        assert!((p.0 - q.0).abs() < 1e-9 && (p.1 - q.1).abs() < 1e-9);
    }

    #[test]
    fn errors_name_row_and_column() {
        let text = to_csv(&sample(), &AlignmentSd::default());
        let bad = text.replacen("clothoid", "spiral", 1);
        let e = parse(Path::new("a.csv"), &bad).unwrap_err().to_string();
        assert!(e.contains("a.csv: row 4, column element"), "{e}");
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        lines[3] = lines[3].replacen(",0,", ",x,", 1);
        let e = parse(Path::new("a.csv"), &lines.join("\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 4, column"), "{e}");
        let e = parse(Path::new("a.csv"), "element\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 1"), "{e}");
        let gap = text.replacen(",1,1,", ",2,1,", 1);
        let e = parse(Path::new("a.csv"), &gap).unwrap_err().to_string();
        assert!(e.contains("row 3: plan_element 2 follows"), "{e}");
    }
}
