//! `evroute validate`: an extracted section table against a reference
//! (Appendix A), from boundaries down to simulated time and energy.
//!
//! The extracted chainage comes from a digitized centerline whose length
//! differs slightly from the reference's; it is scaled to the reference
//! length before matching (the ratio is reported).

use std::path::Path;

use serde::Serialize;

use crate::config::Config;
use crate::error::{Error, Result};
use crate::sim::{Options, simulate};
use crate::stats::{median, quantile};
use crate::track::{Finish, SectionTable, Track};
use crate::vehicle::Vehicle;

/// Boundaries closer than this match (m).
pub const MATCH_TOLERANCE_M: f64 = 5.0;

/// What `evroute validate --json` prints (exactly these keys).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValidationReport {
    /// Extracted sections.
    pub n_extracted: usize,
    /// Reference sections.
    pub n_reference: usize,
    /// F1 of the interior boundaries at ±5 m, after the chainage
    /// registration (see `register`).
    pub boundary_f1: f64,
    /// Matched / extracted boundaries.
    pub boundary_precision: f64,
    /// Matched / reference boundaries.
    pub boundary_recall: f64,
    /// Median |offset| of matched boundaries (m).
    pub boundary_offset_median_m: f64,
    /// Median |R_ext − R_ref| / |R_ref| over the reference curves (a curve
    /// met by a straight or by the opposite turn counts 1).
    pub radius_rel_err_median: f64,
    /// Median |slope_ext − slope_ref| over the reference sections.
    pub slope_err_median: f64,
    /// RMSE of the extracted z at the reference boundaries (m).
    pub z_rmse_m: f64,
    /// (t_ext − t_ref) / t_ref with the same vehicle.
    pub t_final_rel_diff: f64,
    /// (e_ext − e_ref) / e_ref with the same vehicle.
    pub e_c_rel_diff: f64,
}

/// Extra figures not in the JSON contract.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidationDetail {
    /// p90 |offset| of matched boundaries (m).
    pub boundary_offset_p90_m: f64,
    /// Scale b of the chainage registration s_ref = a + b·s_ext (about
    /// reference length / extracted length).
    pub chainage_scale: f64,
    /// Offset a of the registration (m): where the extracted route's start
    /// lies on the reference (a GPS track's first fix, say, 2 m along it).
    pub chainage_offset_m: f64,
    /// Every reference boundary (matched or missed) and every extracted
    /// boundary left unmatched, by chainage.
    pub boundaries: Vec<BoundaryMatch>,
}

/// How one boundary fared in the matching.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MatchKind {
    /// A reference boundary with an extracted one within ±5 m.
    Matched,
    /// A reference boundary with none.
    Missed,
    /// An extracted boundary matched to no reference boundary.
    Extra,
}

/// One row of `out/validation_boundaries.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryMatch {
    /// Matched, missed or extra.
    pub kind: MatchKind,
    /// Reference chainage from its start (m); `None` for an extra boundary.
    pub reference_m: Option<f64>,
    /// Extracted chainage, scaled to the reference length (m): the matched
    /// one, or for a missed boundary the nearest extracted one.
    pub extracted_m: Option<f64>,
    /// Signed radius before and after the boundary (m; `None` = straight),
    /// in the reference table (the extracted one for an extra boundary).
    pub radius_before_m: Option<f64>,
    /// See `radius_before_m`.
    pub radius_after_m: Option<f64>,
}

impl ValidationReport {
    /// The median radius error for a person to read: in % with one decimal
    /// (`as_percent`) or as the fraction with three; "n/a (the reference has
    /// no curves)" when it has none (the median of no curves is NaN).
    pub fn radius_error_text(&self, as_percent: bool) -> String {
        let x = self.radius_rel_err_median;
        if x.is_nan() {
            "n/a (the reference has no curves)".to_string()
        } else if as_percent {
            format!("{:.1} %", 100.0 * x)
        } else {
            format!("{x:.3}")
        }
    }
}

impl ValidationDetail {
    /// The boundaries as CSV: `kind,reference_m,extracted_m,offset_m,
    /// radius_before_m,radius_after_m` (offset = extracted − reference; empty
    /// cells where there is nothing, a straight's radius included).
    pub fn boundaries_csv(&self) -> String {
        let mut out =
            String::from("kind,reference_m,extracted_m,offset_m,radius_before_m,radius_after_m\n");
        let cell = |x: Option<f64>, out: &mut String| {
            if let Some(x) = x {
                crate::io::push_fixed(out, x, 3);
            }
        };
        for b in &self.boundaries {
            out.push_str(match b.kind {
                MatchKind::Matched => "matched",
                MatchKind::Missed => "missed",
                MatchKind::Extra => "extra",
            });
            for x in [
                b.reference_m,
                b.extracted_m,
                b.reference_m.zip(b.extracted_m).map(|(r, e)| e - r),
                b.radius_before_m,
                b.radius_after_m,
            ] {
                out.push(',');
                cell(x, &mut out);
            }
            out.push('\n');
        }
        out
    }
}

/// Compares two tables (chainages from 0) and simulates both with `config`.
pub fn compare(
    extracted: &SectionTable,
    reference: &SectionTable,
    config: &Config,
) -> Result<(ValidationReport, ValidationDetail)> {
    let e0 = extracted.sections[0].x_ini_m;
    let r0 = reference.sections[0].x_ini_m;
    let e_raw: Vec<f64> = extracted.sections[1..]
        .iter()
        .map(|s| s.x_ini_m - e0)
        .collect();
    let rb: Vec<f64> = reference.sections[1..]
        .iter()
        .map(|s| s.x_ini_m - r0)
        .collect();
    let map = register(&e_raw, &rb, reference.length_m() / extracted.length_m());
    let eb: Vec<f64> = e_raw.iter().map(|&e| map.apply(e)).collect();
    let Matching {
        used_e,
        match_of,
        offsets,
    } = match_boundaries(&eb, &rb);
    let scale = map.scale;
    let nearest = |r: f64| {
        let k = eb.partition_point(|&e| e < r);
        [k.checked_sub(1), (k < eb.len()).then_some(k)]
            .into_iter()
            .flatten()
            .min_by(|&a, &b| (eb[a] - r).abs().total_cmp(&(eb[b] - r).abs()))
            .map(|k| eb[k])
    };
    let mut boundaries: Vec<BoundaryMatch> = rb
        .iter()
        .enumerate()
        .map(|(i, &r)| BoundaryMatch {
            kind: if match_of[i].is_some() {
                MatchKind::Matched
            } else {
                MatchKind::Missed
            },
            reference_m: Some(r),
            extracted_m: match_of[i].map(|j| eb[j]).or_else(|| nearest(r)),
            radius_before_m: reference.sections[i].radius_m,
            radius_after_m: reference.sections[i + 1].radius_m,
        })
        .collect();
    for (j, &e) in eb.iter().enumerate() {
        if !used_e[j] {
            boundaries.push(BoundaryMatch {
                kind: MatchKind::Extra,
                reference_m: None,
                extracted_m: Some(e),
                radius_before_m: extracted.sections[j].radius_m,
                radius_after_m: extracted.sections[j + 1].radius_m,
            });
        }
    }
    let at_of = |b: &BoundaryMatch| b.reference_m.or(b.extracted_m).unwrap_or(0.0);
    boundaries.sort_by(|a, b| at_of(a).total_cmp(&at_of(b)));
    let tp = offsets.len() as f64;
    let precision = if eb.is_empty() {
        0.0
    } else {
        tp / eb.len() as f64
    };
    let recall = if rb.is_empty() {
        1.0
    } else {
        tp / rb.len() as f64
    };
    let f1 = if precision + recall > 0.0 {
        2.0 * precision * recall / (precision + recall)
    } else {
        0.0
    };

    // The extracted section covering a reference chainage.
    let at = |s_ref: f64| {
        let s = map.invert(s_ref) + e0;
        let k = extracted.sections.partition_point(|x| x.x_final_m < s);
        &extracted.sections[k.min(extracted.sections.len() - 1)]
    };
    let z_at = |s_ref: f64| {
        let sec = at(s_ref);
        let s = map.invert(s_ref) + e0;
        sec.z_ini_m + sec.slope() * (s - sec.x_ini_m)
    };
    let mut radius_err = Vec::new();
    let mut slope_err = Vec::new();
    for r in &reference.sections {
        let mid = 0.5 * (r.x_ini_m + r.x_final_m) - r0;
        let e = at(mid);
        slope_err.push((e.slope() - r.slope()).abs());
        if let Some(rr) = r.radius_m {
            radius_err.push(match e.radius_m {
                Some(re) if re.signum() == rr.signum() => ((re - rr) / rr).abs(),
                _ => 1.0,
            });
        }
    }
    let mut se = 0.0;
    for r in &reference.sections {
        se += (z_at(r.x_ini_m - r0) - r.z_ini_m).powi(2);
    }
    let z_rmse = (se / reference.sections.len() as f64).sqrt();

    let vehicle = Vehicle::from_config(config);
    let opts = Options::from_config(config);
    let t_ext = simulate(
        &Track::from_table(extracted, &config.track),
        &vehicle,
        &opts,
    )?;
    let t_ref = simulate(
        &Track::from_table(reference, &config.track),
        &vehicle,
        &opts,
    )?;
    Ok((
        ValidationReport {
            n_extracted: extracted.sections.len(),
            n_reference: reference.sections.len(),
            boundary_f1: f1,
            boundary_precision: precision,
            boundary_recall: recall,
            boundary_offset_median_m: median(offsets.clone()),
            radius_rel_err_median: median(radius_err),
            slope_err_median: median(slope_err),
            z_rmse_m: z_rmse,
            t_final_rel_diff: (t_ext.t_final_s - t_ref.t_final_s) / t_ref.t_final_s,
            e_c_rel_diff: (t_ext.e_c_j - t_ref.e_c_j) / t_ref.e_c_j,
        },
        ValidationDetail {
            boundary_offset_p90_m: quantile(offsets, 0.9),
            chainage_scale: scale,
            chainage_offset_m: map.offset_m,
            boundaries,
        },
    ))
}

/// The chainage registration s_ref = offset + scale·s_ext.
#[derive(Debug, Clone, Copy)]
struct ChainageMap {
    offset_m: f64,
    scale: f64,
}

impl ChainageMap {
    fn apply(&self, s_ext: f64) -> f64 {
        self.offset_m + self.scale * s_ext
    }
    fn invert(&self, s_ref: f64) -> f64 {
        (s_ref - self.offset_m) / self.scale
    }
}

/// Boundaries matched one to one, closest pairs first, within ±5 m.
struct Matching {
    used_e: Vec<bool>,
    match_of: Vec<Option<usize>>,
    offsets: Vec<f64>,
}

fn match_boundaries(eb: &[f64], rb: &[f64]) -> Matching {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, &r) in rb.iter().enumerate() {
        let lo = eb.partition_point(|&e| e < r - MATCH_TOLERANCE_M);
        for (j, &e) in eb.iter().enumerate().skip(lo) {
            if e > r + MATCH_TOLERANCE_M {
                break;
            }
            pairs.push(((e - r).abs(), i, j));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut used_e = vec![false; eb.len()];
    let mut match_of: Vec<Option<usize>> = vec![None; rb.len()];
    let mut offsets = Vec::new();
    for (d, i, j) in pairs {
        if match_of[i].is_none() && !used_e[j] {
            used_e[j] = true;
            match_of[i] = Some(j);
            offsets.push(d);
        }
    }
    Matching {
        used_e,
        match_of,
        offsets,
    }
}

/// Registers the extracted chainage on the reference's. The start of the
/// route is the user's: a GPS track begins at its first fix, metres from
/// where the reference does, and may end before it, so the plain length
/// ratio stretches every boundary by the missing end (14 m over 5.3 km
/// moved mid-route boundaries by 7 m, beyond the ±5 m match). Starting from
/// that ratio, s_ref = a + b·s_ext is fitted by least squares to the
/// matched boundaries and the matching redone, a few rounds; the map with
/// the most matches is kept (the ratio itself on a tie). Two parameters
/// against ~100 boundaries: it registers the origin, it cannot fit shapes.
fn register(e_raw: &[f64], rb: &[f64], ratio: f64) -> ChainageMap {
    const ROUNDS: usize = 3;
    let mut best = ChainageMap {
        offset_m: 0.0,
        scale: ratio,
    };
    let count = |m: &ChainageMap| {
        let eb: Vec<f64> = e_raw.iter().map(|&e| m.apply(e)).collect();
        match_boundaries(&eb, rb)
    };
    let mut best_n = count(&best).offsets.len();
    let mut map = best;
    for _ in 0..ROUNDS {
        let eb: Vec<f64> = e_raw.iter().map(|&e| map.apply(e)).collect();
        let m = match_boundaries(&eb, rb);
        let pairs: Vec<(f64, f64)> = m
            .match_of
            .iter()
            .enumerate()
            .filter_map(|(i, j)| j.map(|j| (e_raw[j], rb[i])))
            .collect();
        let Some(fit) = line_fit(&pairs) else { break };
        map = fit;
        let n = count(&map).offsets.len();
        if n > best_n {
            (best, best_n) = (map, n);
        }
    }
    best
}

/// Least-squares y = a + b·x; `None` under 10 pairs or a degenerate x.
fn line_fit(pairs: &[(f64, f64)]) -> Option<ChainageMap> {
    if pairs.len() < 10 {
        return None;
    }
    let n = pairs.len() as f64;
    let (mx, my) = pairs
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
    let (sxx, sxy) = pairs.iter().fold((0.0, 0.0), |(a, b), &(x, y)| {
        (a + (x - mx) * (x - mx), b + (x - mx) * (y - my))
    });
    let scale = sxy / sxx;
    (sxx > 0.0 && scale.is_finite() && scale > 0.5 && scale < 2.0).then_some(ChainageMap {
        offset_m: my - scale * mx,
        scale,
    })
}

/// Runs the stage: out/sections.csv against `reference` (or
/// `sections.reference`); writes out/validation_boundaries.csv (see
/// [`ValidationDetail::boundaries_csv`]).
pub fn run(
    config: &Config,
    reference: Option<&Path>,
) -> Result<(ValidationReport, ValidationDetail)> {
    let finish = Finish {
        x_m: config.track.finish_m,
        z_m: config.track.finish_z_m,
    };
    if reference.is_none()
        && let Some(why) = skip_reason(config)
    {
        return Err(Error::config(
            "sections.reference",
            format!(
                "{why}: set it to a section table (canonical or Appendix A form) to validate against, or pass --reference PATH"
            ),
        ));
    }
    let extracted = SectionTable::read(&config.project.out_dir.join("sections.csv"), finish)?.table;
    let reference =
        SectionTable::read(reference.unwrap_or(&config.sections.reference), finish)?.table;
    let (report, detail) = compare(&extracted, &reference, config)?;
    crate::io::atomic_write(
        &config.project.out_dir.join(BOUNDARIES_FILE),
        detail.boundaries_csv().as_bytes(),
    )?;
    Ok((report, detail))
}

/// Why there is nothing to validate against: `sections.reference` is empty
/// or names no file. `None` when the reference table is there.
pub fn skip_reason(config: &Config) -> Option<String> {
    let path = &config.sections.reference;
    if path.as_os_str().is_empty() {
        Some("no reference table (sections.reference = \"\")".into())
    } else if !path.is_file() {
        Some(format!(
            "no reference table (sections.reference = \"{}\" does not exist)",
            path.display()
        ))
    } else {
        None
    }
}

/// The per-boundary file the stage writes in the output directory.
pub const BOUNDARIES_FILE: &str = "validation_boundaries.csv";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::Section;

    fn t(parts: &[(f64, Option<f64>)]) -> SectionTable {
        let mut x = 0.0;
        let secs = parts
            .iter()
            .enumerate()
            .map(|(i, &(len, r))| {
                let s = Section {
                    id: i as u32 + 1,
                    x_ini_m: x,
                    x_final_m: x + len,
                    z_ini_m: x * 0.05,
                    z_final_m: (x + len) * 0.05,
                    radius_m: r,
                    mu_x: None,
                    mu_y: None,
                    v_posted_kmh: None,
                };
                x += len;
                s
            })
            .collect();
        SectionTable::new(secs, "t".as_ref()).unwrap()
    }

    #[test]
    fn identical_tables_score_perfectly() {
        let a = t(&[
            (100.0, None),
            (60.0, Some(50.0)),
            (80.0, None),
            (40.0, Some(-30.0)),
        ]);
        let (r, d) = compare(&a, &a, &Config::default()).unwrap();
        assert_eq!(
            (r.boundary_f1, r.boundary_precision, r.boundary_recall),
            (1.0, 1.0, 1.0)
        );
        assert_eq!(r.radius_rel_err_median, 0.0);
        assert!(r.z_rmse_m < 1e-12 && r.t_final_rel_diff == 0.0 && r.e_c_rel_diff == 0.0);
        assert_eq!(d.chainage_scale, 1.0);
    }

    #[test]
    fn a_route_starting_late_and_ending_early_is_registered() {
        // 30 sections of 40-80 m; the extracted route starts 2.5 m along the
        // reference and stops 15 m before its end (a GPS track's first and
        // last fixes). The length ratio alone stretches mid-route boundaries
        // by ~8 m, beyond the ±5 m match; registered, every one matches.
        let lens: Vec<f64> = (0..30).map(|i| 40.0 + (i * 37 % 41) as f64).collect();
        let parts: Vec<(f64, Option<f64>)> = lens
            .iter()
            .enumerate()
            .map(|(i, &l)| (l, (i % 2 == 1).then_some(60.0 + i as f64)))
            .collect();
        let reference = t(&parts);
        let mut cut = parts.clone();
        cut[0].0 -= 2.5;
        cut.last_mut().unwrap().0 -= 15.0;
        let extracted = t(&cut);
        let ratio = reference.length_m() / extracted.length_m();
        let (r, d) = compare(&extracted, &reference, &Config::default()).unwrap();
        assert_eq!((r.boundary_precision, r.boundary_recall), (1.0, 1.0));
        assert!(r.boundary_offset_median_m < 1e-6, "{r:?}");
        assert!((d.chainage_offset_m - 2.5).abs() < 1e-6, "{d:?}");
        assert!(
            (d.chainage_scale - 1.0).abs() < 1e-9 && ratio > 1.009,
            "{ratio}"
        );
        assert_eq!(r.radius_rel_err_median, 0.0);
    }

    #[test]
    fn matcher_counts_offsets_misses_and_extras() {
        let reference = t(&[(100.0, None), (60.0, Some(50.0)), (80.0, None)]);
        // Boundaries at 103 (match, 3 m off), 130 (extra), 170 (10 m off: miss + extra).
        let extracted = t(&[
            (103.0, None),
            (27.0, Some(55.0)),
            (40.0, Some(55.0)),
            (70.0, None),
        ]);
        let (r, d) = compare(&extracted, &reference, &Config::default()).unwrap();
        assert_eq!(r.boundary_precision, 1.0 / 3.0);
        assert_eq!(r.boundary_recall, 0.5);
        assert!((r.boundary_offset_median_m - 3.0).abs() < 1e-9);
        assert!((r.radius_rel_err_median - 0.1).abs() < 1e-9);
        // Every boundary once, by chainage: the match at 100 → 103, the
        // extra at 130, the miss at 160 (nearest extracted: 170), the extra at 170.
        let rows: Vec<(MatchKind, Option<f64>, Option<f64>)> = d
            .boundaries
            .iter()
            .map(|b| (b.kind, b.reference_m, b.extracted_m))
            .collect();
        assert_eq!(
            rows,
            [
                (MatchKind::Matched, Some(100.0), Some(103.0)),
                (MatchKind::Extra, None, Some(130.0)),
                (MatchKind::Missed, Some(160.0), Some(170.0)),
                (MatchKind::Extra, None, Some(170.0)),
            ]
        );
        assert_eq!(d.boundaries[0].radius_before_m, None);
        assert_eq!(d.boundaries[0].radius_after_m, Some(50.0));
        assert_eq!(d.boundaries[1].radius_before_m, Some(55.0));
        let csv = d.boundaries_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[0],
            "kind,reference_m,extracted_m,offset_m,radius_before_m,radius_after_m"
        );
        assert_eq!(lines[1], "matched,100.000,103.000,3.000,,50.000");
        assert_eq!(lines[2], "extra,,130.000,,55.000,55.000");
        assert_eq!(lines[3], "missed,160.000,170.000,10.000,50.000,");
        assert_eq!(lines.len(), 5);
    }
}
