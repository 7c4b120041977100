//! The road's cross-section: the carriageway with its crown or
//! superelevation, gravel shoulders, then a ditch and a cut slope or a fill
//! slope on each side; the surface under each lateral offset and its
//! intensity distribution; and a seeded generator of airborne-LIDAR ground
//! points around an axis with that cross-section (the synthetic survey's and
//! the tests' road).
//!
//! The relocation ([`super::relocate`]) uses the same model's two signals:
//! the carriageway is darker than everything beside it (overlapping
//! distributions, not separable point by point), its edge lines are bright,
//! and the platform is a plane whose edges are breaklines.

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::RoadPoint;

/// What a point at some lateral offset falls on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// The carriageway.
    Asphalt,
    /// A painted edge line.
    Paint,
    /// The shoulders.
    Gravel,
    /// Ditches, cut and fill slopes.
    Soil,
    /// Everything beyond.
    Grass,
}

impl Surface {
    /// Mean and standard deviation of the raw LAS intensity on this surface
    /// (a gain of 1): asphalt darkest, paint brightest; asphalt and gravel
    /// overlap by about one σ.
    pub fn intensity_mean_sd(self) -> (f64, f64) {
        match self {
            Surface::Asphalt => (22.0, 7.0),
            Surface::Paint => (110.0, 20.0),
            Surface::Gravel => (38.0, 10.0),
            Surface::Soil => (42.0, 11.0),
            Surface::Grass => (50.0, 14.0),
        }
    }
}

/// What lies beyond a shoulder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// A ditch, then a slope up (the road cut into the hillside).
    Cut,
    /// A slope down (the road on an embankment).
    Fill,
}

/// One cross-section of the road; lateral offsets `d` are positive to the
/// left of the direction of travel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrossSection {
    /// Carriageway width, edge to edge (m).
    pub width_m: f64,
    /// Crown crossfall either side of the axis (dz/dd, ~0.02).
    pub crossfall: f64,
    /// Signed one-way crossfall replacing the crown in tight curves:
    /// z = superelevation · d (negative in a left curve: the inside is lower).
    pub superelevation: f64,
    /// Gravel shoulder width beyond each edge (m).
    pub shoulder_m: f64,
    /// What lies beyond the left shoulder.
    pub left: Side,
    /// What lies beyond the right shoulder.
    pub right: Side,
    /// Width of the painted edge lines (m).
    pub line_width_m: f64,
    /// Distance from the carriageway edge in to the edge line's centre (m).
    pub line_inset_m: f64,
}

/// Ditch width and depth (m), cut and fill slopes (dz/dd), and the largest
/// height of a slope before the natural terrain takes over (m).
const DITCH_W_M: f64 = 1.0;
const DITCH_DEPTH_M: f64 = 0.5;
const CUT_SLOPE: f64 = 1.0;
const FILL_SLOPE: f64 = 0.67;
const SLOPE_HEIGHT_M: f64 = 2.0;
/// Shoulders fall away a little faster than the carriageway.
const SHOULDER_FALL: f64 = 0.04;
/// Natural terrain slope beyond the cut or fill (dz/dd).
const TERRAIN_SLOPE: f64 = 0.1;

impl CrossSection {
    /// A plain two-lane section: crown 2 %, 0.5 m shoulders, 0.15 m lines.
    pub fn standard(width_m: f64) -> Self {
        CrossSection {
            width_m,
            crossfall: 0.02,
            superelevation: 0.0,
            shoulder_m: 0.5,
            left: Side::Cut,
            right: Side::Fill,
            line_width_m: 0.15,
            line_inset_m: 0.1,
        }
    }

    /// The carriageway's z at offset `d` (no clamping to the edges).
    fn carriageway_z(&self, d: f64) -> f64 {
        if self.superelevation != 0.0 {
            self.superelevation * d
        } else {
            -self.crossfall * d.abs()
        }
    }

    /// z of the ground at lateral offset `d` relative to the axis (m).
    pub fn z_offset(&self, d: f64) -> f64 {
        let half = 0.5 * self.width_m;
        let u = d.abs();
        if u <= half {
            return self.carriageway_z(d);
        }
        let edge_z = self.carriageway_z(half * d.signum());
        if u <= half + self.shoulder_m {
            return edge_z - SHOULDER_FALL * (u - half);
        }
        let platform_z = edge_z - SHOULDER_FALL * self.shoulder_m;
        // p: distance beyond the platform's breakline.
        let p = u - half - self.shoulder_m;
        let side = if d > 0.0 { self.left } else { self.right };
        platform_z
            + match side {
                Side::Cut if p < 0.5 * DITCH_W_M => -DITCH_DEPTH_M * p / (0.5 * DITCH_W_M),
                Side::Cut if p < DITCH_W_M => -DITCH_DEPTH_M * (DITCH_W_M - p) / (0.5 * DITCH_W_M),
                Side::Cut => {
                    let run = p - DITCH_W_M;
                    (CUT_SLOPE * run).min(SLOPE_HEIGHT_M)
                        + TERRAIN_SLOPE * (run - SLOPE_HEIGHT_M / CUT_SLOPE).max(0.0)
                }
                Side::Fill => {
                    -(FILL_SLOPE * p).min(SLOPE_HEIGHT_M)
                        - TERRAIN_SLOPE * (p - SLOPE_HEIGHT_M / FILL_SLOPE).max(0.0)
                }
            }
    }

    /// The surface at lateral offset `d`.
    pub fn surface(&self, d: f64) -> Surface {
        let half = 0.5 * self.width_m;
        let u = d.abs();
        if u <= half {
            let line_centre = half - self.line_inset_m;
            if (u - line_centre).abs() <= 0.5 * self.line_width_m {
                Surface::Paint
            } else {
                Surface::Asphalt
            }
        } else if u <= half + self.shoulder_m {
            Surface::Gravel
        } else if u <= half + self.shoulder_m + 3.0 {
            Surface::Soil
        } else {
            Surface::Grass
        }
    }

    /// A raw intensity drawn for a point at offset `d`, scaled by the flight
    /// line's `gain` (log-normal-free: a clamped gaussian).
    pub fn intensity_draw(&self, d: f64, gain: f64, rng: &mut ChaCha8Rng) -> u16 {
        let (mean, sd) = self.surface(d).intensity_mean_sd();
        ((mean + sd * gauss(rng)) * gain).clamp(1.0, 65535.0) as u16
    }
}

/// A sample of a road's axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisSample {
    /// Chainage (m).
    pub s_m: f64,
    /// Easting (m).
    pub x: f64,
    /// Northing (m).
    pub y: f64,
    /// Axis elevation (m).
    pub z_m: f64,
    /// Direction of travel (rad, from +x counter-clockwise).
    pub heading_rad: f64,
    /// Signed curvature (1/m, positive to the left).
    pub curvature_per_m: f64,
}

/// An axis of constant-curvature pieces `(length_m, curvature_per_m)` from
/// `start = (x, y, z, heading)` at `grade` (dz/ds), sampled every `step_m`.
pub fn axis_from_pieces(
    start: (f64, f64, f64, f64),
    pieces: &[(f64, f64)],
    grade: f64,
    step_m: f64,
) -> Vec<AxisSample> {
    let (mut x, mut y, z0, mut h) = start;
    let mut out = Vec::new();
    let mut s = 0.0;
    for &(length_m, k) in pieces {
        let n = (length_m / step_m).ceil().max(1.0) as usize;
        let ds = length_m / n as f64;
        for _ in 0..n {
            out.push(AxisSample {
                s_m: s,
                x,
                y,
                z_m: z0 + grade * s,
                heading_rad: h,
                curvature_per_m: k,
            });
            // Exact step along the arc (or the chord of a straight).
            let dh = k * ds;
            let (c, l) = if dh.abs() < 1e-12 {
                (h, ds)
            } else {
                (h + 0.5 * dh, 2.0 * (0.5 * dh).sin() / k)
            };
            x += l * c.cos();
            y += l * c.sin();
            h += dh;
            s += ds;
        }
    }
    let k_last = pieces.last().map_or(0.0, |p| p.1);
    out.push(AxisSample {
        s_m: s,
        x,
        y,
        z_m: z0 + grade * s,
        heading_rad: h,
        curvature_per_m: k_last,
    });
    out
}

/// One road of a generated cloud: its axis and the carriageway width as a
/// function of chainage.
pub struct SynthRoad<'a> {
    /// The axis, sampled densely (≤ 1 m).
    pub axis: &'a [AxisSample],
    /// Mean carriageway width (m).
    pub width_m: f64,
    /// Amplitude of the slow width variation (m, period 700 m).
    pub width_wave_m: f64,
}

impl SynthRoad<'_> {
    /// The cross-section at chainage `s` with curvature `k`: superelevation
    /// toward the inside below R = 150 m, cut and fill alternating every
    /// 150 m.
    pub fn section_at(&self, s: f64, k: f64) -> CrossSection {
        let mut cs = CrossSection::standard(
            self.width_m + self.width_wave_m * (std::f64::consts::TAU * s / 700.0).sin(),
        );
        if k.abs() > 1.0 / 150.0 {
            cs.superelevation = -k.signum() * 0.05;
        }
        if (s / 150.0).floor() as i64 % 2 == 1 {
            (cs.left, cs.right) = (Side::Fill, Side::Cut);
        }
        cs
    }
}

/// How to sample a cloud.
#[derive(Debug, Clone, PartialEq)]
pub struct CloudSpec {
    /// Seed of every draw.
    pub seed: u64,
    /// Ground point density (points per m²).
    pub density_pts_m2: f64,
    /// Gaussian z noise σ (m).
    pub z_noise_m: f64,
    /// Points are drawn this far either side of each axis (m).
    pub half_width_m: f64,
    /// Write intensities (false: every intensity is 0).
    pub intensity: bool,
    /// Flight lines: strips of this width (m) across x, each with its own
    /// intensity gain (0.75–1.3) and `point_source_id`.
    pub strip_width_m: f64,
    /// Chainage ranges of the first road under canopy: only vegetation
    /// returns (class 5), no ground.
    pub canopy: Vec<(f64, f64)>,
    /// Chainage ranges of the first road with no points at all.
    pub gaps: Vec<(f64, f64)>,
}

impl Default for CloudSpec {
    fn default() -> Self {
        CloudSpec {
            seed: 1,
            density_pts_m2: 0.5,
            z_noise_m: 0.2,
            half_width_m: 20.0,
            intensity: true,
            strip_width_m: 400.0,
            canopy: Vec::new(),
            gaps: Vec::new(),
        }
    }
}

/// Ground points around `roads` (each point takes the cross-section of the
/// nearest road), uniform at the spec's density, deterministic in its seed.
pub fn generate(roads: &[SynthRoad], spec: &CloudSpec) -> Vec<RoadPoint> {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let (all, owner): (Vec<[f64; 2]>, Vec<(usize, usize)>) = roads
        .iter()
        .enumerate()
        .flat_map(|(r, road)| {
            road.axis
                .iter()
                .enumerate()
                .map(move |(i, a)| ([a.x, a.y], (r, i)))
        })
        .unzip();
    if all.is_empty() {
        return Vec::new();
    }
    let tree = ImmutableKdTree::new_from_slice(&all).expect("non-empty axes");
    let gains: Vec<f64> = (0..64).map(|_| 0.75 + 0.55 * rng.random::<f64>()).collect();
    let half = spec.half_width_m;
    let mut out = Vec::new();
    for (r, road) in roads.iter().enumerate() {
        for (i, w) in road.axis.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let step = b.s_m - a.s_m;
            // Poisson count of the strip, thinned on the inside of curves by
            // the area factor (1 − d κ) so the density is uniform in the plane.
            let expected =
                spec.density_pts_m2 * step * 2.0 * half * (1.0 + half * a.curvature_per_m.abs());
            for _ in 0..poisson(expected, &mut rng) {
                let t = rng.random::<f64>() * step;
                let d = (2.0 * rng.random::<f64>() - 1.0) * half;
                if rng.random::<f64>() * (1.0 + half * a.curvature_per_m.abs())
                    > 1.0 - d * a.curvature_per_m
                {
                    continue;
                }
                let (x0, y0) = (a.x + t * a.heading_rad.cos(), a.y + t * a.heading_rad.sin());
                let (x, y) = (x0 - d * a.heading_rad.sin(), y0 + d * a.heading_rad.cos());
                let nn = tree
                    .query(&[x, y])
                    .nearest_one::<SquaredEuclidean<f64>>()
                    .execute();
                // A point drawn here belongs to another stretch (the inside of
                // a hairpin, a second road): that stretch draws its own.
                let (nr, ni) = owner[nn.item as usize];
                if nr != r || ni.abs_diff(i) > 1 {
                    continue;
                }
                let dz_ds = (b.z_m - a.z_m) / step;
                if let Some(p) =
                    draw_point(road, r == 0, a, dz_ds, t, d, (x, y), spec, &gains, &mut rng)
                {
                    out.push(p);
                }
            }
        }
    }
    out
}

/// One point at offset `d`, `t` past axis sample `a`; `None` in a gap.
#[allow(clippy::too_many_arguments)]
fn draw_point(
    road: &SynthRoad,
    first: bool,
    a: AxisSample,
    dz_ds: f64,
    t: f64,
    d: f64,
    (x, y): (f64, f64),
    spec: &CloudSpec,
    gains: &[f64],
    rng: &mut ChaCha8Rng,
) -> Option<RoadPoint> {
    let s = a.s_m + t;
    let inside = |ranges: &[(f64, f64)]| first && ranges.iter().any(|&(lo, hi)| s >= lo && s <= hi);
    if inside(&spec.gaps) {
        return None;
    }
    let cs = road.section_at(s, a.curvature_per_m);
    let ground_z = a.z_m + t * dz_ds + cs.z_offset(d);
    let strip = ((x / spec.strip_width_m).floor() as i64).rem_euclid(gains.len() as i64) as usize;
    let intensity = if spec.intensity {
        cs.intensity_draw(d, gains[strip], rng)
    } else {
        0
    };
    let (z, class) = if inside(&spec.canopy) {
        (ground_z + 8.0 + 7.0 * rng.random::<f64>(), 5)
    } else {
        (ground_z + spec.z_noise_m * gauss(rng), 2)
    };
    Some(RoadPoint {
        x,
        y,
        z,
        intensity,
        source_id: 1 + strip as u16,
        class,
    })
}

/// A standard normal draw (Box–Muller).
pub(crate) fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * rng.random::<f64>()).cos()
}

/// A Poisson draw of mean `lambda` (inversion; a gaussian above 30).
fn poisson(lambda: f64, rng: &mut ChaCha8Rng) -> usize {
    if lambda > 30.0 {
        return (lambda + lambda.sqrt() * gauss(rng)).round().max(0.0) as usize;
    }
    let (mut k, mut p, l) = (0, 1.0, (-lambda).exp());
    loop {
        p *= rng.random::<f64>();
        if p <= l {
            return k;
        }
        k += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_platform_is_a_crowned_plane_with_breaklines_at_its_edges() {
        let cs = CrossSection::standard(6.0);
        assert!((cs.z_offset(3.0) + 0.06).abs() < 1e-12);
        assert!((cs.z_offset(-1.5) - cs.z_offset(1.5)).abs() < 1e-12);
        // Beyond the shoulder: a ditch on the cut side, a fill slope on the other.
        let edge = cs.z_offset(3.5);
        assert!(cs.z_offset(4.0) < edge - 0.4);
        assert!(cs.z_offset(-5.0) < cs.z_offset(-3.5) - 0.9);
        assert_eq!(cs.surface(2.9), Surface::Paint);
        assert_eq!(cs.surface(0.0), Surface::Asphalt);
        assert_eq!(cs.surface(3.2), Surface::Gravel);
    }

    #[test]
    fn arcs_close_on_their_radius() {
        // A full circle of R = 50 m comes back to its start.
        let r = 50.0;
        let ax = axis_from_pieces(
            (0.0, 0.0, 0.0, 0.0),
            &[(std::f64::consts::TAU * r, 1.0 / r)],
            0.0,
            0.5,
        );
        let end = ax.last().unwrap();
        assert!(end.x.hypot(end.y) < 1e-6, "{} {}", end.x, end.y);
    }

    #[test]
    fn the_density_is_the_spec_s() {
        let ax = axis_from_pieces((0.0, 0.0, 0.0, 0.0), &[(500.0, 0.0)], 0.0, 0.5);
        let road = SynthRoad {
            axis: &ax,
            width_m: 6.5,
            width_wave_m: 0.0,
        };
        let pts = generate(&[road], &CloudSpec::default());
        let expected = 0.5 * 500.0 * 40.0;
        assert!(
            (pts.len() as f64 - expected).abs() < 4.0 * expected.sqrt(),
            "{}",
            pts.len()
        );
    }
}
