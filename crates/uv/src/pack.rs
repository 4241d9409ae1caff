//! Packing: every chart scaled to one texel density (UV area ∝ 3D area), rotated to its
//! minimum-area oriented bounding box (rotating calipers on the convex hull), laid
//! landscape, sorted in four orders and packed into the unit square by a bottom-left
//! skyline and (up to [`MAXRECTS_MAX_CHARTS`] charts) by MaxRects (best short side fit,
//! which reuses the holes a skyline leaves under tall charts); both orientations are tried
//! per chart. For the first packer and order the global scale is the largest that fits, found
//! by bisection; every later one is searched only when it packs just above the best so far,
//! and the largest scale wins. Padding: every chart rectangle is inflated by the gap, so two charts are at
//! least `gap` apart and at least `gap / 2` from the square's border. Where the boxes leave
//! much of the square empty, [`pack_outlines`] also packs the charts' outlines on a grid
//! (`raster_pack`), kept when that packs them larger.

use crate::error::UvError;
use crate::geom::{orient2, V2};
use crate::raster_pack;

/// Most bisection steps on the global scale (relative precision 2⁻³⁰).
const BISECTION_STEPS: usize = 30;
/// The bisection stops once the feasible scale is known to this relative precision: the area
/// it leaves unused is at most twice that (a ten-thousandth of the square at 5·10⁻⁵), and
/// every step is a whole packing (most of the UV time of a file of a thousand small charts).
const SCALE_PRECISION: f64 = 5e-5;
/// The gap is inflated by this relative amount, plus [`GAP_SAFETY_ABS`], so that rounding
/// (f64 placement, then every corner rounded to f32 and the apex of a one-triangle chart
/// pushed by a few f32 ulps, see `finish`) never brings two charts closer than the
/// requested gap, nor a chart closer than half of it to the square's border. 10⁻⁴ was short
/// once charts were cut into pieces: one atlas of `occt_trj4_pm2` (328 charts) measured a
/// 3.998-texel gutter for 4 (a shortfall of 4·10⁻⁴ of the gap whose source is not pinned
/// down); 10⁻³ costs a thousandth of the gutter.
const GAP_SAFETY: f64 = 1e-3;
/// Absolute part of the gap inflation: 16 f32 ulps at 1.
const GAP_SAFETY_ABS: f64 = 1.0 / (1u64 << 20) as f64;

/// One chart to pack: per-corner (u,v) in any frame, their convex hull, and the 3D and (u,v)
/// areas.
pub(crate) struct PackItem<'a> {
    pub uv: &'a [[V2; 3]],
    pub hull: &'a [V2],
    pub area_3d: f64,
    pub area_uv: f64,
}

/// Where each chart went: `uv' = scale · R(cos, sin) · uv + offset`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Placement {
    pub scale: f64,
    pub cos: f64,
    pub sin: f64,
    pub offset: V2,
}

impl Placement {
    pub(crate) fn apply(&self, p: V2) -> V2 {
        [
            self.scale * (self.cos * p[0] - self.sin * p[1]) + self.offset[0],
            self.scale * (self.sin * p[0] + self.cos * p[1]) + self.offset[1],
        ]
    }
}

/// Convex hull (counter-clockwise, no collinear points), Andrew's monotone chain, of the
/// points that [`outside_octagon`] keeps.
pub(crate) fn convex_hull(points: &[V2]) -> Vec<V2> {
    monotone_chain(outside_octagon(points))
}

/// The convex hull of `p` (counter-clockwise, no collinear points) by Andrew's monotone chain.
fn monotone_chain(mut p: Vec<V2>) -> Vec<V2> {
    // Points that compare equal are equal bit for bit, so an unstable sort gives the same order.
    p.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut h: Vec<V2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &V2>> = if pass == 0 { Box::new(p.iter()) } else { Box::new(p.iter().rev()) };
        for &q in iter {
            while h.len() >= start + 2 && orient2(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

/// The points not strictly inside the polygon of the extreme points in eight directions (the
/// Akl–Toussaint heuristic): a chart's hull is a few of its many corners, and only these are
/// sorted. The test is exact, so no hull vertex is dropped.
fn outside_octagon(points: &[V2]) -> Vec<V2> {
    // Support functions, counter-clockwise from −y: −y, x − y, x, x + y, y, y − x, −x, −x − y.
    let support: [fn(V2) -> f64; 8] =
        [|p| -p[1], |p| p[0] - p[1], |p| p[0], |p| p[0] + p[1], |p| p[1], |p| p[1] - p[0], |p| -p[0], |p| -p[0] - p[1]];
    let Some(&first) = points.first() else { return Vec::new() };
    let mut extreme = [first; 8];
    for &q in points {
        for (e, f) in extreme.iter_mut().zip(&support) {
            if f(q) > f(*e) {
                *e = q;
            }
        }
    }
    let mut corners: Vec<V2> = Vec::with_capacity(8);
    for e in extreme {
        if corners.last() != Some(&e) && corners.first() != Some(&e) {
            corners.push(e);
        }
    }
    if corners.len() < 3 {
        return points.to_vec();
    }
    let sides: Vec<(V2, V2)> = (0..corners.len()).map(|i| (corners[i], corners[(i + 1) % corners.len()])).collect();
    points.iter().copied().filter(|&q| !sides.iter().all(|&(a, b)| orient2(a, b, q) > 0.0)).collect()
}

/// Rotation (cos, sin) that makes the minimum-area bounding box of `points` axis-aligned.
pub(crate) fn obb_rotation(points: &[V2]) -> (f64, f64, f64) {
    let hull = convex_hull(points);
    let n = hull.len();
    let mut best = (f64::INFINITY, 1.0, 0.0);
    if n < 3 {
        return (0.0, 1.0, 0.0);
    }
    for i in 0..n {
        let (a, b) = (hull[i], hull[(i + 1) % n]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l = dx.hypot(dy);
        if l <= 0.0 {
            continue;
        }
        // Rotate by −angle of the edge: the edge becomes horizontal.
        let (c, s) = (dx / l, -dy / l);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for q in &hull {
            let r = [c * q[0] - s * q[1], s * q[0] + c * q[1]];
            for d in 0..2 {
                lo[d] = lo[d].min(r[d]);
                hi[d] = hi[d].max(r[d]);
            }
        }
        let area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
        if area < best.0 {
            best = (area, c, s);
        }
    }
    best
}

/// The minimum-area box of `points`: the rotation (cos, sin) into it, and the box's low corner
/// and extents in the rotated frame (all zero for no points).
pub(crate) fn obb(points: &[V2]) -> (f64, f64, V2, V2) {
    let (_, c, sn) = obb_rotation(points);
    if points.is_empty() {
        return (c, sn, [0.0; 2], [0.0; 2]);
    }
    let (lo, hi) = rotated_bounds(points, c, sn);
    (c, sn, lo, [hi[0] - lo[0], hi[1] - lo[1]])
}

/// Low and high corners of the axis-aligned box of `points` rotated by (cos, sin)
/// (infinite for no points).
pub(crate) fn rotated_bounds<'a>(points: impl IntoIterator<Item = &'a V2>, c: f64, sn: f64) -> (V2, V2) {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for q in points {
        let r = [c * q[0] - sn * q[1], sn * q[0] + c * q[1]];
        for d in 0..2 {
            lo[d] = lo[d].min(r[d]);
            hi[d] = hi[d].max(r[d]);
        }
    }
    (lo, hi)
}

#[derive(Clone, Copy)]
struct Seg {
    x: f64,
    y: f64,
    w: f64,
}

/// Skyline bottom-left packing of rectangles (already inflated) into width 1. Returns the
/// lower-left corner and whether the rectangle was turned by 90°, or `None` if the stack
/// exceeds height 1.
fn skyline(rects: &[(f64, f64)], order: &[usize]) -> Option<Spots> {
    let mut sky = vec![Seg { x: 0.0, y: 0.0, w: 1.0 }];
    let mut out = vec![(0.0, 0.0, false); rects.len()];
    let mut next: Vec<Seg> = Vec::new();
    for &i in order {
        let mut best: Option<(f64, f64, usize, bool)> = None; // top, x, seg index, turned
        for turned in [false, true] {
            let (w, h) = if turned { (rects[i].1, rects[i].0) } else { rects[i] };
            for s in 0..sky.len() {
                let x = sky[s].x;
                if x + w > 1.0 {
                    break;
                }
                let mut y: f64 = 0.0;
                let mut j = s;
                while j < sky.len() && sky[j].x < x + w {
                    y = y.max(sky[j].y);
                    j += 1;
                }
                let top = y + h;
                if top <= 1.0 && best.is_none_or(|b| top < b.0 || (top == b.0 && x < b.1)) {
                    best = Some((top, x, s, turned));
                }
            }
        }
        let (top, x, _, turned) = best?;
        let (w, h) = if turned { (rects[i].1, rects[i].0) } else { rects[i] };
        out[i] = (x, top - h, turned);
        // Insert the new segment [x, x + w) at height `top`, in one pass in x order: the pieces
        // that start left of x (whole, or cut to end at x), the new segment, the pieces from
        // x + w on (a piece has width > 0, so none starts at x; the skyline is sorted, and its
        // segments do not overlap by a rectangle's width, so every left piece comes before
        // every right one). That is the order sorting by x gave, where the new segment was
        // pushed last and the list sorted and copied for each rectangle; neighbours at one
        // height are joined as they come, as they were after the sort.
        let x1 = x + w;
        next.clear();
        let put = |next: &mut Vec<Seg>, sg: Seg| match next.last_mut() {
            Some(l) if l.y == sg.y => l.w = sg.x + sg.w - l.x,
            _ => next.push(sg),
        };
        let new = Seg { x, y: top, w };
        let mut placed = false;
        for sg in &sky {
            let (a, b) = (sg.x, sg.x + sg.w);
            if b <= x {
                put(&mut next, *sg);
                continue;
            }
            if a < x {
                put(&mut next, Seg { x: a, y: sg.y, w: x - a });
            }
            let right = if a >= x1 { Some(*sg) } else { (b > x1).then_some(Seg { x: x1, y: sg.y, w: b - x1 }) };
            if let Some(r) = right {
                if !placed {
                    put(&mut next, new);
                    placed = true;
                }
                put(&mut next, r);
            }
        }
        if !placed {
            put(&mut next, new);
        }
        std::mem::swap(&mut sky, &mut next);
    }
    Some(out)
}

/// Largest chart count for which the outlines are packed on a grid too (`raster_pack`) ...
/// (`pythonocc_cylinder_block`'s 954 charts, rings and flanges: 0.46 → 0.54 of the square).
const RASTER_MAX_CHARTS: usize = 2000;
/// ... when the boxes used less than this fraction of the square. Over the corpus at 0.6:
/// median utilisation 0.673 → 0.686 (at 0.7: 0.692, for about twice the packing time).
const RASTER_BELOW: f64 = 0.6;

/// Largest chart count for which [`maxrects`] is tried (its cost grows about
/// quadratically with the number of free rectangles).
const MAXRECTS_MAX_CHARTS: usize = 400;

/// An axis-aligned free rectangle of the MaxRects packer: lower-left corner, extent, and upper
/// right corner (`x + w`, `y + h`, summed once).
#[derive(Clone, Copy)]
#[cfg_attr(test, derive(Debug, PartialEq))]
struct Free {
    x: f64,
    y: f64,
    w: f64,
    h: f64,
    x1: f64,
    y1: f64,
}

impl Free {
    fn new(x: f64, y: f64, w: f64, h: f64) -> Free {
        Free { x, y, w, h, x1: x + w, y1: y + h }
    }

    /// True when `other` lies within `self`.
    fn contains(&self, other: &Free) -> bool {
        (self.x <= other.x) & (self.y <= other.y) & (self.x1 >= other.x1) & (self.y1 >= other.y1)
    }
}

/// The corners of a list of free rectangles, coordinate by coordinate, for
/// [`Corners::nested_with`]'s pass over all of them.
#[derive(Default)]
struct Corners {
    x: Vec<f64>,
    y: Vec<f64>,
    x1: Vec<f64>,
    y1: Vec<f64>,
}

impl Corners {
    fn set(&mut self, free: &[Free]) {
        self.x.clear();
        self.y.clear();
        self.x1.clear();
        self.y1.clear();
        self.x.extend(free.iter().map(|f| f.x));
        self.y.extend(free.iter().map(|f| f.y));
        self.x1.extend(free.iter().map(|f| f.x1));
        self.y1.extend(free.iter().map(|f| f.y1));
    }

    /// Bit `b % 64` of word `b / 64` set when rectangle `b` contains `f` or lies within it
    /// ([`Free::contains`] either way): a pass without branches over the coordinates, 64
    /// rectangles to a word, so that the few nested ones are found by their bits.
    fn nested_with(&self, f: &Free, out: &mut Vec<u64>) {
        out.clear();
        let nested = |b: usize| {
            let (x, y, x1, y1) = (self.x[b], self.y[b], self.x1[b], self.y1[b]);
            let within = (f.x <= x) & (f.y <= y) & (f.x1 >= x1) & (f.y1 >= y1);
            let around = (x <= f.x) & (y <= f.y) & (x1 >= f.x1) & (y1 >= f.y1);
            within | around
        };
        let n = self.x.len();
        for start in (0..n).step_by(64) {
            let mut word = 0u64;
            for b in start..n.min(start + 64) {
                word |= u64::from(nested(b)) << (b - start);
            }
            out.push(word);
        }
    }
}

/// MaxRects packing (best short side fit, both orientations, ties to the lower then the
/// left position) of rectangles (already inflated) into the unit square; same result
/// convention as [`skyline`]. Unlike the skyline it keeps the holes left under placed
/// rectangles available for later, smaller ones.
fn maxrects(rects: &[(f64, f64)], order: &[usize]) -> Option<Spots> {
    let mut free = vec![Free::new(0.0, 0.0, 1.0, 1.0)];
    let (mut corners, mut nested) = (Corners::default(), Vec::new());
    let mut out = vec![(0.0, 0.0, false); rects.len()];
    for &i in order {
        let (x, y, turned) = best_fit(&free, rects[i])?;
        out[i] = (x, y, turned);
        let (next, first_new) = split(&free, (x, y, turned), rects[i]);
        free = prune(next, first_new, &mut corners, &mut nested);
    }
    Some(out)
}

/// The best short side fit of a `rect` among the `free` rectangles, either way round: its lower
/// left corner and whether it is turned, ties to the lower then the left position.
fn best_fit(free: &[Free], rect: (f64, f64)) -> Option<(f64, f64, bool)> {
    // (short side leftover, long side leftover, y, x, turned)
    let mut best: Option<(f64, f64, f64, f64, bool)> = None;
    for f in free {
        for turned in [false, true] {
            let (w, h) = if turned { (rect.1, rect.0) } else { rect };
            if w > f.w || h > f.h {
                continue;
            }
            let (dw, dh) = (f.w - w, f.h - h);
            let key = (dw.min(dh), dw.max(dh), f.y, f.x, turned);
            let better = best.is_none_or(|b| {
                key.0
                    .total_cmp(&b.0)
                    .then(key.1.total_cmp(&b.1))
                    .then(key.2.total_cmp(&b.2))
                    .then(key.3.total_cmp(&b.3))
                    .then(key.4.cmp(&b.4))
                    .is_lt()
            });
            if better {
                best = Some(key);
            }
        }
    }
    best.map(|(_, _, y, x, turned)| (x, y, turned))
}

/// The free rectangles once `rect` is placed at `(x, y)` (turned or not): those it does not
/// meet, then the up to four maximal parts of each one it meets; and where the parts start.
fn split(free: &[Free], (x, y, turned): (f64, f64, bool), rect: (f64, f64)) -> (Vec<Free>, usize) {
    let (w, h) = if turned { (rect.1, rect.0) } else { rect };
    let (x1, y1) = (x + w, y + h);
    let hit = |f: &Free| !(x >= f.x1 || x1 <= f.x || y >= f.y1 || y1 <= f.y);
    let mut next: Vec<Free> = free.iter().filter(|f| !hit(f)).copied().collect();
    let first_new = next.len();
    for f in free.iter().filter(|f| hit(f)) {
        let (fx1, fy1) = (f.x1, f.y1);
        if x > f.x {
            next.push(Free::new(f.x, f.y, x - f.x, f.h));
        }
        if x1 < fx1 {
            next.push(Free::new(x1, f.y, fx1 - x1, f.h));
        }
        if y > f.y {
            next.push(Free::new(f.x, f.y, f.w, y - f.y));
        }
        if y1 < fy1 {
            next.push(Free::new(f.x, y1, f.w, fy1 - y1));
        }
    }
    (next, first_new)
}

/// `next` without the free rectangles contained in another (the first of two equal ones
/// stays). Those before `first_new` (the untouched ones) were already maximal among
/// themselves, so only pairs with a later (new) part need a test. A part let go is tested no
/// further. `corners` and `nested` are scratch space.
fn prune(next: Vec<Free>, first_new: usize, corners: &mut Corners, nested: &mut Vec<u64>) -> Vec<Free> {
    let mut keep = vec![true; next.len()];
    corners.set(&next);
    for a in first_new..next.len() {
        if !keep[a] {
            continue;
        }
        let fa = next[a];
        corners.nested_with(&fa, nested);
        'pairs: for (wi, &word) in nested.iter().enumerate() {
            let mut bits = word;
            while bits != 0 {
                let b = 64 * wi + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if a == b || !keep[b] {
                    continue;
                }
                match (fa.contains(&next[b]), next[b].contains(&fa)) {
                    (true, true) => keep[a.max(b)] = false,
                    (true, false) => keep[b] = false,
                    _ => keep[a] = false,
                }
                if !keep[a] {
                    break 'pairs;
                }
            }
        }
    }
    next.into_iter().zip(keep).filter_map(|(f, k)| k.then_some(f)).collect()
}

/// Per chart: density scale, rotation (cos, sin), lower corner and extent of the rotated box.
type Frame = (f64, f64, f64, [f64; 2], [f64; 2]);
/// Lower-left corner and quarter-turn flag of each packed rectangle.
type Spots = Vec<(f64, f64, bool)>;
/// A rectangle packer: inflated rectangles and insertion order → spots, `None` if full.
type Packer = fn(&[(f64, f64)], &[usize]) -> Option<Spots>;

/// Largest global scale (by bisection) at which `packer` packs `order`, with the placements;
/// `None` when even scale 0 does not fit, or, given a `floor` (the best scale of an earlier
/// order), when the order does not fit just above it: it is taken not to win, on one packing
/// (a heuristic: the packers are not monotone in scale, so such an order might have fitted
/// higher up). Without the floor, every order and packer was searched in full, 8 searches of
/// about 15 packings each, and MaxRects was an eighth of the UV stage's time.
fn best_scale(
    frames: &[Frame],
    order: &[usize],
    total: f64,
    gap: f64,
    packer: Packer,
    floor: Option<f64>,
) -> Option<(f64, Spots)> {
    let try_scale = |scale: f64| {
        // Landscape: the short side is the height.
        let rects: Vec<(f64, f64)> = frames
            .iter()
            .map(|f| {
                let (w, h) = (f.4[0].max(f.4[1]), f.4[0].min(f.4[1]));
                (scale * w + gap, scale * h + gap)
            })
            .collect();
        packer(&rects, order)
    };
    let mut hi = if total > 0.0 { 1.0 / total.sqrt() } else { 1.0 };
    let mut lo = floor.map_or(0.0, |f| f * (1.0 + SCALE_PRECISION));
    let mut best = try_scale(lo)?;
    if hi > lo {
        if let Some(p) = try_scale(hi) {
            lo = hi;
            best = p;
            hi *= 2.0;
        }
    } else {
        hi = 2.0 * lo;
    }
    for _ in 0..BISECTION_STEPS {
        if hi - lo <= SCALE_PRECISION * lo {
            break;
        }
        let mid = 0.5 * (lo + hi);
        match try_scale(mid) {
            Some(p) => {
                lo = mid;
                best = p;
            }
            None => hi = mid,
        }
    }
    Some((lo, best))
}

/// The gap with the safety margin for rounding.
fn inflated(gap: f64) -> f64 {
    gap * (1.0 + GAP_SAFETY) + GAP_SAFETY_ABS
}

/// The scale that brings a chart's (u,v) area to its 3D area (1 for a degenerate chart).
pub(crate) fn density(area_3d: f64, area_uv: f64) -> f64 {
    if area_3d > 0.0 && area_uv > 0.0 {
        (area_3d / area_uv).sqrt()
    } else {
        1.0
    }
}

/// Packs the charts by outline (`raster_pack`) where their boxes, as `boxes` placed them,
/// used less than [`RASTER_BELOW`] of the square; `None` where that is not tried or packs
/// them no larger. `gap` as for [`pack`].
pub(crate) fn pack_outlines(items: &[PackItem], gap: f64, boxes: &[Placement]) -> Option<Vec<Placement>> {
    if !(2..=RASTER_MAX_CHARTS).contains(&items.len()) || boxes.len() != items.len() {
        return None;
    }
    let densities: Vec<f64> = items.iter().map(|it| density(it.area_3d, it.area_uv)).collect();
    let area: f64 = items.iter().zip(&densities).map(|(it, s)| s * s * it.area_uv.abs()).sum();
    let scale = boxes[0].scale / densities[0];
    if !(area > 0.0 && scale > 0.0) || scale * scale * area >= RASTER_BELOW {
        return None;
    }
    // Each chart starts in the rotation its box was packed in (its minimum-area box's, or
    // a quarter or half turn of it).
    let outlines: Vec<raster_pack::Outline> = items
        .iter()
        .zip(&densities)
        .zip(boxes)
        .map(|((it, &s), b)| raster_pack::Outline::new(it.uv, s, (b.cos, b.sin)))
        .collect();
    raster_pack::pack(&outlines, inflated(gap), scale, 1.0 / area.sqrt()).map(|p| p.1)
}

/// Packs the charts; `gap` is in UV units of the unit square.
pub(crate) fn pack(items: &[PackItem], gap: f64) -> Result<Vec<Placement>, UvError> {
    let gap = inflated(gap);
    // Per chart: density scale, rotation, and extents of the rotated, scaled chart.
    let mut frames: Vec<Frame> = Vec::with_capacity(items.len());
    for it in items {
        let s = density(it.area_3d, it.area_uv);
        let pts: Vec<V2> = it.hull.iter().map(|p| [s * p[0], s * p[1]]).collect();
        let (c, sn, lo, extents) = obb(&pts);
        frames.push((s, c, sn, lo, extents));
    }
    let total: f64 = frames.iter().map(|f| f.4[0] * f.4[1]).sum();
    let key = |i: usize| {
        let e = frames[i].4;
        (e[0].min(e[1]), e[0].max(e[1]))
    };
    // Several orders (short side, long side, area, perimeter; all descending, ties by
    // index); the one that allows the largest scale wins (the first on ties).
    let metric: [&dyn Fn(usize) -> f64; 4] =
        [&|i| key(i).0, &|i| key(i).1, &|i| key(i).0 * key(i).1, &|i| key(i).0 + key(i).1];
    let mut winner: Option<(f64, Spots)> = None;
    let mut packers: Vec<Packer> = vec![skyline];
    if items.len() <= MAXRECTS_MAX_CHARTS {
        packers.push(maxrects);
    }
    for packer in packers {
        for m in metric {
            let mut order: Vec<usize> = (0..items.len()).collect();
            order.sort_by(|&a, &b| m(b).total_cmp(&m(a)).then(key(b).1.total_cmp(&key(a).1)).then(a.cmp(&b)));
            let floor = winner.as_ref().map(|w| w.0);
            match best_scale(&frames, &order, total, gap, packer, floor) {
                Some(found) if floor.is_none_or(|f| found.0 > f) => winner = Some(found),
                None if floor.is_none() => {
                    return Err(UvError::AtlasFull { num_charts: items.len(), resolution: 0, padding: 0.0 })
                }
                _ => {}
            }
        }
    }
    let Some((lo, best)) = winner else { return Ok(Vec::new()) };
    let scale = lo;
    Ok(frames
        .iter()
        .zip(&best)
        .map(|(f, &(x, y, turned))| {
            let (s, c, sn, lo, e) = *f;
            let landscape_turn = e[1] > e[0];
            // Chart frame → rotated (c, sn) → maybe a quarter turn to landscape → maybe the
            // packer's quarter turn. Two quarter turns are a half turn.
            let quarter = landscape_turn as u8 + turned as u8;
            let (qc, qs) = match quarter % 4 {
                0 => (1.0, 0.0),
                1 => (0.0, 1.0),
                _ => (-1.0, 0.0),
            };
            let (cc, ss) = (qc * c - qs * sn, qs * c + qc * sn);
            // Bounding box of the chart after the full rotation, from the rotated box.
            let corners = [[lo[0], lo[1]], [lo[0] + e[0], lo[1]], [lo[0], lo[1] + e[1]], [lo[0] + e[0], lo[1] + e[1]]];
            let (mn, _) = rotated_bounds(&corners, qc, qs);
            let k = scale * s;
            Placement {
                scale: k,
                cos: cc,
                sin: ss,
                offset: [x + 0.5 * gap - scale * mn[0], y + 0.5 * gap - scale * mn[1]],
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dropping the points inside the eight extremes' polygon leaves the hull as it was: on a
    /// grid (ties in every direction and collinear sides), a disc with its centre, a thin
    /// sliver and a few points.
    #[test]
    fn the_octagon_drops_no_hull_vertex() {
        let grid: Vec<V2> = (0..100).map(|i| [f64::from(i % 10), f64::from(i / 10)]).collect();
        let disc: Vec<V2> = (0..200)
            .map(|i| {
                let (r, a) = (f64::from(i % 7) / 6.0, f64::from(i) * 2.399);
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        let sliver: Vec<V2> = (0..50).map(|i| [f64::from(i), 1e-9 * f64::from(i * i % 13)]).collect();
        let few = vec![[0.0, 0.0], [1.0, 0.0], [0.5, 0.2]];
        assert_eq!(outside_octagon(&grid).len(), 36, "only the grid's border is kept");
        for points in [grid, disc, sliver, few] {
            assert_eq!(convex_hull(&points), monotone_chain(points.clone()));
        }
    }

    /// A rectangle of `w` × `h` as a two-triangle chart.
    fn rect(w: f64, h: f64) -> Vec<[V2; 3]> {
        vec![[[0.0, 0.0], [w, 0.0], [w, h]], [[0.0, 0.0], [w, h], [0.0, h]]]
    }

    /// The convex hull of each chart's corners.
    fn hulls(charts: &[Vec<[V2; 3]>]) -> Vec<Vec<V2>> {
        charts.iter().map(|c| convex_hull(&c.iter().flatten().copied().collect::<Vec<_>>())).collect()
    }

    /// Pack items for charts whose (u,v) is already to scale (3D area = (u,v) area).
    fn rect_items<'a>(charts: &'a [Vec<[V2; 3]>], hulls: &'a [Vec<V2>]) -> Vec<PackItem<'a>> {
        charts
            .iter()
            .zip(hulls)
            .map(|(c, h)| {
                let a: f64 = c.iter().map(|q| crate::geom::signed_area2(q[0], q[1], q[2])).sum();
                PackItem { uv: c, hull: h, area_3d: a, area_uv: a }
            })
            .collect()
    }

    /// Packed boxes never overlap, keep the gap and stay inside the square.
    #[test]
    fn packed_boxes_are_disjoint() -> Result<(), UvError> {
        let mut charts = Vec::new();
        for i in 0..40 {
            let (w, h) = (0.2 + 0.05 * (i % 7) as f64, 0.1 + 0.03 * (i % 5) as f64);
            charts.push(rect(w, h));
        }
        let hulls = hulls(&charts);
        let items = rect_items(&charts, &hulls);
        let gap = 4.0 / 1024.0;
        let placed = pack(&items, gap)?;
        let boxes: Vec<([f64; 2], [f64; 2])> = charts
            .iter()
            .zip(&placed)
            .map(|(c, p)| {
                let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
                for q in c.iter().flatten() {
                    let r = p.apply(*q);
                    for d in 0..2 {
                        lo[d] = lo[d].min(r[d]);
                        hi[d] = hi[d].max(r[d]);
                    }
                }
                (lo, hi)
            })
            .collect();
        let mut used = 0.0;
        for (i, a) in boxes.iter().enumerate() {
            assert!(
                a.0[0] >= 0.5 * gap && a.0[1] >= 0.5 * gap && a.1[0] <= 1.0 - 0.5 * gap && a.1[1] <= 1.0 - 0.5 * gap
            );
            used += (a.1[0] - a.0[0]) * (a.1[1] - a.0[1]);
            for b in &boxes[i + 1..] {
                let sep = (b.0[0] - a.1[0]).max(a.0[0] - b.1[0]).max(b.0[1] - a.1[1]).max(a.0[1] - b.1[1]);
                assert!(sep >= gap, "boxes {i} too close: {sep}");
            }
        }
        assert!(used > 0.7, "utilisation {used}");
        Ok(())
    }

    /// Mixed tall and flat rectangles leave holes under the skyline that MaxRects fills:
    /// the packed boxes cover more of the square than the skyline alone achieves (0.865; 0.909 with MaxRects).
    #[test]
    fn mixed_rectangles_pack_densely() -> Result<(), UvError> {
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut charts = Vec::new();
        for _ in 0..60 {
            let (w, h) = (0.05 + rnd(), 0.05 + 0.3 * rnd());
            charts.push(rect(w, h));
        }
        let hulls = hulls(&charts);
        let items = rect_items(&charts, &hulls);
        let placed = pack(&items, 2.0 / 1024.0)?;
        let used: f64 = items.iter().zip(&placed).map(|(it, p)| it.area_uv * p.scale * p.scale).sum();
        assert!(used > 0.89, "utilisation {used}");
        Ok(())
    }

    /// MaxRects with its free rectangles pruned pair by pair, as before `Corners`: the same
    /// free rectangles after every placement and the same spots, on 300 random sets of up to
    /// 120 rectangles (tall, flat, tiny, some too large to fit, some of equal sizes so that free
    /// rectangles coincide), in both orders.
    #[test]
    fn the_prune_by_bits_keeps_the_spots_of_the_pairwise_one() -> Result<(), UvError> {
        let pruned = std::cell::Cell::new(0usize);
        let pairwise = |rects: &[(f64, f64)], order: &[usize]| -> Option<Spots> {
            let mut free = vec![Free::new(0.0, 0.0, 1.0, 1.0)];
            let mut out = vec![(0.0, 0.0, false); rects.len()];
            for &i in order {
                let spot = best_fit(&free, rects[i])?;
                out[i] = spot;
                let (next, first_new) = split(&free, spot, rects[i]);
                let (mut corners, mut nested) = (Corners::default(), Vec::new());
                let by_bits = prune(next.clone(), first_new, &mut corners, &mut nested);
                let contains =
                    |a: &Free, b: &Free| a.x <= b.x && a.y <= b.y && a.x + a.w >= b.x + b.w && a.y + a.h >= b.y + b.h;
                let mut keep = vec![true; next.len()];
                for a in first_new..next.len() {
                    for b in 0..next.len() {
                        if a == b || !keep[b] || !keep[a] {
                            continue;
                        }
                        match (contains(&next[a], &next[b]), contains(&next[b], &next[a])) {
                            (true, true) => keep[a.max(b)] = false,
                            (true, false) => keep[b] = false,
                            (false, true) => keep[a] = false,
                            (false, false) => {}
                        }
                    }
                }
                free = next.into_iter().zip(keep).filter_map(|(f, k)| k.then_some(f)).collect();
                assert_eq!(by_bits, free, "the free rectangles after placing {i}");
                pruned.set(pruned.get() + 1);
            }
            Some(out)
        };
        let mut seed = 99u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut compared, mut full) = (0, 0);
        for set in 0..300 {
            let n = 1 + (rnd() * 120.0) as usize;
            let scale = [0.02, 0.08, 0.3][set % 3];
            let sizes: Vec<(f64, f64)> = (0..4).map(|_| (scale * rnd(), scale * rnd())).collect();
            let rects: Vec<(f64, f64)> = (0..n)
                .map(|k| match k % 5 {
                    0 => sizes[k % 4],
                    1 => (scale * 3.0 * rnd(), scale * 0.2 * rnd()),
                    2 => (scale * 0.2 * rnd(), scale * 3.0 * rnd()),
                    _ => (scale * rnd(), scale * rnd()),
                })
                .collect();
            let forward: Vec<usize> = (0..n).collect();
            let backward: Vec<usize> = (0..n).rev().collect();
            for order in [forward, backward] {
                let (got, want) = (maxrects(&rects, &order), pairwise(&rects, &order));
                assert_eq!(got, want, "set {set}");
                compared += 1;
                full += usize::from(want.is_none());
            }
        }
        assert!(full > 20 && full < compared - 20, "{full} of {compared} sets full: both outcomes are tested");
        assert!(pruned.get() > 10_000, "{} prunes compared", pruned.get());
        Ok(())
    }
}
