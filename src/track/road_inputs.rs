//! What the sections stage reads of a relocated road (crate::road::stage):
//! the axis's own σ in out/centerline_vertices.csv (`x,y,sd_m`) for the
//! Cramér–Rao bound, and the carriageway's width in out/road.csv for
//! sections.geojson.

use std::path::Path;

use crate::error::{Error, Result};

/// The noise σ the bound takes from a vertices file whose third column
/// `sd_m` gives each sample's lateral σ (the axis relocated in the cloud,
/// `crate::road::stage::axis_measurements`): the σ whose information per
/// sample is the samples' mean, (mean 1/σᵢ²)^(−1/2). `None` for a file of
/// digitized vertices (x,y: their σ is estimated from their scatter), a
/// missing file or an unusable column.
pub fn read_vertex_sd(path: &Path) -> Result<Option<f64>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Error::io(path, e)),
    };
    let mut lines = text.lines();
    if lines.next().map(str::trim) != Some("x,y,sd_m") {
        return Ok(None);
    }
    let (mut info, mut n) = (0.0, 0usize);
    for line in lines {
        let sd = line
            .split(',')
            .nth(2)
            .and_then(|v| v.trim().parse::<f64>().ok());
        match sd {
            Some(sd) if sd.is_finite() && sd > 0.0 => {
                info += 1.0 / (sd * sd);
                n += 1;
            }
            _ => return Ok(None),
        }
    }
    Ok((n > 0).then(|| (n as f64 / info).sqrt()))
}

/// The carriageway's width along the relocated road (out/road.csv, the
/// stations the cloud saw), for sections.geojson.
pub(super) struct RoadWidths {
    tree: kiddo::ImmutableKdTree<f64, 2>,
    width_m: Vec<f64>,
}

impl RoadWidths {
    /// The median width at the road stations nearest `pts` (None: none seen).
    pub(super) fn median_along(&self, pts: &[(f64, f64)]) -> Option<f64> {
        let w: Vec<f64> = pts
            .iter()
            .map(|p| {
                let nn = self
                    .tree
                    .query(&[p.0, p.1])
                    .nearest_one::<kiddo::SquaredEuclidean<f64>>()
                    .execute();
                self.width_m[nn.item as usize]
            })
            .collect();
        (!w.is_empty()).then(|| (1000.0 * crate::stats::median(w)).round() / 1000.0)
    }
}

/// Reads road.csv's seen stations (x, y, width); `None` when the file is
/// absent (`road.plan_source = "vertices"`) or sees nothing.
pub(super) fn road_widths(path: &Path) -> Result<Option<RoadWidths>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Error::io(path, e)),
    };
    let (mut xy, mut width_m) = (Vec::new(), Vec::new());
    // s_m,x,y,z_m,width_m,offset_m,left_edge_m,right_edge_m,lateral_sd_m,cues,seen
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|v| v.trim().parse::<f64>().ok());
        if let (Some(x), Some(y), Some(w), Some("1")) =
            (num(1), num(2), num(4), f.get(10).map(|v| v.trim()))
        {
            xy.push([x, y]);
            width_m.push(w);
        }
    }
    if xy.is_empty() {
        return Ok(None);
    }
    Ok(Some(RoadWidths {
        tree: kiddo::ImmutableKdTree::new_from_slice(&xy).expect("non-empty"),
        width_m,
    }))
}
