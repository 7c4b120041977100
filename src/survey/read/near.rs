//! A bitmap of the cells near a centerline: the reader's first test of a
//! point, before the corridor's exact one. Most points of a tile that meets
//! the corridor lie inside its bounding box but far from the road; one
//! lookup here turns them away without a k-d tree query.

use crate::geom::foot_on_segment;

/// At most this many cells (a bitmap of 8 MiB): the cell grows for very
/// long, wide corridors.
const MAX_CELLS: f64 = (1u64 << 26) as f64;

/// Cells that may hold a point within `half_width_m` of the polyline. A
/// point in an unmarked cell is certainly farther: the test never rejects
/// a point the corridor keeps.
#[derive(Debug, Clone)]
pub struct NearCells {
    x0: f64,
    y0: f64,
    cell_m: f64,
    nx: usize,
    ny: usize,
    bits: Vec<u64>,
}

impl NearCells {
    /// Marks every cell whose centre lies within `half_width_m` plus half
    /// the cell's diagonal of a segment: a point p of a cell with centre c
    /// has d(p) ≥ d(c) − |p − c| ≥ d(c) − diagonal/2, so a cell left
    /// unmarked holds no point within the half width.
    pub fn new(vertices: &[(f64, f64)], half_width_m: f64) -> NearCells {
        let r = half_width_m.max(0.0);
        let (mut lo, mut hi) = (
            (f64::INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for v in vertices {
            lo = (lo.0.min(v.0), lo.1.min(v.1));
            hi = (hi.0.max(v.0), hi.1.max(v.1));
        }
        let area = (hi.0 - lo.0 + 2.0 * r) * (hi.1 - lo.1 + 2.0 * r);
        // Half the half width: the marked band is about 1.7 times as wide
        // as the corridor, and the cells stay few.
        let cell_m = (0.5 * r).max((area / MAX_CELLS).sqrt()).max(0.01);
        if !(area.is_finite() && cell_m.is_finite()) {
            return NearCells {
                x0: 0.0,
                y0: 0.0,
                cell_m: 1.0,
                nx: 0,
                ny: 0,
                bits: Vec::new(),
            };
        }
        let (x0, y0) = (lo.0 - r - cell_m, lo.1 - r - cell_m);
        let nx = ((hi.0 + r + cell_m - x0) / cell_m).ceil() as usize + 1;
        let ny = ((hi.1 + r + cell_m - y0) / cell_m).ceil() as usize + 1;
        let mut grid = NearCells {
            x0,
            y0,
            cell_m,
            nx,
            ny,
            bits: vec![0; (nx * ny).div_ceil(64)],
        };
        let reach = r + cell_m * std::f64::consts::FRAC_1_SQRT_2;
        for w in vertices.windows(2) {
            grid.mark_segment(w[0], w[1], reach);
        }
        if vertices.len() == 1 {
            grid.mark_segment(vertices[0], vertices[0], reach);
        }
        grid
    }

    /// Marks the cells whose centres lie within `reach` of segment a–b.
    fn mark_segment(&mut self, a: (f64, f64), b: (f64, f64), reach: f64) {
        let c = self.cell_m;
        let span = |lo: f64, hi: f64, o: f64, n: usize| {
            let i0 = ((lo - reach - o) / c).floor().max(0.0) as usize;
            let i1 = (((hi + reach - o) / c).ceil().max(0.0) as usize).min(n - 1);
            (i0, i1)
        };
        let (i0, i1) = span(a.0.min(b.0), a.0.max(b.0), self.x0, self.nx);
        let (j0, j1) = span(a.1.min(b.1), a.1.max(b.1), self.y0, self.ny);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let centre = (
                    self.x0 + (i as f64 + 0.5) * c,
                    self.y0 + (j as f64 + 0.5) * c,
                );
                let (_, q) = foot_on_segment(centre, a, b);
                if (centre.0 - q.0).powi(2) + (centre.1 - q.1).powi(2) <= reach * reach {
                    let k = j * self.nx + i;
                    self.bits[k / 64] |= 1 << (k % 64);
                }
            }
        }
    }

    /// False when (x, y) is certainly farther than the half width from the
    /// polyline (outside the grid, or in an unmarked cell).
    #[inline]
    pub fn may_contain(&self, x: f64, y: f64) -> bool {
        let (fx, fy) = ((x - self.x0) / self.cell_m, (y - self.y0) / self.cell_m);
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.nx as f64 && fy < self.ny as f64) {
            return false;
        }
        let k = fy as usize * self.nx + fx as usize;
        self.bits[k / 64] >> (k % 64) & 1 == 1
    }

    /// Whether the box (min x, min y, max x, max y) touches a marked cell:
    /// false only when no point of the box can pass [`NearCells::may_contain`]
    /// (a COPC node's square, [`super::copc`]).
    pub fn meets_box(&self, b: [f64; 4]) -> bool {
        if self.nx == 0 || b.iter().any(|v| v.is_nan()) {
            return false;
        }
        let c = self.cell_m;
        let cell = |v: f64, o: f64, n: usize| ((v - o) / c).floor().clamp(-1.0, n as f64) as i64;
        let (i0, i1) = (cell(b[0], self.x0, self.nx), cell(b[2], self.x0, self.nx));
        let (j0, j1) = (cell(b[1], self.y0, self.ny), cell(b[3], self.y0, self.ny));
        let (i0, i1) = (i0.max(0), i1.min(self.nx as i64 - 1));
        let (j0, j1) = (j0.max(0), j1.min(self.ny as i64 - 1));
        for j in j0..=j1 {
            for i in i0..=i1 {
                let k = j as usize * self.nx + i as usize;
                if self.bits[k / 64] >> (k % 64) & 1 == 1 {
                    return true;
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::foot_on_segment;
    use rand::{RngExt, SeedableRng};

    /// The distance from p to the polyline, by brute force.
    fn distance(p: (f64, f64), line: &[(f64, f64)]) -> f64 {
        line.windows(2)
            .map(|w| {
                let (_, q) = foot_on_segment(p, w[0], w[1]);
                (p.0 - q.0).hypot(p.1 - q.1)
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn never_rejects_a_point_within_the_half_width_and_rejects_most_far_ones() {
        // A hairpin and a long straight: 15 m either side.
        let line = [
            (0.0, 0.0),
            (400.0, 0.0),
            (420.0, 30.0),
            (0.0, 60.0),
            (-300.0, 500.0),
        ];
        let grid = NearCells::new(&line, 15.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (mut far, mut far_rejected) = (0, 0);
        for _ in 0..200_000 {
            let p = (
                rng.random_range(-400.0..500.0),
                rng.random_range(-100.0..600.0),
            );
            let d = distance(p, &line);
            let may = grid.may_contain(p.0, p.1);
            if d <= 15.0 {
                assert!(may, "{p:?} at {d} m rejected");
            }
            // Farther than the marked band (15 m + cell 7.5 m × √2) reaches.
            if d > 15.0 + 7.5 * 1.5 {
                far += 1;
                far_rejected += usize::from(!may);
            }
        }
        assert!(far > 100_000);
        assert_eq!(far_rejected, far, "a cell this far is never marked");
    }

    #[test]
    fn a_box_meets_the_cells_when_one_of_its_points_may_be_near() {
        let line = [(0.0, 0.0), (400.0, 0.0), (420.0, 30.0), (0.0, 60.0)];
        let grid = NearCells::new(&line, 15.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (mut met, mut missed) = (0, 0);
        for _ in 0..3_000 {
            let (x, y) = (
                rng.random_range(-200.0..600.0),
                rng.random_range(-200.0..300.0),
            );
            let side = rng.random_range(0.5..80.0);
            let b = [x, y, x + side, y + side];
            // Any point of the box that may be near: the box must meet.
            let any = (0..400).any(|_| {
                grid.may_contain(rng.random_range(b[0]..b[2]), rng.random_range(b[1]..b[3]))
            });
            let meets = grid.meets_box(b);
            if any {
                assert!(meets, "{b:?} holds a near point but is said to miss");
            }
            met += usize::from(meets);
            missed += usize::from(!meets);
        }
        assert!(met > 100 && missed > 100, "{met} met, {missed} missed");
        assert!(!grid.meets_box([f64::NAN, 0.0, 1.0, 1.0]));
        assert!(!grid.meets_box([5_000.0, 5_000.0, 6_000.0, 6_000.0]));
        assert!(grid.meets_box([-1e6, -1e6, 1e6, 1e6]));
    }

    #[test]
    fn degenerate_lines_and_points_off_the_grid() {
        let grid = NearCells::new(&[(5.0, 5.0)], 2.0);
        assert!(grid.may_contain(5.5, 4.0));
        assert!(!grid.may_contain(50.0, 5.0));
        assert!(!grid.may_contain(f64::NAN, 5.0));
        let empty = NearCells::new(&[], 2.0);
        assert!(!empty.may_contain(0.0, 0.0));
    }
}
