//! Removing needles from a face's triangulation. Refinement near a singular or strongly
//! non-uniform parametrisation (a spindle torus near its apex, a loft's twisted end) can leave
//! two refinement points a hair apart in 3D, and the triangles between them are needles that
//! no bound asks for and that no UV flattening can lay out safely. Such an edge is collapsed:
//! its refinement point moves onto the other end, provided the mesh stays a manifold (the link
//! condition), no triangle around turns over against the surface normal, and the caller's
//! `within_bounds` accepts every triangle it changes (in the mesher: counter-clockwise in
//! (u,v) and within the chord). The caller measures the deviation on the result.

use crate::edge_collapse::Stars;
use nurbs::Vec3;

/// Collapses every edge shorter than `min_edge` (3D) that has a movable end. `tris` are over
/// vertex ids; `position(v)` gives any vertex's 3D position, and `movable(v)` the surface
/// normal (in the sense of the triangles' orientation) of a refinement point, `None` for a
/// boundary point. Returns the number of collapses. Triangles that lose their area are
/// removed from `tris`.
pub(crate) fn collapse_short_edges(
    tris: &mut Vec<[usize; 3]>,
    min_edge: f64,
    position: &dyn Fn(usize) -> Vec3,
    movable: &dyn Fn(usize) -> Option<Vec3>,
    within_bounds: &dyn Fn([usize; 3]) -> bool,
) -> usize {
    let mut stars = Stars::new(tris);
    let mut collapses = 0;
    for t in 0..tris.len() {
        for k in 0..3 {
            if !stars.alive[t] {
                break;
            }
            let (a, b) = (tris[t][k], tris[t][(k + 1) % 3]);
            if (position(a) - position(b)).length() >= min_edge {
                continue;
            }
            // Move a refinement point onto the other end (a onto b when both may move).
            let (v, w, normal) = match (movable(a), movable(b)) {
                (Some(m), _) => (a, b, m),
                (None, Some(m)) => (b, a, m),
                (None, None) => continue,
            };
            // No triangle that keeps its area may turn over, nor leave the chord: two points a
            // hair apart in 3D may lie far apart in (u,v) (across a singular region), and the
            // surface between them is not the triangle's.
            let accept = |changed: &[[usize; 3]]| {
                changed.iter().all(|&t| {
                    let p = t.map(position);
                    (p[1] - p[0]).cross(p[2] - p[0]).dot(normal) > 0.0 && within_bounds(t)
                })
            };
            collapses += usize::from(stars.collapse(tris, v, w, &accept));
        }
    }
    stars.retain_alive(tris);
    collapses
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A strip of a planar grid with one refinement point a hair from its neighbour: the needle
    /// goes, the rest stays, and no triangle turns over.
    #[test]
    fn a_hair_edge_is_collapsed() {
        // 3×3 grid of points 0..8, plus point 9 a hair right of the centre (4).
        let mut pts: Vec<Vec3> = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                pts.push(Vec3::new(i as f64, j as f64, 0.0));
            }
        }
        pts.push(Vec3::new(1.0 + 1e-6, 1.0, 0.0));
        let mut tris: Vec<[usize; 3]> = vec![
            [0, 1, 4],
            [0, 4, 3],
            [1, 2, 9],
            [1, 9, 4],
            [2, 5, 9],
            [3, 4, 7],
            [3, 7, 6],
            [4, 9, 7],
            [9, 5, 8],
            [9, 8, 7],
        ];
        let up = Vec3::new(0.0, 0.0, 1.0);
        let position = |v: usize| pts[v];
        let movable = |v: usize| (v == 9 || v == 4).then_some(up);
        let area = |tris: &[[usize; 3]]| -> f64 {
            tris.iter().map(|t| 0.5 * (pts[t[1]] - pts[t[0]]).cross(pts[t[2]] - pts[t[0]]).dot(up)).sum()
        };
        let before = area(&tris);
        assert_eq!(collapse_short_edges(&mut tris, 1e-3, &position, &movable, &|_| true), 1);
        assert_eq!(tris.len(), 8);
        assert!((area(&tris) - before).abs() < 1e-5);
        for t in &tris {
            assert!((pts[t[1]] - pts[t[0]]).cross(pts[t[2]] - pts[t[0]]).dot(up) > 0.0, "{t:?}");
        }
    }
}
