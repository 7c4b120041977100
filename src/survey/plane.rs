//! The robust local plane of the drape and the checks that it describes the
//! ground around its station rather than an extrapolation from one side.

use nalgebra::{Matrix3, Vector3};

/// A plane z = a + b dx + c dy fitted around a station (dx, dy relative to
/// the station), with what the drape checks it against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneFit {
    /// The plane at the station: its intercept a (m).
    pub z_m: f64,
    /// Standard error of the plane's prediction at the station (m).
    pub z_std_m: f64,
    /// Points kept by the robust fit.
    pub n_points: usize,
    /// Lowest kept point (m).
    pub z_min_m: f64,
    /// Highest kept point (m).
    pub z_max_m: f64,
    /// Largest angle between the bearings of two successive kept points seen
    /// from the station (rad): above π the station is outside their convex
    /// hull, and the plane extrapolates.
    pub max_gap_rad: f64,
}

/// Least-squares plane through (dx, dy, z) with two rounds of 3σ rejection
/// (σ = 1.4826 × median absolute residual, robust to the tree tops a ground
/// class lets through).
///
/// Its standard error is the textbook prediction variance of a linear model
/// at x₀ = (1, 0, 0), the station: Var ẑ₀ = s² x₀ᵀ(AᵀA)⁻¹x₀ = s² (AᵀA)⁻¹₀₀,
/// with s² = Σr²/(n − 3). Since the coordinates are relative to the station,
/// (AᵀA)⁻¹₀₀ = 1/n + d̄ᵀS⁻¹d̄ (d̄ the points' mean offset, S their scatter
/// matrix): the leverage grows as the points lie farther to one side.
pub fn robust_plane(p: &[(f64, f64, f64)], min_points: usize) -> Option<PlaneFit> {
    let mut keep: Vec<bool> = vec![true; p.len()];
    let mut result = None;
    for _round in 0..3 {
        let Some((coef, inv, n)) = solve(p, &keep, min_points) else {
            return result;
        };
        let res: Vec<f64> = p
            .iter()
            .map(|q| q.2 - (coef[0] + coef[1] * q.0 + coef[2] * q.1))
            .collect();
        let kept_res = || res.iter().zip(&keep).filter(|(_, k)| **k).map(|(r, _)| *r);
        let mut abs: Vec<f64> = kept_res().map(f64::abs).collect();
        abs.sort_by(f64::total_cmp);
        let sigma = (1.4826 * abs[abs.len() / 2]).max(1e-6);
        let ss: f64 = kept_res().map(|r| r * r).sum();
        let s2 = ss / (n as f64 - 3.0).max(1.0);
        result = Some(describe(
            p,
            &keep,
            coef[0],
            (s2 * inv[(0, 0)]).max(0.0).sqrt(),
            n,
        ));
        let next: Vec<bool> = res.iter().map(|r| r.abs() <= 3.0 * sigma).collect();
        if next == keep {
            break;
        }
        keep = next;
    }
    result
}

/// The normal equations of the kept points: (coefficients, (AᵀA)⁻¹, count),
/// or None when too few or collinear.
fn solve(
    p: &[(f64, f64, f64)],
    keep: &[bool],
    min_points: usize,
) -> Option<(Vector3<f64>, Matrix3<f64>, usize)> {
    let mut ata = Matrix3::<f64>::zeros();
    let mut atb = Vector3::<f64>::zeros();
    let mut n = 0;
    for (q, &k) in p.iter().zip(keep) {
        if k {
            let a = Vector3::new(1.0, q.0, q.1);
            ata += a * a.transpose();
            atb += a * q.2;
            n += 1;
        }
    }
    if n < min_points.max(3) {
        return None;
    }
    // Collinear points leave the plane's tilt across them free: the centred
    // scatter matrix S = AᵀA's lower block − n d̄d̄ᵀ is then singular.
    let nf = n as f64;
    let (mx, my) = (ata[(0, 1)] / nf, ata[(0, 2)] / nf);
    let (sxx, syy, sxy) = (
        ata[(1, 1)] - nf * mx * mx,
        ata[(2, 2)] - nf * my * my,
        ata[(1, 2)] - nf * mx * my,
    );
    if sxx * syy - sxy * sxy <= 1e-9 * (sxx + syy).powi(2) {
        return None;
    }
    let inv = ata.try_inverse()?;
    Some((inv * atb, inv, n))
}

/// The fit with the range and the angular coverage of its kept points.
fn describe(p: &[(f64, f64, f64)], keep: &[bool], z: f64, se: f64, n: usize) -> PlaneFit {
    let kept = || p.iter().zip(keep).filter(|(_, k)| **k).map(|(q, _)| *q);
    let z_min_m = kept().map(|q| q.2).fold(f64::INFINITY, f64::min);
    let z_max_m = kept().map(|q| q.2).fold(f64::NEG_INFINITY, f64::max);
    PlaneFit {
        z_m: z,
        z_std_m: se,
        n_points: n,
        z_min_m,
        z_max_m,
        max_gap_rad: max_angular_gap(kept().map(|q| (q.0, q.1))),
    }
}

/// The largest angle between successive bearings of the offsets (rad); 2π
/// with fewer than two of them. A point on the station itself covers every
/// direction (gap 0): the station is then one of the points.
pub fn max_angular_gap(offsets: impl Iterator<Item = (f64, f64)>) -> f64 {
    use std::f64::consts::TAU;
    let mut bearings = Vec::new();
    for (dx, dy) in offsets {
        if dx.hypot(dy) < 1e-9 {
            return 0.0;
        }
        bearings.push(dy.atan2(dx));
    }
    if bearings.len() < 2 {
        return TAU;
    }
    bearings.sort_by(f64::total_cmp);
    let wrap = bearings[0] + TAU - bearings[bearings.len() - 1];
    bearings
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(wrap, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn plane_fit_recovers_a_tilted_plane_and_rejects_outliers() {
        let mut p = Vec::new();
        for i in -5..=5 {
            for j in -5..=5 {
                let (x, y) = (i as f64 * 0.5, j as f64 * 0.5);
                p.push((x, y, 100.0 + 0.05 * x - 0.02 * y));
            }
        }
        p.push((0.1, 0.1, 140.0)); // a tree top
        let f = robust_plane(&p, 6).unwrap();
        assert!((f.z_m - 100.0).abs() < 1e-9, "{}", f.z_m);
        assert!(f.z_std_m < 1e-6);
        assert_eq!(f.n_points, 121);
        assert!(f.z_max_m < 101.0, "the tree top is not in the range");
        assert_eq!(f.max_gap_rad, 0.0, "a point on the station");
    }

    #[test]
    fn angular_gap_of_surrounding_and_one_sided_points() {
        let ring = (0..8).map(|k| {
            let a = k as f64 * PI / 4.0;
            (a.cos(), a.sin())
        });
        assert!((max_angular_gap(ring) - PI / 4.0).abs() < 1e-12);
        // All on the east side: the gap is the whole west.
        let east = [(1.0, -1.0), (1.0, 0.0), (1.0, 1.0)];
        assert!((max_angular_gap(east.into_iter()) - 1.5 * PI).abs() < 1e-12);
        assert_eq!(max_angular_gap([(1.0, 0.0)].into_iter()), 2.0 * PI);
    }

    #[test]
    fn collinear_points_give_no_plane() {
        let p: Vec<_> = (0..10).map(|i| (i as f64, 2.0 * i as f64, 5.0)).collect();
        assert!(robust_plane(&p, 3).is_none());
    }
}
