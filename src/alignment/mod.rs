//! The road as it is built: a plan of lines, clothoids and arcs, and a
//! profile of grades joined by parabolic vertical curves (Norma 3.1-IC, the
//! AASHTO Green Book; LandXML and OpenDRIVE store roads so).
//!
//! The plan is a chain of elements whose curvature is linear in chainage:
//! a line (κ = 0), an arc (κ constant) or a clothoid (κ from one value to
//! another). Curvature is continuous where a clothoid joins its
//! neighbours and may jump elsewhere (a line meeting an arc directly, as in
//! Table A1), so a lines-and-arcs road is an alignment with no clothoid.
//! The profile is a chain of vertical elements whose grade is linear in
//! chainage: a constant grade, or a parabolic vertical curve.
//!
//! Chainage `s` runs along the plan (the road's horizontal length), from 0
//! at the start, as everywhere in evroute.

pub mod clothoid;
pub mod csv;
pub mod faithful;
pub mod fresnel;
pub mod geojson;
pub mod landxml;
pub mod opendrive;
pub mod through;
mod xmltree;

use crate::error::{Error, Result};
use crate::track::SectionTable;

/// What a plan element is, from its end curvatures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanKind {
    /// κ = 0 throughout.
    Line,
    /// κ constant, non-zero.
    Arc,
    /// κ linear in chainage from one value to another.
    Clothoid,
}

impl PlanKind {
    /// The name used in `alignment.csv`.
    pub fn name(self) -> &'static str {
        match self {
            PlanKind::Line => "line",
            PlanKind::Arc => "arc",
            PlanKind::Clothoid => "clothoid",
        }
    }
}

/// One element of the plan: curvature linear in chainage over its length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanElement {
    /// Chainage of the start (m).
    pub s_ini_m: f64,
    /// Length along the axis (m).
    pub length_m: f64,
    /// Signed curvature at the start (1/m, + = left).
    pub curvature_ini_per_m: f64,
    /// Signed curvature at the end (1/m, + = left).
    pub curvature_final_per_m: f64,
}

impl PlanElement {
    /// Line, arc or clothoid.
    pub fn kind(&self) -> PlanKind {
        if self.curvature_ini_per_m != self.curvature_final_per_m {
            PlanKind::Clothoid
        } else if self.curvature_ini_per_m == 0.0 {
            PlanKind::Line
        } else {
            PlanKind::Arc
        }
    }

    /// Chainage of the end (m).
    pub fn s_final_m(&self) -> f64 {
        self.s_ini_m + self.length_m
    }

    /// Curvature `u` metres along (1/m).
    pub fn curvature_at(&self, u: f64) -> f64 {
        if self.length_m <= 0.0 {
            return self.curvature_ini_per_m;
        }
        let t = (u / self.length_m).clamp(0.0, 1.0);
        self.curvature_ini_per_m + t * (self.curvature_final_per_m - self.curvature_ini_per_m)
    }

    /// The clothoid parameter A = √(L / |Δκ|) (m); `None` for a line or arc.
    pub fn clothoid_parameter_m(&self) -> Option<f64> {
        let dk = (self.curvature_final_per_m - self.curvature_ini_per_m).abs();
        (dk > 0.0).then(|| (self.length_m / dk).sqrt())
    }
}

/// One element of the profile: grade linear in chainage over its length
/// (a constant grade, or a parabolic vertical curve).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerticalElement {
    /// Chainage of the start (m).
    pub s_ini_m: f64,
    /// Horizontal length (m).
    pub length_m: f64,
    /// Elevation at the start (m).
    pub z_ini_m: f64,
    /// dz/ds at the start (fraction).
    pub grade_ini: f64,
    /// dz/ds at the end (fraction).
    pub grade_final: f64,
}

impl VerticalElement {
    /// Chainage of the end (m).
    pub fn s_final_m(&self) -> f64 {
        self.s_ini_m + self.length_m
    }

    /// dz/ds `u` metres along.
    pub fn grade_at(&self, u: f64) -> f64 {
        if self.length_m <= 0.0 {
            return self.grade_ini;
        }
        let t = (u / self.length_m).clamp(0.0, 1.0);
        self.grade_ini + t * (self.grade_final - self.grade_ini)
    }

    /// Elevation `u` metres along: z₀ + g₀u + (g₁ − g₀)u²/(2L), the parabola
    /// whose grade is linear in u.
    pub fn z_at(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, self.length_m.max(0.0));
        let curve = if self.length_m > 0.0 {
            (self.grade_final - self.grade_ini) * u * u / (2.0 * self.length_m)
        } else {
            0.0
        };
        self.z_ini_m + self.grade_ini * u + curve
    }

    /// Elevation at the end (m).
    pub fn z_final_m(&self) -> f64 {
        self.z_at(self.length_m)
    }

    /// True when the grade changes along the element.
    pub fn is_vertical_curve(&self) -> bool {
        self.grade_ini != self.grade_final
    }
}

/// Where and which way the plan starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartPose {
    /// Easting of the start (m).
    pub x_m: f64,
    /// Northing of the start (m).
    pub y_m: f64,
    /// Heading at the start (rad, counter-clockwise from +x).
    pub heading_rad: f64,
}

/// A road's alignment: plan and profile over the same chainage.
#[derive(Debug, Clone, PartialEq)]
pub struct Alignment {
    start: StartPose,
    plan: Vec<PlanElement>,
    profile: Vec<VerticalElement>,
    /// Start pose of every plan element (chained from `start`).
    poses: Vec<(f64, f64, f64)>,
}

/// Relative gap or overlap between neighbours the constructor tolerates (m).
const JOIN_TOLERANCE_M: f64 = 1e-6;

impl Alignment {
    /// An alignment from its start pose, plan and profile. Both chains must
    /// be contiguous (each element starting where the previous ends), start
    /// at chainage 0, hold finite values and positive lengths, and end at
    /// the same chainage.
    pub fn new(
        start: StartPose,
        plan: Vec<PlanElement>,
        profile: Vec<VerticalElement>,
    ) -> Result<Self> {
        let bad = |message: String| Error::Argument {
            what: "Alignment::new",
            message,
        };
        if plan.is_empty() || profile.is_empty() {
            return Err(bad("the plan and the profile need an element each".into()));
        }
        if ![start.x_m, start.y_m, start.heading_rad]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(bad("the start pose is not finite".into()));
        }
        check_chain(
            plan.iter().map(|e| {
                (
                    e.s_ini_m,
                    e.length_m,
                    [e.curvature_ini_per_m, e.curvature_final_per_m],
                )
            }),
            "plan",
        )
        .map_err(bad)?;
        check_chain(
            profile
                .iter()
                .map(|e| (e.s_ini_m, e.length_m, [e.grade_ini, e.grade_final])),
            "profile",
        )
        .map_err(bad)?;
        for (k, w) in profile.windows(2).enumerate() {
            let gap = (w[1].z_ini_m - w[0].z_final_m()).abs();
            if !w[1].z_ini_m.is_finite() || gap > 1e-6 * (1.0 + w[0].z_final_m().abs()) {
                return Err(bad(format!(
                    "profile element {} starts at z {} m where element {} ends at {} m",
                    k + 2,
                    w[1].z_ini_m,
                    k + 1,
                    w[0].z_final_m()
                )));
            }
        }
        let (plan_end, profile_end) = (
            plan.last().map_or(0.0, PlanElement::s_final_m),
            profile.last().map_or(0.0, VerticalElement::s_final_m),
        );
        if (plan_end - profile_end).abs() > JOIN_TOLERANCE_M * (1.0 + plan_end) {
            return Err(bad(format!(
                "the plan ends at {plan_end} m and the profile at {profile_end} m"
            )));
        }
        let mut poses = Vec::with_capacity(plan.len());
        let mut pose = (start.x_m, start.y_m, start.heading_rad);
        for e in &plan {
            poses.push(pose);
            pose = clothoid::advance(
                pose,
                e.curvature_ini_per_m,
                e.curvature_final_per_m,
                e.length_m,
                e.length_m,
            );
        }
        Ok(Alignment {
            start,
            plan,
            profile,
            poses,
        })
    }

    /// The lines and arcs of a section table, each section's grade constant
    /// (no vertical curves), starting at `start`: the alignment that a
    /// constant-section table describes.
    pub fn from_table(table: &SectionTable, start: StartPose) -> Result<Self> {
        let s0 = table.sections.first().map_or(0.0, |s| s.x_ini_m);
        let plan = table
            .sections
            .iter()
            .map(|s| {
                let k = s.radius_m.map_or(0.0, |r| 1.0 / r);
                PlanElement {
                    s_ini_m: s.x_ini_m - s0,
                    length_m: s.length_m(),
                    curvature_ini_per_m: k,
                    curvature_final_per_m: k,
                }
            })
            .collect();
        let profile = table
            .sections
            .iter()
            .map(|s| VerticalElement {
                s_ini_m: s.x_ini_m - s0,
                length_m: s.length_m(),
                z_ini_m: s.z_ini_m,
                grade_ini: s.slope(),
                grade_final: s.slope(),
            })
            .collect();
        Alignment::new(start, plan, profile)
    }

    /// The start pose.
    pub fn start(&self) -> StartPose {
        self.start
    }

    /// The plan elements in chainage order.
    pub fn plan(&self) -> &[PlanElement] {
        &self.plan
    }

    /// The profile elements in chainage order.
    pub fn profile(&self) -> &[VerticalElement] {
        &self.profile
    }

    /// Length along the plan (m).
    pub fn length_m(&self) -> f64 {
        self.plan.last().map_or(0.0, PlanElement::s_final_m)
    }

    /// Index of the plan element holding chainage `s` (the later one at a
    /// shared end; clamped to the first and last).
    pub fn plan_index(&self, s: f64) -> usize {
        self.plan
            .partition_point(|e| e.s_ini_m <= s)
            .saturating_sub(1)
    }

    /// Index of the profile element holding chainage `s` (as [`Self::plan_index`]).
    pub fn profile_index(&self, s: f64) -> usize {
        self.profile
            .partition_point(|e| e.s_ini_m <= s)
            .saturating_sub(1)
    }

    /// Signed curvature at chainage `s` (1/m; at a jump, the later element's).
    pub fn curvature_at(&self, s: f64) -> f64 {
        let e = &self.plan[self.plan_index(s)];
        e.curvature_at(s - e.s_ini_m)
    }

    /// dz/ds at chainage `s`.
    pub fn grade_at(&self, s: f64) -> f64 {
        let e = &self.profile[self.profile_index(s)];
        e.grade_at(s - e.s_ini_m)
    }

    /// Elevation at chainage `s` (m).
    pub fn z_at(&self, s: f64) -> f64 {
        let e = &self.profile[self.profile_index(s)];
        e.z_at(s - e.s_ini_m)
    }

    /// Position and heading (x, y, heading) at chainage `s`.
    pub fn pose_at(&self, s: f64) -> (f64, f64, f64) {
        self.pose_on_element(self.plan_index(s), s)
    }

    /// Position and heading at chainage `s` taken on plan element `k`
    /// (clamped to it): at a shared end, the element asked for.
    pub fn pose_on_element(&self, k: usize, s: f64) -> (f64, f64, f64) {
        let e = &self.plan[k];
        let u = (s - e.s_ini_m).clamp(0.0, e.length_m);
        clothoid::advance(
            self.poses[k],
            e.curvature_ini_per_m,
            e.curvature_final_per_m,
            e.length_m,
            u,
        )
    }

    /// Position and heading at chainage `s`, `left_m` metres to the left
    /// of the axis (negative: to the right), e.g. a lane or road edge.
    pub fn offset_pose_at(&self, s: f64, left_m: f64) -> (f64, f64, f64) {
        let (x, y, h) = self.pose_at(s);
        let (sin, cos) = h.sin_cos();
        (x - left_m * sin, y + left_m * cos, h)
    }

    /// Start pose (x, y, heading) of plan element `k`.
    pub fn element_pose(&self, k: usize) -> (f64, f64, f64) {
        self.poses[k]
    }
}

/// Checks that a chain of (start, length, values) is contiguous from 0,
/// finite, and of positive lengths; the message names the element (1-based).
fn check_chain(
    chain: impl Iterator<Item = (f64, f64, [f64; 2])>,
    what: &str,
) -> std::result::Result<(), String> {
    let mut expected = 0.0_f64;
    for (k, (s, l, v)) in chain.enumerate() {
        let n = k + 1;
        if !(s.is_finite() && l.is_finite() && v.iter().all(|x| x.is_finite())) {
            return Err(format!("{what} element {n} has a value that is not finite"));
        }
        if l <= 0.0 {
            return Err(format!("{what} element {n} has length {l} m (must be > 0)"));
        }
        if (s - expected).abs() > JOIN_TOLERANCE_M * (1.0 + expected.abs()) {
            return Err(format!(
                "{what} element {n} starts at {s} m, expected {expected} m (contiguous from 0)"
            ));
        }
        expected = s + l;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn start() -> StartPose {
        StartPose {
            x_m: 0.0,
            y_m: 0.0,
            heading_rad: 0.0,
        }
    }

    fn plan(s: f64, l: f64, k0: f64, k1: f64) -> PlanElement {
        PlanElement {
            s_ini_m: s,
            length_m: l,
            curvature_ini_per_m: k0,
            curvature_final_per_m: k1,
        }
    }

    #[test]
    fn kinds_curvature_and_vertical_parabola() {
        let a = Alignment::new(
            start(),
            vec![
                plan(0.0, 100.0, 0.0, 0.0),
                plan(100.0, 50.0, 0.0, 0.01),
                plan(150.0, 80.0, 0.01, 0.01),
            ],
            vec![
                VerticalElement {
                    s_ini_m: 0.0,
                    length_m: 130.0,
                    z_ini_m: 10.0,
                    grade_ini: 0.02,
                    grade_final: 0.02,
                },
                VerticalElement {
                    s_ini_m: 130.0,
                    length_m: 100.0,
                    z_ini_m: 12.6,
                    grade_ini: 0.02,
                    grade_final: -0.04,
                },
            ],
        )
        .unwrap();
        let kinds: Vec<_> = a.plan().iter().map(PlanElement::kind).collect();
        assert_eq!(kinds, [PlanKind::Line, PlanKind::Clothoid, PlanKind::Arc]);
        assert!((a.curvature_at(125.0) - 0.005).abs() < 1e-15);
        assert!((a.plan()[1].clothoid_parameter_m().unwrap() - 5000f64.sqrt()).abs() < 1e-9);
        // The parabola: grade halfway −0.01, z at the end 12.6 + (0.02 − 0.04)·50.
        assert!((a.grade_at(180.0) + 0.01).abs() < 1e-15);
        assert!((a.z_at(230.0) - (12.6 - 1.0)).abs() < 1e-12);
        assert_eq!(a.length_m(), 230.0);
    }

    #[test]
    fn rejects_gaps_and_bad_values() {
        let v = |l: f64| {
            vec![VerticalElement {
                s_ini_m: 0.0,
                length_m: l,
                z_ini_m: 0.0,
                grade_ini: 0.0,
                grade_final: 0.0,
            }]
        };
        let gap = vec![plan(0.0, 10.0, 0.0, 0.0), plan(11.0, 10.0, 0.0, 0.0)];
        let e = Alignment::new(start(), gap, v(21.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("plan element 2 starts at 11"), "{e}");
        let nan = vec![plan(0.0, 10.0, f64::NAN, 0.0)];
        assert!(Alignment::new(start(), nan, v(10.0)).is_err());
        let zero = vec![plan(0.0, 0.0, 0.0, 0.0)];
        assert!(Alignment::new(start(), zero, v(0.0)).is_err());
        let short = vec![plan(0.0, 10.0, 0.0, 0.0)];
        let e = Alignment::new(start(), short, v(12.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("ends at 10"), "{e}");
    }
}
