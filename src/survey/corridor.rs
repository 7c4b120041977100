//! The corridor around the centerline: which points the drape and the
//! road's relocation read.

use kiddo::{ImmutableKdTree, SquaredEuclidean};

use super::centerline::Centerline;

/// Points within `half_width` of the centerline, found with a k-d tree over
/// the centerline densified to `step` (then the exact distance to the two
/// segments beside the nearest vertex).
pub struct Corridor {
    tree: ImmutableKdTree<f64, 2>,
    /// Densified vertices and the index of the original segment they lie on.
    dense: Vec<([f64; 2], usize)>,
    vertices: Vec<(f64, f64)>,
    half_width: f64,
    /// (min x, min y, max x, max y) grown by the half width.
    pub bbox: [f64; 4],
}

impl Corridor {
    /// Builds the corridor index.
    pub fn new(line: &Centerline, half_width: f64) -> Corridor {
        let step = (half_width / 2.0).clamp(0.5, 10.0);
        let mut dense = Vec::new();
        for (i, w) in line.vertices.windows(2).enumerate() {
            let len = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
            let n = (len / step).ceil().max(1.0) as usize;
            for k in 0..n {
                let t = k as f64 / n as f64;
                dense.push((
                    [
                        w[0].0 + t * (w[1].0 - w[0].0),
                        w[0].1 + t * (w[1].1 - w[0].1),
                    ],
                    i,
                ));
            }
        }
        let last = *line.vertices.last().expect("two vertices");
        dense.push(([last.0, last.1], line.vertices.len() - 2));
        let pts: Vec<[f64; 2]> = dense.iter().map(|d| d.0).collect();
        let tree = ImmutableKdTree::new_from_slice(&pts).expect("non-empty centerline");
        let mut bbox = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for v in &line.vertices {
            bbox = [
                bbox[0].min(v.0),
                bbox[1].min(v.1),
                bbox[2].max(v.0),
                bbox[3].max(v.1),
            ];
        }
        let g = half_width;
        Corridor {
            tree,
            dense,
            vertices: line.vertices.clone(),
            half_width,
            bbox: [bbox[0] - g, bbox[1] - g, bbox[2] + g, bbox[3] + g],
        }
    }

    /// Does the box (min x, min y, max x, max y) meet the corridor's box?
    pub fn meets_box(&self, b: [f64; 4]) -> bool {
        b[0] <= self.bbox[2] && b[2] >= self.bbox[0] && b[1] <= self.bbox[3] && b[3] >= self.bbox[1]
    }

    /// Is (x, y) within the half width of the centerline?
    pub fn contains(&self, x: f64, y: f64) -> bool {
        if x < self.bbox[0] || x > self.bbox[2] || y < self.bbox[1] || y > self.bbox[3] {
            return false;
        }
        let nn = self
            .tree
            .query(&[x, y])
            .nearest_one::<SquaredEuclidean<f64>>()
            .execute();
        let r = self.half_width;
        // The nearest densified vertex is within step/2 of the true nearest point.
        let step_slack = (r / 2.0).clamp(0.5, 10.0);
        if nn.distance > (r + step_slack) * (r + step_slack) {
            return false;
        }
        if nn.distance <= r * r {
            return true;
        }
        let seg = self.dense[nn.item as usize].1;
        let lo = seg.saturating_sub(1);
        let hi = (seg + 1).min(self.vertices.len() - 2);
        (lo..=hi)
            .any(|s| segment_distance2((x, y), self.vertices[s], self.vertices[s + 1]) <= r * r)
    }
}

/// Squared distance to segment a–b: [`crate::geom::closest_on_segment`]
/// without its square root, for the per-point corridor test.
fn segment_distance2(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (_, (qx, qy)) = crate::geom::foot_on_segment(p, a, b);
    (p.0 - qx).powi(2) + (p.1 - qy).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn corridor_contains_points_near_the_line() {
        let line = Centerline::new(
            vec![(0.0, 0.0), (100.0, 0.0), (100.0, 100.0)],
            Path::new("t"),
        )
        .unwrap();
        let c = Corridor::new(&line, 10.0);
        assert!(c.contains(50.0, 9.9));
        assert!(!c.contains(50.0, 10.1));
        assert!(c.contains(109.9, 50.0));
        assert!(!c.contains(111.0, 50.0));
        assert!(c.contains(107.0, -7.0)); // near the corner, within 10 m of (100, 0)
        assert!(!c.contains(108.0, -8.0));
        assert!(!c.contains(-500.0, 0.0));
    }
}
