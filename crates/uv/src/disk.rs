//! Disk-ification of a chart: hole filling (a centroid fan per filled loop), cuts joining
//! the remaining boundary loops along shortest paths, and a cut through a closed genus-0
//! chart between two far-apart vertices. The result is a [`DiskMesh`] plus the map from
//! the chart's corners to the disk's vertices.

use rustc_hash::FxHashSet;
use std::f64::consts::PI;

use crate::bff::DiskMesh;
use crate::error::UvError;
use crate::geom::{dist3, V3};
use crate::laplacian::Intrinsic;
use crate::mesh_topology::{HalfEdge, Topology};
use crate::paths::{farthest, path_edges, Graph, Search};

/// How to make a chart a disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Diskify {
    /// The chart is a disk already.
    AsIs,
    /// Fill every loop except the `keep` longest, then cut to join the kept loops.
    FillAndCut {
        /// Number of (longest) loops kept open.
        keep: usize,
    },
    /// Closed genus-0 chart: cut along the shortest path between two far vertices.
    ClosedCut,
    /// Chart of genus ≥ 1 (a torus, a part with a through hole): every loop but the longest
    /// is filled, then the handles are cut along the shortest system of loops through the
    /// boundary (or a root vertex when there is none): a tree–cotree decomposition.
    HandleCut,
    /// Disk chart with strongly curved interior vertices (cone apexes): cut along shortest
    /// paths from each of them to the boundary (or to an earlier cut), so that the curvature
    /// lands on the boundary — a cone's side then develops onto a circular sector.
    ConeCut,
}

/// Interior vertices whose angle defect |2π − Σθ| exceeds this are cone points.
const CONE_DEFECT: f64 = 1.0;
/// Most cone points cut open (the largest defects).
const MAX_CONES: usize = 8;

/// A disk built from a chart.
pub(crate) struct Prepared {
    /// The disk to flatten (may hold extra filler vertices and triangles after the chart's).
    pub disk: DiskMesh,
    /// Disk vertex of every chart corner (`3 * t + k`).
    pub chart_corner: Vec<u32>,
    /// For a single cut between two loops: the boundary positions (indices into
    /// `disk.boundary`) of the four copies of the cut's end points, in loop order — the
    /// corners of a rectangle. Empty otherwise.
    pub rectangle_corners: Vec<usize>,
}

fn loop_length(topo: &Topology, positions: &[V3], lp: &[HalfEdge]) -> f64 {
    lp.iter().map(|&h| dist3(positions[topo.start(h) as usize], positions[topo.end(h) as usize])).sum()
}

fn no_seam(_: u32, _: u32) -> bool {
    false
}

/// Builds the disk. `positions` are indexed by the chart topology's local vertices.
/// Returns `Ok(None)` when the method does not yield a disk for this chart.
pub(crate) fn prepare(topo: &Topology, positions: &[V3], how: Diskify) -> Result<Option<Prepared>, UvError> {
    let nt = topo.triangles.len();
    let mut pos = positions.to_vec();
    let mut tris = topo.triangles.clone();
    let mut closed_cut = false;
    let handles = how == Diskify::HandleCut;
    match how {
        Diskify::AsIs => {}
        Diskify::ConeCut => {
            if !topo.is_disk() {
                return Ok(None);
            }
            let Some(seams) = cone_seams(topo, positions) else { return Ok(None) };
            let seam = |a: u32, b: u32| seams.contains(&(a.min(b), a.max(b)));
            let cut = Topology::build(&topo.triangles, &seam)?;
            let cpos: Vec<V3> = cut.vertex_source.iter().map(|&v| positions[v as usize]).collect();
            return Ok(finish(cut, cpos, nt, &[]));
        }
        Diskify::ClosedCut => closed_cut = true,
        Diskify::FillAndCut { .. } | Diskify::HandleCut => {
            let keep = if let Diskify::FillAndCut { keep } = how { keep } else { 1 };
            let mut order: Vec<(f64, usize)> =
                topo.loops.iter().enumerate().map(|(i, l)| (loop_length(topo, positions, l), i)).collect();
            order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            for &(_, li) in order.iter().skip(keep.max(1)) {
                let lp = &topo.loops[li];
                // Centroid of the loop polygon, weighted by edge length.
                let (mut c, mut w) = ([0.0; 3], 0.0);
                for &h in lp {
                    let (a, b) = (positions[topo.start(h) as usize], positions[topo.end(h) as usize]);
                    let l = dist3(a, b);
                    for d in 0..3 {
                        c[d] += 0.5 * l * (a[d] + b[d]);
                    }
                    w += l;
                }
                if w <= 0.0 || w.is_nan() {
                    return Ok(None);
                }
                let cv = pos.len() as u32;
                pos.push(c.map(|x| x / w));
                for &h in lp {
                    tris.push([topo.end(h), topo.start(h), cv]);
                }
            }
        }
    }
    let (filled, fpos) = if tris.len() == nt {
        (topo.clone(), pos)
    } else {
        let f = Topology::build(&tris, &no_seam)?;
        let fp: Vec<V3> = f.vertex_source.iter().map(|&v| pos[v as usize]).collect();
        (f, fp)
    };

    // Seams on the filled topology's local vertices.
    let mut seams: FxHashSet<(u32, u32)> = FxHashSet::default();
    let mut endpoints: Vec<u32> = Vec::new();
    let need_join = filled.loops.len() > 1;
    if handles {
        if filled.genus() < 1 || need_join {
            return Ok(None);
        }
        let Some(h) = handle_seams(&filled, &fpos) else { return Ok(None) };
        seams = h;
    } else if need_join || (closed_cut && filled.loops.is_empty()) {
        let graph = Graph::new(filled.num_vertices(), &filled.interior_vertex_pairs(), &fpos);
        let (mut dist, mut pred) = (Vec::new(), Vec::new());
        if need_join {
            let mut loop_of = vec![u32::MAX; filled.num_vertices()];
            let mut lengths: Vec<(f64, usize)> = Vec::new();
            for (i, lp) in filled.loops.iter().enumerate() {
                for &h in lp {
                    loop_of[filled.start(h) as usize] = i as u32;
                }
                lengths.push((loop_length(&filled, &fpos, lp), i));
            }
            lengths.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            let root = lengths[0].1;
            let mut joined = vec![false; filled.loops.len()];
            joined[root] = true;
            let mut sources: Vec<u32> = filled.loops[root].iter().map(|&h| filled.start(h)).collect();
            for _ in 1..filled.loops.len() {
                let target = graph.dijkstra(
                    &sources,
                    &|v| loop_of[v as usize] != u32::MAX && !joined[loop_of[v as usize] as usize],
                    &mut dist,
                    &mut pred,
                );
                let Some(t) = target else { return Ok(None) };
                let path = path_edges(&pred, t);
                if filled.loops.len() == 2 {
                    endpoints.push(t);
                    endpoints.push(path.last().map_or(t, |e| e.0));
                }
                for (a, b) in path {
                    seams.insert((a.min(b), a.max(b)));
                    sources.push(a);
                    sources.push(b);
                }
                let li = loop_of[t as usize] as usize;
                joined[li] = true;
                sources.extend(filled.loops[li].iter().map(|&h| filled.start(h)));
                sources.sort_unstable();
                sources.dedup();
            }
        } else {
            graph.dijkstra(&[0], &|_| false, &mut dist, &mut pred);
            let Some(a) = farthest(&dist) else { return Ok(None) };
            graph.dijkstra(&[a], &|_| false, &mut dist, &mut pred);
            let Some(b) = farthest(&dist) else { return Ok(None) };
            if a == b {
                return Ok(None);
            }
            for (x, y) in path_edges(&pred, b) {
                seams.insert((x.min(y), x.max(y)));
            }
        }
    }
    let cut = if seams.is_empty() {
        filled
    } else {
        let seam = |a: u32, b: u32| seams.contains(&(a.min(b), a.max(b)));
        let cut = Topology::build(&filled.triangles, &seam)?;
        let cpos: Vec<V3> = cut.vertex_source.iter().map(|&v| fpos[v as usize]).collect();
        return Ok(finish(cut, cpos, nt, &endpoints));
    };
    Ok(finish(cut, fpos, nt, &[]))
}

/// Seams cutting every handle of a connected chart with at most one boundary loop: the
/// greedy shortest system of loops (Erickson & Whittlesey 2005). A shortest-path tree grows
/// from the boundary (or from vertex 0 of a closed chart); a spanning tree of the dual takes
/// the edges not in it, longest loops first; each edge left over closes one loop with the
/// tree, and those loops are the seams. `None` when the count of loops is not 2·genus.
fn handle_seams(topo: &Topology, positions: &[V3]) -> Option<FxHashSet<(u32, u32)>> {
    let nv = topo.num_vertices();
    let graph = Graph::new(nv, &topo.interior_vertex_pairs(), positions);
    let mut roots: Vec<u32> = topo.loops.iter().flatten().map(|&h| topo.start(h)).collect();
    if roots.is_empty() {
        roots.push(0);
    }
    roots.sort_unstable();
    roots.dedup();
    let (mut dist, mut pred) = (Vec::new(), Vec::new());
    graph.dijkstra(&roots, &|_| false, &mut dist, &mut pred);
    let in_tree = |a: u32, b: u32| pred[a as usize] == b || pred[b as usize] == a;
    // Dual edges (interior edges off the tree), longest loop first.
    let mut dual: Vec<(f64, usize)> = Vec::new();
    for (i, &(t, k, _, _)) in topo.interior.iter().enumerate() {
        let tri = topo.triangles[t as usize];
        let (a, b) = (tri[k as usize], tri[(k as usize + 1) % 3]);
        if !in_tree(a, b) {
            let len = dist[a as usize] + dist[b as usize] + dist3(positions[a as usize], positions[b as usize]);
            if !len.is_finite() {
                return None;
            }
            dual.push((len, i));
        }
    }
    dual.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    let mut faces = crate::union_find::UnionFind::new(topo.triangles.len());
    let mut seams = FxHashSet::default();
    let mut loops = 0i64;
    for &(_, i) in &dual {
        let (ta, k, tb, _) = topo.interior[i];
        if faces.find(ta) != faces.find(tb) {
            faces.union(ta, tb);
            continue;
        }
        loops += 1;
        let tri = topo.triangles[ta as usize];
        let (a, b) = (tri[k as usize], tri[(k as usize + 1) % 3]);
        seams.insert((a.min(b), a.max(b)));
        for v in [a, b] {
            for (x, y) in path_edges(&pred, v) {
                seams.insert((x.min(y), x.max(y)));
            }
        }
    }
    (loops == 2 * topo.genus()).then_some(seams)
}

/// Seams joining the cone points of a disk chart to its boundary: repeated multi-source
/// shortest paths from the boundary and the seams so far to the nearest remaining cone.
/// `None` when the chart has no cone point.
fn cone_seams(topo: &Topology, positions: &[V3]) -> Option<FxHashSet<(u32, u32)>> {
    let nv = topo.num_vertices();
    let mut on_boundary = vec![false; nv];
    for lp in &topo.loops {
        for &h in lp {
            on_boundary[topo.start(h) as usize] = true;
        }
    }
    let sums = Intrinsic::new(positions, &topo.triangles).angle_sums(&topo.triangles, nv);
    let mut cones: Vec<(f64, u32)> = (0..nv)
        .filter(|&v| !on_boundary[v])
        .map(|v| ((2.0 * PI - sums[v]).abs(), v as u32))
        .filter(|&(d, _)| d > CONE_DEFECT)
        .collect();
    if cones.is_empty() {
        return None;
    }
    cones.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    cones.truncate(MAX_CONES);
    let cones: Vec<u32> = cones.iter().map(|&(_, v)| v).collect();
    seams_to_boundary(topo, positions, &cones)
}

/// Seams joining the given interior vertices of a disk to its boundary: repeated
/// multi-source shortest paths from the boundary and the seams so far to the nearest
/// remaining vertex. `None` when one cannot be reached.
pub(crate) fn seams_to_boundary(topo: &Topology, positions: &[V3], cones: &[u32]) -> Option<FxHashSet<(u32, u32)>> {
    let nv = topo.num_vertices();
    let mut is_cone = vec![false; nv];
    for &v in cones {
        is_cone[v as usize] = true;
    }
    let graph = Graph::new(nv, &topo.interior_vertex_pairs(), positions);
    let mut search = Search::new(nv);
    for v in topo.loops.iter().flatten().map(|&h| topo.start(h)) {
        search.add_source(v);
    }
    let mut seams = FxHashSet::default();
    for _ in 0..cones.len() {
        // Resumed with each seam's vertices as sources: one search in all, where one from
        // scratch per cone was a third of the cone placement's instructions (occt_bug28414).
        let t = graph.resume(&mut search, &|v| is_cone[v as usize])?;
        is_cone[t as usize] = false;
        for (a, b) in path_edges(&search.pred, t) {
            seams.insert((a.min(b), a.max(b)));
            search.add_source(a);
            search.add_source(b);
        }
    }
    Some(seams)
}

pub(crate) fn finish(topo: Topology, positions: Vec<V3>, nt: usize, endpoints: &[u32]) -> Option<Prepared> {
    if !topo.is_disk() {
        return None;
    }
    let chart_corner = topo.corner_vertex[..3 * nt].to_vec();
    let mut rectangle_corners: Vec<usize> = topo.loops[0]
        .iter()
        .enumerate()
        .filter(|(_, h)| endpoints.contains(&topo.vertex_source[topo.start(**h) as usize]))
        .map(|(i, _)| i)
        .collect();
    if rectangle_corners.len() != 4 || endpoints.len() != 2 || endpoints[0] == endpoints[1] {
        rectangle_corners.clear();
    }
    let boundary = topo.loops[0].iter().map(|h| (h.tri, h.slot)).collect();
    Some(Prepared {
        disk: DiskMesh { positions, triangles: topo.triangles, boundary },
        chart_corner,
        rectangle_corners,
    })
}
