//! Point-to-segment and point-to-triangle distances in 3D.

use nurbs::Vec3;

/// Distance from `p` to the segment a–b.
pub(crate) fn distance_to_segment(p: Vec3, a: Vec3, b: Vec3) -> f64 {
    let d = b - a;
    let l2 = d.dot(d);
    let t = if l2 > 0.0 { ((p - a).dot(d) / l2).clamp(0.0, 1.0) } else { 0.0 };
    (a + d * t - p).length()
}

/// Distance from `p` to the triangle a, b, c (a degenerate triangle counts as its sides).
pub(crate) fn distance_to_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f64 {
    let n = (b - a).cross(c - a);
    let n2 = n.dot(n);
    let sides = || distance_to_segment(p, a, b).min(distance_to_segment(p, b, c)).min(distance_to_segment(p, c, a));
    if n2 <= 0.0 {
        return sides();
    }
    // The projection onto the plane, inside when its barycentric coordinates are all ≥ 0.
    let d = (p - a).dot(n) / n2;
    let q = p - n * d;
    let inside = [(a, b), (b, c), (c, a)].iter().all(|&(x, y)| (y - x).cross(q - x).dot(n) >= 0.0);
    if inside {
        (p - q).length()
    } else {
        sides()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_to_the_plane_inside_and_to_the_sides_outside() {
        let (a, b, c) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0));
        assert!((distance_to_triangle(Vec3::new(0.2, 0.2, 0.5), a, b, c) - 0.5).abs() < 1e-15);
        assert!((distance_to_triangle(Vec3::new(2.0, 0.0, 0.0), a, b, c) - 1.0).abs() < 1e-15);
        assert!((distance_to_triangle(Vec3::new(1.0, 1.0, 0.0), a, b, c) - 0.5f64.sqrt()).abs() < 1e-15);
        assert!((distance_to_triangle(Vec3::new(0.5, -1.0, 0.0), a, b, a) - 1.0).abs() < 1e-15);
    }
}
