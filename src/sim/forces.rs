//! Forces on one section: resistance (eq. 10–12), the speed limit (eq. 48–49),
//! the traction envelope min(powertrain, grip, comfort) (eq. 16, 26, 36–39) and
//! the braking law (eq. 40–42), each cut into speed bands with one closed form.

use super::law::{Force, Law, Method, Resistance};
use super::quad::{solve_bracketed, solve_from};
use crate::config::Drive;
use crate::track::TrackSection;
use crate::vehicle::{G, Vehicle};

/// The most bands one traction envelope can have.
pub const MAX_BANDS: usize = 8;

/// What limits the force in a band (the trace's `limit` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// Motor torque, eq. 26 below v_c (regime 1).
    Torque,
    /// Tyre grip on the driven axle(s), eq. 36–39 (regime 1).
    Grip,
    /// Longitudinal comfort limit a_x (regime 1).
    Comfort,
    /// Motor power, eq. 26 above v_c (regime 2).
    Power,
    /// Constant speed at v_max, eq. 57 (regime 3).
    Cruise,
    /// Braking at the grip limit, eq. 40–41 (regime 4).
    BrakeGrip,
    /// Braking at the deceleration limit, eq. 42 (regime 4).
    BrakeLimit,
}

impl Limit {
    /// The paper's regime number (Fig. 9).
    pub fn regime(self) -> u8 {
        match self {
            Limit::Torque | Limit::Grip | Limit::Comfort => 1,
            Limit::Power => 2,
            Limit::Cruise => 3,
            Limit::BrakeGrip | Limit::BrakeLimit => 4,
        }
    }

    /// Lower-case name for files.
    pub fn name(self) -> &'static str {
        match self {
            Limit::Torque => "torque",
            Limit::Grip => "grip",
            Limit::Comfort => "comfort",
            Limit::Power => "power",
            Limit::Cruise => "cruise",
            Limit::BrakeGrip => "brake_grip",
            Limit::BrakeLimit => "brake_limit",
        }
    }
}

/// A speed interval [lo, hi] with one law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Lower speed (m/s).
    pub lo: f64,
    /// Upper speed (m/s).
    pub hi: f64,
    /// The law.
    pub law: Law,
    /// What limits the force.
    pub limit: Limit,
}

/// Up to N bands sorted by speed, contiguous, covering [0, top].
#[derive(Debug, Clone, Copy)]
pub struct Bands<const N: usize> {
    len: usize,
    items: [Band; N],
}

impl<const N: usize> Bands<N> {
    fn new(first: Band) -> Self {
        Bands {
            len: 1,
            items: [first; N],
        }
    }

    fn push(&mut self, band: Band) {
        if self.len < N {
            self.items[self.len] = band;
            self.len += 1;
        }
    }

    /// Inserts `band` at position `at`, dropping the last band if full.
    fn insert(&mut self, at: usize, band: Band) {
        let end = self.len.min(N - 1);
        for k in (at..end).rev() {
            self.items[k + 1] = self.items[k];
        }
        self.items[at] = band;
        self.len = (self.len + 1).min(N);
    }

    /// The bands as a slice.
    pub fn as_slice(&self) -> &[Band] {
        &self.items[..self.len]
    }

    /// Index of the band holding `v`; at a shared edge, the upper band when
    /// `upward`, else the lower.
    pub fn index_of(&self, v: f64, upward: bool) -> usize {
        let bands = self.as_slice();
        for (i, b) in bands.iter().enumerate() {
            let inside = if upward {
                v >= b.lo && v < b.hi
            } else {
                v > b.lo && v <= b.hi
            };
            if inside {
                return i;
            }
        }
        if v <= bands[0].lo { 0 } else { self.len - 1 }
    }
}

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
}

/// The braking law on [0, ∞): grip-limited below a speed, capped above.
pub type Braking = Bands<2>;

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

/// R(v) on a section: rolling + grade (eq. 11–12), drag (eq. 10), and the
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
    }
}

/// The grip limit F = g0 + g1 v² + g2 v⁴ of the driven axle(s).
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

impl Braking {
    /// Builds the braking law of one section alone (the backward pass needs no traction).
    pub fn of_section(
        vehicle: &Vehicle,
        sec: &TrackSection,
        method: Method,
    ) -> Result<Braking, ModelError> {
        let res = resistance(vehicle, sec);
        braking_bands(vehicle, sec, &res, vehicle.effective_mass_kg(), method)
    }

    /// Braking distance from `v_hi` down to `v_lo` (m).
    #[inline]
    pub fn distance(&self, v_hi: f64, v_lo: f64) -> f64 {
        let mut s = 0.0;
        for b in self.as_slice() {
            let top = v_hi.min(b.hi);
            let bottom = v_lo.max(b.lo);
            if top > bottom {
                s += b.law.distance(top, bottom);
            }
        }
        s
    }

    /// The speed from which braking over `d` metres ends at `v_end` (m/s).
    pub fn brake_back(&self, v_end: f64, d: f64, tol: f64) -> f64 {
        let mut v = v_end;
        let mut left = d;
        for b in self.as_slice() {
            if v >= b.hi {
                continue;
            }
            let full = if b.hi.is_finite() {
                b.law.distance(b.hi, v)
            } else {
                f64::INFINITY
            };
            if full >= left {
                return speed_before(&b.law, v, left, b.hi, tol);
            }
            left -= full;
            v = b.hi;
        }
        v
    }
}

/// The speed v ≥ v2 from which `law` (a deceleration) reaches v2 after `d` m.
fn speed_before(law: &Law, v2: f64, d: f64, v_cap: f64, tol: f64) -> f64 {
    if d <= 0.0 {
        return v2;
    }
    // Running the autonomous ODE du/ds = 2a backwards is speed_after with −d
    // for the closed linear form; otherwise bracket and solve.
    if let Some(v) = law.speed_back_closed(v2, d) {
        return v;
    }
    let hi = if v_cap.is_finite() {
        v_cap
    } else {
        let mut hi = (v2 * v2 + 2.0 * (-law.accel_at(v2)).max(1.0) * d).sqrt() + 1.0;
        while law.distance(hi, v2) < d && hi < 1e6 {
            hi *= 2.0;
        }
        hi
    };
    solve_bracketed(
        |v| (law.distance(v, v2) - d, -v / law.accel_at(v)),
        v2,
        hi,
        tol,
    )
    .unwrap_or(hi)
}

/// The traction envelope on [0, v_max], written into `bands`.
fn traction_bands(
    vehicle: &Vehicle,
    sec: &TrackSection,
    res: &Resistance,
    m_eff: f64,
    v_max: f64,
    method: Method,
    bands: &mut Bands<MAX_BANDS>,
) {
    let f_torque = vehicle.torque_force_n();
    let power = vehicle.max_power_w;
    let v_c = vehicle.cutoff_speed_ms();
    let (g0, g1, g2) = grip_force(vehicle, sec, res);
    let grip = |v: f64| {
        let u = v * v;
        g0 + u * (g1 + g2 * u)
    };
    let motor = |v: f64| if v < v_c { f_torque } else { power / v };

    // Breakpoints of min(motor, grip) on (0, v_max).
    let mut cuts = [0.0f64; MAX_BANDS];
    let mut n_cuts = 0;
    let mut add = |v: f64| {
        if v > 0.0 && v < v_max && n_cuts < MAX_BANDS - 2 {
            cuts[n_cuts] = v;
            n_cuts += 1;
        }
    };
    add(v_c);
    // grip = torque on (0, v_c): a quadratic in u = v².
    let top_t = v_c.min(v_max);
    if g2 == 0.0 {
        if g1 != 0.0 {
            let u = (f_torque - g0) / g1;
            if u > 0.0 {
                let v = u.sqrt();
                if v < top_t {
                    add(v);
                }
            }
        }
    } else {
        let disc = g1 * g1 - 4.0 * g2 * (g0 - f_torque);
        if disc >= 0.0 {
            for sign in [-1.0, 1.0] {
                let u = (-g1 + sign * disc.sqrt()) / (2.0 * g2);
                if u > 0.0 && u.sqrt() < top_t {
                    add(u.sqrt());
                }
            }
        }
    }
    // grip = power on (v_c, v_max): roots of v·grip(v) − P.
    if v_c < v_max {
        let h = |v: f64| {
            (
                v * grip(v) - power,
                g0 + 3.0 * g1 * v * v + 5.0 * g2 * v.powi(4),
            )
        };
        let monotone = g0 >= 0.0 && g1 >= 0.0 && g2 >= 0.0;
        if monotone {
            // One root at most; grip is nearly constant, so P / g0 is close.
            let (h_lo, h_hi) = (h(v_c).0, h(v_max).0);
            if h_lo < 0.0 && h_hi > 0.0 {
                add(solve_from(
                    h,
                    v_c,
                    v_max,
                    -1.0,
                    power / g0.max(1e-9),
                    1e-15,
                    f64::INFINITY,
                ));
            }
        } else {
            let pieces = 16;
            let step = (v_max - v_c) / pieces as f64;
            for k in 0..pieces {
                let (a, b) = (v_c + k as f64 * step, v_c + (k + 1) as f64 * step);
                if h(a).0.signum() != h(b).0.signum()
                    && let Some(v) = solve_bracketed(h, a, b, 1e-15)
                {
                    add(v);
                }
            }
        }
    }
    let cuts = &mut cuts[..n_cuts];
    cuts.sort_by(f64::total_cmp);

    let pick = |lo: f64, hi: f64| {
        let mid = 0.5 * (lo + hi);
        if grip(mid) < motor(mid) {
            (
                Force::Poly {
                    f0: g0,
                    f1: g1,
                    f2: g2,
                },
                Limit::Grip,
            )
        } else if mid < v_c {
            (
                Force::Poly {
                    f0: f_torque,
                    f1: 0.0,
                    f2: 0.0,
                },
                Limit::Torque,
            )
        } else {
            (Force::Power { p: power }, Limit::Power)
        }
    };
    let mut edges = [0.0f64; MAX_BANDS];
    edges[1..=cuts.len()].copy_from_slice(cuts);
    edges[cuts.len() + 1] = v_max;
    let n_edges = cuts.len() + 2;
    // Merge neighbouring intervals with the same limit, then build one law each.
    let mut pieces = [(0.0f64, 0.0f64, Force::Power { p: 0.0 }, Limit::Power); MAX_BANDS];
    let mut n_pieces = 0;
    for w in 0..n_edges - 1 {
        let (force, limit) = pick(edges[w], edges[w + 1]);
        if n_pieces > 0 && pieces[n_pieces - 1].3 == limit {
            pieces[n_pieces - 1].1 = edges[w + 1];
        } else {
            pieces[n_pieces] = (edges[w], edges[w + 1], force, limit);
            n_pieces += 1;
        }
    }
    let band = |(lo, hi, force, limit): (f64, f64, Force, Limit)| Band {
        lo,
        hi,
        law: Law::new(force, m_eff, *res, method),
        limit,
    };
    bands.len = 0;
    for p in pieces.iter().take(n_pieces) {
        bands.push(band(*p));
    }
    apply_comfort(bands, vehicle, res, m_eff, method);
    split_at_terminal_speeds(bands);
}

/// Caps the traction force at m γ a_x + R(v) where that is lower (eq. 16).
fn apply_comfort(
    bands: &mut Bands<MAX_BANDS>,
    vehicle: &Vehicle,
    res: &Resistance,
    m_eff: f64,
    method: Method,
) {
    let a_x = vehicle.max_long_accel_ms2;
    if !a_x.is_finite() {
        return;
    }
    // Cheap dismissal: F_cap ≥ m γ a_x + min R, while no band force exceeds
    // the torque force or the grip's upper bound on [0, v_max].
    let top = bands.as_slice()[bands.len - 1].hi;
    let min_res = res.a.min(res.at(top));
    let mut max_force: f64 = vehicle.torque_force_n();
    for b in bands.as_slice() {
        if let Force::Poly { f0, f1, f2 } = b.law.force {
            let u = b.hi * b.hi;
            max_force = max_force.max(f0 + f1.max(0.0) * u + f2.max(0.0) * u * u);
        }
    }
    if m_eff * a_x + min_res >= max_force * 1.001 {
        return;
    }
    let cap_law = Law::new(Force::Accel { a: a_x }, m_eff, *res, method);
    let mut out: Option<Bands<MAX_BANDS>> = None;
    for b in bands.as_slice() {
        let diff = |v: f64| b.law.force_at(v.max(1e-9)) - cap_law.force_at(v);
        // Scan for sign changes of (band force − cap force), refine each.
        let n = 32;
        let mut edges = vec![b.lo];
        for k in 0..n {
            let (x0, x1) = (
                b.lo + (b.hi - b.lo) * k as f64 / n as f64,
                b.lo + (b.hi - b.lo) * (k + 1) as f64 / n as f64,
            );
            if diff(x0).signum() != diff(x1).signum()
                && let Some(v) = solve_bracketed(
                    |v| {
                        let h = 1e-7 * v.max(1.0);
                        (diff(v), (diff(v + h) - diff(v - h)) / (2.0 * h))
                    },
                    x0,
                    x1,
                    1e-15,
                )
            {
                edges.push(v);
            }
        }
        edges.push(b.hi);
        for w in edges.windows(2) {
            let mid = 0.5 * (w[0] + w[1]);
            let piece = if diff(mid) > 0.0 {
                Band {
                    lo: w[0],
                    hi: w[1],
                    law: cap_law,
                    limit: Limit::Comfort,
                }
            } else {
                Band {
                    lo: w[0],
                    hi: w[1],
                    ..*b
                }
            };
            match &mut out {
                None => out = Some(Bands::new(piece)),
                Some(o) => o.push(piece),
            }
        }
    }
    if let Some(o) = out {
        *bands = o;
    }
}

/// Splits bands where the net acceleration crosses zero, and records that
/// terminal speed on both sides (for the quadrature substitution).
fn split_at_terminal_speeds(bands: &mut Bands<MAX_BANDS>) {
    let mut k = 0;
    while k < bands.len {
        // Look through a reference: most bands have no zero, and a Band is
        // 144 bytes.
        let band = &bands.items[k];
        if let Some(vr) = band.law.zero_in(band.lo, band.hi) {
            let b = *band;
            let mut law = b.law;
            law.root = Some(vr);
            bands.items[k] = Band { hi: vr, law, ..b };
            bands.insert(k + 1, Band { lo: vr, law, ..b });
            k += 1;
        }
        k += 1;
    }
}

fn braking_bands(
    vehicle: &Vehicle,
    sec: &TrackSection,
    res: &Resistance,
    m_eff: f64,
    method: Method,
) -> Result<Braking, ModelError> {
    let (_, cos) = sec.grade_sin_cos();
    // F_b = m g μ_x η_b (eq. 40); the grade's normal load factor cos θ is kept.
    let f_b = vehicle.mass_kg * G * sec.mu_x * vehicle.braking_efficiency * cos;
    if f_b + res.a <= 0.0 {
        return Err(ModelError::CannotBrake { slope: sec.slope });
    }
    let d_cap = vehicle
        .max_braking_decel_ms2
        .min(vehicle.max_long_accel_ms2);
    let grip = Band {
        lo: 0.0,
        hi: f64::INFINITY,
        law: Law::new(
            Force::Poly {
                f0: -f_b,
                f1: 0.0,
                f2: 0.0,
            },
            m_eff,
            *res,
            method,
        ),
        limit: Limit::BrakeGrip,
    };
    let capped = |lo: f64| Band {
        lo,
        hi: f64::INFINITY,
        law: Law::new(Force::Accel { a: -d_cap }, m_eff, *res, method),
        limit: Limit::BrakeLimit,
    };
    // Deceleration (F_b + R(v)) / (m γ) grows with v; it meets the cap where
    // A + B u + C u² = m γ d_cap − F_b.
    let target = m_eff * d_cap - f_b - res.a;
    if target <= 0.0 {
        return Ok(Bands::new(capped(0.0)));
    }
    if !d_cap.is_finite() {
        return Ok(Bands::new(grip));
    }
    let u = if res.c > 0.0 {
        (-res.b + (res.b * res.b + 4.0 * res.c * target).sqrt()) / (2.0 * res.c)
    } else if res.b > 0.0 {
        target / res.b
    } else {
        f64::INFINITY
    };
    if !u.is_finite() {
        return Ok(Bands::new(grip));
    }
    let v_bc = u.sqrt();
    let mut bands = Bands::new(Band { hi: v_bc, ..grip });
    bands.push(capped(v_bc));
    Ok(bands)
}
