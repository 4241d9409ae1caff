//! Tangent tips of a face's boundary. Where two edges of a loop leave a vertex tangent to each
//! other, the face between them is a tongue that narrows to nothing (or the outside is a slit
//! that does), and near the vertex the gap between the two edges is smaller than either one's
//! sag over a segment: their chords cross in (u,v), and the triangulation cannot take the loop.
//! Sampling the edges finer (the crossing retries of `model_mesh`) moves the crossing towards
//! the vertex but does not end it where the edges are tangent to within the file's precision
//! (`occt_bug32596`'s #281: edges #27 and #28, 0.1 µm apart over 2 mm).
//!
//! As a last resort, after those retries, a face may take its loops with such a tip
//! straightened: the boundary points of each of the two chains between the tip and the end of
//! the crossing are laid, in (u,v) only, on the straight line from the tip to the chain's first
//! point left as it was, in the order and at the spacing (by length) they had. Their 3D
//! positions, which the neighbouring faces share, do not move, so the shell stays closed; the
//! face's triangles in the tongue are slivers as wide as the gap between the two edges.

use crate::face_domain::{segments_cross, BPoint, Key};

/// How a face takes its loops into the triangulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Tips {
    /// As the edges were sampled.
    AsSampled,
    /// With tangent tips whose chords cross straightened (see the module).
    Straightened,
}

/// Most steps along the loop from the end of one crossing segment to the start of the other
/// for the two to count as the two sides of one tip. Finer edges put more points between the
/// tip and the crossing: at 64, `occt_bug32596`'s #161 and #149 failed at `--quality max`.
const MAX_TIP_STEPS: usize = 1024;
/// A tip turns the loop back on itself: the cosine between the directions into and out of it
/// is under this (a turn of more than about 154°).
const TIP_COS: f64 = -0.9;

/// A segment of loop `pts` (a closed polygon of the plane the triangulation uses) that crosses
/// segment `seg` (points `seg` and `seg + 1`), the nearest along the loop first.
pub(crate) fn crossing_of(pts: &[(f64, f64)], seg: usize) -> Option<usize> {
    let n = pts.len();
    if n < 4 || seg >= n {
        return None;
    }
    let (a0, a1) = (pts[seg], pts[(seg + 1) % n]);
    (2..n - 1)
        .flat_map(|d| [(seg + d) % n, (seg + n - d) % n])
        .find(|&t| segments_cross(a0, a1, pts[t], pts[(t + 1) % n]))
}

/// The cosine of the turn at point `k` of a loop (1 straight on, −1 straight back), or `None`
/// where a side has no length.
fn turn_cos(pts: &[(f64, f64)], k: usize) -> Option<f64> {
    let n = pts.len();
    let (p, q, r) = (pts[(k + n - 1) % n], pts[k], pts[(k + 1) % n]);
    let (a, b) = ((q.0 - p.0, q.1 - p.1), (r.0 - q.0, r.1 - q.1));
    let (la, lb) = (a.0.hypot(a.1), b.0.hypot(b.1));
    (la > 0.0 && lb > 0.0).then(|| (a.0 * b.0 + a.1 * b.1) / (la * lb))
}

/// Straightens the tip between crossing segments `s` and `t` of a loop (see the module): moves
/// the (u,v) of `loop_points`, whose images in the triangulation's plane (an affine image of
/// (u,v), so straight lines stay straight) are `pts`. `false`, with nothing moved, where the two
/// segments are not the two sides of one tip: a B-rep vertex between two different edge points
/// (not a seam's or a cut's turn, whose two sides are one line) where the loop turns back.
pub(crate) fn straighten_tip(loop_points: &mut [BPoint], pts: &[(f64, f64)], s: usize, t: usize) -> bool {
    let n = pts.len();
    if n != loop_points.len() || n < 4 || s >= n || t >= n {
        return false;
    }
    // One way round from one segment's end to the other's start holds the tip: the shorter of
    // the two that has one.
    let steps = |from: usize, to: usize| (to + n - from) % n;
    let is_tip = |k: usize| {
        let key = |i: usize| loop_points[i % n].key;
        matches!(key(k), Key::Vertex(_)) && key(k + n - 1) != key(k + 1)
    };
    let tip_between = |first: usize, last: usize| {
        let between = steps((first + 1) % n, last);
        if between > MAX_TIP_STEPS {
            return None;
        }
        (0..=between)
            .map(|d| (first + 1 + d) % n)
            .filter(|&k| is_tip(k))
            .filter_map(|k| turn_cos(pts, k).map(|c| (k, c)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|&(_, c)| c < TIP_COS)
            .map(|(k, _)| (between, first, last, k))
    };
    let Some((_, first, last, tip)) = [tip_between(s, t), tip_between(t, s)].into_iter().flatten().min() else {
        return false;
    };
    // Each chain runs from the tip to the first point left as it was: the start of the first
    // segment on one side, the end of the last on the other. Per point moved: the chain's end
    // and the point's share of the chain's length.
    let mut moved = Vec::new();
    for (end, step) in [(first, n - 1), ((last + 1) % n, 1)] {
        let mut path = vec![tip];
        let mut k = tip;
        while k != end && path.len() <= n {
            k = (k + step) % n;
            path.push(k);
        }
        let mut lengths = Vec::with_capacity(path.len());
        let mut total = 0.0;
        for w in path.windows(2) {
            total += (pts[w[1]].0 - pts[w[0]].0).hypot(pts[w[1]].1 - pts[w[0]].1);
            lengths.push(total);
        }
        if total.is_nan() || total <= 0.0 {
            return false;
        }
        // The points moved are one edge's, the one leaving the tip this way: a chain that runs
        // on through another vertex is not one side of this tip.
        let moved_keys = || path.iter().skip(1).take(path.len().saturating_sub(2)).map(|&k| loop_points[k].key);
        let edge_of = |key: Key| match key {
            Key::EdgePoint(e, _) => Some(e),
            _ => None,
        };
        let first_edge = moved_keys().next().map(edge_of);
        if moved_keys().any(|key| Some(edge_of(key)) != first_edge || edge_of(key).is_none()) {
            return false;
        }
        for (i, &k) in path.iter().enumerate().skip(1).take(path.len().saturating_sub(2)) {
            moved.push((k, end, lengths[i - 1] / total));
        }
    }
    let tip_uv = loop_points[tip].uv;
    for (k, end, f) in moved {
        let end_uv = loop_points[end].uv;
        loop_points[k].uv = (tip_uv.0 + f * (end_uv.0 - tip_uv.0), tip_uv.1 + f * (end_uv.1 - tip_uv.1));
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use nurbs::{EdgeId, Vec3, VertexId};

    /// A tongue along +u from a tip at the origin (a B-rep vertex) between a lower chain of `m`
    /// points of one edge and an upper chain of `m` points of another, closed by a box. The
    /// lower chain's first `wrong` points lie above the upper chain's, so its chord from point
    /// `wrong` to `wrong + 1` crosses the upper one's, as the chords of two tangent edges do.
    /// Returns the loop and the index of that lower segment.
    fn tongue(m: usize, wrong: usize) -> (Vec<BPoint>, usize) {
        let point = |key, u: f64, v: f64| BPoint { key, p: Vec3::new(u, v, 0.0), uv: (u, v) };
        let mut l = vec![point(Key::Vertex(VertexId::from_index(0)), 0.0, 0.0)];
        for k in 1..=m {
            let x = k as f64;
            let y = if k <= wrong { 0.012 * x + 0.001 } else { 0.01 * x };
            l.push(point(Key::EdgePoint(EdgeId::from_index(0), k as u32), x, y));
        }
        // Wide and tall, so that the box's corners turn by about 135°, not back.
        let far = 2.0 * m as f64;
        l.push(point(Key::Vertex(VertexId::from_index(1)), far, -(m as f64)));
        l.push(point(Key::Vertex(VertexId::from_index(2)), far, m as f64));
        for k in (1..=m).rev() {
            l.push(point(Key::EdgePoint(EdgeId::from_index(1), k as u32), k as f64, 0.012 * k as f64));
        }
        (l, wrong)
    }

    fn plane(l: &[BPoint]) -> Vec<(f64, f64)> {
        l.iter().map(|bp| bp.uv).collect()
    }

    fn crossings(pts: &[(f64, f64)]) -> usize {
        let n = pts.len();
        (0..n)
            .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
            .filter(|&(a, b)| segments_cross(pts[a], pts[(a + 1) % n], pts[b], pts[(b + 1) % n]))
            .count()
    }

    fn collinear(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> bool {
        ((b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)).abs() < 1e-12
    }

    #[test]
    fn a_tangent_tip_whose_chords_cross_is_straightened() -> Result<(), String> {
        let (mut l, seg) = tongue(5, 2);
        let before = l.clone();
        let n = l.len();
        assert!(crossings(&plane(&l)) > 0);
        let t = crossing_of(&plane(&l), seg).ok_or("the lower chord 2-3 crosses the upper one")?;
        let pts = plane(&l);
        assert!(straighten_tip(&mut l, &pts, seg, t));
        assert_eq!(crossings(&plane(&l)), 0, "{:?}", plane(&l));
        // The points between the tip and each chain's first point beyond the crossing (3 below,
        // the upper point over 3 above) lie on the line to it, at their share of the chain's
        // length; every other point stays, and no 3D point moves.
        let (tip, low_end, up_end) = (l[0].uv, l[3].uv, l[n - 3].uv);
        let chain = |ks: &[usize]| -> Vec<f64> {
            let d: Vec<f64> = ks
                .windows(2)
                .map(|w| (before[w[1]].uv.0 - before[w[0]].uv.0).hypot(before[w[1]].uv.1 - before[w[0]].uv.1))
                .collect();
            let total: f64 = d.iter().sum();
            d.iter()
                .scan(0.0, |acc, x| {
                    *acc += x;
                    Some(*acc / total)
                })
                .collect()
        };
        let low_shares = chain(&[0, 1, 2, 3]);
        for (k, share) in [1, 2].into_iter().zip(&low_shares) {
            assert!(collinear(tip, low_end, l[k].uv), "lower point {k} at {:?}", l[k].uv);
            assert!((l[k].uv.0 - share * low_end.0).abs() < 1e-12, "lower point {k} at its share");
        }
        for k in [n - 1, n - 2] {
            assert!(collinear(tip, up_end, l[k].uv), "upper point {k} at {:?}", l[k].uv);
        }
        let moved = [1, 2, n - 2, n - 1];
        for (k, (p, b)) in l.iter().zip(&before).enumerate() {
            assert_eq!(p.p, b.p);
            if !moved.contains(&k) {
                assert_eq!(p.uv, b.uv, "point {k} moved");
            }
        }
        Ok(())
    }

    /// Two crossing sides that do not meet at a turn back (a bow tie) are no tip: nothing moves.
    #[test]
    fn crossing_sides_without_a_tip_are_left_alone() -> Result<(), String> {
        let bow: Vec<BPoint> = [(0.0, 0.0), (2.0, 2.0), (2.0, 0.0), (0.0, 2.0)]
            .iter()
            .enumerate()
            .map(|(k, &(u, v))| BPoint {
                key: Key::Vertex(VertexId::from_index(k)),
                p: Vec3::new(u, v, 0.0),
                uv: (u, v),
            })
            .collect();
        let mut l = bow.clone();
        assert_eq!(crossing_of(&plane(&l), 0), Some(2));
        assert!(!straighten_tip(&mut l, &plane(&bow), 0, 2));
        assert!(l.iter().zip(&bow).all(|(p, b)| p.uv == b.uv));
        Ok(())
    }

    /// A turn back that is not a B-rep vertex between two edges (a seam's or a cut's, whose
    /// sides are one line, or a point inside an edge) is not straightened, nor are two sides
    /// that cross further from the tip than `MAX_TIP_STEPS`. Within it, the tip is found the
    /// long way round when the short way (through the box) has none.
    #[test]
    fn only_a_vertex_near_the_crossing_is_a_tip() -> Result<(), String> {
        let (mut l, seg) = tongue(5, 2);
        l[0].key = Key::EdgePoint(EdgeId::from_index(0), 0);
        let t = crossing_of(&plane(&l), seg).ok_or("crossing")?;
        let before = l.clone();
        assert!(!straighten_tip(&mut l, &plane(&before), seg, t));
        let (mut far, seg) = tongue(MAX_TIP_STEPS / 2 + 10, MAX_TIP_STEPS / 2 + 1);
        let t = crossing_of(&plane(&far), seg).ok_or("crossing far out")?;
        let before = far.clone();
        assert!(!straighten_tip(&mut far, &plane(&before), seg, t));
        assert!(far.iter().zip(&before).all(|(p, b)| p.uv == b.uv));
        let (mut near, seg) = tongue(MAX_TIP_STEPS / 2 + 10, MAX_TIP_STEPS / 2);
        let t = crossing_of(&plane(&near), seg).ok_or("crossing nearer")?;
        let pts = plane(&near);
        assert!(straighten_tip(&mut near, &pts, seg, t), "a crossing at the limit");
        Ok(())
    }
}
