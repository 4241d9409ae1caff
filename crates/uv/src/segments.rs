//! Segment intersection and distance queries over a uniform grid.

use rustc_hash::FxHashMap;

use crate::buckets::Buckets;
use crate::geom::{orient2, V2};

/// Grid cells per segment on average is kept near one by sizing cells to the mean
/// segment length; this caps how many cells one segment may span.
const MAX_CELLS_PER_SEGMENT: f64 = 64.0;

/// The low and high corners of the box of `segs`.
pub(crate) fn bbox(segs: &[[V2; 2]]) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for s in segs {
        for p in s {
            for d in 0..2 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
    }
    (lo, hi)
}

/// Buckets segment indices into square cells of side `cell` (segments inflated by `pad`): each
/// cell's segments in index order, the cells in the order of their first segment. The cells
/// are numbered as first met and their lists laid out by a counting sort: a vector per
/// cell cost an allocation per cell (on `assembly_parts` the report's gap measure went 149 →
/// 128 M instructions and the flattenings' crossing test 113 → 67 M).
pub(crate) fn grid(segs: &[[V2; 2]], cell: f64, pad: f64) -> Buckets<u32> {
    let mut ids: FxHashMap<(i64, i64), u32> = FxHashMap::default();
    let mut pairs: Vec<(usize, u32)> = Vec::with_capacity(2 * segs.len());
    for (i, s) in segs.iter().enumerate() {
        let (lo, hi) = bbox(std::slice::from_ref(s));
        let x0 = ((lo[0] - pad) / cell).floor() as i64;
        let x1 = ((hi[0] + pad) / cell).floor() as i64;
        let y0 = ((lo[1] - pad) / cell).floor() as i64;
        let y1 = ((hi[1] + pad) / cell).floor() as i64;
        for x in x0..=x1 {
            for y in y0..=y1 {
                let n = ids.len() as u32;
                let id = *ids.entry((x, y)).or_insert(n);
                pairs.push((id as usize, i as u32));
            }
        }
    }
    Buckets::new(ids.len(), pairs.iter().map(|p| p.0), pairs.iter().copied())
}

/// Cell size for a set of segments: about the mean length, but never so small that one
/// segment spans more than [`MAX_CELLS_PER_SEGMENT`] cells per axis.
pub(crate) fn cell_size(segs: &[[V2; 2]]) -> f64 {
    let (lo, hi) = bbox(segs);
    let ext = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let mut mean = 0.0;
    let mut longest: f64 = 0.0;
    for s in segs {
        let l = (s[1][0] - s[0][0]).hypot(s[1][1] - s[0][1]);
        mean += l;
        longest = longest.max(l);
    }
    mean /= segs.len().max(1) as f64;
    let c = mean.max(longest / MAX_CELLS_PER_SEGMENT).max(ext * 1e-9);
    if c > 0.0 && c.is_finite() {
        c
    } else {
        1.0
    }
}

/// True when two segments cross at a point interior to both (touching at shared end
/// points or collinear contact does not count), by exact orientation predicates.
pub(crate) fn cross(a: [V2; 2], b: [V2; 2]) -> bool {
    let o1 = orient2(a[0], a[1], b[0]);
    let o2 = orient2(a[0], a[1], b[1]);
    let o3 = orient2(b[0], b[1], a[0]);
    let o4 = orient2(b[0], b[1], a[1]);
    o1 * o2 < 0.0 && o3 * o4 < 0.0
}

/// Whether any two segments cross properly.
pub(crate) fn any_proper_intersection(segs: &[[V2; 2]]) -> bool {
    if segs.len() < 2 {
        return false;
    }
    let cell = cell_size(segs);
    let g = grid(segs, cell, 0.0);
    for list in g.iter() {
        for (i, &a) in list.iter().enumerate() {
            for &b in &list[i + 1..] {
                if cross(segs[a as usize], segs[b as usize]) {
                    return true;
                }
            }
        }
    }
    false
}

/// Distance between two segments (0 when they intersect).
pub(crate) fn segment_distance(a: [V2; 2], b: [V2; 2]) -> f64 {
    if cross(a, b) {
        return 0.0;
    }
    point_segment(a[0], b).min(point_segment(a[1], b)).min(point_segment(b[0], a)).min(point_segment(b[1], a))
}

fn point_segment(p: V2, s: [V2; 2]) -> f64 {
    let d = [s[1][0] - s[0][0], s[1][1] - s[0][1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = if l2 > 0.0 { (((p[0] - s[0][0]) * d[0] + (p[1] - s[0][1]) * d[1]) / l2).clamp(0.0, 1.0) } else { 0.0 };
    (p[0] - s[0][0] - t * d[0]).hypot(p[1] - s[0][1] - t * d[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// The grid holds, per cell, the segments whose padded box meets it, each once and in index
    /// order: the lists a map of a vector per cell gives, cell for cell.
    #[test]
    fn the_grid_lists_each_cells_segments_in_order() {
        let segs: Vec<[V2; 2]> = (0..200)
            .map(|i| {
                let t = f64::from(i);
                let a = [(t * 0.37).sin() * 3.0, (t * 0.11).cos() * 2.0];
                [a, [a[0] + (t * 0.7).cos() * 0.4, a[1] - (t * 0.3).sin() * 0.9]]
            })
            .collect();
        let (cell, pad) = (0.25, 0.05);
        let mut expected: BTreeMap<(i64, i64), Vec<u32>> = BTreeMap::new();
        for (i, s) in segs.iter().enumerate() {
            let (lo, hi) = bbox(std::slice::from_ref(s));
            for x in ((lo[0] - pad) / cell).floor() as i64..=((hi[0] + pad) / cell).floor() as i64 {
                for y in ((lo[1] - pad) / cell).floor() as i64..=((hi[1] + pad) / cell).floor() as i64 {
                    expected.entry((x, y)).or_default().push(i as u32);
                }
            }
        }
        let mut got: Vec<Vec<u32>> = grid(&segs, cell, pad).iter().map(<[u32]>::to_vec).collect();
        let mut want: Vec<Vec<u32>> = expected.into_values().collect();
        got.sort();
        want.sort();
        assert_eq!(got, want);
    }
}
