//! Stations on a fitted chain: which element owns each station (by chainage
//! along the stations' polyline), and each station's chainage along the
//! chain itself, the road's length as fitted.

use super::g1::Element;
use crate::geom::nearest_on_polyline;

/// Chainage of every point along the points' polyline (from 0).
pub fn chainages(pts: &[(f64, f64)]) -> Vec<f64> {
    let mut s = 0.0;
    pts.iter()
        .enumerate()
        .map(|(i, q)| {
            if i > 0 {
                s += (q.0 - pts[i - 1].0).hypot(q.1 - pts[i - 1].1);
            }
            s
        })
        .collect()
}

/// Where each element starts along the points' polyline (points are
/// stations in road order): the projection of its start point, searched
/// forward from the previous element's start over about the previous
/// element's length. Each is (segment index i, fraction t in [0, 1]) of the
/// segment from point i to point i + 1, non-decreasing.
pub fn starts(chain: &[Element], pts: &[(f64, f64)]) -> Vec<(usize, f64)> {
    starts_along(chain, pts, &chainages(pts))
}

/// [`starts`] with the points' [`chainages`] already known.
fn starts_along(chain: &[Element], pts: &[(f64, f64)], cum: &[f64]) -> Vec<(usize, f64)> {
    if pts.len() < 2 {
        return vec![(0, 0.0); chain.len()];
    }
    // Nearest point of segments [lo, hi) to q: (segment, fraction, distance).
    let project = |q: (f64, f64), lo: usize, hi: usize| {
        nearest_on_polyline(q, lo..hi.min(pts.len() - 1), |i| pts[i])
    };
    let index_at = |s: f64| cum.partition_point(|&c| c < s);
    let chainage = |(i, t): (usize, f64)| cum[i] + t * (cum[(i + 1).min(cum.len() - 1)] - cum[i]);
    let mut out = Vec::with_capacity(chain.len());
    let mut at = (0usize, 0.0f64);
    for (k, e) in chain.iter().enumerate() {
        let (lo, reach) = if k == 0 {
            (0, 2.0 * e.length_m + 10.0)
        } else {
            let l = chain[k - 1].length_m;
            (at.0, chainage(at) + 1.5 * l + 10.0)
        };
        if let Some((i, t, _)) = project((e.x, e.y), lo, index_at(reach) + 1)
            && ((i, t) >= at || k == 0)
        {
            at = (i, t);
        }
        out.push(at);
    }
    out
}

/// The element of every point: element k owns the points from its start
/// ([`starts`]) to the next element's. Chainage, unlike a nearest-element
/// rule, does not confuse the two legs of a hairpin or the far side of a
/// tight arc.
pub fn assign(chain: &[Element], pts: &[(f64, f64)]) -> Vec<usize> {
    assign_along(chain, pts, &chainages(pts))
}

/// [`assign`] with the points' [`chainages`] already known.
pub(super) fn assign_along(chain: &[Element], pts: &[(f64, f64)], cum: &[f64]) -> Vec<usize> {
    let mut owner = vec![0usize; pts.len()];
    if chain.len() < 2 || pts.len() < 2 {
        return owner;
    }
    let st = starts_along(chain, pts, cum);
    let mut k = 0;
    for (i, o) in owner.iter_mut().enumerate() {
        // Point i belongs to element k + 1 once that element starts at or
        // before it.
        while k + 1 < chain.len() && (st[k + 1].0 < i || (st[k + 1].0 == i && st[k + 1].1 == 0.0)) {
            k += 1;
        }
        *o = k;
    }
    owner
}

/// Where points fall on a chain: see [`axis_chainages`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OnAxis {
    /// Each point's chainage along the chain (m), non-decreasing.
    pub chainage_m: Vec<f64>,
    /// Each point's foot on its element (m): the fitted road's position
    /// at that chainage.
    pub foot: Vec<(f64, f64)>,
    /// Each element's start chainage (m), on the same scale.
    pub element_start_m: Vec<f64>,
}

/// Chainage along the chain itself, in metres from the foot of the first
/// point. Element k starts Σ_{j<k} L_j along; a point is at its element's
/// start plus its foot's distance along that element ([`Element::along`],
/// held within interior elements), and the points' chainages never
/// decrease.
///
/// This is the road's length as fitted. The points' own polyline
/// ([`chainages`]) is longer wherever the points zig-zag with digitizing
/// noise (by about σ²/spacing per chord) and shorter where its chords cut
/// inside a curve, so its chainage drifts from the road's.
pub fn axis_chainages(chain: &[Element], pts: &[(f64, f64)]) -> OnAxis {
    let mut starts = Vec::with_capacity(chain.len());
    let mut total = 0.0;
    for e in chain {
        starts.push(total);
        total += e.length_m;
    }
    if chain.is_empty() || pts.is_empty() {
        return OnAxis {
            chainage_m: vec![0.0; pts.len()],
            foot: pts.to_vec(),
            element_start_m: starts,
        };
    }
    let owner = assign(chain, pts);
    let last = chain.len() - 1;
    let mut out = Vec::with_capacity(pts.len());
    let mut foot = Vec::with_capacity(pts.len());
    let mut prev: Option<(usize, f64)> = None;
    for (q, &k) in pts.iter().zip(&owner) {
        let e = &chain[k];
        let near = match prev {
            Some((j, u)) if j == k => u,
            _ => 0.0,
        };
        let mut u = e.along(*q, near);
        if k > 0 {
            u = u.max(0.0);
        }
        if k < last {
            u = u.min(e.length_m);
        }
        prev = Some((k, u));
        let (x, y, _) = e.at(u);
        foot.push((x, y));
        let c = starts[k] + u;
        out.push(match out.last() {
            Some(&before) if c < before => before,
            _ => c,
        });
    }
    let origin = out[0];
    for c in &mut out {
        *c -= origin;
    }
    for s in &mut starts {
        *s -= origin;
    }
    OnAxis {
        chainage_m: out,
        foot,
        element_start_m: starts,
    }
}

/// Each point's squared distance to the element that owns it ([`assign`]),
/// the non-finite ones left out: the residuals the noise estimates use.
pub fn squared_offsets(chain: &[Element], pts: &[(f64, f64)]) -> Vec<f64> {
    let owner = assign(chain, pts);
    pts.iter()
        .zip(&owner)
        .map(|(q, &k)| chain[k].offset(*q).powi(2))
        .filter(|v| v.is_finite())
        .collect()
}
