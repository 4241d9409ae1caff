//! Segment intersection and distance queries over a uniform grid.

use rustc_hash::FxHashMap;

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

/// Buckets segment indices into square cells of side `cell` (segments inflated by `pad`).
pub(crate) fn grid(segs: &[[V2; 2]], cell: f64, pad: f64) -> FxHashMap<(i64, i64), Vec<u32>> {
    let mut g: FxHashMap<(i64, i64), Vec<u32>> = FxHashMap::default();
    for (i, s) in segs.iter().enumerate() {
        let (lo, hi) = bbox(std::slice::from_ref(s));
        let x0 = ((lo[0] - pad) / cell).floor() as i64;
        let x1 = ((hi[0] + pad) / cell).floor() as i64;
        let y0 = ((lo[1] - pad) / cell).floor() as i64;
        let y1 = ((hi[1] + pad) / cell).floor() as i64;
        for x in x0..=x1 {
            for y in y0..=y1 {
                g.entry((x, y)).or_default().push(i as u32);
            }
        }
    }
    g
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
    let mut keys: Vec<&(i64, i64)> = g.keys().collect();
    keys.sort_unstable();
    for k in keys {
        let list = &g[k];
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
