//! Point-to-segment and point-to-triangle distances in 3D.

use nurbs::Vec3;

/// Distance from `p` to the segment a–b.
pub(crate) fn distance_to_segment(p: Vec3, a: Vec3, b: Vec3) -> f64 {
    let d = b - a;
    let l2 = d.dot(d);
    let t = if l2 > 0.0 { ((p - a).dot(d) / l2).clamp(0.0, 1.0) } else { 0.0 };
    (a + d * t - p).length()
}

/// Where `p` projects onto the line through a and b, as a fraction of the way from a to b
/// (unclamped; one half for a degenerate segment).
pub(crate) fn segment_fraction(p: Vec3, a: Vec3, b: Vec3) -> f64 {
    let d = b - a;
    let l2 = d.dot(d);
    if l2 > 0.0 {
        (p - a).dot(d) / l2
    } else {
        0.5
    }
}

/// The barycentric coordinates, for a, b and c, of `p` projected onto the triangle's plane (the
/// centroid's for a degenerate triangle).
pub(crate) fn plane_weights(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> [f64; 3] {
    let n = (b - a).cross(c - a);
    let n2 = n.dot(n);
    if n2 <= 0.0 {
        return [1.0 / 3.0; 3];
    }
    let wa = (c - b).cross(p - b).dot(n) / n2;
    let wb = (a - c).cross(p - c).dot(n) / n2;
    [wa, wb, 1.0 - wa - wb]
}

/// The barycentric coordinates, for a, b and c, of the centre of the circle through them (none
/// for a degenerate triangle).
pub(crate) fn circumcentre_weights(a: Vec3, b: Vec3, c: Vec3) -> Option<[f64; 3]> {
    // With the opposite sides' squared lengths, the weights are a²(b² + c² − a²) and so on.
    let (la, lb, lc) = ((c - b).dot(c - b), (a - c).dot(a - c), (b - a).dot(b - a));
    let w = [la * (lb + lc - la), lb * (lc + la - lb), lc * (la + lb - lc)];
    let sum = w[0] + w[1] + w[2];
    (sum > 0.0).then(|| w.map(|x| x / sum))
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

    #[test]
    fn fractions_and_weights_of_projections() {
        let (a, b, c) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0));
        assert!((segment_fraction(Vec3::new(0.25, 3.0, 1.0), a, b) - 0.25).abs() < 1e-15);
        assert!((segment_fraction(Vec3::new(-1.0, 0.0, 0.0), a, b) + 1.0).abs() < 1e-15);
        let w = plane_weights(Vec3::new(0.2, 0.3, 5.0), a, b, c);
        assert!((w[0] - 0.5).abs() < 1e-15 && (w[1] - 0.2).abs() < 1e-15 && (w[2] - 0.3).abs() < 1e-15, "{w:?}");
        // The right angle's hypotenuse midpoint is the circumcentre.
        let w = circumcentre_weights(a, b, c).unwrap_or_default();
        assert!(w[0].abs() < 1e-15 && (w[1] - 0.5).abs() < 1e-15 && (w[2] - 0.5).abs() < 1e-15, "{w:?}");
        assert!(circumcentre_weights(a, b, a).is_none());
    }
}
