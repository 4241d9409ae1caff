//! Points inserted on a mesh's edges, and the triangles split at them. A long chart whose
//! triangles run its whole length (a rod's cylinder, meshed in needles from one end to the
//! other) cannot be cut into pieces between its triangles, so it packs whole and sets the
//! atlas's scale (`occt_bug32314`: 22 m rods 12 mm thick, 0.2 % of the square used). Where
//! that happens, [`unwrap`](crate::unwrap) asks for points where its cuts cross the long
//! triangles' sides ([`Atlas::splits`](crate::Atlas::splits)); [`refine`] inserts them, each
//! triangle cut into ears of the polygon its corners and side points make, and the caller
//! unwraps the refined mesh again. The points lie on the triangles' sides, so the surface and
//! its deviation are unchanged, and a side shared by two triangles gets the same points in
//! both, so a watertight mesh stays watertight.

use crate::geom::{dot3, norm3, sub3, V3};
use crate::options::UvInput;
use rustc_hash::FxHashMap;

/// Points to insert on one edge: `a` and `b` are the edge's ends as the first input vertex at
/// each position (every vertex at the same position shares the edge), `a < b` as
/// [`Atlas::splits`](crate::Atlas::splits) gives them; `at` holds the points' parameters from
/// `a` to `b`, ascending, inside (0, 1).
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeSplit {
    /// The end with the lower index.
    pub a: u32,
    /// The end with the higher index.
    pub b: u32,
    /// Parameters from `a` to `b`, ascending, in (0, 1).
    pub at: Vec<f64>,
}

/// A vertex [`refine`] adds: at `a + t (b − a)`, between two input vertices. The ends are the
/// side's own vertices, in the order of their positions' first vertices (as in
/// [`EdgeSplit`]), so points at one position on vertices split for normals have the same ends'
/// positions, the same `t` and so the same position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SidePoint {
    /// The first end (an input vertex).
    pub a: u32,
    /// The second end (an input vertex).
    pub b: u32,
    /// The parameter from `a` to `b`.
    pub t: f64,
}

/// A refined mesh ([`refine`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    /// The added vertices: vertex `n + i` is `points[i]`, where `n` is the input's vertex count.
    pub points: Vec<SidePoint>,
    /// The triangles, each parent's pieces in a row, parents in input order, with the parent's
    /// winding.
    pub triangles: Vec<[u32; 3]>,
    /// The input triangle each comes from.
    pub parent: Vec<u32>,
}

/// One corner of a triangle's polygon: its vertex, the triangle's sides it lies on (bit k for
/// the side from corner k to k + 1) and its position.
#[derive(Clone, Copy)]
struct Corner {
    vertex: u32,
    sides: u8,
    p: V3,
}

/// A triangle's smallest angle (radians; larger is better shaped).
fn shape(a: V3, b: V3, c: V3) -> f64 {
    let angle = |p: V3, q: V3, r: V3| {
        let (u, v) = (sub3(q, p), sub3(r, p));
        let (lu, lv) = (norm3(u), norm3(v));
        if lu == 0.0 || lv == 0.0 {
            return 0.0;
        }
        (dot3(u, v) / (lu * lv)).clamp(-1.0, 1.0).acos()
    };
    angle(a, b, c).min(angle(b, c, a)).min(angle(c, a, b))
}

/// Cuts a convex polygon (corners in order, collinear runs marked by shared side bits) into
/// triangles, each time the ear with the largest smallest angle among those whose corners are
/// not on one side and whose removal leaves a polygon that is not.
fn ears(mut poly: Vec<Corner>, out: &mut Vec<[u32; 3]>) {
    while poly.len() > 3 {
        let n = poly.len();
        let mut on_side = [0usize; 3];
        for c in &poly {
            for (s, count) in on_side.iter_mut().enumerate() {
                *count += usize::from(c.sides & (1 << s) != 0);
            }
        }
        let mut best: Option<(f64, usize)> = None;
        for i in 0..n {
            let (p, c, q) = (poly[(i + n - 1) % n], poly[i], poly[(i + 1) % n]);
            if p.sides & c.sides & q.sides != 0 {
                continue;
            }
            // The rest all on one side: a zero-area remainder.
            if (0..3).any(|s| on_side[s] - usize::from(c.sides & (1 << s) != 0) == n - 1) {
                continue;
            }
            let score = shape(p.p, c.p, q.p);
            if best.is_none_or(|(b, _)| score > b) {
                best = Some((score, i));
            }
        }
        // There is always one: a run of points on one side ends next to a corner off it. A
        // fan keeps the area all the same.
        let Some((_, i)) = best else {
            debug_assert!(false, "no ear in a triangle's polygon");
            out.extend((1..n - 1).map(|k| [poly[0].vertex, poly[k].vertex, poly[k + 1].vertex]));
            return;
        };
        out.push([poly[(i + n - 1) % n].vertex, poly[i].vertex, poly[(i + 1) % n].vertex]);
        poly.remove(i);
    }
    if let [a, b, c] = poly.as_slice() {
        out.push([a.vertex, b.vertex, c.vertex]);
    }
}

/// Inserts the points of `splits` on the input's edges and cuts every triangle with points on
/// its sides into triangles over its corners and those points. Splits on edges no triangle
/// has are ignored, and so are parameters that are not finite and inside (0, 1) or repeat; an
/// edge given twice takes the points of both. A triangle whose corners share a position is cut
/// too (into pieces of zero area), so that its sides keep the points of their edges.
pub fn refine(input: &UvInput, splits: &[EdgeSplit]) -> Refined {
    let rep = crate::charts::weld(input.positions);
    let mut by_edge: FxHashMap<(u32, u32), Vec<f64>> = FxHashMap::default();
    for s in splits.iter().filter(|s| s.a != s.b) {
        by_edge.entry((s.a.min(s.b), s.a.max(s.b))).or_default().extend(
            s.at.iter()
                .filter(|t| t.is_finite() && **t > 0.0 && **t < 1.0)
                .map(|&t| if s.a <= s.b { t } else { 1.0 - t }),
        );
    }
    for at in by_edge.values_mut() {
        at.sort_by(f64::total_cmp);
        at.dedup();
    }
    let n = input.positions.len() as u32;
    let mut points: Vec<SidePoint> = Vec::new();
    let mut point_id: FxHashMap<(u32, u32, u64), u32> = FxHashMap::default();
    let mut triangles = Vec::with_capacity(input.triangles.len());
    let mut parent = Vec::with_capacity(input.triangles.len());
    let position = |v: u32| input.positions[v as usize];
    for (ti, tri) in input.triangles.iter().enumerate() {
        let r = tri.map(|v| rep[v as usize]);
        let sides: [&[f64]; 3] = [0, 1, 2].map(|k| {
            let (ra, rb) = (r[k], r[(k + 1) % 3]);
            by_edge.get(&(ra.min(rb), ra.max(rb))).map_or(&[][..], Vec::as_slice)
        });
        if sides.iter().all(|s| s.is_empty()) {
            triangles.push(*tri);
            parent.push(ti as u32);
            continue;
        }
        let mut poly = Vec::new();
        for k in 0..3 {
            let (va, vb) = (tri[k], tri[(k + 1) % 3]);
            poly.push(Corner { vertex: va, sides: (1 << k) | (1 << ((k + 2) % 3)), p: position(va) });
            // Points in the side's direction; each given from the end with the lower
            // representative.
            let forward = r[k] < r[(k + 1) % 3];
            let (a, b) = if forward { (va, vb) } else { (vb, va) };
            let m = sides[k].len();
            for j in 0..m {
                let t = sides[k][if forward { j } else { m - 1 - j }];
                let next = n + points.len() as u32;
                let id = *point_id.entry((a, b, t.to_bits())).or_insert(next);
                if id == next {
                    points.push(SidePoint { a, b, t });
                }
                let (pa, pb) = (position(a), position(b));
                let p = [0, 1, 2].map(|i| pa[i] + t * (pb[i] - pa[i]));
                poly.push(Corner { vertex: id, sides: 1 << k, p });
            }
        }
        let before = triangles.len();
        ears(poly, &mut triangles);
        parent.extend(std::iter::repeat_n(ti as u32, triangles.len() - before));
    }
    Refined { points, triangles, parent }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::cross3;

    fn area_normal(p: &[V3], t: [u32; 3]) -> V3 {
        let q = t.map(|v| p[v as usize]);
        cross3(sub3(q[1], q[0]), sub3(q[2], q[0]))
    }

    /// The refined mesh's positions: the input's, then the points'.
    fn positions(input: &[V3], r: &Refined) -> Vec<V3> {
        let mut p = input.to_vec();
        for s in &r.points {
            let (a, b) = (input[s.a as usize], input[s.b as usize]);
            p.push([0, 1, 2].map(|i| a[i] + s.t * (b[i] - a[i])));
        }
        p
    }

    #[test]
    fn a_needle_split_on_both_long_sides_becomes_a_strip() {
        // A needle 100 long, 1 wide: points at 0.25, 0.5 and 0.75 on both long sides.
        let p = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [100.0, 0.5, 0.0]];
        let tris = [[0, 2, 1]];
        let input = UvInput::new(&p, &tris);
        let at = vec![0.25, 0.5, 0.75];
        let splits = [EdgeSplit { a: 0, b: 2, at: at.clone() }, EdgeSplit { a: 1, b: 2, at }];
        let r = refine(&input, &splits);
        assert_eq!(r.points.len(), 6);
        // 3 corners and 6 points: 9 polygon corners, 7 triangles.
        assert_eq!(r.triangles.len(), 7);
        assert!(r.parent.iter().all(|&t| t == 0));
        let all = positions(&p, &r);
        let n0 = area_normal(&p, tris[0]);
        let mut area = 0.0;
        for &t in &r.triangles {
            let n = area_normal(&all, t);
            assert!(dot3(n, n0) > 0.0, "winding kept and no zero-area piece");
            area += norm3(n);
            // A strip: no piece spans more than half the needle's length.
            let xs = t.map(|v| all[v as usize][0]);
            assert!(xs.iter().cloned().fold(f64::MIN, f64::max) - xs.iter().cloned().fold(f64::MAX, f64::min) <= 50.0);
        }
        assert!((area - norm3(n0)).abs() < 1e-9 * norm3(n0));
    }

    #[test]
    fn a_shared_side_gets_the_same_points_on_both_triangles_and_on_copies() {
        // Two triangles sharing the side 1-2; vertex 4 is a copy of vertex 2 (split for
        // normals) used by the second triangle.
        let p = [[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.0, 1.0, 0.0], [20.0, 1.0, 0.0], [10.0, 1.0, 0.0]];
        let tris = [[0, 1, 2], [1, 3, 4]];
        let input = UvInput::new(&p, &tris);
        // The welded edge 1-2 (2 is the first vertex at its position).
        let r = refine(&input, &[EdgeSplit { a: 1, b: 2, at: vec![0.5] }]);
        // The first triangle's side 1-2 and the second's side 4-1 are the same edge; the
        // second triangle's side runs over the copy 4, so its point is its own vertex, at the
        // same position.
        assert_eq!(r.points.len(), 2);
        let all = positions(&p, &r);
        assert_eq!(all[5], all[6]);
        assert_eq!(r.triangles.len(), 4);
        assert_eq!(r.parent, vec![0, 0, 1, 1]);
    }

    #[test]
    fn parameters_outside_the_side_or_repeated_are_left_out() {
        let p = [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let tris = [[0, 1, 2]];
        let bad = [EdgeSplit { a: 0, b: 1, at: vec![0.75, f64::NAN, 0.25, 1.0, 0.0, -0.5, 0.25] }];
        let r = refine(&UvInput::new(&p, &tris), &bad);
        let ts: Vec<f64> = r.points.iter().map(|s| s.t).collect();
        assert_eq!(ts, vec![0.25, 0.75]);
        // The edge given from its other end: the same points.
        let reversed = [EdgeSplit { a: 1, b: 0, at: vec![0.25, 0.75] }];
        let r = refine(&UvInput::new(&p, &tris), &reversed);
        assert_eq!(r.points.iter().map(|s| s.t).collect::<Vec<_>>(), vec![0.25, 0.75]);
        assert_eq!(r.triangles.len(), 3);
    }

    #[test]
    fn a_triangle_with_two_corners_at_one_place_keeps_its_sides_split() {
        // Vertex 3 sits where vertex 1 does: the zero-area triangle [1, 2, 3] shares the side
        // 1-2 (welded) with [0, 1, 2] and must take its point too.
        let p = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [2.0, 0.0, 0.0]];
        let tris = [[0, 1, 2], [1, 3, 2]];
        let r = refine(&UvInput::new(&p, &tris), &[EdgeSplit { a: 1, b: 2, at: vec![0.5] }]);
        // Both of its sides 3-2 and 2-1 are that edge: 5 corners, 3 pieces.
        let of = |t: u32| r.triangles.iter().zip(&r.parent).filter(|(_, &q)| q == t).count();
        assert_eq!((of(0), of(1)), (2, 3));
    }

    #[test]
    fn triangles_without_points_stay_as_they_are() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let tris = [[0, 1, 2]];
        let r = refine(&UvInput::new(&p, &tris), &[EdgeSplit { a: 5, b: 7, at: vec![0.5] }]);
        assert_eq!(r.triangles, vec![[0, 1, 2]]);
        assert!(r.points.is_empty());
    }
}
