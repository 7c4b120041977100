//! Test roads with clothoids and vertical curves, shared by
//! `tests/faithful_table.rs` and `benches/faithful.rs`.
#![allow(dead_code)]

use std::f64::consts::PI;

use evroute::alignment::{Alignment, PlanElement, StartPose, VerticalElement};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A plan built element by element.
#[derive(Default)]
pub struct Plan {
    elements: Vec<PlanElement>,
    s_m: f64,
}

impl Plan {
    /// Appends an element of `length_m` from curvature `k0` to `k1` (1/m).
    pub fn push(&mut self, length_m: f64, k0: f64, k1: f64) -> &mut Self {
        self.elements.push(PlanElement {
            s_ini_m: self.s_m,
            length_m,
            curvature_ini_per_m: k0,
            curvature_final_per_m: k1,
        });
        self.s_m += length_m;
        self
    }

    /// A bend: clothoid in, arc of radius `r_m` (signed) turning `turn_rad`
    /// in all, clothoid out, each clothoid `spiral_m` long.
    pub fn bend(&mut self, r_m: f64, spiral_m: f64, turn_rad: f64) -> &mut Self {
        let k = 1.0 / r_m;
        // Each clothoid turns L κ / 2; the arc takes the rest.
        let arc_m = ((turn_rad - spiral_m * k.abs()) / k.abs()).max(1.0);
        self.push(spiral_m, 0.0, k)
            .push(arc_m, k, k)
            .push(spiral_m, k, 0.0)
    }

    /// κ(s) = κ₀ sin(2π s / λ) over `periods` periods, as a chain of
    /// clothoids `λ / per_period` long between samples of the sine.
    pub fn sine(
        &mut self,
        k0: f64,
        wavelength_m: f64,
        periods: usize,
        per_period: usize,
    ) -> &mut Self {
        let n = periods * per_period;
        let h = wavelength_m / per_period as f64;
        let k = |i: usize| k0 * (2.0 * PI * i as f64 / per_period as f64).sin();
        for i in 0..n {
            self.push(h, k(i), k(i + 1));
        }
        self
    }

    /// Length so far (m).
    pub fn length_m(&self) -> f64 {
        self.s_m
    }
}

/// A profile built element by element.
pub struct Profile {
    elements: Vec<VerticalElement>,
    s_m: f64,
    z_m: f64,
    grade: f64,
}

impl Profile {
    /// A profile starting at elevation `z_m` on grade `grade`.
    pub fn new(z_m: f64, grade: f64) -> Self {
        Profile {
            elements: Vec::new(),
            s_m: 0.0,
            z_m,
            grade,
        }
    }

    /// The current grade for `length_m`.
    pub fn constant(&mut self, length_m: f64) -> &mut Self {
        self.curve(length_m, self.grade)
    }

    /// A parabolic vertical curve to `grade` over `length_m`.
    pub fn curve(&mut self, length_m: f64, grade: f64) -> &mut Self {
        let e = VerticalElement {
            s_ini_m: self.s_m,
            length_m,
            z_ini_m: self.z_m,
            grade_ini: self.grade,
            grade_final: grade,
        };
        self.z_m = e.z_final_m();
        self.s_m += length_m;
        self.grade = grade;
        self.elements.push(e);
        self
    }
}

/// The alignment of a plan and a profile, the profile's last element
/// stretched or cut to end with the plan.
pub fn alignment(plan: &Plan, profile: &Profile) -> Alignment {
    let mut vertical = profile.elements.clone();
    let end = plan.s_m;
    vertical.retain(|e| e.s_ini_m < end - 1.0);
    let last = vertical.last_mut().expect("a profile element");
    last.length_m = end - last.s_ini_m;
    let start = StartPose {
        x_m: 0.0,
        y_m: 0.0,
        heading_rad: 0.0,
    };
    Alignment::new(start, plan.elements.clone(), vertical).expect("a valid test alignment")
}

/// Line–clothoid–arc–clothoid–line with hairpins of R 15, 12, 30 and 20 m,
/// climbing 6 % then 10 % then 2 % through parabolic vertical curves
/// (about 1.5 km).
pub fn hairpins() -> Alignment {
    let mut plan = Plan::default();
    plan.push(200.0, 0.0, 0.0)
        .bend(15.0, 20.0, PI)
        .push(150.0, 0.0, 0.0)
        .bend(-12.0, 18.0, PI)
        .push(180.0, 0.0, 0.0)
        .bend(30.0, 30.0, 0.8 * PI)
        .push(120.0, 0.0, 0.0)
        .bend(-20.0, 25.0, PI)
        .push(200.0, 0.0, 0.0);
    let mut profile = Profile::new(100.0, 0.06);
    profile
        .constant(300.0)
        .curve(120.0, 0.10)
        .constant(300.0)
        .curve(150.0, 0.02)
        .constant(2000.0);
    alignment(&plan, &profile)
}

/// Curvature varying smoothly with no constant arc: κ₀ = 1/25 m⁻¹,
/// λ = 240 m, five periods in 10 m clothoids, between 100 m lines; grade
/// rolling between +8 % and −2 % through 200 m vertical curves.
pub fn sine_road() -> Alignment {
    let mut plan = Plan::default();
    plan.push(100.0, 0.0, 0.0)
        .sine(1.0 / 25.0, 240.0, 5, 24)
        .push(100.0, 0.0, 0.0);
    let mut profile = Profile::new(50.0, 0.0);
    profile
        .curve(200.0, 0.08)
        .curve(200.0, -0.02)
        .curve(200.0, 0.08)
        .curve(200.0, -0.02)
        .curve(200.0, 0.04)
        .constant(2000.0);
    alignment(&plan, &profile)
}

/// A mountain-like road of `length_m` from `seed`: straights of 40–250 m
/// between hairpins (R 12–30 m, clothoids 10–30 m, turning 0.6–1 π) and
/// stretches of sine curvature (R 40–80 m at the peaks); climbing 4–10 %
/// with 80–150 m vertical curves between grades.
pub fn mountain(length_m: f64, seed: u64) -> Alignment {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut plan = Plan::default();
    while plan.length_m() < length_m - 600.0 {
        plan.push(rng.random_range(40.0..250.0), 0.0, 0.0);
        let sign = if rng.random_range(0.0..1.0) < 0.5 {
            -1.0
        } else {
            1.0
        };
        if rng.random_range(0.0..1.0) < 0.7 {
            let r = rng.random_range(12.0..30.0);
            let spiral = rng.random_range(10.0..30.0);
            plan.bend(sign * r, spiral, rng.random_range(0.6..1.0) * PI);
        } else {
            let r = rng.random_range(40.0..80.0);
            plan.sine(sign / r, rng.random_range(150.0..300.0), 1, 16);
        }
    }
    let rest = length_m - plan.length_m();
    plan.push(rest, 0.0, 0.0);
    let mut profile = Profile::new(400.0, 0.05);
    let mut s = 0.0;
    while s < length_m {
        let (run, curve) = (
            rng.random_range(150.0..500.0),
            rng.random_range(80.0..150.0),
        );
        profile
            .constant(run)
            .curve(curve, rng.random_range(0.04..0.10));
        s += run + curve;
    }
    profile.constant(1000.0);
    alignment(&plan, &profile)
}
