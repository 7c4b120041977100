//! Forces on one section: resistance (eq. 10–12), the speed limit (eq. 48–49),
//! the grip limit (eq. 36–39) and the section model the solver drives with:
//! the traction envelope (`envelope.rs`) and the braking law
//! ([`super::braking`]), each cut into speed bands ([`super::bands`]).

pub use super::bands::{Band, Bands, Limit, MAX_BANDS};
pub use super::braking::Braking;
use super::envelope::traction_bands;
use super::law::{Force, Law, Method, Resistance};
use super::regen::Regen;
use crate::config::Drive;
use crate::track::TrackSection;
use crate::vehicle::{G, Vehicle};

/// Everything the section solver needs about one section.
#[derive(Debug, Clone, Copy)]
pub struct SectionModel<'b> {
    /// v_max(i), eq. 49 (m/s).
    pub v_max: f64,
    /// Resistance on this section.
    pub res: Resistance,
    /// m_t γ (kg).
    pub m_eff: f64,
    /// Traction envelope on [0, v_max].
    pub traction: Bands<MAX_BANDS>,
    /// Braking law on [0, ∞), computed once per section by the backward
    /// pass and borrowed (it is 300 bytes; copying it showed as memcpy).
    pub braking: &'b Braking,
    /// The bounds of regenerative braking on this section.
    pub regen: Regen,
}

/// Why a section cannot be modelled at all.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    /// Even at rest the brakes cannot hold the car on this descent.
    CannotBrake {
        /// Grade (fraction).
        slope: f64,
    },
}

/// v_max(i) = min(v_top, √(a_y r), √(μ_y g r), v_posted), eq. 48–49 (m/s).
pub fn speed_limit(vehicle: &Vehicle, sec: &TrackSection) -> f64 {
    let v_top = vehicle.top_speed_ms();
    let v_ay = match sec.radius_m {
        Some(r) => {
            let r = r.abs();
            (vehicle.max_lat_accel_ms2 * r)
                .sqrt()
                .min((sec.mu_y * G * r).sqrt())
        }
        None => f64::INFINITY,
    };
    v_top.min(v_ay).min(sec.v_posted_ms)
}

/// R(v) on a section: rolling + grade (eq. 11–12), drag (eq. 10, in the air
/// speed v + w under a head wind w: ½ ρ C_x A (v + w)|v + w|), and the
/// tyre curve resistance R_c = F_y² / C_α with F_y = m v² / r when enabled.
pub fn resistance(vehicle: &Vehicle, sec: &TrackSection) -> Resistance {
    let (sin, _) = sec.grade_sin_cos();
    let m = vehicle.mass_kg;
    let c = match (vehicle.cornering_stiffness_n_per_rad, sec.radius_m) {
        (Some(c_alpha), Some(r)) => m * m / (r * r * c_alpha),
        _ => 0.0,
    };
    Resistance {
        a: m * G * (vehicle.rolling_resistance + sin),
        b: vehicle.drag_n_s2_per_m2,
        c,
        wind_ms: vehicle.head_wind_ms,
    }
}

/// The grip limit F = g0 + g1 v² + g2 v⁴ of the driven axle(s) (under a
/// wind, g1 multiplies the drag shape D(v) = (v + w)|v + w| instead of v²:
/// it is the weight transfer of the drag B D(v)).
///
/// Moments about the rear (front) contact point with the inertial force m a,
/// the drag and the grade all acting at the CG height h (h_a = h, as the paper
/// assumes), and m a = (F − R)/γ from eq. 14:
///
/// ```text
/// W_r = [m g l1 cos θ + h (m a + R_a + m g sin θ)] / L      (eq. 30, 34)
/// W_f = [m g l2 cos θ − h (m a + R_a + m g sin θ)] / L      (eq. 31, 35)
/// ```
///
/// Setting F = μ_x W and solving for F (linear in F):
///
/// ```text
/// rear:  F = μ [m g (l1 cos θ + h sin θ (1 − 1/γ) − h f_r/γ) + h(1 − 1/γ) B v² − (h/γ) C v⁴] / (L − μ h/γ)
/// front: F = μ [m g (l2 cos θ − h sin θ (1 − 1/γ) + h f_r/γ) − h(1 − 1/γ) B v² + (h/γ) C v⁴] / (L + μ h/γ)
/// all:   F = μ m g cos θ
/// ```
///
/// With γ = 1 and C = 0 these are eq. 37 and the corrected eq. 39: the paper's
/// eq. 32–33 and 38 carry the wrong sign of the transfer term, and eq. 39 the
/// wrong denominator (weight moves *off* the front axle under traction).
pub fn grip_force(vehicle: &Vehicle, sec: &TrackSection, res: &Resistance) -> (f64, f64, f64) {
    let (sin, cos) = sec.grade_sin_cos();
    let m = vehicle.mass_kg;
    let mu = sec.mu_x;
    let h = vehicle.cg_height_m;
    let l = vehicle.wheelbase_m;
    let gamma = vehicle.mass_factor;
    let keep = 1.0 - 1.0 / gamma;
    let f_r = vehicle.rolling_resistance;
    match vehicle.drive {
        Drive::All => (mu * m * G * cos, 0.0, 0.0),
        Drive::Rear => {
            let k = mu / (l - mu * h / gamma);
            let l1 = vehicle.cg_to_front_axle_m;
            (
                k * m * G * (l1 * cos + h * sin * keep - h * f_r / gamma),
                k * h * keep * res.b,
                -k * h / gamma * res.c,
            )
        }
        Drive::Front => {
            let k = mu / (l + mu * h / gamma);
            let l2 = vehicle.cg_to_rear_axle_m();
            (
                k * m * G * (l2 * cos - h * sin * keep + h * f_r / gamma),
                -k * h * keep * res.b,
                k * h / gamma * res.c,
            )
        }
    }
}

impl<'b> SectionModel<'b> {
    /// Builds the model of one section around its braking law
    /// ([`Braking::of_section`]).
    pub fn with_braking(
        vehicle: &Vehicle,
        sec: &TrackSection,
        method: Method,
        braking: &'b Braking,
    ) -> SectionModel<'b> {
        // Placeholders that `rebuild` overwrites (a cheap law: no root).
        let res = Resistance {
            a: 0.0,
            b: 0.0,
            c: 0.0,
            wind_ms: 0.0,
        };
        let mut model = SectionModel {
            v_max: 0.0,
            res,
            m_eff: 1.0,
            traction: Bands::new(Band {
                lo: 0.0,
                hi: 0.0,
                law: Law::new(Force::Accel { a: 0.0 }, 1.0, res, method),
                limit: Limit::Power,
            }),
            braking,
            regen: Regen::of_section(vehicle, sec, &res),
        };
        model.rebuild(vehicle, sec, method, braking);
        model
    }

    /// Rebuilds the model in place for another section (the same as
    /// [`SectionModel::with_braking`], without moving the band arrays).
    pub fn rebuild(
        &mut self,
        vehicle: &Vehicle,
        sec: &TrackSection,
        method: Method,
        braking: &'b Braking,
    ) {
        self.res = resistance(vehicle, sec);
        self.m_eff = vehicle.effective_mass_kg();
        self.v_max = speed_limit(vehicle, sec);
        traction_bands(
            vehicle,
            sec,
            &self.res,
            self.m_eff,
            self.v_max,
            method,
            &mut self.traction,
        );
        self.braking = braking;
        self.regen = Regen::of_section(vehicle, sec, &self.res);
    }

    /// Braking distance from `v_hi` down to `v_lo` (m).
    #[inline]
    pub fn brake_distance(&self, v_hi: f64, v_lo: f64) -> f64 {
        self.braking.distance(v_hi, v_lo)
    }

    /// Net traction acceleration at `v` (m/s²).
    pub fn traction_accel(&self, v: f64) -> f64 {
        let bands = &self.traction;
        let i = bands.index_of(v, true);
        bands.as_slice()[i].law.accel_at(v)
    }

    /// Braking deceleration magnitude at `v` (m/s², > 0).
    pub fn brake_decel(&self, v: f64) -> f64 {
        let bands = self.braking;
        let i = bands.index_of(v, true);
        -bands.as_slice()[i].law.accel_at(v)
    }

    /// Braking deceleration and its slope d/dv at `v`.
    pub fn brake_decel_slope(&self, v: f64) -> (f64, f64) {
        let bands = self.braking;
        let law = &bands.as_slice()[bands.index_of(v, true)].law;
        (-law.accel_at(v), -law.accel_slope(v))
    }
}
