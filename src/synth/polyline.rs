//! An alignment through a road's surveyed nodes (e.g. an OpenStreetMap
//! way with heights from a DEM), to synthesize a survey around a real road.
//!
//! Plan: a centripetal Catmull–Rom spline through the nodes (it passes
//! through every node and does not overshoot on their uneven spacing),
//! resampled uniformly in arc length every ≈ `step_m`, then a chain of
//! clothoids of that length whose curvature is linear between samples. The
//! sample curvatures are the mean of the two neighbouring pieces' mean
//! curvatures (turn of the tangent over the piece), which keeps every
//! heading within a quarter piece's turn of the spline's: no drift. The
//! curvature is continuous everywhere, as on an old mountain road.
//!
//! Profile: the nodes' heights linear in chainage between nodes (constant
//! grades), the chainage of a node being the spline's length up to it.

use std::path::Path;

use super::super::alignment::through::{clothoid_chain, tangent_headings};
use super::super::alignment::{Alignment, StartPose, VerticalElement};
use crate::error::{Error, Result};
use crate::survey::crs::{Crs, WGS84};

/// Window of a running mean of the tangent's heading (m); 0 = none. The
/// spline's curvature peaks at a node of a sharp corner (Catmull–Rom is
/// only C¹ at nodes): on CS-340 to 1/3.5 m at a hairpin whose three-node
/// circle is 6.6 m. Averaging would round those peaks but shifts the road
/// after every hairpin (on CS-340, 4 m: nodes up to 2.1 m off the axis;
/// 8 m: 5.0 m; none: 0.64 m), so the axis keeps the spline's own heading.
const CURVATURE_WINDOW_M: f64 = 0.0;
/// Dense sub-samples per metre of chord while measuring the spline.
const DENSE_PER_M: f64 = 4.0;

/// The alignment through `nodes` (x, y, z in a projected CRS, metres),
/// plan pieces of about `step_m`.
pub fn alignment_through(nodes: &[[f64; 3]], step_m: f64) -> Result<Alignment> {
    let bad = |message: String| Error::Argument {
        what: "synth::polyline::alignment_through",
        message,
    };
    let pts = dedupe(nodes);
    if pts.len() < 3 || !(step_m.is_finite() && step_m > 0.0) {
        return Err(bad(format!(
            "needs 3 distinct nodes and a step > 0 m (got {} nodes, step {step_m} m)",
            pts.len()
        )));
    }
    let (dense, node_s) = dense_spline(&pts);
    let total = *dense.last().map(|(s, _)| s).expect("dense");
    let n = (total / step_m).ceil().max(2.0) as usize;
    let h = total / n as f64;
    let samples: Vec<[f64; 2]> = (0..=n).map(|k| at_length(&dense, k as f64 * h)).collect();
    let half = (CURVATURE_WINDOW_M / (2.0 * h)).round() as usize;
    let theta = running_mean(&tangent_headings(&samples), half);
    let plan = clothoid_chain(&theta, &vec![h; n]);
    let start = StartPose {
        x_m: samples[0][0],
        y_m: samples[0][1],
        heading_rad: theta[0],
    };
    let mut profile = Vec::with_capacity(pts.len());
    for (i, w) in pts.windows(2).enumerate() {
        let len = node_s[i + 1] - node_s[i];
        let g = (w[1][2] - w[0][2]) / len;
        profile.push(VerticalElement {
            s_ini_m: node_s[i],
            length_m: len,
            z_ini_m: w[0][2],
            grade_ini: g,
            grade_final: g,
        });
    }
    // The plan's chainage is the profile's to rounding; make the ends agree.
    if let Some(last) = profile.last_mut() {
        last.length_m = n as f64 * h - last.s_ini_m;
    }
    Alignment::new(start, plan, profile)
}

/// Consecutive nodes closer than 1 mm are one.
fn dedupe(nodes: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let mut out: Vec<[f64; 3]> = Vec::with_capacity(nodes.len());
    for p in nodes {
        if out
            .last()
            .is_none_or(|q| (p[0] - q[0]).hypot(p[1] - q[1]) > 1e-3)
        {
            out.push(*p);
        }
    }
    out
}

/// The spline densely sampled as (arc length, point), and each node's arc length.
fn dense_spline(pts: &[[f64; 3]]) -> (Vec<(f64, [f64; 2])>, Vec<f64>) {
    let p: Vec<[f64; 2]> = pts.iter().map(|q| [q[0], q[1]]).collect();
    let n = p.len();
    // Reflected end points give the end segments a natural tangent.
    let get = |i: isize| -> [f64; 2] {
        if i < 0 {
            [2.0 * p[0][0] - p[1][0], 2.0 * p[0][1] - p[1][1]]
        } else if i as usize >= n {
            [
                2.0 * p[n - 1][0] - p[n - 2][0],
                2.0 * p[n - 1][1] - p[n - 2][1],
            ]
        } else {
            p[i as usize]
        }
    };
    let mut dense = vec![(0.0, p[0])];
    let mut node_s = vec![0.0];
    for i in 0..n - 1 {
        let q = [get(i as isize - 1), p[i], p[i + 1], get(i as isize + 2)];
        let chord = dist(q[1], q[2]);
        let m = ((chord * DENSE_PER_M).ceil() as usize).max(8);
        for j in 1..=m {
            let pt = catmull_rom(&q, j as f64 / m as f64);
            let prev = dense.last().expect("dense");
            dense.push((prev.0 + dist(prev.1, pt), pt));
        }
        node_s.push(dense.last().expect("dense").0);
    }
    (dense, node_s)
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The centripetal Catmull–Rom point at t ∈ [0, 1] between q[1] and q[2]
/// (Barry–Goldman pyramid with knot steps √chord).
fn catmull_rom(q: &[[f64; 2]; 4], t: f64) -> [f64; 2] {
    let mut knots = [0.0; 4];
    for i in 1..4 {
        knots[i] = knots[i - 1] + dist(q[i - 1], q[i]).sqrt().max(1e-9);
    }
    let u = knots[1] + t * (knots[2] - knots[1]);
    let lerp = |a: [f64; 2], b: [f64; 2], ta: f64, tb: f64| {
        let w = (u - ta) / (tb - ta);
        [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])]
    };
    let a1 = lerp(q[0], q[1], knots[0], knots[1]);
    let a2 = lerp(q[1], q[2], knots[1], knots[2]);
    let a3 = lerp(q[2], q[3], knots[2], knots[3]);
    let b1 = lerp(a1, a2, knots[0], knots[2]);
    let b2 = lerp(a2, a3, knots[1], knots[3]);
    lerp(b1, b2, knots[1], knots[2])
}

/// The point at arc length `s` on the dense polyline.
fn at_length(dense: &[(f64, [f64; 2])], s: f64) -> [f64; 2] {
    let i = dense.partition_point(|d| d.0 < s).clamp(1, dense.len() - 1);
    let (a, b) = (dense[i - 1], dense[i]);
    let w = if b.0 > a.0 {
        ((s - a.0) / (b.0 - a.0)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    [
        a.1[0] + w * (b.1[0] - a.1[0]),
        a.1[1] + w * (b.1[1] - a.1[1]),
    ]
}

/// Centred running mean over 2·`half` + 1 values (fewer at the ends).
fn running_mean(v: &[f64], half: usize) -> Vec<f64> {
    let mut prefix = vec![0.0];
    for x in v {
        prefix.push(prefix.last().expect("prefix") + x);
    }
    (0..v.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(v.len()));
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect()
}

/// Reads a node file with columns `lat_deg`, `lon_deg` and `z_column`
/// (a header row naming them; other columns ignored) and projects it to
/// EPSG `epsg`: (x, y, z) per node.
pub fn read_nodes(path: &Path, epsg: u16, z_column: &str) -> Result<Vec<[f64; 3]>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let table_err = |location: String, message: String| Error::Table {
        path: path.to_path_buf(),
        location,
        message,
    };
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| {
        header.iter().position(|h| *h == name).ok_or_else(|| {
            table_err(
                "row 1: ".into(),
                format!("no column `{name}`: expected lat_deg, lon_deg and {z_column}"),
            )
        })
    };
    let (ilat, ilon, iz) = (col("lat_deg")?, col("lon_deg")?, col(z_column)?);
    let mut ll = Vec::new();
    let mut z = Vec::new();
    for (k, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let num = |i: usize| -> Result<f64> {
            cells
                .get(i)
                .and_then(|c| c.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    table_err(
                        format!("row {}, column {}: ", k + 2, header[i]),
                        "expected a finite number".into(),
                    )
                })
        };
        ll.push((num(ilon)?, num(ilat)?));
        z.push(num(iz)?);
    }
    let wgs = Crs::from_epsg(WGS84).map_err(|e| table_err(String::new(), e.0))?;
    let dst = Crs::from_epsg(epsg).map_err(|e| table_err(String::new(), e.0))?;
    wgs.transform(&dst, &mut ll)
        .map_err(|e| table_err(String::new(), e.0))?;
    Ok(ll.iter().zip(z).map(|(p, z)| [p.0, p.1, z]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_nodes_give_its_curvature_and_length() {
        // 37 nodes on a circle of radius 40 m, every 10°, climbing 5 %.
        let r = 40.0;
        let nodes: Vec<[f64; 3]> = (0..=36)
            .map(|i| {
                let t = f64::from(i) * 10f64.to_radians();
                [r * t.sin(), r * (1.0 - t.cos()), 0.05 * r * t]
            })
            .collect();
        let a = alignment_through(&nodes, 1.0).unwrap();
        let len = std::f64::consts::TAU * r;
        // Centripetal Catmull–Rom on a 10° polygon: within 0.1 % in length
        // and 1 % in curvature away from the ends.
        assert!((a.length_m() - len).abs() < 1e-3 * len, "{}", a.length_m());
        for s in [20.0, 100.0, 200.0] {
            let k = a.curvature_at(s);
            assert!((k * r - 1.0).abs() < 0.01, "κ {k} at {s}");
        }
        let end = a.pose_at(a.length_m());
        assert!(end.0.hypot(end.1) < 0.2, "{end:?}");
        assert!((a.z_at(a.length_m()) - 0.05 * len).abs() < 0.05);
    }
}
