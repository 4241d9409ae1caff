//! `uv` — automatic UV atlases for any triangle mesh: charts from groups (CAD faces) or
//! normal creases, disk topology, Boundary First Flattening, packing into \[0,1\]².
//!
//! The front door is [`unwrap`]: a borrowed [`UvInput`] (positions, triangles, optional
//! per-triangle groups and native (u,v)) and [`UvOptions`] give an owned [`Atlas`] with
//! per-corner (u,v) inside the unit square, the chart of each triangle and per-chart
//! figures ([`ChartInfo`]). [`metrics`] measures any atlas.
//!
//! ```
//! # fn main() -> Result<(), uv::UvError> {
//! let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
//! let triangles = [[0, 1, 2], [0, 2, 3]];
//! let atlas = uv::unwrap(&uv::UvInput::new(&positions, &triangles), &uv::UvOptions::default())?;
//! assert_eq!(atlas.charts.len(), 1);
//! assert_eq!(uv::metrics::flipped_triangles(&atlas.corner_uvs), 0);
//! # Ok(()) }
//! ```
//!
//! # Method
//! 1. **Charts** ([`Candidate`] per chart): vertices are welded by identical position; one
//!    chart per connected piece of a group, or without groups per region grown across
//!    edges flatter than the crease angle. Non-manifold edges and bow-tie vertices are
//!    split, triangles that repeat a vertex become their own (zero-area) charts.
//! 2. **Disk topology**: a disk is flattened as is, and also cut from its cone points
//!    (interior vertices with an angle defect above 1 rad, e.g. a cone's apex) to the
//!    boundary along shortest edge paths, so that a cone develops onto a sector. A genus-0 chart with b ≥ 2 boundary
//!    loops gets these candidates: hole filling (a centroid fan on every loop but the
//!    longest, dropped after flattening), a cut joining all loops along shortest edge
//!    paths, and (b ≥ 3) filling all loops but the two longest and cutting between those
//!    two (a tube with cross holes). When exactly one cut joins two loops, the cut disk is
//!    also flattened as a rectangle (π/2 prescribed at the four copies of the cut's end
//!    points), which gives straight borders even when the cut zigzags a little on an
//!    irregular mesh; a boundary that turns by more than π in all between the corners is not
//!    tried (its straightened sides come out far off the best candidate). A closed genus-0
//!    chart is cut between two far-apart vertices, and is also unwrapped in six sides (its
//!    triangles by the axis and sign their normals lean to most), kept in sides where their QC
//!    and area distortion both come out no worse and one better; a chart of genus
//!    ≥ 1 has its other loops filled and its handles cut along the greedy shortest system of
//!    loops (tree–cotree). The input's native (u,v), scaled per axis to the 3D metric, is a
//!    candidate whenever it is given. When no candidate meets
//!    [`UvOptions::max_area_distortion`], cones are placed on the candidates' disks (the one
//!    whose flattenings had the lowest QC first, until one comes out within the bound) where
//!    the conformal scale factor is largest, cut open to the boundary, and the disk is flattened
//!    with those scale factors on the cut ([`Candidate::Cones`]).
//! 3. **Flattening**: BFF with the minimal-area-distortion boundary condition (u = 0),
//!    intrinsic mollified cotan Laplacian on the intrinsic Delaunay triangulation (edge
//!    flips; the input triangulation's Laplacian when that flips a 3D sliver, fails or has a QC
//!    over 1.02, the lower QC winning, unless the QC is over 1.25 or the area distortion over
//!    the valid bound, which no triangulation mends) factorised once per
//!    disk and triangulation (shared by its free-boundary and rectangle targets and by cone
//!    placement, where each cone is a correction on that factorisation) with faer's sparse
//!    Cholesky (AMD ordering) and reused for every solve, harmonic extension of the closed
//!    boundary curve. Prescribed corner angles add one factorisation of the grounded full
//!    Laplacian (the Neumann problem for the boundary scale factors). Where the best QC is still
//!    over 1.02 (strips of needle triangles), each disk's least-squares conformal map (free
//!    boundary, two pins, `lscm.rs`) is a candidate too ([`Candidate::Conformal`]).
//! 4. **Selection**: among candidates with no flipped or collapsed triangle (a triangle
//!    thinned 1000× relative to its 3D shape counts as collapsed when such triangles carry
//!    more than 10⁻⁴ of the area; a triangle whose (u,v) area share exceeds its 3D share
//!    1000× is inflated, and such triangles may carry at most 1 % of the (u,v) area), a mean area distortion of at most 10 and a boundary
//!    that does not cross itself (a fold of a sliver, aspect < 10⁻⁵ in 3D and in (u,v), does not count; a
//!    few folds are first untangled by moving their vertices to their neighbours' mean), the
//!    lowest area-weighted QC among those within the distortion bound wins; ties (QC within 0.002,
//!    0.01 for the rectangle, area distortion within 0.01) go to native, then rectangle,
//!    then cuts. When nothing is valid, or the winner's area distortion exceeds
//!    [`UvOptions::max_area_distortion`], the chart is split in two (geodesic Voronoi
//!    regions of two far-apart seeds) and each half is unwrapped again, down to single
//!    triangles.
//! 5. **Packing**: one texel density for all charts, rotation to the minimum-area oriented
//!    box (rotating calipers; a chart whose box is over 1.5 times longer than wide and longer
//!    than half the side of a square holding all boxes, a thread's band or a sphere cut at
//!    cones, is also packed cut across its length into pieces no longer than that side, each
//!    keeping its (u,v), kept when that packs 2 % tighter; where such a chart's triangles run
//!    across the cuts (a rod's needles from end to end) and the atlas uses under half of the
//!    square, [`Atlas::splits`] gives the points where the cuts cross them, for the caller to
//!    insert with [`refine`] and unwrap again; an atlas still under 0.6 of the square also
//!    tries its long charts cut from a third of the square's side, kept when that packs 2 %
//!    tighter; then a chart that fills under 0.85
//!    of its box and sets the scale too, a disc or a ring, is tried cut in halves, kept when
//!    that packs 2 % tighter as boxes and as finally packed), skyline bottom-left and (up to
//!    400 charts) MaxRects best-short-side-fit packing in four sort orders with both
//!    orientations per chart, largest global scale by bisection (later orders only when they
//!    beat the best so far), [`UvOptions::padding`] texels between charts. Where the boxes use
//!    less than 60 % of the square (up to 2000 charts), the charts' outlines are packed on a
//!    grid of cells too (a ring's hole takes small charts, discs share their boxes' corners),
//!    kept when that packs them larger. Charts (and split parts) flatten in parallel with
//!    rayon; the output does not depend on the thread count (faer runs sequentially inside a
//!    chart).
//! 6. **Rounding**: no triangle is clockwise in the atlas, in f64 or once the corners are
//!    narrowed to f32. A one-triangle chart is written f32-exact, its apex pushed off the
//!    longest edge by f32 ulps if rounding left it clockwise; a triangle of a larger chart
//!    that the placement's f64 rounding or the narrowing would make clockwise (a sliver a
//!    few f32 ulps thick) is collapsed onto its longest edge (exactly zero area).
//!
//! # Conventions
//! Positions in any unit; angles in radians; (u,v) in \[0,1\]² with counter-clockwise
//! triangles; padding in texels at [`UvOptions::resolution`].
//!
//! # Status
//! Works and is tested on generated meshes (disk, hemisphere, cylinders regular,
//! anisotropic, irregular, with native (u,v) and with cross holes, cone frustum, sphere,
//! torus, plane with holes, annulus, fillet chain, boxes with and without groups, smooth
//! closed part, degenerate/non-manifold input): the hard gates (no flips, no overlapping
//! texels at 1024² and 512², gutter ≥ 4 texels at 1024², inside the square,
//! bit-identical output) and quality bounds. Missing: holomorphic extension (tried; no QC
//! gain on the test meshes, so not kept), a torus flattened whole (its handle cut with cones
//! overlaps itself, so it is split in two and each band gets cones), cut paths steered by a
//! flow field (plain shortest edge paths; the rectangle candidate straightens the borders),
//! rectangles for cone frusta (annular sectors instead), and merging of tangent-continuous
//! groups ([`UvOptions::merge_tangent`] is accepted and ignored). Charts are packed as boxes, so
//! rings and charts cut open at cones leave their holes and notches empty.
#![deny(missing_docs)]
#![forbid(unsafe_code)]
#![deny(rustdoc::broken_intra_doc_links)]

mod bff;
mod buckets;
mod candidates;
mod chart_quality;
mod charts;
mod cones;
mod disk;
mod elongated;
mod error;
mod finish;
mod geom;
mod laplacian;
mod lscm;
mod mesh_topology;
pub mod metrics;
mod native;
mod options;
mod pack;
mod paths;
mod raster_pack;
mod refine;
mod segments;
mod split;
mod union_find;
mod untangle;

use rayon::prelude::*;

pub use error::UvError;
pub use options::{UvInput, UvOptions};
pub use refine::{refine, EdgeSplit, Refined, SidePoint};

/// The group of triangles that belong to no group: charts among them are split at normal
/// creases, as without groups.
pub const UNGROUPED: u32 = u32::MAX;

/// Which method produced a chart's (u,v).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Candidate {
    /// The chart was a disk, flattened directly with BFF.
    Disk,
    /// Inner loops filled with centroid fans, then BFF.
    HoleFill,
    /// Cut along shortest paths joining all boundary loops, then BFF.
    Cut,
    /// Inner loops filled except the two longest, which are joined by a cut, then BFF.
    FillCut,
    /// A single cut between two loops with π/2 prescribed at the cut's four end copies:
    /// the chart becomes a rectangle (straight borders).
    Rectangle,
    /// Closed chart cut between two far-apart vertices, then BFF.
    ClosedCut,
    /// Chart of genus ≥ 1 (a torus) with its loops but the longest filled, cut along the
    /// shortest system of loops through its handles, then BFF.
    HandleCut,
    /// Disk chart cut from its cone points (interior vertices with an angle defect above
    /// 1 rad, e.g. a cone's apex) to the boundary, then BFF.
    ConeCut,
    /// One of the above whose area distortion was too high, with cones placed greedily at
    /// the largest conformal scale factors and cut open to the boundary, then BFF with
    /// those scale factors on the cut (a sphere, a torus band, a deep cap).
    Cones,
    /// A least-squares conformal map (free boundary, two pins) of one of the above disks, tried
    /// where BFF's best QC is over 1.02 (strips of needle triangles).
    Conformal,
    /// The input's native (u,v), scaled per axis to the 3D metric.
    Native,
    /// A single triangle laid out isometrically (the last fallback).
    Triangle,
}

/// Figures of one chart.
#[derive(Debug, Clone, PartialEq)]
pub struct ChartInfo {
    /// Number of triangles.
    pub num_triangles: u32,
    /// The winning method.
    pub candidate: Candidate,
    /// Area-weighted mean quasi-conformal error σ₁/σ₂ (1 = conformal).
    pub qc_mean: f64,
    /// Area-weighted mean max(r, 1/r) of the area ratio, normalised within the chart.
    pub area_distortion: f64,
    /// 3D area of the chart.
    pub area_3d: f64,
    /// (u,v) area of the chart in the atlas.
    pub area_uv: f64,
    /// How many times the input chart was split in two to get this one (0: not split).
    pub split_level: u32,
    /// Which flattened chart this is or is a piece of: a long chart cut across its length for
    /// packing gives pieces with the same number (numbered from 0, in chart order), also when a
    /// piece was flattened again on its own.
    pub flattened: u32,
}

impl Atlas {
    /// How many charts were flattened, counting the pieces a long chart was cut into for
    /// packing as one.
    pub fn flattened_charts(&self) -> usize {
        self.charts.iter().map(|c| c.flattened as usize + 1).max().unwrap_or(0)
    }
}

/// The result of [`unwrap`].
#[derive(Debug, Clone, PartialEq)]
pub struct Atlas {
    /// (u,v) of each triangle corner, inside \[0,1\]²; every triangle counter-clockwise or
    /// of exactly zero area, in f64 and after narrowing to f32.
    pub corner_uvs: Vec<[[f64; 2]; 3]>,
    /// Chart index of each triangle.
    pub chart_of_triangle: Vec<u32>,
    /// Per chart figures.
    pub charts: Vec<ChartInfo>,
    /// Points to insert on edges, where a long chart's triangles run across the cuts between
    /// the pieces it should be packed in (a rod's needles from end to end); empty when there
    /// are none. The atlas is complete without them; a caller that inserts them ([`refine`])
    /// and unwraps the refined mesh again gets pieces that pack tighter.
    pub splits: Vec<EdgeSplit>,
}

/// A cut (long charts' pieces, sparse charts' halves) is kept when it uses this much more of
/// the square than the charts it was cut from.
const CUT_GAIN: f64 = 1.02;

/// Atlases using less of the square than this, finally packed, also try long charts cut
/// from [`WIDER_SHARE`] of the square's side, kept where that packs CUT_GAIN tighter, outlines
/// included. As the only rule (for half the side), a third had let `stepcode_io1`'s strips
/// nest in its rings (0.47 → 0.54) but lost the countersunk screw 0.65 → 0.56 and
/// `occt_trj8_k1` 0.67 → 0.62; as a second try over the 71 files, `stepcode_io1` went 0.473 →
/// 0.542 at 2 texels, `occt_linkrods` 0.599 → 0.618 at 4, `kcl_ball-bearing` 0.504 → 0.510,
/// and no file packed looser.
const WIDER_CUTS_BELOW: f64 = 0.6;
/// The fraction of the square's side from which a long chart is cut in that second try.
const WIDER_SHARE: f64 = 1.0 / 3.0;

/// A long chart's piece takes its own conformal map only where that map's area distortion is
/// at most this over the piece's kept (u,v) (the QC is what it is taken for).
const REFLATTEN_AREA_SLACK: f64 = 1e-2;

/// An atlas that uses less of the square than this asks for points on its long charts'
/// triangles ([`Atlas::splits`]). Over the corpus and fixtures, 73 part atlases asked for
/// points at any fill; the 15 that packed over 10 % tighter refined had all used at most 0.34
/// of the square (a rod 0.19 → 0.84, `occt_bug32314`'s 22 m rods 0.002 → 0.86), and above 0.5
/// the best gain was 8 %, for a second unwrap of the part.
const SPLIT_BELOW: f64 = 0.5;

/// The fraction of the square that placed charts cover.
fn used_of(charts: &[candidates::FlatChart], placements: &[pack::Placement]) -> f64 {
    charts.iter().zip(placements).map(|(c, p)| c.quality.area_uv * p.scale * p.scale).sum()
}

/// What the packer needs of each chart.
fn pack_items(charts: &[candidates::FlatChart]) -> Vec<pack::PackItem<'_>> {
    charts
        .iter()
        .map(|c| pack::PackItem { uv: &c.uv, hull: &c.hull, area_3d: c.quality.area_3d, area_uv: c.quality.area_uv })
        .collect()
}

/// Computes a UV atlas of the mesh. Errors only on invalid input or options, or when the
/// charts cannot fit the square at the requested padding. Runs on a worker of rayon's pool
/// (from outside it, each of the unwrap's parallel sections would wait for a worker to wake).
pub fn unwrap(input: &UvInput, options: &UvOptions) -> Result<Atlas, UvError> {
    rayon::scope(|_| unwrap_in_pool(input, options))
}

/// [`unwrap`], on a worker of the thread pool.
fn unwrap_in_pool(input: &UvInput, options: &UvOptions) -> Result<Atlas, UvError> {
    input.validate()?;
    options.validate()?;
    let seg = charts::segment(input, options.crease_angle);
    let ctx = candidates::Context {
        positions: input.positions,
        welded: &seg.welded,
        native: input.native_uv,
        max_area_distortion: options.max_area_distortion,
    };
    let flat: Vec<candidates::FlatChart> = seg
        .charts
        .par_iter()
        .map(|c| candidates::unwrap_chart(&ctx, c, 0))
        .collect::<Vec<_>>()
        .into_iter()
        .flatten()
        .collect();
    // A (u,v) that is not finite (a bug, or an input beyond what `validate` foresaw) is an
    // error before the packing sizes charts by it: the caller writes the mesh without UVs.
    if let Some(c) = flat.iter().find(|c| c.uv.iter().flatten().flatten().any(|x| !x.is_finite())) {
        let t = c.triangles.first().copied().unwrap_or(0);
        return Err(UvError::Internal(format!("the chart of triangle {t} got a (u,v) that is not finite")));
    }
    let p3 = |t: u32| seg.welded[t as usize].map(|v| input.positions[v as usize]);
    let gap = options.padding / options.resolution as f64;
    // Packs charts; also gives the fraction of the square they cover.
    let pack_all = |charts: &[candidates::FlatChart]| -> Result<(Vec<pack::Placement>, f64), UvError> {
        let items = pack_items(charts);
        let placements = pack::pack(&items, gap).map_err(|e| match e {
            UvError::AtlasFull { num_charts, .. } => {
                UvError::AtlasFull { num_charts, resolution: options.resolution, padding: options.padding }
            }
            other => other,
        })?;
        let used = used_of(charts, &placements);
        Ok((placements, used))
    };
    // Where the boxes leave much of the square empty, the outlines may pack larger; the
    // placements kept and the fraction of the square they cover.
    let by_outline = |charts: &[candidates::FlatChart], boxes: Vec<pack::Placement>| -> (Vec<pack::Placement>, f64) {
        let placements = pack::pack_outlines(&pack_items(charts), gap, &boxes).unwrap_or(boxes);
        let used = used_of(charts, &placements);
        (placements, used)
    };
    let (mut placements, mut used) = pack_all(&flat)?;
    // The charts cut (with the whole chart each piece comes from), when a cut is kept.
    let mut cut_kept: Option<elongated::Cut> = None;
    // Long charts cut into pieces, kept when that packs tighter. More pieces mean more
    // gutters: a cut that does not fit leaves the whole charts, and so does one that packs no
    // more than CUT_GAIN tighter (pieces whose triangles all run the chart's length
    // interleave, each as long as the whole: the same packing up to the bisection's
    // precision, for worse boxes).
    // A piece's own conformal map, where that is valid and distorts area hardly more.
    let reflatten = |piece: &candidates::FlatChart| {
        let bound = piece.quality.area_distortion + REFLATTEN_AREA_SLACK;
        candidates::conformal_alone(&ctx, &piece.triangles, piece.split_level)
            .filter(|alone| alone.quality.area_distortion <= bound)
    };
    let cuts = elongated::cut_elongated(&flat, elongated::MAX_SHARE, &p3, &seg.welded, &reflatten);
    let splits = cuts.splits;
    // Pieces with their own maps first, then the plain ones (the same cut, each piece keeping
    // the chart's (u,v)), which may pack tighter.
    for cut in [cuts.long, cuts.long_plain].into_iter().flatten() {
        if cut_kept.is_some() {
            break;
        }
        if let Some((cut_placements, cut_used)) = pack_all(&cut.0).ok().filter(|c| c.1 > CUT_GAIN * used) {
            (placements, used, cut_kept) = (cut_placements, cut_used, Some(cut));
        }
    }
    let (mut placements, used_outline) = by_outline(cut_kept.as_ref().map_or(&flat, |c| &c.0), placements);
    // Sparse charts (a disc, a ring) also cut in halves, with the long charts cut as above
    // whether or not that was kept alone: kept where that packs CUT_GAIN tighter as boxes
    // (which spares the outline packing of most such cuts) and then as finally packed, since
    // the whole charts' outlines can nest tighter than the halves' (`uv_figures` over the
    // corpus, at 4 and 2 texels: of 75 atlases whose halves packed tighter as boxes, 12 did
    // not as finally packed).
    if let Some(cut) = cuts.with_halves {
        if let Some((boxes, _)) = pack_all(&cut.0).ok().filter(|c| c.1 > CUT_GAIN * used) {
            let (cut_placements, cut_used) = by_outline(&cut.0, boxes);
            if cut_used > CUT_GAIN * used_outline {
                (placements, cut_kept) = (cut_placements, Some(cut));
            }
        }
    }
    // Where the atlas is still poorly used, long charts are also tried cut from a third of the
    // square's side rather than a half, kept where that packs CUT_GAIN tighter as finally packed.
    let mut final_used = used_of(cut_kept.as_ref().map_or(&flat, |c| &c.0), &placements);
    if final_used < WIDER_CUTS_BELOW {
        if let Some(cut) = elongated::cut_long(&flat, WIDER_SHARE, &p3, &reflatten) {
            if let Ok((boxes, _)) = pack_all(&cut.0) {
                let (cut_placements, cut_used) = by_outline(&cut.0, boxes);
                if cut_used > CUT_GAIN * final_used {
                    (placements, cut_kept, final_used) = (cut_placements, Some(cut), cut_used);
                }
            }
        }
    }
    let (flat, flattened) = cut_kept.unwrap_or_else(|| {
        let n = flat.len() as u32;
        (flat, (0..n).collect())
    });
    let splits = if final_used < SPLIT_BELOW { splits } else { Vec::new() };
    let nt = input.triangles.len();
    let mut corner_uvs = vec![[[0.0; 2]; 3]; nt];
    let mut chart_of_triangle = vec![u32::MAX; nt];
    let mut charts = Vec::with_capacity(flat.len());
    for (ci, (c, p)) in flat.iter().zip(&placements).enumerate() {
        let zero_area = |i: usize| {
            let q = p3(c.triangles[i]);
            geom::area3(q[0], q[1], q[2]) == 0.0
        };
        let placed = finish::place(&c.uv, p, &zero_area);
        let mut area_uv = 0.0;
        for (&t, q2) in c.triangles.iter().zip(placed) {
            area_uv += geom::signed_area2(q2[0], q2[1], q2[2]);
            corner_uvs[t as usize] = q2;
            chart_of_triangle[t as usize] = ci as u32;
        }
        charts.push(ChartInfo {
            num_triangles: c.triangles.len() as u32,
            candidate: c.candidate,
            qc_mean: c.quality.qc,
            area_distortion: c.quality.area_distortion,
            area_3d: c.quality.area_3d,
            area_uv,
            split_level: c.split_level,
            flattened: flattened[ci],
        });
    }
    if chart_of_triangle.contains(&u32::MAX) {
        return Err(UvError::Internal("a triangle got no chart".into()));
    }
    Ok(Atlas { corner_uvs, chart_of_triangle, charts, splits })
}
