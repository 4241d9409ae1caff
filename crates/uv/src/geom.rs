//! Small vector helpers on `[f64; N]`.

pub(crate) type V3 = [f64; 3];
pub(crate) type V2 = [f64; 2];

pub(crate) fn sub3(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn dot3(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn cross3(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
pub(crate) fn norm3(a: V3) -> f64 {
    dot3(a, a).sqrt()
}
pub(crate) fn dist3(a: V3, b: V3) -> f64 {
    norm3(sub3(a, b))
}
/// Area of the 3D triangle.
pub(crate) fn area3(a: V3, b: V3, c: V3) -> f64 {
    0.5 * norm3(cross3(sub3(b, a), sub3(c, a)))
}
/// Signed area of the 2D triangle (positive when counter-clockwise), plain f64.
pub(crate) fn signed_area2(a: V2, b: V2, c: V2) -> f64 {
    0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
}
/// Exact orientation sign of three 2D points (robust predicate): > 0 counter-clockwise.
pub(crate) fn orient2(a: V2, b: V2, c: V2) -> f64 {
    use robust::{orient2d, Coord};
    orient2d(Coord { x: a[0], y: a[1] }, Coord { x: b[0], y: b[1] }, Coord { x: c[0], y: c[1] })
}

/// Singular values (σ₁ ≥ σ₂ ≥ 0) and determinant of the Jacobian of the affine map that takes
/// the 3D triangle `p` to the 2D triangle `q`. `None` when the 3D triangle is degenerate.
pub(crate) fn jacobian_singular_values(p: [V3; 3], q: [V2; 3]) -> Option<(f64, f64, f64)> {
    let e1 = sub3(p[1], p[0]);
    let e2 = sub3(p[2], p[0]);
    let l1 = norm3(e1);
    let n = norm3(cross3(e1, e2));
    if l1 <= 0.0 || n <= 0.0 || !n.is_finite() {
        return None;
    }
    // Local frame: p1 on the x axis.
    let x2 = dot3(e2, e1) / l1;
    let y2 = n / l1;
    // Q = [[l1, x2], [0, y2]], Q⁻¹ = [[1/l1, -x2/(l1 y2)], [0, 1/y2]].
    let u1 = [q[1][0] - q[0][0], q[1][1] - q[0][1]];
    let u2 = [q[2][0] - q[0][0], q[2][1] - q[0][1]];
    let j00 = u1[0] / l1;
    let j10 = u1[1] / l1;
    let j01 = (u2[0] - u1[0] * x2 / l1) / y2;
    let j11 = (u2[1] - u1[1] * x2 / l1) / y2;
    let e = 0.5 * (j00 + j11);
    let f = 0.5 * (j00 - j11);
    let g = 0.5 * (j10 + j01);
    let h = 0.5 * (j10 - j01);
    let qq = (e * e + h * h).sqrt();
    let rr = (f * f + g * g).sqrt();
    Some((qq + rr, (qq - rr).abs(), j00 * j11 - j01 * j10))
}
