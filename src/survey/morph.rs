//! Raster steps of the SMRF ground filter ([`super::ground`]): a regular
//! grid, filling empty cells, grey-scale opening and slope.

/// A regular grid of `nx` × `ny` square cells, row-major, cell (i, j)
/// covering [x0 + i·cell, x0 + (i+1)·cell) × [y0 + j·cell, …).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// West edge (m).
    pub x0: f64,
    /// South edge (m).
    pub y0: f64,
    /// Cell side (m).
    pub cell_m: f64,
}

impl Grid {
    /// The index of the cell holding (x, y), if on the grid.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<usize> {
        let fi = ((x - self.x0) / self.cell_m).floor();
        let fj = ((y - self.y0) / self.cell_m).floor();
        let inside = fi >= 0.0 && fj >= 0.0 && fi < self.nx as f64 && fj < self.ny as f64;
        inside.then(|| fj as usize * self.nx + fi as usize)
    }

    /// The up to eight cells around cell `c`.
    pub fn neighbours(&self, c: usize) -> impl Iterator<Item = usize> + '_ {
        let (i, j) = ((c % self.nx) as i64, (c / self.nx) as i64);
        (-1..=1)
            .flat_map(move |dj| (-1..=1).map(move |di| (i + di, j + dj)))
            .filter(move |&(a, b)| {
                (a, b) != (i, j) && a >= 0 && b >= 0 && a < self.nx as i64 && b < self.ny as i64
            })
            .map(move |(a, b)| b as usize * self.nx + a as usize)
    }

    /// Bilinear interpolation of cell-centre values at (x, y), clamped to the
    /// outer cell centres.
    pub fn bilinear(&self, v: &[f64], x: f64, y: f64) -> f64 {
        let axis = |u: f64, n: usize| {
            let f = u / self.cell_m - 0.5;
            let i0 = (f.floor().max(0.0) as usize).min(n.saturating_sub(2));
            (i0, (f - i0 as f64).clamp(0.0, 1.0), (i0 + 1).min(n - 1))
        };
        let (i0, tx, i1) = axis(x - self.x0, self.nx);
        let (j0, ty, j1) = axis(y - self.y0, self.ny);
        let at = |i: usize, j: usize| v[j * self.nx + i];
        let south = at(i0, j0) * (1.0 - tx) + at(i1, j0) * tx;
        let north = at(i0, j1) * (1.0 - tx) + at(i1, j1) * tx;
        south * (1.0 - ty) + north * ty
    }
}

/// Fills the empty (NaN) cells ring by ring from the filled ones: each gets
/// the mean of its neighbours filled in earlier rings (a nearest-value fill
/// that never overshoots the values around it). All NaN stays all NaN.
pub fn inpaint(v: &[f64], g: &Grid) -> Vec<f64> {
    let mut z = v.to_vec();
    let mut queued: Vec<bool> = z.iter().map(|x| !x.is_nan()).collect();
    let mut ring: Vec<usize> = (0..z.len())
        .filter(|&c| z[c].is_nan() && g.neighbours(c).any(|n| !z[n].is_nan()))
        .collect();
    for &c in &ring {
        queued[c] = true;
    }
    while !ring.is_empty() {
        let values: Vec<f64> = ring
            .iter()
            .map(|&c| {
                let (sum, n) = g
                    .neighbours(c)
                    .filter(|&n| !z[n].is_nan())
                    .fold((0.0, 0u32), |(s, k), n| (s + z[n], k + 1));
                sum / f64::from(n)
            })
            .collect();
        for (&c, &val) in ring.iter().zip(&values) {
            z[c] = val;
        }
        let mut next = Vec::new();
        for &c in &ring {
            for n in g.neighbours(c) {
                if !queued[n] {
                    queued[n] = true;
                    next.push(n);
                }
            }
        }
        ring = next;
    }
    z
}

/// The running `op` (min or max) over windows of 2r + 1 along one line, in
/// O(n) whatever r (van Herk 1992; Gil & Werman 1993): block-wise prefix and
/// suffix runs, each window spanning at most two blocks. Outside the line
/// counts as `pad` (the op's identity).
fn running(line: &[f64], r: usize, op: fn(f64, f64) -> f64, pad: f64, out: &mut [f64]) {
    let (n, w) = (line.len(), 2 * r + 1);
    let m = n + 2 * r;
    let p = |k: usize| {
        if k < r || k >= r + n {
            pad
        } else {
            line[k - r]
        }
    };
    let mut prefix = vec![pad; m];
    let mut suffix = vec![pad; m];
    for k in 0..m {
        prefix[k] = if k % w == 0 {
            p(k)
        } else {
            op(prefix[k - 1], p(k))
        };
    }
    for k in (0..m).rev() {
        suffix[k] = if k % w == w - 1 || k == m - 1 {
            p(k)
        } else {
            op(suffix[k + 1], p(k))
        };
    }
    for (i, o) in out.iter_mut().enumerate().take(n) {
        *o = op(suffix[i], prefix[i + 2 * r]);
    }
}

/// The running op over (2r+1)² squares: rows, then columns (separable).
fn square(v: &[f64], g: &Grid, r: usize, op: fn(f64, f64) -> f64, pad: f64) -> Vec<f64> {
    let mut rows = vec![0.0; v.len()];
    for j in 0..g.ny {
        let s = j * g.nx..(j + 1) * g.nx;
        running(&v[s.clone()], r, op, pad, &mut rows[s]);
    }
    let mut out = vec![0.0; v.len()];
    let (mut col, mut res) = (vec![0.0; g.ny], vec![0.0; g.ny]);
    for i in 0..g.nx {
        for j in 0..g.ny {
            col[j] = rows[j * g.nx + i];
        }
        running(&col, r, op, pad, &mut res);
        for j in 0..g.ny {
            out[j * g.nx + i] = res[j];
        }
    }
    out
}

/// Grey-scale opening (erosion then dilation) with a (2r+1)² square: removes
/// what rises above the surface over less than the window. Empty (NaN)
/// cells take no part and stay empty.
pub fn open(v: &[f64], g: &Grid, r: usize) -> Vec<f64> {
    let absent_as = |x: &[f64], pad: f64| -> Vec<f64> {
        x.iter()
            .zip(v)
            .map(|(&a, &known)| if known.is_nan() { pad } else { a })
            .collect()
    };
    let eroded = square(&absent_as(v, f64::INFINITY), g, r, f64::min, f64::INFINITY);
    let dilated = square(
        &absent_as(&eroded, f64::NEG_INFINITY),
        g,
        r,
        f64::max,
        f64::NEG_INFINITY,
    );
    absent_as(&dilated, f64::NAN)
}

/// SMRF's step 2: the minimum surface (empty cells, NaN, skipped) opened with radii
/// 1, 2, … cells up to `window_m`, each opening applied to the last; a cell
/// is an object where the opening of radius w (m) lowered it by more than
/// `slope` × w.
pub fn progressive_objects(surface: &[f64], g: &Grid, slope: f64, window_m: f64) -> Vec<bool> {
    let r_max = ((window_m / g.cell_m).ceil() as usize).max(1);
    let mut objects = vec![false; surface.len()];
    let mut last = surface.to_vec();
    for r in 1..=r_max {
        let opened = open(&last, g, r);
        let dh_max_m = slope * r as f64 * g.cell_m;
        for (c, o) in objects.iter_mut().enumerate() {
            if last[c] - opened[c] > dh_max_m {
                *o = true;
            }
        }
        last = opened;
    }
    objects
}

/// Slope |∇z| of a filled grid: central differences, one-sided at the edges.
pub fn slope_grid(z: &[f64], g: &Grid) -> Vec<f64> {
    let d = |a: usize, b: usize, steps: usize| (z[b] - z[a]) / (steps as f64 * g.cell_m);
    (0..z.len())
        .map(|c| {
            let (i, j) = (c % g.nx, c / g.nx);
            let (il, ir) = (i.saturating_sub(1), (i + 1).min(g.nx - 1));
            let (jl, jr) = (j.saturating_sub(1), (j + 1).min(g.ny - 1));
            let dx = if ir > il {
                d(j * g.nx + il, j * g.nx + ir, ir - il)
            } else {
                0.0
            };
            let dy = if jr > jl {
                d(jl * g.nx + i, jr * g.nx + i, jr - jl)
            } else {
                0.0
            };
            let s = dx.hypot(dy);
            if s.is_finite() { s } else { 0.0 }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(nx: usize, ny: usize) -> Grid {
        Grid {
            nx,
            ny,
            x0: 0.0,
            y0: 0.0,
            cell_m: 1.0,
        }
    }

    #[test]
    fn running_min_matches_brute_force() {
        let line: Vec<f64> = (0..37).map(|k| ((k * 7919) % 23) as f64).collect();
        for r in 0..6 {
            let mut out = vec![0.0; line.len()];
            running(&line, r, f64::min, f64::INFINITY, &mut out);
            for (i, &got) in out.iter().enumerate() {
                let lo = i.saturating_sub(r);
                let hi = (i + r).min(line.len() - 1);
                let want = line[lo..=hi].iter().copied().fold(f64::INFINITY, f64::min);
                assert_eq!(got, want, "r {r} i {i}");
            }
        }
    }

    #[test]
    fn opening_removes_a_narrow_bump_and_keeps_a_plane() {
        let g = grid(20, 20);
        let mut v: Vec<f64> = (0..400).map(|c| 0.1 * (c % 20) as f64).collect();
        let plane = v.clone();
        v[10 * 20 + 10] += 5.0; // a one-cell tower
        let o = open(&v, &g, 1);
        // A tilted plane is lowered by at most its rise over the window.
        for c in 0..400 {
            assert!(
                plane[c] - o[c] <= 0.1 + 1e-12 && o[c] <= plane[c] + 1e-12,
                "{c}"
            );
        }
        let obj = progressive_objects(&v, &g, 0.3, 3.0);
        assert_eq!(obj.iter().filter(|o| **o).count(), 1);
        assert!(obj[210]);
    }

    #[test]
    fn inpaint_fills_within_the_known_range() {
        let g = grid(5, 4);
        let mut v = vec![f64::NAN; 20];
        v[0] = 1.0;
        v[19] = 3.0;
        let z = inpaint(&v, &g);
        assert!(z.iter().all(|x| (1.0..=3.0).contains(x)));
        assert_eq!(
            inpaint(&[f64::NAN; 4], &grid(2, 2))
                .iter()
                .filter(|x| x.is_nan())
                .count(),
            4
        );
    }

    #[test]
    fn slope_and_bilinear_of_a_plane() {
        let g = Grid {
            nx: 6,
            ny: 5,
            x0: 10.0,
            y0: 20.0,
            cell_m: 2.0,
        };
        let f = |x: f64, y: f64| 3.0 * x - 4.0 * y;
        let v: Vec<f64> = (0..30)
            .map(|c| {
                f(
                    10.0 + 2.0 * ((c % 6) as f64 + 0.5),
                    20.0 + 2.0 * ((c / 6) as f64 + 0.5),
                )
            })
            .collect();
        assert!(slope_grid(&v, &g).iter().all(|s| (s - 5.0).abs() < 1e-9));
        assert!((g.bilinear(&v, 14.3, 25.1) - f(14.3, 25.1)).abs() < 1e-9);
        assert_eq!(g.cell_of(9.9, 21.0), None);
        assert_eq!(g.cell_of(12.5, 22.0), Some(6 + 1));
    }
}
