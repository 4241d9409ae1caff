//! One chart from segmentation to a flip-free flattening: topology, the disk-ification
//! candidates, BFF on each, the native (u,v), selection of the best valid candidate, and
//! recursive splitting when nothing is valid or the area distortion is too high.

use crate::bff::{Boundary, Flattener};
use crate::chart_quality::{evaluate, Quality, MAX_VALID_AREA_DISTORTION};
use crate::cones::place_cones;
use crate::disk::{prepare, Diskify};
use crate::geom::{dist3, V2, V3};
use crate::lscm::lscm;
use crate::mesh_topology::Topology;
use crate::native::scaled_native;
use crate::split::split_into;
use crate::untangle::untangle;
use crate::Candidate;
use rayon::prelude::*;

/// QC differences below this are ties; ties go to the candidate with straighter borders
/// (see [`preference`]), provided its area distortion is within [`AREA_TIE`] of the best.
const QC_TIE: f64 = 2e-3;
/// A rectangle (straight borders, texture grids line up) may cost this much more QC than
/// the best candidate.
const RECTANGLE_QC_TIE: f64 = 1e-2;
/// A rectangle is tried only where the disk's boundary between its four corners turns by at
/// most this much in all (Σ |π − angle sum|, radians): each side is made straight. Seen on the
/// fixtures: turning 0 → QC 1.000, 1.2 → 1.05, 1.6 → 1.07, 4.7 → 1.27, 12.3 → flipped; on the
/// torus's halves (a jagged split line, 263) QC 10⁴, each a Neumann factorisation for nothing.
/// Rectangles win only within [`RECTANGLE_QC_TIE`] of the best, so the bound is loose: it
/// skips the hopeless. The sum grows with the number of boundary vertices of a zigzag, so a
/// finer mesh of the same cut turns more; over the corpus and fixtures, at the default and at
/// the high quality, no winning rectangle was lost (cylindrical charts' box fill unchanged).
const RECTANGLE_TURNING: f64 = std::f64::consts::PI;
/// Area distortion tolerance of a tie.
const AREA_TIE: f64 = 1e-2;
/// Splits triggered by area distortion stop at this depth (splits for validity do not): at
/// most 2⁶ = 64 parts of one chart for distortion (of each side of a closed chart unwrapped in
/// sides, see [`unwrap_sides`]).
const MAX_DISTORTION_SPLITS: u32 = 6;
/// Charts with fewer triangles are never split for area distortion.
const MIN_SPLIT_TRIANGLES: usize = 16;
/// Most cones placed on one chart before it is split instead.
const MAX_PLACED_CONES: usize = 24;
/// Cones are placed until the predicted area distortion is within this fraction of the
/// split bound's excess (`1 + 0.5 · (max − 1)`): the flattening lands a little off the
/// prediction.
const CONE_TARGET_FRACTION: f64 = 0.5;

/// A flattening on the intrinsic Delaunay triangulation whose QC is over this is tried on the
/// input's triangulation too, and the lower QC wins. Needle triangles (a long strip meshed along
/// its rulings, `occt_bug29715`) flatten more conformally, triangle by triangle, on their own
/// edges: 1.0985 on the intrinsic Delaunay triangulation, 1.0551 on the input's. Not lower: at
/// 1.01 every sphere (1.010–1.014 with its cones) was flattened twice for the same QC, 30 % more
/// UV time on `kcl_ball-bearing`.
const RETRY_QC: f64 = 1.02;
/// ... but not when it is over this: a shape that far from conformal (before RECTANGLE_TURNING,
/// the rectangle of a ball of kcl_ball-bearing, QC 1.87) is not the triangulation's doing, and
/// the retry cost a factorisation for nothing.
const RETRY_QC_MAX: f64 = 1.25;

/// Where the best valid flattening's QC is over this, the least-squares conformal map of each
/// disk is a candidate too (`lscm.rs`).
const CONFORMAL_FROM: f64 = 1.02;

/// Cones on a further disk are not tried once one disk's cones are within the area bound at a
/// QC of at most this.
const CONES_ENOUGH_QC: f64 = 1.02;

/// Whether the native candidate wins whatever the others give: valid, within the area bound,
/// and within half the ties of QC 1 and area distortion 1, the least any candidate can have
/// (their means never round below 1; half the tie is a margin, not a need).
fn unbeatable(q: &Quality, max_area_distortion: f64) -> bool {
    q.valid && q.qc <= 1.0 + 0.5 * QC_TIE && q.area_distortion <= (1.0 + 0.5 * AREA_TIE).min(max_area_distortion)
}

/// Whether a flattening on the intrinsic Delaunay triangulation stands without a retry on the
/// input's: valid and within [`RETRY_QC`], or so far off (a QC over [`RETRY_QC_MAX`], an area
/// distortion past the valid bound: the hole-filled disk of a ball, a whole sphere but a cap,
/// at 3325) that the shape is to blame, not the triangulation.
fn no_retry(q: &Quality) -> bool {
    (q.valid && (q.qc <= RETRY_QC || q.qc > RETRY_QC_MAX)) || q.area_distortion > MAX_VALID_AREA_DISTORTION
}

/// A disk's [`Flattener`]s, made when first asked for: index 0 on the intrinsic Delaunay
/// triangulation, 1 on the input's (`None` when the factorisation failed). When the intrinsic
/// Delaunay triangulation is the input's (no edge flipped), the one flattener serves both.
#[derive(Default)]
struct Flatteners([Option<Option<Flattener>>; 2]);

impl Flatteners {
    fn get(&mut self, disk: &crate::bff::DiskMesh, delaunay: bool) -> Option<&Flattener> {
        let slot = if !delaunay && self.delaunay_is_input() { 0 } else { usize::from(!delaunay) };
        self.0[slot].get_or_insert_with(|| Flattener::new(disk, delaunay).ok()).as_ref()
    }

    /// True when the Delaunay flattener was made and is on the input triangulation: flattening
    /// on the input's would give the same (u,v).
    fn delaunay_is_input(&self) -> bool {
        matches!(&self.0[0], Some(Some(f)) if f.on_input())
    }

    /// Lets the Delaunay flattener go, keeping it as the input's when it is the same.
    fn release_delaunay(&mut self) {
        let d = self.0[0].take();
        if matches!(&d, Some(Some(f)) if f.on_input()) && self.0[1].is_none() {
            self.0[1] = d;
        }
    }

    /// Lets the input triangulation's flattener go.
    fn release_input(&mut self) {
        self.0[1] = None;
    }
}

/// A candidate's per-corner (u,v) and its quality.
type Flattening = (Candidate, Vec<[V2; 3]>, Quality);

/// A disk's flattening (per vertex) → per-corner (u,v) and its quality.
type Judge<'a> = dyn Fn(&crate::disk::Prepared, Vec<V2>) -> (Vec<[V2; 3]>, Quality) + 'a;

/// Flattens `prep`'s disk with `boundary` as candidate `cand` on the intrinsic Delaunay
/// triangulation and then, unless that one stands (`no_retry`), its area distortion is over
/// `split_bound` or the two are the same triangulation, on the input's. `judge` turns a
/// flattening into per-corner (u,v) and its quality. Returns the results, Delaunay's first.
///
/// The retry is for the QC of needle triangles. The area distortion is the conformal map's
/// and barely moves with the triangulation (a tube's hole-filled disk on `kcl_ball-bearing`:
/// 1.8434 on both), so a valid candidate over the split bound is taken to stay over it: it
/// loses to any within, and when none is within, the chart is split whichever wins.
/// `split_bound` is the bound for a chart that is split then, and infinite for one that is
/// not. A heuristic, not a proof: the retry could have come within the bound, or had a lower
/// QC that changed the order of the cones' disks or spared the conformal maps; over the 70
/// files no atlas changed. An invalid flattening is retried as before: a flipped sliver counts
/// as a distortion of 10⁶ over its area, which puts a flattening over the bound that the input
/// triangulation's can bring valid and within it.
fn flatten_both(
    flatteners: &mut Flatteners,
    prep: &crate::disk::Prepared,
    boundary: Boundary,
    cand: Candidate,
    judge: &Judge,
    split_bound: f64,
) -> Vec<Flattening> {
    let mut out = Vec::new();
    for delaunay in [true, false] {
        if !delaunay && flatteners.delaunay_is_input() {
            break;
        }
        if let Some(Ok(uvv)) = flatteners.get(&prep.disk, delaunay).map(|f| f.flatten(&prep.disk, boundary)) {
            let (uv, q) = judge(prep, uvv);
            let done = no_retry(&q) || (q.valid && q.area_distortion > split_bound);
            out.push((cand, uv, q));
            if done {
                break;
            }
        }
    }
    out
}

/// Shared, read-only context of an unwrap.
pub(crate) struct Context<'a> {
    pub positions: &'a [V3],
    /// Welded triangles of the whole mesh.
    pub welded: &'a [[u32; 3]],
    pub native: Option<&'a [[V2; 3]]>,
    pub max_area_distortion: f64,
}

/// A flattened chart in its own frame (any rotation/translation, metric scale).
#[derive(Clone)]
pub(crate) struct FlatChart {
    pub triangles: Vec<u32>,
    pub uv: Vec<[V2; 3]>,
    /// The convex hull of `uv`, computed once: packing and the elongation test take the
    /// chart's minimum-area box from it (sorting every corner of a big chart for each box was
    /// most of the packing's time).
    pub hull: Vec<V2>,
    pub candidate: Candidate,
    pub quality: Quality,
    pub split_level: u32,
}

impl FlatChart {
    pub(crate) fn new(
        triangles: Vec<u32>,
        uv: Vec<[V2; 3]>,
        candidate: Candidate,
        quality: Quality,
        split_level: u32,
    ) -> FlatChart {
        let corners: Vec<V2> = uv.iter().flatten().copied().collect();
        let hull = crate::pack::convex_hull(&corners);
        FlatChart { triangles, uv, hull, candidate, quality, split_level }
    }
}

/// Lower is preferred among candidates whose QC is within [`QC_TIE`].
fn preference(c: Candidate) -> u8 {
    match c {
        Candidate::Native => 0,
        Candidate::Rectangle => 1,
        Candidate::Cut | Candidate::FillCut | Candidate::ConeCut | Candidate::Cones => 2,
        Candidate::Disk | Candidate::ClosedCut | Candidate::HandleCut | Candidate::Conformal => 3,
        Candidate::HoleFill => 4,
        Candidate::Triangle => 5,
    }
}

fn is_degenerate(t: [u32; 3]) -> bool {
    t[0] == t[1] || t[1] == t[2] || t[0] == t[2]
}

/// Lays one triangle out isometrically (counter-clockwise).
fn triangle_layout(p: [V3; 3]) -> [V2; 3] {
    let c = dist3(p[0], p[1]);
    let b = dist3(p[0], p[2]);
    let a = dist3(p[1], p[2]);
    if c <= 0.0 {
        return [[0.0, 0.0], [0.0, 0.0], [0.0, b]];
    }
    let x = ((b * b + c * c - a * a) / (2.0 * c)).clamp(-b, b);
    let y = (b * b - x * x).max(0.0).sqrt();
    [[0.0, 0.0], [c, 0.0], [x, y]]
}

fn single(ctx: &Context, t: u32, level: u32) -> FlatChart {
    let p = ctx.welded[t as usize].map(|v| ctx.positions[v as usize]);
    let uv = vec![triangle_layout(p)];
    let topo = Topology::build(&[[0, 1, 2]], &|_, _| false);
    let quality = match topo {
        Ok(tp) => evaluate(&tp, &[p], &uv),
        Err(_) => Quality { valid: true, qc: 1.0, area_distortion: 1.0, area_3d: 0.0, area_uv: 0.0 },
    };
    FlatChart::new(vec![t], uv, Candidate::Triangle, quality, level)
}

/// Unwraps the triangles `tris` (ids into the whole mesh) as one or more charts.
pub(crate) fn unwrap_chart(ctx: &Context, tris: &[u32], level: u32) -> Vec<FlatChart> {
    let mut out = Vec::new();
    let (good, bad): (Vec<u32>, Vec<u32>) = tris.iter().partition(|&&t| !is_degenerate(ctx.welded[t as usize]));
    out.extend(bad.iter().map(|&t| single(ctx, t, level)));
    if good.is_empty() {
        return out;
    }
    let local: Vec<[u32; 3]> = good.iter().map(|&t| ctx.welded[t as usize]).collect();
    let topo = match Topology::build(&local, &|_, _| false) {
        Ok(t) => t,
        Err(_) => {
            out.extend(split_in_two(ctx, &good, None, level));
            return out;
        }
    };
    if topo.num_components > 1 {
        let mut parts = vec![Vec::new(); topo.num_components];
        for (i, &c) in topo.component.iter().enumerate() {
            parts[c as usize].push(good[i]);
        }
        for p in parts {
            out.extend(unwrap_chart(ctx, &p, level));
        }
        return out;
    }
    out.extend(unwrap_component(ctx, &good, &topo, level));
    out
}

/// Per-corner (u,v) of a disk flattening (`uvv`, per disk vertex) of the chart `topo` (3D
/// corners `p3`) and its quality; a flattening with a few folds (3D slivers) is untangled first.
fn judge(topo: &Topology, p3: &[[V3; 3]], prep: &crate::disk::Prepared, mut uvv: Vec<V2>) -> (Vec<[V2; 3]>, Quality) {
    let n = topo.triangles.len();
    let corners_of = |uvv: &[V2]| -> Vec<[V2; 3]> {
        (0..n).map(|t| [0, 1, 2].map(|k| uvv[prep.chart_corner[3 * t + k] as usize])).collect()
    };
    let uv = corners_of(&uvv);
    let q = evaluate(topo, p3, &uv);
    if !q.valid && untangle(&prep.disk, n, &mut uvv) {
        let fixed = corners_of(&uvv);
        let qf = evaluate(topo, p3, &fixed);
        if qf.valid {
            return (fixed, qf);
        }
    }
    (uv, q)
}

/// The least-squares conformal map of the triangles `tris` alone, when they make one disk
/// without degenerate triangles and the map is valid ([`Candidate::Conformal`]).
pub(crate) fn conformal_alone(ctx: &Context, tris: &[u32], level: u32) -> Option<FlatChart> {
    if tris.iter().any(|&t| is_degenerate(ctx.welded[t as usize])) {
        return None;
    }
    let local: Vec<[u32; 3]> = tris.iter().map(|&t| ctx.welded[t as usize]).collect();
    let topo = Topology::build(&local, &|_, _| false).ok().filter(Topology::is_disk)?;
    let positions: Vec<V3> = topo.vertex_source.iter().map(|&v| ctx.positions[v as usize]).collect();
    let p3: Vec<[V3; 3]> = topo.triangles.iter().map(|t| t.map(|v| positions[v as usize])).collect();
    let prep = prepare(&topo, &positions, Diskify::AsIs).ok().flatten()?;
    let (uv, q) = judge(&topo, &p3, &prep, lscm(&prep.disk).ok()?);
    q.valid.then(|| FlatChart::new(tris.to_vec(), uv, Candidate::Conformal, q, level))
}

/// Area-weighted mean QC and area distortion of charts; `None` when they have no area.
fn mean_distortion(charts: &[FlatChart]) -> Option<(f64, f64)> {
    let area: f64 = charts.iter().map(|c| c.quality.area_3d).sum();
    let mean =
        |f: &dyn Fn(&Quality) -> f64| charts.iter().map(|c| c.quality.area_3d * f(&c.quality)).sum::<f64>() / area;
    (area > 0.0).then(|| (mean(&|q| q.qc), mean(&|q| q.area_distortion)))
}

/// A closed genus-0 chart (a sphere, a closed smooth body) in six, by the axis and sign its
/// triangles' normals lean to most (a zero-area triangle goes with +z), each side unwrapped on
/// its own. A side is never closed (a closed surface's normals fill at least two sides), so
/// none is split in sides again.
fn unwrap_sides(ctx: &Context, tris: &[u32], level: u32) -> Vec<FlatChart> {
    let mut sides: Vec<Vec<u32>> = vec![Vec::new(); 6];
    for &t in tris {
        let q = ctx.welded[t as usize].map(|v| ctx.positions[v as usize]);
        let n = crate::geom::cross3(crate::geom::sub3(q[1], q[0]), crate::geom::sub3(q[2], q[0]));
        let axis = (0..3).max_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs())).unwrap_or(0);
        sides[2 * axis + usize::from(n[axis] < 0.0)].push(t);
    }
    sides.retain(|s| !s.is_empty());
    sides.par_iter().map(|s| unwrap_chart(ctx, s, level)).collect::<Vec<_>>().into_iter().flatten().collect()
}

/// Unwraps one connected chart: whole, and a closed genus-0 chart also in sides
/// ([`unwrap_sides`], in parallel with the whole), kept in sides where their QC and area
/// distortion are both no worse and one is better, unless the whole is within the ties of
/// perfect already. The sides' gain is in packing: a sphere cut open with cones flattens to a
/// ragged shape (the fixtures' spheres, QC 1.0137 and area distortion 1.0997, used 0.433 of
/// the square in two pieces), its sides to six rounded squares (1.0117, 1.0938, 0.562).
fn unwrap_component(ctx: &Context, tris: &[u32], topo: &Topology, level: u32) -> Vec<FlatChart> {
    let closed = topo.loops.is_empty() && topo.genus() == 0 && level == 0 && tris.len() >= 6 * MIN_SPLIT_TRIANGLES;
    if !closed {
        return unwrap_whole(ctx, tris, topo, level);
    }
    let (whole, sides) = rayon::join(|| unwrap_whole(ctx, tris, topo, level), || unwrap_sides(ctx, tris, level));
    let perfect = |(qc, ad): (f64, f64)| qc <= 1.0 + QC_TIE && ad <= 1.0 + AREA_TIE;
    match (mean_distortion(&whole), mean_distortion(&sides)) {
        (Some(w), Some(s)) if !perfect(w) && s.0 <= w.0 && s.1 <= w.1 && (s.0 < w.0 || s.1 < w.1) => sides,
        _ => whole,
    }
}

fn unwrap_whole(ctx: &Context, tris: &[u32], topo: &Topology, level: u32) -> Vec<FlatChart> {
    let positions: Vec<V3> = topo.vertex_source.iter().map(|&v| ctx.positions[v as usize]).collect();
    let p3: Vec<[V3; 3]> = topo.triangles.iter().map(|t| t.map(|v| positions[v as usize])).collect();
    let mut plans = Vec::new();
    let (b, genus) = (topo.loops.len(), topo.genus());
    if topo.is_disk() {
        plans.push((Candidate::Disk, Diskify::AsIs));
        plans.push((Candidate::ConeCut, Diskify::ConeCut));
    } else if b >= 2 && genus == 0 {
        plans.push((Candidate::HoleFill, Diskify::FillAndCut { keep: 1 }));
        plans.push((Candidate::Cut, Diskify::FillAndCut { keep: b }));
        if b >= 3 {
            plans.push((Candidate::FillCut, Diskify::FillAndCut { keep: 2 }));
        }
    } else if b == 0 && genus == 0 {
        plans.push((Candidate::ClosedCut, Diskify::ClosedCut));
    } else if genus >= 1 {
        plans.push((Candidate::HandleCut, Diskify::HandleCut));
    }
    // The face's own (u,v), scaled. Where it is conformal and area-true to within the ties, it
    // is the choice whatever the flattenings give (it is preferred in a tie, and no candidate
    // has a QC or an area distortion under 1), so they are not made.
    let native = ctx.native.and_then(|native| {
        let nat: Vec<[V2; 3]> = tris.iter().map(|&t| native[t as usize]).collect();
        let local: Vec<[u32; 3]> = tris.iter().map(|&t| ctx.welded[t as usize]).collect();
        let uv = scaled_native(ctx.positions, &local, &nat)?;
        let q = evaluate(topo, &p3, &uv);
        Some((Candidate::Native, uv, q))
    });
    if let Some((_, uv, q)) = native.as_ref().filter(|n| unbeatable(&n.2, ctx.max_area_distortion)) {
        return vec![FlatChart::new(tris.to_vec(), uv.clone(), Candidate::Native, *q, level)];
    }
    let mut results: Vec<Flattening> = Vec::new();
    let mut preps = Vec::new();
    // A chart this big, this few splits down, is split when its best candidate is over the
    // area bound (`too_distorted` below).
    let splittable = tris.len() >= MIN_SPLIT_TRIANGLES && level < MAX_DISTORTION_SPLITS;
    let split_bound = if splittable { ctx.max_area_distortion } else { f64::INFINITY };
    let judge = |prep: &crate::disk::Prepared, uvv: Vec<V2>| judge(topo, &p3, prep, uvv);
    for (cand, how) in plans {
        let Ok(Some(prep)) = prepare(topo, &positions, how) else { continue };
        let first = results.len();
        let mut targets = vec![(cand, None)];
        if !prep.rectangle_corners.is_empty()
            && prep.disk.boundary_turning(&prep.rectangle_corners) <= RECTANGLE_TURNING
        {
            let mut k = vec![0.0; prep.disk.boundary.len()];
            for &i in &prep.rectangle_corners {
                k[i] = 0.5 * std::f64::consts::PI;
            }
            targets.push((Candidate::Rectangle, Some(k)));
        }
        // The disk's Laplacian, factorised once per triangulation for all its targets.
        let mut flatteners = Flatteners::default();
        for (cand, k) in targets {
            let boundary = k.as_deref().map_or(Boundary::MinArea, Boundary::Curvature);
            // Intrinsic Delaunay Laplacian first; the input triangulation's when that one
            // flips a 3D sliver, fails, or is over `RETRY_QC` (see `no_retry`).
            results.extend(flatten_both(&mut flatteners, &prep, boundary, cand, &judge, split_bound));
        }
        // The intrinsic Delaunay factorisation serves this plan's targets only (kept on as the
        // input triangulation's when it is that one, for the cones).
        flatteners.release_delaunay();
        let best = results[first..].iter().filter(|r| r.2.valid).map(|r| r.2.qc).fold(f64::INFINITY, f64::min);
        preps.push((prep, flatteners, best));
    }
    results.extend(native);
    // Too distorted everywhere: cones placed on the disks (best first, see below), cut open
    // and flattened again.
    let within = |r: &Flattening| r.2.valid && r.2.area_distortion <= ctx.max_area_distortion;
    // The cones need only the input triangulation's factorisation, and none is needed when a
    // candidate is within the bound already: the other factors are let go.
    let cones_needed = tris.len() >= MIN_SPLIT_TRIANGLES && !results.iter().any(within);
    if !cones_needed {
        for (_, f, _) in &mut preps {
            f.release_input();
        }
    }
    if cones_needed {
        let target = 1.0 + CONE_TARGET_FRACTION * (ctx.max_area_distortion - 1.0);
        // The disks whose own flattenings had the lowest QC first (the cones mend the area
        // distortion; the QC of the cut they open stays), and no further once one disk's cones
        // are within the bounds (on a ball of kcl_ball-bearing, cones on the cut disk came out
        // at QC 1.0106, and on the hole-filled one, flattened too before, at 1.0136). The disks
        // keep their order for the conformal maps below.
        let mut order: Vec<usize> = (0..preps.len()).collect();
        order.sort_by(|&a, &b| preps[a].2.total_cmp(&preps[b].2));
        for i in order {
            let (prep, flatteners, _) = &mut preps[i];
            if results.iter().any(|r| r.0 == Candidate::Cones && within(r) && r.2.qc <= CONES_ENOUGH_QC) {
                break;
            }
            // The cones' Laplacian is the input triangulation's with the boundary fixed.
            let Some(plain) = flatteners.get(&prep.disk, false) else { continue };
            let Ok(Some(cd)) = place_cones(prep, plain.solver(), target, MAX_PLACED_CONES) else { continue };
            let boundary = Boundary::Scale(&cd.scale);
            results.extend(flatten_both(
                &mut Flatteners::default(),
                &cd.prep,
                boundary,
                Candidate::Cones,
                &judge,
                split_bound,
            ));
        }
    }
    // A poor QC everywhere: the least-squares conformal map of each disk, which measures
    // conformality triangle by triangle.
    let best_qc = results.iter().filter(|r| r.2.valid).map(|r| r.2.qc).fold(f64::INFINITY, f64::min);
    if best_qc > CONFORMAL_FROM {
        for (prep, _, _) in &preps {
            if let Ok(uvv) = lscm(&prep.disk) {
                let (uv, q) = judge(prep, uvv);
                results.push((Candidate::Conformal, uv, q));
            }
        }
    }
    // Candidates within the area distortion bound, when there are any, else every valid one.
    let any_within = results.iter().any(within);
    let eligible = |r: &Flattening| if any_within { within(r) } else { r.2.valid };
    let lowest = results.iter().filter(|r| eligible(r)).min_by(|a, b| a.2.qc.total_cmp(&b.2.qc));
    let (best_qc, best_ad) = lowest.map_or((f64::INFINITY, f64::INFINITY), |r| (r.2.qc, r.2.area_distortion));
    let best = results
        .into_iter()
        .filter(|r| {
            let tie = if r.0 == Candidate::Rectangle { RECTANGLE_QC_TIE } else { QC_TIE };
            eligible(r) && r.2.qc <= best_qc + tie && r.2.area_distortion <= best_ad + AREA_TIE
        })
        .min_by(|a, b| preference(a.0).cmp(&preference(b.0)).then(a.2.qc.total_cmp(&b.2.qc)));
    if let Some((cand, uv, q)) = best {
        let too_distorted = q.area_distortion > ctx.max_area_distortion && splittable;
        if !too_distorted {
            return vec![FlatChart::new(tris.to_vec(), uv, cand, q, level)];
        }
    }
    // Nothing valid, or too distorted: in two, and each half again only while it needs it.
    // Splitting into as many parts as the excess distortion asked (up to 8 at once) assumed the
    // excess shrinks with a part's size; on a torus it does not (the inner and outer sides
    // differ in scale at every size), and a torus minus a disk came out as 10 charts, not 2.
    split_in_two(ctx, tris, Some((topo, &positions)), level)
}

/// Splits the chart in two (geodesic Voronoi regions of two far-apart seeds) and unwraps each
/// half (in parallel, results in half order); a single triangle is laid out directly. Without a
/// topology the triangle list is halved.
fn split_in_two(ctx: &Context, tris: &[u32], topo: Option<(&Topology, &[V3])>, level: u32) -> Vec<FlatChart> {
    if tris.len() == 1 {
        return vec![single(ctx, tris[0], level)];
    }
    let label: Vec<u32> = match topo {
        Some((t, pos)) => split_into(t, pos, 2),
        None => (0..tris.len()).map(|i| u32::from(i >= tris.len() / 2)).collect(),
    };
    let n = label.iter().map(|&l| l as usize + 1).max().unwrap_or(1);
    let mut parts: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (&t, &l) in tris.iter().zip(&label) {
        parts[l as usize].push(t);
    }
    parts.retain(|p| !p.is_empty());
    if parts.len() < 2 {
        let mid = tris.len() / 2;
        parts = vec![tris[..mid].to_vec(), tris[mid..].to_vec()];
    }
    parts.par_iter().map(|p| unwrap_chart(ctx, p, level + 1)).collect::<Vec<_>>().into_iter().flatten().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::UvError;
    use crate::geom::V3;

    /// An open tube of `nu` × `nv` quads, each cut in two along its longer diagonal (each ring
    /// turned by a third of a quad against the one before), radius 1, length `len`.
    fn tube(nu: u32, nv: u32, len: f64) -> (Vec<V3>, Vec<[u32; 3]>) {
        let mut positions = Vec::new();
        for j in 0..=nv {
            for i in 0..nu {
                let a = 2.0 * std::f64::consts::PI * (f64::from(i) + f64::from(j) / 3.0) / f64::from(nu);
                positions.push([a.cos(), a.sin(), len * f64::from(j) / f64::from(nv)]);
            }
        }
        let id = |i: u32, j: u32| j * nu + i % nu;
        let mut tris = Vec::new();
        for j in 0..nv {
            for i in 0..nu {
                tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        (positions, tris)
    }

    /// A short tube with one end filled flattens far over the area bound (its fan's cone takes
    /// the whole end), at a QC that would be retried on the input triangulation: with a split
    /// bound under its area distortion the retry is not made, without one it is, and it does
    /// not bring the area distortion under the bound.
    #[test]
    fn a_candidate_over_the_split_bound_is_not_flattened_again() -> Result<(), UvError> {
        let (positions, tris) = tube(48, 16, 1.0);
        let topo = Topology::build(&tris, &|_, _| false)?;
        let pos: Vec<V3> = topo.vertex_source.iter().map(|&v| positions[v as usize]).collect();
        let p3: Vec<[V3; 3]> = topo.triangles.iter().map(|t| t.map(|v| pos[v as usize])).collect();
        let prep = prepare(&topo, &pos, Diskify::FillAndCut { keep: 1 })?.ok_or(UvError::Internal("no disk".into()))?;
        let judge = |prep: &crate::disk::Prepared, uvv: Vec<V2>| judge(&topo, &p3, prep, uvv);
        let run = |bound: f64| {
            flatten_both(&mut Flatteners::default(), &prep, Boundary::MinArea, Candidate::HoleFill, &judge, bound)
        };
        let both = run(f64::INFINITY);
        assert_eq!(both.len(), 2, "{:?}", both.iter().map(|r| r.2).collect::<Vec<_>>());
        assert!(!no_retry(&both[0].2), "{:?}", both[0].2);
        let bound = 1.2;
        assert!(both.iter().all(|r| r.2.area_distortion > bound), "{:?}", both.iter().map(|r| r.2).collect::<Vec<_>>());
        let one = run(bound);
        assert_eq!(one.len(), 1);
        assert_eq!(one[0].1, both[0].1);
        Ok(())
    }
}
