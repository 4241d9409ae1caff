//! Unfolding a face's triangulation by swapping diagonals and collapsing edges. Along a row of
//! the parametrisation that is straight in (u,v) and curved in 3D (a latitude of a torus near its crest, a
//! B-spline's rows bunched along a boundary curve), a long side and the row beside it bend apart,
//! and a triangle counter-clockwise in (u,v) can turn over in 3D against the surface normal.
//! Splitting it (refinement's fold splits) mends most; where that stalls (a cusp makes two
//! slivers of each split), the quadrilateral a folded triangle forms with its neighbour is often
//! well shaped in 3D across its other diagonal. The swap is kept when the two triangles it makes
//! are folded fewer times than the two it replaces and the caller's `within_bounds` accepts both
//! (in the mesher: counter-clockwise in (u,v) and within the chord). Where a refinement point
//! lies closer to a long boundary side than that side's sag (a crest of a torus, bounded by a
//! circle whose chords cut inside it), every triangle on it folds whichever diagonal it takes: the
//! point is collapsed onto a neighbour instead, when no triangle around it folds after and all
//! are within bounds. The caller measures the deviation on the result.

use crate::edge_collapse::Stars;
use rustc_hash::FxHashMap;

/// Rounds of swaps then collapses (a collapse can make a swap possible, and the reverse).
const UNFOLD_ROUNDS: usize = 3;
/// Rounds over the folded triangles within one call of `swap_folds` (a swap can make a
/// neighbour's swap possible).
const ROUNDS: usize = 8;

/// An undirected edge's key.
fn edge(a: usize, b: usize) -> (usize, usize) {
    (a.min(b), a.max(b))
}

/// Mends the folded triangles of `tris` (over vertex ids, consistently oriented): swaps, then
/// collapses, while a round changes anything. `fixed(a, b)` says an edge may not be swapped
/// (the face's boundary, a cut, a pole line), `movable(v)` that a vertex is a refinement point,
/// `folded(t)` that a triangle turns over against the surface, and `within_bounds(t)` that a
/// new triangle is acceptable. Triangles that lose their area are removed from `tris`.
pub(crate) fn unfold(
    tris: &mut Vec<[usize; 3]>,
    fixed: &dyn Fn(usize, usize) -> bool,
    movable: &dyn Fn(usize) -> bool,
    folded: &dyn Fn([usize; 3]) -> bool,
    within_bounds: &dyn Fn([usize; 3]) -> bool,
) {
    // Per triangle of `tris`, kept in step with it by both steps.
    let mut is_folded: Vec<bool> = tris.iter().map(|&t| folded(t)).collect();
    for _ in 0..UNFOLD_ROUNDS {
        if !is_folded.contains(&true) {
            break;
        }
        let swaps = swap_folds(tris, &mut is_folded, fixed, folded, within_bounds);
        if collapse_folds(tris, &mut is_folded, movable, folded, within_bounds) + swaps == 0 {
            break;
        }
    }
}

/// Swaps diagonals of folded triangles where that leaves fewer folded (see [`unfold`];
/// `is_folded` is `folded` of each triangle, and stays so). Returns the number of swaps.
fn swap_folds(
    tris: &mut [[usize; 3]],
    is_folded: &mut [bool],
    fixed: &dyn Fn(usize, usize) -> bool,
    folded: &dyn Fn([usize; 3]) -> bool,
    within_bounds: &dyn Fn([usize; 3]) -> bool,
) -> usize {
    let mut of_edge: FxHashMap<(usize, usize), Vec<usize>> = FxHashMap::default();
    for (i, t) in tris.iter().enumerate() {
        for k in 0..3 {
            of_edge.entry(edge(t[k], t[(k + 1) % 3])).or_default().push(i);
        }
    }
    let mut swaps = 0;
    for _ in 0..ROUNDS {
        let before = swaps;
        for t in 0..tris.len() {
            if !is_folded[t] {
                continue;
            }
            for k in 0..3 {
                let [a, b, c] = [0, 1, 2].map(|i| tris[t][(k + i) % 3]);
                if fixed(a, b) {
                    continue;
                }
                let n = match of_edge.get(&edge(a, b)).map(Vec::as_slice) {
                    Some(&[x, y]) => {
                        if x == t {
                            y
                        } else {
                            x
                        }
                    }
                    _ => continue,
                };
                // The neighbour runs b → a (consistent orientation); its third corner is d.
                let Some(d) = tris[n].iter().copied().find(|&x| x != a && x != b) else { continue };
                let runs_back = (0..3).any(|i| tris[n][i] == b && tris[n][(i + 1) % 3] == a);
                if !runs_back || d == c || of_edge.contains_key(&edge(c, d)) {
                    continue;
                }
                // The quadrilateral a, d, b, c (counter-clockwise) across its other diagonal.
                let (x, y) = ([a, d, c], [d, b, c]);
                let old = usize::from(is_folded[t]) + usize::from(is_folded[n]);
                let (fx, fy) = (folded(x), folded(y));
                if usize::from(fx) + usize::from(fy) >= old || !within_bounds(x) || !within_bounds(y) {
                    continue;
                }
                for (s, old_tri) in [(t, tris[t]), (n, tris[n])] {
                    for i in 0..3 {
                        if let Some(list) = of_edge.get_mut(&edge(old_tri[i], old_tri[(i + 1) % 3])) {
                            list.retain(|&r| r != s);
                        }
                    }
                }
                of_edge.remove(&edge(a, b));
                (tris[t], tris[n]) = (x, y);
                (is_folded[t], is_folded[n]) = (fx, fy);
                for (s, tri) in [(t, x), (n, y)] {
                    for i in 0..3 {
                        of_edge.entry(edge(tri[i], tri[(i + 1) % 3])).or_default().push(s);
                    }
                }
                swaps += 1;
                break;
            }
        }
        if swaps == before {
            break;
        }
    }
    swaps
}

/// Collapses refinement points of folded triangles onto a neighbour where that leaves no
/// triangle around them folded (see [`unfold`]; `is_folded` as for `swap_folds`, and the
/// triangles that lose their area are removed from both). Returns the number of collapses.
fn collapse_folds(
    tris: &mut Vec<[usize; 3]>,
    is_folded: &mut Vec<bool>,
    movable: &dyn Fn(usize) -> bool,
    folded: &dyn Fn([usize; 3]) -> bool,
    within_bounds: &dyn Fn([usize; 3]) -> bool,
) -> usize {
    let mut stars = Stars::new(tris);
    let accept = |changed: &[[usize; 3]]| changed.iter().all(|&t| !folded(t) && within_bounds(t));
    let mut collapses = 0;
    for t in 0..tris.len() {
        if !stars.alive[t] || !is_folded[t] {
            continue;
        }
        'corners: for v in tris[t].into_iter().filter(|&v| movable(v)) {
            let around = stars.around(v);
            // Onto the folded triangle's other corners first, then the rest of the ring.
            let mut ends: Vec<usize> = tris[t].into_iter().filter(|&w| w != v).collect();
            let mut ring: Vec<usize> =
                around.iter().flat_map(|&s| tris[s]).filter(|&w| w != v && !ends.contains(&w)).collect();
            ring.sort_unstable();
            ring.dedup();
            ends.extend(ring);
            for w in ends {
                if stars.collapse(tris, v, w, &accept) {
                    for &s in &around {
                        is_folded[s] = false;
                    }
                    collapses += 1;
                    break 'corners;
                }
            }
        }
    }
    stars.retain_alive(tris);
    stars.retain_alive(is_folded);
    collapses
}

#[cfg(test)]
mod tests {
    use super::*;
    use nurbs::Vec3;

    /// Two triangles on a diagonal a–b where the corner c lies just on the wrong side of it, so
    /// that (a, b, c) faces down against +z as a sliver along a curved row does; across the
    /// other diagonal, c–d, both face up.
    #[test]
    fn a_fold_is_swapped_away() {
        let pts = [
            Vec3::new(0.0, 0.0, 0.0),  // a
            Vec3::new(2.0, 0.0, 0.0),  // b
            Vec3::new(1.0, -0.1, 0.0), // c: just below a–b, so (a, b, c) runs clockwise
            Vec3::new(1.0, -1.0, 0.0), // d
        ];
        let up = Vec3::new(0.0, 0.0, 1.0);
        let flat = |t: [usize; 3]| (pts[t[1]] - pts[t[0]]).cross(pts[t[2]] - pts[t[0]]);
        let folded = |t: [usize; 3]| flat(t).dot(up) <= 0.0;
        // (a, b, c) and its neighbour (b, a, d): the first folds, the second does not.
        let mut tris = vec![[0, 1, 2], [1, 0, 3]];
        assert!(folded(tris[0]) && !folded(tris[1]));
        // Across c–d: (a, d, c) and (d, b, c), both facing up.
        let flags = |tris: &[[usize; 3]]| tris.iter().map(|&t| folded(t)).collect::<Vec<bool>>();
        assert_eq!(swap_folds(&mut tris, &mut flags(&[[0, 1, 2], [1, 0, 3]]), &|_, _| false, &folded, &|_| true), 1);
        assert!(tris.iter().all(|&t| !folded(t)), "{tris:?}");
        // A fixed edge is left alone, and so is a swap the bounds refuse.
        let mut kept = vec![[0, 1, 2], [1, 0, 3]];
        let mut kept_flags = flags(&kept);
        assert_eq!(swap_folds(&mut kept, &mut kept_flags, &|a, b| edge(a, b) == (0, 1), &folded, &|_| true), 0);
        assert_eq!(swap_folds(&mut kept, &mut kept_flags, &|_, _| false, &folded, &|_| false), 0);
        assert_eq!(kept, vec![[0, 1, 2], [1, 0, 3]]);
    }

    /// A refinement point lying just beyond a boundary side in 3D (inside the face in (u,v)):
    /// its triangle on that side faces down whatever the diagonals, and collapsing the point
    /// onto a corner of that side leaves two triangles facing up.
    #[test]
    fn a_point_beyond_a_side_is_collapsed() {
        // The square a, b, c, d and the point v, topologically inside it, below a–b in 3D.
        let pts = [
            Vec3::new(0.0, 0.0, 0.0),  // a
            Vec3::new(2.0, 0.0, 0.0),  // b
            Vec3::new(2.0, 2.0, 0.0),  // c
            Vec3::new(0.0, 2.0, 0.0),  // d
            Vec3::new(1.0, -0.1, 0.0), // v
        ];
        let up = Vec3::new(0.0, 0.0, 1.0);
        let folded = |t: [usize; 3]| (pts[t[1]] - pts[t[0]]).cross(pts[t[2]] - pts[t[0]]).dot(up) <= 0.0;
        let mut tris = vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
        assert_eq!(tris.iter().filter(|&&t| folded(t)).count(), 1);
        // Only v may move; the bounds refusing everything leave the mesh as it was.
        let flags = |tris: &[[usize; 3]]| tris.iter().map(|&t| folded(t)).collect::<Vec<bool>>();
        let mut refused = (tris.clone(), flags(&tris));
        assert_eq!(collapse_folds(&mut refused.0, &mut refused.1, &|v| v == 4, &folded, &|_| false), 0);
        let mut is_folded = flags(&tris);
        assert_eq!(collapse_folds(&mut tris, &mut is_folded, &|v| v == 4, &folded, &|_| true), 1);
        assert_eq!(tris.len(), 2, "{tris:?}");
        assert_eq!(is_folded, vec![false, false]);
        assert!(tris.iter().all(|&t| !folded(t) && !t.contains(&4)), "{tris:?}");
    }
}
