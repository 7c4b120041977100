//! The traction envelope min(powertrain, grip, comfort) on [0, v_max]
//! (eq. 16, 26, 36–39), cut into speed bands with one closed form each and
//! split where the net acceleration crosses zero.

use super::bands::{Band, Bands, Limit, MAX_BANDS};
use super::forces::grip_force;
use super::law::{Force, Law, Method, Resistance};
use super::quad::{solve_bracketed, solve_from};
use crate::track::TrackSection;
use crate::vehicle::Vehicle;

/// The traction envelope on [0, v_max], written into `bands`.
pub(super) fn traction_bands(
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
    let windy = res.wind_ms != 0.0;
    let grip = |v: f64| {
        let u = v * v;
        if windy {
            g0 + g1 * res.shape(v) + g2 * u * u
        } else {
            g0 + u * (g1 + g2 * u)
        }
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
    if windy && g2 == 0.0 {
        // grip = g0 + g1 D(v) with D monotone: one root at most, where
        // D(v) = (F_T − g0)/g1, i.e. v = sign(d) √|d| − w.
        if g1 != 0.0 {
            let d = (f_torque - g0) / g1;
            let v = d.signum() * d.abs().sqrt() - res.wind_ms;
            if v < top_t {
                add(v);
            }
        }
    } else if windy {
        // grip(v) − F_T is no polynomial in u under a wind: scan and refine.
        let g = |v: f64| {
            let h = 1e-7 * v.max(1.0);
            (grip(v) - f_torque, (grip(v + h) - grip(v - h)) / (2.0 * h))
        };
        for v in sign_changes(g, 0.0, top_t) {
            add(v);
        }
    } else if g2 == 0.0 {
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
            let slope = if windy {
                grip(v) + v * (g1 * res.shape_slope(v) + 4.0 * g2 * v * v * v)
            } else {
                g0 + 3.0 * g1 * v * v + 5.0 * g2 * v.powi(4)
            };
            (v * grip(v) - power, slope)
        };
        // Under a wind D(v) is increasing, so with g1, g2 ≥ 0 grip is too,
        // and v grip(v) increases on [v_c, ∞) where grip(v_c) > 0.
        let monotone = if windy {
            g1 >= 0.0 && g2 >= 0.0 && grip(v_c) > 0.0
        } else {
            g0 >= 0.0 && g1 >= 0.0 && g2 >= 0.0
        };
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
    let windy = res.wind_ms != 0.0;
    // R is increasing in v (b, c ≥ 0), so its least value is at rest.
    let min_res = if windy {
        res.at(0.0).min(res.at(top))
    } else {
        res.a.min(res.at(top))
    };
    let mut max_force: f64 = vehicle.torque_force_n();
    for b in bands.as_slice() {
        if let Force::Poly { f0, f1, f2 } = b.law.force {
            let u = b.hi * b.hi;
            // D(v) is monotone: its largest magnitude is at a band end.
            let f1_term = if windy {
                f1.abs() * res.shape(b.lo).abs().max(res.shape(b.hi).abs())
            } else {
                f1.max(0.0) * u
            };
            max_force = max_force.max(f0 + f1_term + f2.max(0.0) * u * u);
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

/// The roots of `f` (value, slope) in (lo, hi): sign changes over 32
/// pieces, each refined by the bracketed solver.
fn sign_changes(f: impl Fn(f64) -> (f64, f64), lo: f64, hi: f64) -> Vec<f64> {
    let n = 32;
    let mut roots = Vec::new();
    if hi <= lo {
        return roots;
    }
    for k in 0..n {
        let a = lo + (hi - lo) * k as f64 / n as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / n as f64;
        if f(a).0.signum() != f(b).0.signum()
            && let Some(v) = solve_bracketed(&f, a, b, 1e-15)
        {
            roots.push(v);
        }
    }
    roots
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

#[cfg(test)]
#[path = "envelope_tests.rs"]
mod tests;
