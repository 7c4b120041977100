//! Tests of [`super`] under a wind: the band edges (closed for grip =
//! torque, Newton for a monotone grip = power) are where the limits cross.

use super::*;
use crate::config::{Config, Drive};
use crate::sim::forces::resistance;

/// The envelope min(motor, grip, comfort) at v, computed directly.
fn envelope_at(v: &Vehicle, sec: &TrackSection, res: &Resistance, m_eff: f64, s: f64) -> f64 {
    let (g0, g1, g2) = grip_force(v, sec, res);
    let grip = g0 + g1 * res.shape(s) + g2 * s.powi(4);
    let motor = if s < v.cutoff_speed_ms() {
        v.torque_force_n()
    } else {
        v.max_power_w / s
    };
    let cap = m_eff * v.max_long_accel_ms2 + res.at(s);
    grip.min(motor).min(cap)
}

/// Over winds, drives, grip levels and grades: each band's force is the
/// envelope at sampled speeds inside it (1e-12 relative), and each edge
/// between two limits is where their forces cross, to 1e-10 of the speed
/// (the gap over the difference of their slopes).
#[test]
fn windy_band_edges_are_where_the_limits_cross() {
    let (mut checked_edges, mut grip_torque) = (0, 0);
    let section = |slope: f64, mu: f64| TrackSection {
        id: 1,
        x_ini_m: 0.0,
        length_m: 100.0,
        slope,
        radius_m: None,
        mu_x: mu,
        mu_y: mu,
        v_posted_ms: f64::INFINITY,
    };
    for w in [-6.0, -1.0, 2.0, 7.0] {
        for drive in [Drive::Rear, Drive::Front, Drive::All] {
            let mut c = Config::default();
            c.track.head_wind_ms = w;
            c.vehicle.drive = drive;
            // A comfort cap of 2.5 m/s² on the all-wheel-drive car (it
            // binds at low speed there), the default 60 (never) otherwise.
            if drive == Drive::All {
                c.driving.max_long_accel_ms2 = 2.5;
            }
            let v = Vehicle::from_config(&c);
            for slope in [-0.08, 0.0, 0.06] {
                // μ where grip equals the torque force at v_c / 2 (bisection),
                // and a hair either side: grip = torque edges below v_c.
                let grip_at = |mu: f64, s: f64| {
                    let sec = section(slope, mu);
                    let res = resistance(&v, &sec);
                    let (g0, g1, g2) = grip_force(&v, &sec, &res);
                    g0 + g1 * res.shape(s) + g2 * s.powi(4)
                };
                let (mut lo, mut hi) = (0.01, 5.0);
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    if grip_at(mid, 0.5 * v.cutoff_speed_ms()) < v.torque_force_n() {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                for mu in [0.25, 0.6, 1.2, lo * (1.0 - 2e-5), lo * (1.0 + 2e-5)] {
                    let sec = section(slope, mu);
                    let res = resistance(&v, &sec);
                    let m_eff = v.effective_mass_kg();
                    let v_max = 70.0;
                    let mut bands = Bands::new(Band {
                        lo: 0.0,
                        hi: 1.0,
                        law: Law::new(Force::Accel { a: 0.0 }, 1.0, res, Method::Exact(4)),
                        limit: Limit::Torque,
                    });
                    traction_bands(&v, &sec, &res, m_eff, v_max, Method::Exact(4), &mut bands);
                    let what = format!("w {w} {drive:?} μ {mu} slope {slope}");
                    for b in bands.as_slice() {
                        for k in 1..40 {
                            let s = b.lo + (b.hi - b.lo) * k as f64 / 40.0;
                            let (f, e) = (b.law.force_at(s), envelope_at(&v, &sec, &res, m_eff, s));
                            assert!(
                                (f - e).abs() <= 1e-12 * e.abs().max(1.0),
                                "{what}: {:?} at {s}: {f} vs envelope {e}",
                                b.limit
                            );
                        }
                    }
                    for pair in bands.as_slice().windows(2) {
                        let edge = pair[0].hi;
                        let (l0, l1) = (&pair[0].law, &pair[1].law);
                        let (f0, f1) = (l0.force_at(edge), l1.force_at(edge));
                        let h = 1e-4 * edge;
                        let slope =
                            |l: &Law| (l.force_at(edge + h) - l.force_at(edge - h)) / (2.0 * h);
                        let crossing = (slope(l0) - slope(l1)).abs();
                        if pair[0].limit == pair[1].limit || crossing < 1e-6 {
                            continue;
                        }
                        // Where the two forces cross, from their gap and slopes.
                        let off = (f0 - f1).abs() / crossing;
                        assert!(
                            off <= 1e-10 * edge,
                            "{what}: {:?}/{:?} edge {edge} off by {off:e} m/s",
                            pair[0].limit,
                            pair[1].limit
                        );
                        checked_edges += 1;
                        grip_torque += usize::from(
                            [pair[0].limit, pair[1].limit].contains(&Limit::Torque)
                                && [pair[0].limit, pair[1].limit].contains(&Limit::Grip),
                        );
                    }
                }
            }
        }
    }
    // The grid crosses limits, grip = torque among them.
    assert!(
        checked_edges > 50 && grip_torque > 10,
        "{checked_edges} edges, {grip_torque} grip/torque"
    );
}
