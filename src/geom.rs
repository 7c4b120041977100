//! Plane geometry shared by the stages (survey corridor, segmentation).

/// The point of segment a–b nearest `q`: its fraction t ∈ [0, 1] along the
/// segment and its distance (a zero-length segment gives t = 0).
pub fn closest_on_segment(q: (f64, f64), a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((q.0 - a.0) * dx + (q.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (t, (a.0 + t * dx - q.0).hypot(a.1 + t * dy - q.1))
}

#[cfg(test)]
mod tests {
    use super::*;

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
