//! From packed charts to the final corners: no triangle may be clockwise, neither in f64 nor
//! once a writer narrows the corners to f32 (glTF). The packing's rotation and scale round in f64 and the narrowing moves a
//! corner by up to half an f32 ulp, which flips a triangle whose atlas height is within a
//! few ulps of zero: a 3D sliver, a zero-area or near-collinear triangle, or any triangle of
//! a chart only a few ulps wide.
//!
//! - A one-triangle chart owns its three corners: after rounding, its apex is pushed away
//!   from the longest edge one ulp at a time until it is counter-clockwise (its gutter is
//!   thousands of ulps wide).
//! - In a larger chart, a corner is shared, so pushing it could make a neighbour overlap;
//!   a triangle clockwise in f64 or in f32 has its apex moved onto the nearer end of its
//!   longest edge instead (exactly zero area in both, nothing covered twice). Such a triangle
//!   is thinner than a few f32 ulps (about 2·10⁻⁷, a five-thousandth of a texel at 1024²),
//!   so what it loses is invisible.

use crate::geom::{orient2, V2};
use crate::pack::Placement;

/// Rounds to the nearest f32.
pub(crate) fn snap(p: V2) -> V2 {
    p.map(|x| x as f32 as f64)
}

fn longest(q: &[V2; 3]) -> (usize, f64) {
    let mut best = (0, 0.0);
    for k in 0..3 {
        let (a, b) = (q[k], q[(k + 1) % 3]);
        let l = (a[0] - b[0]).hypot(a[1] - b[1]);
        if l > best.1 {
            best = (k, l);
        }
    }
    best
}

/// Corners of a triangle of a multi-triangle chart, kept in f64: a triangle that is
/// clockwise in f64 or once rounded to f32 is collapsed onto its longest edge (its apex
/// takes the nearer end's value, so it has exactly zero area in f64 and in f32).
fn place_shared(q: &[V2; 3]) -> [V2; 3] {
    let s = q.map(snap);
    let mut q = *q;
    if orient2(q[0], q[1], q[2]) < 0.0 || orient2(s[0], s[1], s[2]) < 0.0 {
        let (k, _) = longest(&q);
        let (a, b, apex) = (k, (k + 1) % 3, (k + 2) % 3);
        let d = |p: V2, r: V2| (p[0] - r[0]).hypot(p[1] - r[1]);
        q[apex] = if d(q[apex], q[a]) <= d(q[apex], q[b]) { q[a] } else { q[b] };
    }
    q
}

/// The next f32 after `x` in the direction of `dir` (> 0 up, < 0 down), as f64.
fn step(x: f64, dir: f64) -> f64 {
    let f = x as f32;
    let next = if dir > 0.0 {
        next_up(f)
    } else if dir < 0.0 {
        next_down(f)
    } else {
        f
    };
    next as f64
}

fn next_up(f: f32) -> f32 {
    if f == 0.0 {
        f32::from_bits(1)
    } else if f > 0.0 {
        f32::from_bits(f.to_bits() + 1)
    } else {
        f32::from_bits(f.to_bits() - 1)
    }
}

fn next_down(f: f32) -> f32 {
    -next_up(-f)
}

/// The f32-rounded corners of a one-triangle chart, counter-clockwise (or exactly
/// degenerate when `zero_area` and rounding left it so): the apex opposite the longest edge
/// moves away from that edge one ulp at a time.
pub(crate) fn snap_single(q: &[V2; 3], zero_area: bool) -> [V2; 3] {
    let mut s = q.map(snap);
    let o = orient2(s[0], s[1], s[2]);
    if o > 0.0 || (o == 0.0 && zero_area) {
        return s;
    }
    let (mut k, mut l) = longest(&s);
    if l == 0.0 {
        // All three corners on one f32 point: open the edge along u.
        s[1][0] = step(s[1][0], 1.0);
        (k, l) = longest(&s);
    }
    debug_assert!(l > 0.0);
    let (a, b, apex) = (k, (k + 1) % 3, (k + 2) % 3);
    // Left normal of the edge a → b: moving the apex along it raises the orientation.
    let n = [-(s[b][1] - s[a][1]), s[b][0] - s[a][0]];
    for _ in 0..1 << 16 {
        if orient2(s[0], s[1], s[2]) > 0.0 {
            break;
        }
        s[apex] = [step(s[apex][0], n[0]), step(s[apex][1], n[1])];
    }
    s
}

/// Atlas corners of a chart: placed, flip-free in f64 and once rounded to f32
/// ([`place_shared`]; a one-triangle chart is f32-exact, see [`snap_single`]).
pub(crate) fn place(uv: &[[V2; 3]], p: &Placement, zero_area: &dyn Fn(usize) -> bool) -> Vec<[V2; 3]> {
    if uv.len() == 1 {
        return vec![snap_single(&uv[0].map(|x| p.apply(x)), zero_area(0))];
    }
    uv.iter().map(|q| place_shared(&q.map(|x| p.apply(x)))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_sliver_is_counter_clockwise_after_rounding() {
        // A sliver far thinner than an f32 ulp, slightly clockwise in f64.
        let q = [[0.3, 0.3], [0.7, 0.7], [0.5, 0.5 - 1e-13]];
        let s = snap_single(&q, false);
        assert!(orient2(s[0], s[1], s[2]) > 0.0);
        assert!(s.iter().flatten().all(|&x| x == x as f32 as f64));
        // All three corners on one f32 point.
        let q = [[0.5, 0.5], [0.5 + 1e-12, 0.5], [0.5, 0.5 + 1e-12]];
        let s = snap_single(&q, false);
        assert!(orient2(s[0], s[1], s[2]) > 0.0);
        // A zero-area triangle may stay exactly degenerate.
        let q = [[0.25, 0.25], [0.5, 0.5], [0.75, 0.75]];
        let s = snap_single(&q, true);
        assert!(orient2(s[0], s[1], s[2]) >= 0.0);
    }

    #[test]
    fn shared_sliver_collapses_instead_of_flipping() {
        // Counter-clockwise in f64, clockwise once rounded to f32.
        let q = [[0.1, 0.2], [0.9, 0.7], [0.104 - 1e-9, 0.2025 + 1e-9]];
        let s = q.map(snap);
        assert!(orient2(q[0], q[1], q[2]) > 0.0 && orient2(s[0], s[1], s[2]) < 0.0);
        let r = place_shared(&q);
        let s = r.map(snap);
        assert!(orient2(r[0], r[1], r[2]) == 0.0 && orient2(s[0], s[1], s[2]) == 0.0);
        // Collinear in the chart, clockwise by 1e-30 after the packing's rotation.
        let q = [[0.25, 0.25], [0.75, 0.75 + 1e-16], [0.5, 0.5]];
        assert!(orient2(q[0], q[1], q[2]) < 0.0);
        let r = place_shared(&q);
        assert!(orient2(r[0], r[1], r[2]) == 0.0);
        // A triangle safely counter-clockwise is left alone.
        let q = [[0.3, 0.3], [0.7, 0.3], [0.5, 0.6]];
        assert_eq!(place_shared(&q), q);
    }
}
