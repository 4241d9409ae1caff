//! Tangent tips of a face's boundary. Where two edges of a loop leave a vertex tangent to each
//! other, the face between them is a tongue that narrows to nothing (or the outside is a slit
//! that does), and near the vertex the gap between the two edges is smaller than either one's
//! sag over a segment: their chords cross in (u,v), and the triangulation cannot take the loop.
//! Sampling the edges finer (the crossing retries of `model_mesh`) moves the crossing towards
//! the vertex but does not end it where the edges are tangent to within the file's precision
//! (`occt_bug32596`'s #281 and #161: two edges 0.1 µm apart over 2 mm).
//!
//! As a last resort, after those retries, a face may take its loops with such a tip
//! straightened: the boundary points of each of the two chains between the tip and the end of
//! the crossing are laid, in (u,v) only, on the straight line from the tip to the chain's first
//! point left as it was, in the order and at the spacing (by length) they had. Their 3D
//! positions, which the neighbouring faces share, do not move, so the shell stays closed; the
//! face's triangles in the tongue are slivers as wide as the gap between the two edges.

use crate::face_domain::BPoint;

/// How a face takes its loops into the triangulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Tips {
    /// As the edges were sampled.
    AsSampled,
    /// With tangent tips whose chords cross straightened (see the module).
    Straightened,
}

/// Most points between the two crossing segments, along the loop, for them to count as the two
/// sides of one tip.
const MAX_TIP_POINTS: usize = 64;
/// A tip turns the loop back on itself: the cosine between the directions into and out of it
/// is under this (a turn of more than about 154°).
const TIP_COS: f64 = -0.9;

/// Whether segments `a0`–`a1` and `b0`–`b1` cross at a point inside both.
fn segments_cross(a0: [f64; 2], a1: [f64; 2], b0: [f64; 2], b1: [f64; 2]) -> bool {
    let orient = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
    let (d1, d2) = (orient(a0, a1, b0), orient(a0, a1, b1));
    let (d3, d4) = (orient(b0, b1, a0), orient(b0, b1, a1));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// A segment of loop `pts` (a closed polygon of the plane the triangulation uses) that crosses
/// segment `seg` (points `seg` and `seg + 1`), the nearest along the loop first.
pub(crate) fn crossing_of(pts: &[[f64; 2]], seg: usize) -> Option<usize> {
    let n = pts.len();
    if n < 4 {
        return None;
    }
    let (a0, a1) = (pts[seg], pts[(seg + 1) % n]);
    (2..n - 1)
        .flat_map(|d| [(seg + d) % n, (seg + n - d) % n])
        .find(|&t| segments_cross(a0, a1, pts[t], pts[(t + 1) % n]))
}

/// The cosine of the turn at point `k` of a loop (1 straight on, −1 straight back), or `None`
/// where a side has no length.
fn turn_cos(pts: &[[f64; 2]], k: usize) -> Option<f64> {
    let n = pts.len();
    let (p, q, r) = (pts[(k + n - 1) % n], pts[k], pts[(k + 1) % n]);
    let (a, b) = ([q[0] - p[0], q[1] - p[1]], [r[0] - q[0], r[1] - q[1]]);
    let (la, lb) = (a[0].hypot(a[1]), b[0].hypot(b[1]));
    (la > 0.0 && lb > 0.0).then(|| (a[0] * b[0] + a[1] * b[1]) / (la * lb))
}

/// Straightens the tip between crossing segments `s` and `t` of `loop_pts` (see the module),
/// moving the (u,v) of `loop_points` and the plane points `pts` (the same points in the
/// triangulation's plane, an affine image of (u,v)) alike. `false`, with nothing moved, where
/// the two segments are not the two sides of one tip.
pub(crate) fn straighten_tip(loop_points: &mut [BPoint], pts: &mut [[f64; 2]], s: usize, t: usize) -> bool {
    let n = pts.len();
    if n != loop_points.len() || n < 4 || s >= n || t >= n {
        return false;
    }
    // The shorter way round from one segment's end to the other's start holds the tip.
    let steps = |from: usize, to: usize| (to + n - from) % n;
    let (first, last) = if steps((s + 1) % n, t) <= steps((t + 1) % n, s) { (s, t) } else { (t, s) };
    let between = steps((first + 1) % n, last);
    if between > MAX_TIP_POINTS {
        return false;
    }
    let tip = (0..=between)
        .map(|d| (first + 1 + d) % n)
        .filter_map(|k| turn_cos(pts, k).map(|c| (k, c)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let Some((tip, _)) = tip.filter(|&(_, c)| c < TIP_COS) else {
        return false;
    };
    // Each chain runs from the tip to the first point left as it was: the start of the first
    // segment on one side, the end of the last on the other.
    let chains = [(first, n - 1), (last + 1, 1)];
    let mut moved = Vec::new();
    for (end, step) in chains {
        let end = end % n;
        let mut path = vec![tip];
        while *path.last().unwrap_or(&end) != end && path.len() <= n {
            path.push((path[path.len() - 1] + step) % n);
        }
        let lengths: Vec<f64> = path
            .windows(2)
            .map(|w| (pts[w[1]][0] - pts[w[0]][0]).hypot(pts[w[1]][1] - pts[w[0]][1]))
            .scan(0.0, |acc, l| {
                *acc += l;
                Some(*acc)
            })
            .collect();
        let total = lengths.last().copied().unwrap_or(0.0);
        if total.is_nan() || total <= 0.0 {
            return false;
        }
        for (i, &k) in path.iter().enumerate().skip(1).take(path.len().saturating_sub(2)) {
            moved.push((k, end, lengths[i - 1] / total));
        }
    }
    let (tip_uv, tip_pt) = (loop_points[tip].uv, pts[tip]);
    for (k, end, f) in moved {
        let (end_uv, end_pt) = (loop_points[end].uv, pts[end]);
        loop_points[k].uv = (tip_uv.0 + f * (end_uv.0 - tip_uv.0), tip_uv.1 + f * (end_uv.1 - tip_uv.1));
        pts[k] = [tip_pt[0] + f * (end_pt[0] - tip_pt[0]), tip_pt[1] + f * (end_pt[1] - tip_pt[1])];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::face_domain::Key;
    use nurbs::{EdgeId, Vec3};

    fn loop_of(uv: &[(f64, f64)]) -> (Vec<BPoint>, Vec<[f64; 2]>) {
        let points = uv
            .iter()
            .enumerate()
            .map(|(k, &(u, v))| BPoint {
                key: Key::EdgePoint(EdgeId::from_index(0), k as u32),
                p: Vec3::new(u, v, 0.0),
                uv: (u, v),
            })
            .collect();
        (points, uv.iter().map(|&(u, v)| [u, v]).collect())
    }

    fn crossings(pts: &[[f64; 2]]) -> usize {
        let n = pts.len();
        let seg = |k: usize| (pts[k], pts[(k + 1) % n]);
        (0..n)
            .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
            .filter(|&(a, b)| {
                let ((a0, a1), (b0, b1)) = (seg(a), seg(b));
                segments_cross(a0, a1, b0, b1)
            })
            .count()
    }

    /// A tongue along +u from a tip at the origin, between a lower chain (tip, 1, 2) and an
    /// upper one (5, 6, tip) closed by a box: near the tip the lower chain's point 1 lies above
    /// the upper chain's chord, and its chord 1–2 crosses the upper chord 5–6, as the chords of
    /// two tangent edges do.
    fn tongue() -> Vec<(f64, f64)> {
        vec![(0.0, 0.0), (1.0, 0.012), (3.0, 0.02), (5.0, -1.0), (5.0, 1.0), (3.0, 0.05), (2.0, 0.011)]
    }

    #[test]
    fn a_tangent_tip_whose_chords_cross_is_straightened() -> Result<(), String> {
        let (mut points, mut pts) = loop_of(&tongue());
        assert_eq!(crossings(&pts), 1);
        let t = crossing_of(&pts, 1).ok_or("segment 1 crosses segment 5")?;
        assert_eq!(t, 5);
        assert!(straighten_tip(&mut points, &mut pts, 1, t));
        assert_eq!(crossings(&pts), 0, "{pts:?}");
        // The tip, the box and each chain's far end stay; the two points between lie on the
        // lines from the tip to those ends, at their share of the chain's length.
        let before = tongue();
        for k in [0, 2, 3, 4, 5] {
            assert_eq!(points[k].uv, before[k]);
        }
        let on_line = |k: usize, end: usize| {
            let (p, e) = (points[k].uv, points[end].uv);
            (p.0 * e.1 - p.1 * e.0).abs() < 1e-12
        };
        assert!(on_line(1, 2) && on_line(6, 5));
        assert!((points[1].uv.0 - 1.0).abs() < 1e-3 && (points[6].uv.0 - 2.0).abs() < 1e-3);
        // Only (u,v) moves: the 3D points are the edges' own, shared with the next face.
        for ((p, b), q) in points.iter().zip(&before).zip(&pts) {
            assert_eq!(p.p, Vec3::new(b.0, b.1, 0.0));
            assert_eq!([p.uv.0, p.uv.1], *q, "the plane points move with the (u,v)");
        }
        Ok(())
    }

    /// Two crossing sides that do not meet at a turn back (a bow tie) are no tip: nothing moves.
    #[test]
    fn crossing_sides_without_a_tip_are_left_alone() {
        let bow: Vec<(f64, f64)> = vec![(0.0, 0.0), (2.0, 2.0), (2.0, 0.0), (0.0, 2.0)];
        let (mut points, mut pts) = loop_of(&bow);
        let t = crossing_of(&pts, 0);
        assert_eq!(t, Some(2));
        assert!(!straighten_tip(&mut points, &mut pts, 0, 2));
        assert!(points.iter().zip(&bow).all(|(p, b)| p.uv == *b));
    }
}
