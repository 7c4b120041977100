//! Plane geometry shared by the stages (survey corridor, segmentation).

/// The point of segment a–b nearest `q`: its fraction t ∈ [0, 1] along the
/// segment and the point itself (a zero-length segment gives t = 0, a).
pub fn foot_on_segment(q: (f64, f64), a: (f64, f64), b: (f64, f64)) -> (f64, (f64, f64)) {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((q.0 - a.0) * dx + (q.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (t, (a.0 + t * dx, a.1 + t * dy))
}

/// The point of segment a–b nearest `q`: its fraction t ∈ [0, 1] along the
/// segment and its distance (a zero-length segment gives t = 0).
pub fn closest_on_segment(q: (f64, f64), a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let (t, f) = foot_on_segment(q, a, b);
    (t, (f.0 - q.0).hypot(f.1 - q.1))
}

/// The point nearest `q` on the segments i → i + 1 of a polyline, for i in
/// `segments` (`vertex(i)` gives vertex i): (segment i, fraction t, distance),
/// the first of equals; `None` for an empty range.
pub fn nearest_on_polyline(
    q: (f64, f64),
    segments: std::ops::Range<usize>,
    vertex: impl Fn(usize) -> (f64, f64),
) -> Option<(usize, f64, f64)> {
    let mut best: Option<(usize, f64, f64)> = None;
    for i in segments {
        let (t, d) = closest_on_segment(q, vertex(i), vertex(i + 1));
        if best.is_none_or(|b| d < b.2) {
            best = Some((i, t, d));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_point_of_a_polyline() {
        let pts = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)];
        assert_eq!(
            nearest_on_polyline((12.0, 4.0), 0..2, |i| pts[i]),
            Some((1, 0.4, 2.0))
        );
        assert_eq!(
            nearest_on_polyline((3.0, -1.0), 0..1, |i| pts[i]),
            Some((0, 0.3, 1.0))
        );
        assert_eq!(nearest_on_polyline((3.0, -1.0), 1..1, |i| pts[i]), None);
    }

    #[test]
    fn closest_points_on_segments() {
        assert_eq!(
            closest_on_segment((1.0, 1.0), (0.0, 0.0), (2.0, 0.0)),
            (0.5, 1.0)
        );
        assert_eq!(
            closest_on_segment((-3.0, 4.0), (0.0, 0.0), (2.0, 0.0)),
            (0.0, 5.0)
        );
        assert_eq!(
            closest_on_segment((1.0, 1.0), (0.0, 0.0), (0.0, 0.0)),
            (0.0, 2f64.sqrt())
        );
    }
}
