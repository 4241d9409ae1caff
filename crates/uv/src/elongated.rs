//! Cutting long charts into pieces before packing. A thread's helical face flattens to a
//! band a hundred times longer than wide; packed whole, its box sets the atlas scale and the
//! square stays empty (1.6 % used on a countersunk screw). A chart whose minimum-area box is
//! more than [`MAX_ASPECT`] times longer than wide and longer than [`MAX_SHARE`] of the side of
//! a square holding every chart's box (at one texel density) is cut across its length into
//! pieces no longer than [`PIECE_SHARE`] of that side (at most [`MAX_PIECES`]), by the
//! triangles' centroids. Each piece keeps its (u,v), so it stays flip-free and injective; only
//! the packing sees separate charts. A piece whose QC is poor gets its own conformal map, taken
//! where it is much better and valid ([`REFLATTEN_QC`]), with the plain pieces as a second
//! choice for the caller. Long charts that do not
//! set the atlas's scale (a fillet's strip on a large part) stay whole, and the caller keeps
//! the pieces only when they pack tighter.
//!
//! A lone strip k times longer than wide needs about √k pieces to stack into a square: pieces
//! as long as the square's side give that, where half the side (the first choice) gave twice
//! as many charts for the same fill (`occt_bug29715`, a single 10 : 1 strip: 7 charts and 0.48
//! of the square, against 4 charts and 0.61). Cutting from 4 : 1 instead of 10 : 1 raised the
//! median utilisation over the corpus from 0.632 to 0.640 (`sparkfun_standoff` 0.44 → 0.66);
//! from 1.5 : 1 instead of 4 : 1, from 0.656 to 0.673, for 1.050 charts per face instead of
//! 1.043: a sphere cut open at cones flattens to a ragged 2 : 1 shape (0.30 of the square,
//! 0.38 in two pieces), a lone cylinder to a 2.4 : 1 rectangle (0.63 → 0.69); at 2 : 1 the
//! sphere stays whole.
//!
//! A long chart whose triangles run across the cuts (a rod's cylinder, meshed in needles from
//! end to end) cannot be cut between them: where the triangles with a side over half a piece
//! long along the chart hold over a quarter of its area, the cut also gives the points where it
//! crosses those sides (`Cuts::splits`), for the caller to split the triangles at
//! ([`crate::refine`]) and unwrap again.
//!
//! As a second choice (`Cuts::with_halves`), it also cuts in two a chart within the aspect
//! that fills less than [`SPARSE_FILL`] of its box and sets the scale as above: a disc or a
//! ring, whose halves pack side by side where two whole discs leave the square's other corners
//! empty. The caller keeps that only where it packs 2 % tighter, both as boxes and as finally
//! packed (outlines included): over the corpus, `trimesh_base_interface` went from 0.443 of the
//! square to 0.551 at 2 texels, `build123d_m6` 0.648 → 0.672, and no file packed looser.

use crate::candidates::FlatChart;
use crate::chart_quality::{distortion, Quality};
use crate::geom::{signed_area2, V2, V3};
use crate::pack::{density, obb};
use crate::refine::EdgeSplit;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

/// Charts longer than this (box length over width) may be cut.
const MAX_ASPECT: f64 = 1.5;
/// ... when their length exceeds this fraction of the side of the square holding all boxes.
pub(crate) const MAX_SHARE: f64 = 0.5;
/// Most pieces per chart.
const MAX_PIECES: usize = 64;
/// Pieces are no longer than this fraction of that side.
const PIECE_SHARE: f64 = 1.0;
/// A chart within the aspect that fills less of its box than this and sets the atlas's scale
/// as above may be cut in two across its length (a disc fills π/4 of its box in the limit, a
/// 16-gon 0.796, a 12-gon 0.804, an 8-gon 0.828; a ring less; an L or a U too). Two equal discs
/// fill at most 0.54 of the square, on its diagonal; four halves about 0.7 without gutters
/// (`trimesh_base_interface`, two notched discs holding most of its area: 0.443 → 0.551).
const SPARSE_FILL: f64 = 0.85;
/// A piece whose kept (u,v) have a QC over this gets its own least-squares conformal map, and
/// takes it where that is much better (see [`REFLATTEN_GAIN`]). A long chart's map spreads the
/// angle defects of its whole length; a piece alone has more free boundary. `occt_bug29715`'s
/// one B-spline strip (a mesh of needles along its rulings, with angle defects up to 0.036
/// rad) flattens at QC 1.052 whole, and at 1.023 as four pieces mapped one by one, for 0.583
/// of the square instead of 0.641. Minimising the MIPS energy over the whole strip instead
/// (σ₁/σ₂ + σ₂/σ₁, area-weighted: its excess over twice the area fell 4 %) left the QC at
/// 1.052. Running every candidate on a piece instead of the conformal map alone cost 4.7 s
/// over the corpus (415 pieces). From 1.01, 277 more pieces (873 000 triangles over the
/// corpus) were mapped, and none took its map.
const REFLATTEN_QC: f64 = 1.02;
/// ... where that takes its QC's excess over 1 below this fraction of the kept (u,v)'s. The
/// pieces' own flattenings curve where the chart's run straight, and pack looser: with every
/// candidate tried, `occt_pr1sy`'s two strips went from QC 1.0227 to 1.0200, and from 0.604 of
/// the square to 0.551. `occt_bug29715`'s four pieces keep between 0.34 and 0.65 of their
/// excess.
const REFLATTEN_GAIN: f64 = 0.75;

/// A long chart's triangle side that runs along the chart's length for more than this fraction
/// of a piece gets points where the cuts between pieces cross it ([`crate::refine`]) ...
const LONG_SIDE_SHARE: f64 = 0.5;
/// ... where the triangles with such a side hold more than this fraction of the chart's (u,v)
/// area (fewer are left to the cut by centroid, which smoothing mends).
const LONG_AREA_SHARE: f64 = 0.25;
/// A cut that crosses a side closer to its end than this fraction of the side adds no point
/// there (the end is as good), nor one this close to another point.
const END_SHARE: f64 = 1e-3;

/// A chart's minimum-area box: the rotation into it, its low corner and its extents.
fn frame(c: &FlatChart) -> ((f64, f64), [f64; 2], [f64; 2]) {
    let (cos, sin, lo, extents) = obb(&c.hull);
    ((cos, sin), lo, extents)
}

/// A box's length (`frame`'s longer extent) and a point's coordinate along it from the box's
/// low end.
fn lengthwise(((cos, sin), lo, e): ((f64, f64), [f64; 2], [f64; 2])) -> (f64, impl Fn(V2) -> f64 + Copy) {
    let (axis, long) = if e[0] >= e[1] { (0, e[0]) } else { (1, e[1]) };
    (long, move |p: V2| [cos * p[0] - sin * p[1], sin * p[0] + cos * p[1]][axis] - lo[axis])
}

/// Charts after a cut, and for each the index of the chart it comes from.
pub(crate) type Cut = (Vec<FlatChart>, Vec<u32>);

/// A chart's pieces keeping its (u,v), and the same where some take their own maps.
type Pieces = (Vec<FlatChart>, Option<Vec<FlatChart>>);

/// The cuts [`cut_elongated`] offers.
pub(crate) struct Cuts {
    /// The long charts that would set the atlas's scale cut into pieces; `None` when there is
    /// no such chart.
    pub long: Option<Cut>,
    /// `long` with every piece keeping the chart's (u,v), when some piece in `long` has its own
    /// map ([`REFLATTEN_QC`]): a second choice, as own maps may pack looser.
    pub long_plain: Option<Cut>,
    /// The same, with the charts that fill their box sparsely and set the scale cut in halves
    /// too (see [`SPARSE_FILL`]); `None` when there is no such chart (it would be `long`).
    pub with_halves: Option<Cut>,
    /// Points on the edges of long charts whose triangles run across the cuts between their
    /// pieces ([`LONG_SIDE_SHARE`]), where the cuts cross them; by edge, sorted.
    pub splits: Vec<EdgeSplit>,
}

/// Cuts the long charts of `charts` that would set the atlas's scale, and in a second choice
/// the ones that fill their box sparsely too; `p3(t)` gives a triangle's 3D corners,
/// `welded` its corners' welded vertices, and `reflatten` may flatten a piece again on its own
/// (see [`REFLATTEN_QC`]). Each chart's box and pieces are found once for both.
pub(crate) fn cut_elongated(
    charts: &[FlatChart],
    max_share: f64,
    p3: &(dyn Fn(u32) -> [V3; 3] + Sync),
    welded: &[[u32; 3]],
    reflatten: &(dyn Fn(&FlatChart) -> Option<FlatChart> + Sync),
) -> Cuts {
    cuts(charts, max_share, p3, Some(welded), reflatten)
}

/// [`Cuts::long`] alone: the long charts cut, without the halves, the plain pieces or the
/// splits (nor the work they take).
pub(crate) fn cut_long(
    charts: &[FlatChart],
    max_share: f64,
    p3: &(dyn Fn(u32) -> [V3; 3] + Sync),
    reflatten: &(dyn Fn(&FlatChart) -> Option<FlatChart> + Sync),
) -> Option<Cut> {
    cuts(charts, max_share, p3, None, reflatten).long
}

/// [`cut_elongated`], or with `welded` `None` [`cut_long`].
fn cuts(
    charts: &[FlatChart],
    max_share: f64,
    p3: &(dyn Fn(u32) -> [V3; 3] + Sync),
    welded: Option<&[[u32; 3]]>,
    reflatten: &(dyn Fn(&FlatChart) -> Option<FlatChart> + Sync),
) -> Cuts {
    let all = welded.is_some();
    let frames: Vec<_> = charts.iter().map(frame).collect();
    // Extents at one texel density (UV area scaled to the 3D area).
    let density_of = |c: &FlatChart| density(c.quality.area_3d, c.quality.area_uv);
    let boxes: f64 = charts.iter().zip(&frames).map(|(c, f)| density_of(c).powi(2) * f.2[0] * f.2[1]).sum();
    let side = boxes.sqrt();
    // Pieces per chart (0: left whole), and whether it is a sparse chart halved.
    let pieces_of = |c: &FlatChart, e: [f64; 2]| -> (usize, bool) {
        let (long, short) = (e[0].max(e[1]), e[0].min(e[1]));
        let limit = max_share * side / density_of(c);
        if c.triangles.len() < 2 || short.is_nan() || short <= 0.0 || long <= limit {
            (0, false)
        } else if long > MAX_ASPECT * short {
            (((long / (PIECE_SHARE * side / density_of(c))).ceil() as usize).clamp(2, MAX_PIECES), false)
        } else if all && c.quality.area_uv.abs() < SPARSE_FILL * long * short {
            (2, true)
        } else {
            (0, false)
        }
    };
    let plan: Vec<(usize, bool)> = charts.iter().zip(&frames).map(|(c, f)| pieces_of(c, f.2)).collect();
    let (any_long, any_sparse) = (plan.iter().any(|p| p.0 > 0 && !p.1), plan.iter().any(|p| p.1));
    if !any_long && !any_sparse {
        return Cuts { long: None, long_plain: None, with_halves: None, splits: Vec::new() };
    }
    let mut by_edge: FxHashMap<(u32, u32), Vec<f64>> = FxHashMap::default();
    for ((c, f), &(k, sparse)) in charts.iter().zip(&frames).zip(&plan) {
        if let (true, Some(welded)) = (k > 0 && !sparse, welded) {
            splits_of(c, *f, k, welded, &mut by_edge);
        }
    }
    let mut splits: Vec<EdgeSplit> = by_edge
        .into_iter()
        .map(|((a, b), mut at)| {
            // One point per cut: the copies of a side (a seam's two sides in the chart) give
            // parameters a rounding apart, and cuts are at least 1/MAX_PIECES of a side apart.
            at.sort_by(f64::total_cmp);
            at.dedup_by(|t, kept| *t - *kept < END_SHARE);
            EdgeSplit { a, b, at }
        })
        .collect();
    splits.sort_by_key(|s| (s.a, s.b));
    // Each chart cut, or `None` when it stays whole.
    let cut: Vec<Option<Pieces>> = charts
        .par_iter()
        .zip(frames)
        .zip(&plan)
        .map(|((c, f), &(k, _))| (k > 0).then(|| pieces(c, f, k, p3, reflatten)))
        .collect();
    // The charts with those `take` picks cut, into the pieces with their own maps where there
    // are such (`own`), else into the plain pieces.
    let assemble = |take: &dyn Fn(usize) -> bool, own: bool| -> Cut {
        let mut out = Vec::with_capacity(charts.len());
        let mut origin = Vec::with_capacity(charts.len());
        for (ci, (c, pieces)) in charts.iter().zip(&cut).enumerate() {
            let chosen = pieces.as_ref().filter(|_| take(ci)).map(|(plain, mapped)| match mapped {
                Some(m) if own => m,
                _ => plain,
            });
            match chosen {
                Some(ps) => {
                    out.extend(ps.iter().cloned());
                    origin.extend(std::iter::repeat_n(ci as u32, ps.len()));
                }
                None => {
                    out.push(c.clone());
                    origin.push(ci as u32);
                }
            }
        }
        (out, origin)
    };
    let long = |ci: usize| !plan[ci].1;
    let any_own = cut.iter().enumerate().any(|(ci, p)| long(ci) && p.as_ref().is_some_and(|p| p.1.is_some()));
    Cuts {
        long: any_long.then(|| assemble(&long, true)),
        long_plain: (all && any_long && any_own).then(|| assemble(&long, false)),
        with_halves: any_sparse.then(|| assemble(&|_| true, true)),
        splits,
    }
}

/// Adds to `by_edge` the points where the cuts of `c` into `k` pieces across the length of its
/// box (`frame`) cross its triangles' long sides, when the triangles with such sides hold much
/// of it ([`LONG_SIDE_SHARE`], [`LONG_AREA_SHARE`]). Points are keyed by the side's welded
/// ends, lower first, with parameters from that end: triangles sharing a side in the chart
/// share its corners' (u,v) and give the same parameters.
fn splits_of(
    c: &FlatChart,
    frame: ((f64, f64), [f64; 2], [f64; 2]),
    k: usize,
    welded: &[[u32; 3]],
    by_edge: &mut FxHashMap<(u32, u32), Vec<f64>>,
) {
    let (long, along) = lengthwise(frame);
    let piece = long / k as f64;
    let long_side = |a: f64, b: f64| (a - b).abs() > LONG_SIDE_SHARE * piece;
    let (mut long_area, mut area) = (0.0, 0.0);
    for q in &c.uv {
        let x = q.map(along);
        let a = signed_area2(q[0], q[1], q[2]).abs();
        area += a;
        if (0..3).any(|i| long_side(x[i], x[(i + 1) % 3])) {
            long_area += a;
        }
    }
    if long_area <= LONG_AREA_SHARE * area {
        return;
    }
    for (&t, q) in c.triangles.iter().zip(&c.uv) {
        let (x, w) = (q.map(along), welded[t as usize]);
        for i in 0..3 {
            let j = (i + 1) % 3;
            if w[i] == w[j] || !long_side(x[i], x[j]) {
                continue;
            }
            let ((ra, xa), (rb, xb)) =
                if w[i] < w[j] { ((w[i], x[i]), (w[j], x[j])) } else { ((w[j], x[j]), (w[i], x[i])) };
            let at = by_edge.entry((ra, rb)).or_default();
            for m in 1..k {
                let s = (m as f64 * piece - xa) / (xb - xa);
                if s > END_SHARE && s < 1.0 - END_SHARE {
                    at.push(s);
                }
            }
        }
    }
}

/// A chart cut across the length of its box (`frame`) into `k` pieces by triangle centroid,
/// each keeping its (u,v) and measured alone; empty pieces are left out. Second, where a
/// piece's QC is over [`REFLATTEN_QC`]: the cuts smoothed ([`smooth_cuts`]), and each piece
/// over it with its own map (`reflatten`) where that leaves under [`REFLATTEN_GAIN`] of its
/// QC's excess; `None` when no piece takes its own map.
fn pieces(
    c: &FlatChart,
    frame: ((f64, f64), [f64; 2], [f64; 2]),
    k: usize,
    p3: &dyn Fn(u32) -> [V3; 3],
    reflatten: &dyn Fn(&FlatChart) -> Option<FlatChart>,
) -> Pieces {
    let (long, along) = lengthwise(frame);
    let mut piece_of: Vec<usize> =
        c.uv.iter()
            .map(|q| {
                let centre = along([(q[0][0] + q[1][0] + q[2][0]) / 3.0, (q[0][1] + q[1][1] + q[2][1]) / 3.0]);
                ((centre / long * k as f64) as usize).min(k - 1)
            })
            .collect();
    let plain = split_by(c, &piece_of, k, p3);
    if plain.iter().all(|p| p.quality.qc <= REFLATTEN_QC) {
        return (plain, None);
    }
    smooth_cuts(&c.uv, &mut piece_of);
    let mut taken = false;
    let mut own = Vec::with_capacity(plain.len());
    for piece in split_by(c, &piece_of, k, p3) {
        let excess = piece.quality.qc - 1.0;
        match (excess > REFLATTEN_QC - 1.0).then(|| reflatten(&piece)).flatten() {
            Some(alone) if alone.quality.qc - 1.0 < REFLATTEN_GAIN * excess => {
                taken = true;
                own.push(alone);
            }
            _ => own.push(piece),
        }
    }
    (plain, taken.then_some(own))
}

/// The non-empty pieces of `c` by `piece_of` (per triangle, below `k`), each keeping its (u,v),
/// measured alone.
fn split_by(c: &FlatChart, piece_of: &[usize], k: usize, p3: &dyn Fn(u32) -> [V3; 3]) -> Vec<FlatChart> {
    let mut pieces: Vec<(Vec<u32>, Vec<[V2; 3]>)> = vec![(Vec::new(), Vec::new()); k];
    for ((&t, q), &i) in c.triangles.iter().zip(&c.uv).zip(piece_of) {
        pieces[i].0.push(t);
        pieces[i].1.push(*q);
    }
    pieces
        .into_iter()
        .filter(|p| !p.0.is_empty())
        .map(|(triangles, uv)| {
            let corners: Vec<[V3; 3]> = triangles.iter().map(|&t| p3(t)).collect();
            let quality = Quality { valid: c.quality.valid, ..distortion(&corners, &uv) };
            FlatChart::new(triangles, uv, c.candidate, quality, c.split_level)
        })
        .collect()
}

/// Passes of [`smooth_cuts`].
const SMOOTHING_PASSES: usize = 4;

/// Moves each triangle that juts into a neighbouring piece (two of its sides shared with that
/// piece) into it, in triangle order, [`SMOOTHING_PASSES`] times. Cutting by centroid leaves
/// such teeth along a cut wherever the triangles are long; a tooth's tip, free on two sides,
/// made the pieces' own flattenings cross their boundaries. Sides are found by their corners'
/// (u,v), which neighbouring triangles of a flattened chart share exactly (not those of a
/// native (u,v) chart across its faces' borders, where nothing moves).
fn smooth_cuts(uv: &[[V2; 3]], piece_of: &mut [usize]) {
    let key = |p: V2| (p[0].to_bits(), p[1].to_bits());
    let side = |q: &[V2; 3], i: usize| {
        let (a, b) = (key(q[i]), key(q[(i + 1) % 3]));
        if a <= b {
            (a, b)
        } else {
            (b, a)
        }
    };
    // Per side, its triangles and how many use it; a side not used by exactly two distinct
    // triangles (a chart's boundary, a sliver's collapsed side) joins none.
    let mut by_side: FxHashMap<_, ([u32; 2], u32)> = FxHashMap::default();
    for (t, q) in uv.iter().enumerate() {
        for i in 0..3 {
            let (pair, uses) = by_side.entry(side(q, i)).or_insert(([u32::MAX; 2], 0));
            if *uses < 2 {
                pair[*uses as usize] = t as u32;
            }
            *uses += 1;
        }
    }
    let by_side: FxHashMap<_, [u32; 2]> = by_side
        .into_iter()
        .map(|(k, (pair, uses))| (k, if uses == 2 && pair[0] != pair[1] { pair } else { [u32::MAX; 2] }))
        .collect();
    let neighbours: Vec<[u32; 3]> = uv
        .iter()
        .enumerate()
        .map(|(t, q)| {
            [0, 1, 2].map(|i| {
                let pair = by_side[&side(q, i)];
                if pair[0] == t as u32 {
                    pair[1]
                } else {
                    pair[0]
                }
            })
        })
        .collect();
    for _ in 0..SMOOTHING_PASSES {
        let mut moved = false;
        for t in 0..uv.len() {
            let other: Vec<usize> = neighbours[t]
                .iter()
                .filter(|&&n| n != u32::MAX)
                .map(|&n| piece_of[n as usize])
                .filter(|&p| p != piece_of[t])
                .collect();
            if let Some(&p) = other.iter().find(|&&p| other.iter().filter(|&&q| q == p).count() >= 2) {
                piece_of[t] = p;
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Welded corners for triangles that share no vertex.
    fn unshared(n: usize) -> Vec<[u32; 3]> {
        (0..n as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect()
    }

    /// A `n` × 1 strip of unit squares (two triangles each), alone, cut: the pieces, checked
    /// to hold every triangle once with its (u,v) unchanged.
    fn cut_strip(n: usize) -> Vec<FlatChart> {
        let mut uv = Vec::new();
        let mut triangles = Vec::new();
        for i in 0..n {
            let x = i as f64;
            uv.push([[x, 0.0], [x + 1.0, 0.0], [x + 1.0, 1.0]]);
            uv.push([[x, 0.0], [x + 1.0, 1.0], [x, 1.0]]);
            triangles.push(2 * i as u32);
            triangles.push(2 * i as u32 + 1);
        }
        let area = n as f64;
        let q = Quality { valid: true, qc: 1.0, area_distortion: 1.0, area_3d: area, area_uv: area };
        let chart = FlatChart::new(triangles, uv.clone(), crate::Candidate::Disk, q, 0);
        let p3 = |t: u32| uv[t as usize].map(|p| [p[0], p[1], 0.0]);
        let (out, origin) =
            cut_elongated(&[chart], MAX_SHARE, &p3, &unshared(2 * n), &|_| None).long.expect("the strip is cut");
        assert!(origin.iter().all(|&o| o == 0));
        assert_eq!(out.iter().map(|c| c.triangles.len()).sum::<usize>(), 2 * n);
        for c in &out {
            assert!((c.quality.area_3d - c.quality.area_uv).abs() < 1e-9);
            for (&t, q) in c.triangles.iter().zip(&c.uv) {
                assert_eq!(*q, uv[t as usize]);
            }
        }
        out
    }

    /// A row of six triangles, each sharing a side with the next: the third, in piece 1
    /// between two of piece 0, goes to piece 0; then the fourth has one neighbour in each
    /// piece and stays.
    #[test]
    fn a_triangle_jutting_into_a_piece_joins_it() {
        let top = |i: usize| [i as f64, 1.0];
        let bottom = |i: usize| [i as f64, 0.0];
        let uv: Vec<[V2; 3]> = (0..6)
            .map(|t| {
                if t % 2 == 0 {
                    [bottom(t / 2), bottom(t / 2 + 1), top(t / 2)]
                } else {
                    [bottom(t / 2 + 1), top(t / 2 + 1), top(t / 2)]
                }
            })
            .collect();
        let mut piece_of = vec![0, 0, 1, 0, 1, 1];
        smooth_cuts(&uv, &mut piece_of);
        assert_eq!(piece_of, vec![0, 0, 0, 0, 1, 1]);
    }

    /// A 40 × 1 strip (the square holding its box has side √40 ≈ 6.3) becomes 7 pieces, none
    /// longer than that side by more than a square (slabs are cut by centroid).
    #[test]
    fn a_long_strip_is_cut_into_pieces_as_long_as_the_square() {
        let out = cut_strip(40);
        assert_eq!(out.len(), 7);
        for c in &out {
            let (_, _, e) = frame(c);
            let long = e[0].max(e[1]);
            assert!(long <= PIECE_SHARE * 40f64.sqrt() + 1.0 + 1e-9, "{long}");
        }
    }

    /// A sheared 8 × 1 strip (QC 1.35 in its (u,v)): its pieces take their own maps when
    /// those are much better, with the plain pieces offered second, and keep the chart's (u,v)
    /// when the maps are barely better.
    #[test]
    fn poor_pieces_take_their_own_maps_only_when_much_better() {
        let n = 8;
        let mut uv = Vec::new();
        for i in 0..n {
            let x = i as f64;
            uv.push([[x, 0.0], [x + 1.0, 0.0], [x + 1.0, 1.0]]);
            uv.push([[x, 0.0], [x + 1.0, 1.0], [x, 1.0]]);
        }
        let area = n as f64;
        let q = Quality { valid: true, qc: 1.35, area_distortion: 1.0, area_3d: area, area_uv: area };
        let chart = FlatChart::new((0..2 * n as u32).collect(), uv.clone(), crate::Candidate::Disk, q, 0);
        let p3 = |t: u32| uv[t as usize].map(|p| [p[0] + 0.3 * p[1], p[1], 0.0]);
        let with_qc = |qc: f64| {
            move |piece: &FlatChart| {
                let mut own = piece.clone();
                own.quality.qc = qc;
                Some(own)
            }
        };
        let much = cut_elongated(std::slice::from_ref(&chart), MAX_SHARE, &p3, &unshared(2 * n), &with_qc(1.01));
        let (own, _) = much.long.expect("cut");
        assert!(own.iter().all(|p| p.quality.qc == 1.01), "every piece takes its map");
        let (plain, _) = much.long_plain.expect("the plain pieces too");
        assert!(plain.iter().all(|p| p.quality.qc > 1.1), "measured alone, sheared");
        let barely = cut_elongated(&[chart], MAX_SHARE, &p3, &unshared(2 * n), &with_qc(1.3));
        assert!(barely.long_plain.is_none());
        let (kept, _) = barely.long.expect("cut");
        assert!(kept.iter().all(|p| p.quality.qc > 1.1));
        for (c, plain) in kept.iter().zip(&plain) {
            assert_eq!(c.triangles, plain.triangles, "the plain cut, not the smoothed one");
        }
    }

    /// A 6 × 1 strip is past the 1.5 : 1 aspect: 3 pieces of 2 × 1 (side √6 ≈ 2.45).
    #[test]
    fn a_six_to_one_strip_is_cut_in_three() {
        let out = cut_strip(6);
        assert_eq!(out.len(), 3);
        assert!(out.iter().all(|c| c.triangles.len() == 4));
    }

    /// A disc (a 64-gon or a 12-gon fan of radius 1, alone; 0.786 and 0.804 of its box) is
    /// halved only when asked, into two pieces of about half its triangles each, (u,v)
    /// unchanged.
    #[test]
    fn a_disc_is_halved_only_when_asked() {
        for n in [64, 12] {
            halved_disc(n);
        }
    }

    fn halved_disc(n: usize) {
        let at = |k: usize| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            [a.cos(), a.sin()]
        };
        let uv: Vec<[V2; 3]> = (0..n).map(|k| [[0.0, 0.0], at(k), at(k + 1)]).collect();
        let area: f64 = uv.iter().map(|q| signed_area2(q[0], q[1], q[2])).sum();
        let q = Quality { valid: true, qc: 1.0, area_distortion: 1.0, area_3d: area, area_uv: area };
        let chart = FlatChart::new((0..n as u32).collect(), uv.clone(), crate::Candidate::Disk, q, 0);
        let p3 = |t: u32| uv[t as usize].map(|p| [p[0], p[1], 0.0]);
        let cuts = cut_elongated(&[chart], MAX_SHARE, &p3, &unshared(n), &|_| None);
        assert!(cuts.long.is_none());
        let (out, origin) = cuts.with_halves.expect("the disc is halved");
        assert_eq!(out.len(), 2);
        assert_eq!(origin, vec![0, 0]);
        for c in &out {
            assert!(c.triangles.len().abs_diff(n / 2) <= 1, "{}", c.triangles.len());
            assert!((c.quality.area_uv - 0.5 * area).abs() < 0.1 * area, "{n}-gon: {}", c.quality.area_uv);
            for (&t, q) in c.triangles.iter().zip(&c.uv) {
                assert_eq!(*q, uv[t as usize]);
            }
        }
    }

    /// A `w` × 1 rectangle of two triangles (corners 0 (0,0), 1 (w,0), 2 (w,1), 3 (0,1)) as a
    /// flat chart, with its (u,v).
    fn rectangle(w: f64) -> (FlatChart, Vec<[V2; 3]>) {
        let uv: Vec<[V2; 3]> = vec![[[0.0, 0.0], [w, 0.0], [w, 1.0]], [[0.0, 0.0], [w, 1.0], [0.0, 1.0]]];
        let q = Quality { valid: true, qc: 1.0, area_distortion: 1.0, area_3d: w, area_uv: w };
        (FlatChart::new(vec![0, 1], uv.clone(), crate::Candidate::Disk, q, 0), uv)
    }

    /// A 1.4 × 1 rectangle is under the aspect bound: left whole.
    #[test]
    fn a_short_strip_is_not_cut() {
        let (chart, uv) = rectangle(1.4);
        let p3 = |t: u32| uv[t as usize].map(|p| [p[0], p[1], 0.0]);
        let cuts = cut_elongated(&[chart], MAX_SHARE, &p3, &unshared(2), &|_| None);
        assert!(cuts.long.is_none() && cuts.with_halves.is_none());
    }

    /// A 16 × 1 strip of two needles from end to end (a rod's cylinder): the cut into 4
    /// pieces crosses both long sides and the diagonal at 1/4, 1/2 and 3/4, and asks for
    /// points there, once per edge; a strip of unit squares asks for none.
    #[test]
    fn needles_from_end_to_end_ask_for_points_where_the_cuts_cross_them() {
        let (chart, uv) = rectangle(16.0);
        let p3 = |t: u32| uv[t as usize].map(|p| [p[0], p[1], 0.0]);
        let welded = [[0, 1, 2], [0, 2, 3]];
        let cuts = cut_elongated(&[chart], MAX_SHARE, &p3, &welded, &|_| None);
        let edges: Vec<(u32, u32)> = cuts.splits.iter().map(|s| (s.a, s.b)).collect();
        assert_eq!(edges, vec![(0, 1), (0, 2), (2, 3)]);
        let near = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
        assert!(near(&cuts.splits[0].at, &[0.25, 0.5, 0.75]), "{:?}", cuts.splits[0].at);
        assert!(near(&cuts.splits[1].at, &[0.25, 0.5, 0.75]));
        // From corner 2 at x = 16 to corner 3 at x = 0.
        assert!(near(&cuts.splits[2].at, &[0.25, 0.5, 0.75]));
        assert!(cut_strip_splits(16).is_empty());
    }

    fn cut_strip_splits(n: usize) -> Vec<EdgeSplit> {
        let mut uv = Vec::new();
        let mut welded = Vec::new();
        for i in 0..n {
            let x = i as f64;
            let v = 2 * i as u32;
            uv.push([[x, 0.0], [x + 1.0, 0.0], [x + 1.0, 1.0]]);
            uv.push([[x, 0.0], [x + 1.0, 1.0], [x, 1.0]]);
            welded.push([v, v + 2, v + 3]);
            welded.push([v, v + 3, v + 1]);
        }
        let area = n as f64;
        let q = Quality { valid: true, qc: 1.0, area_distortion: 1.0, area_3d: area, area_uv: area };
        let chart = FlatChart::new((0..2 * n as u32).collect(), uv.clone(), crate::Candidate::Disk, q, 0);
        let p3 = |t: u32| uv[t as usize].map(|p| [p[0], p[1], 0.0]);
        cut_elongated(&[chart], MAX_SHARE, &p3, &welded, &|_| None).splits
    }
}
