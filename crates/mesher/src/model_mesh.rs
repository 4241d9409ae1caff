//! Meshing a whole model, or some of its parts: edges first (once each, in parallel), then every
//! face in parallel, then one welded mesh per shape item.

use crate::edge_prep::EdgePrep;
use crate::edge_sampler::{discretize_edge, discretize_prepared, EdgeBounds, EdgePolyline};
use crate::face_mesh::{FaceMesh, CROSSING};
use crate::fold_retry::{retry_folded, EdgeState};
use crate::prepare::Prepared;
use crate::shell_mesh::{crease_normals, is_every_edge_used_twice, mesh_face_isolated, weld, ShellMesh};
use crate::tangent_tips::Tips;
use crate::{MeshError, MeshOptions};
use nurbs::{EdgeId, FaceId, Model, PartId, ShapeKind, Vec3};
use rayon::prelude::*;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The mesh of one shape item of a part.
#[derive(Clone, Debug, PartialEq)]
pub struct ItemMesh {
    /// Index into the part's `items`.
    pub item: usize,
    /// What was meshed.
    pub kind: ShapeKind,
    /// True for a closed shell or a solid: the welded mesh is meant to be a closed 2-manifold.
    pub closed: bool,
    /// The mesh, in the part's coordinates before the item's own placement.
    pub mesh: ShellMesh,
}

/// The meshes of one part.
#[derive(Clone, Debug, PartialEq)]
pub struct PartMesh {
    /// The part.
    pub part: PartId,
    /// The options it was meshed with.
    pub options: MeshOptions,
    /// The absolute chord used (model units).
    pub chord: f64,
    /// One mesh per shape item, in item order (invisible items included).
    pub items: Vec<ItemMesh>,
}

impl PartMesh {
    /// Triangles over all items.
    pub fn triangle_count(&self) -> usize {
        self.items.iter().map(|i| i.mesh.triangles.len()).sum()
    }
    /// Faces that failed, over all items.
    pub fn failures(&self) -> impl Iterator<Item = &(FaceId, MeshError)> {
        self.items.iter().flat_map(|i| i.mesh.failures.iter())
    }
    /// Faces meshed with a tangent tip straightened (see [`ShellMesh::straightened`]), over all
    /// items.
    pub fn straightened(&self) -> impl Iterator<Item = FaceId> + '_ {
        self.items.iter().flat_map(|i| i.mesh.straightened.iter().copied())
    }
    /// Largest deviation measured between a triangle and its exact surface (model units).
    pub fn max_error(&self) -> f64 {
        self.items.iter().map(|i| i.mesh.max_error).fold(0.0, f64::max)
    }
}

/// Seconds spent per phase.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshTimings {
    /// Preparing what does not depend on the tolerances (zero when it was prepared before).
    pub prepare_s: f64,
    /// Edge discretisation.
    pub edges_s: f64,
    /// Face triangulation and refinement.
    pub faces_s: f64,
    /// Welding and normals.
    pub weld_s: f64,
}

/// The meshes of a model. `parts` and `edge_failures` are the same whatever the number of
/// threads; `timings`, `slowest_faces` and `part_seconds` are measurements and vary from run to
/// run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelMesh {
    /// One entry per meshed part, in part order.
    pub parts: Vec<PartMesh>,
    /// Edges that could not be discretised (the faces using them fail too).
    pub edge_failures: Vec<MeshError>,
    /// Time per phase.
    pub timings: MeshTimings,
    /// The slowest faces to mesh (at most [`SLOWEST_KEPT`]), slowest first, with seconds.
    pub slowest_faces: Vec<(FaceId, f64)>,
    /// Per entry of `parts`, the seconds its edges, its faces and its welding took, summed over
    /// them (CPU time across threads, not wall time): a part's share of the work. An edge or a
    /// face that several of the parts use counts for each.
    pub part_seconds: Vec<f64>,
}

/// How many of the slowest faces [`ModelMesh::slowest_faces`] keeps.
pub const SLOWEST_KEPT: usize = 10;

/// Progress of [`mesh_parts`]: faces done out of all faces to mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshProgress {
    /// Faces meshed so far.
    pub done: usize,
    /// Faces to mesh.
    pub total: usize,
}

/// True when every edge of the face meshes, in weld-key space, is used by exactly two triangles.
fn is_closed_in_keys(faces: &[(FaceId, bool, &FaceMesh)]) -> bool {
    let triangles = faces.iter().flat_map(|(_, _, m)| m.triangles.iter().map(|t| t.map(|i| m.keys[i as usize])));
    is_every_edge_used_twice(triangles, faces.iter().map(|(_, _, m)| m.triangles.len()).sum())
}

/// Signed volume enclosed by face meshes with their flips (positive: normals point out), summed
/// about the first vertex so that a part far from the origin keeps its precision.
fn signed_volume(faces: &[(FaceId, bool, &FaceMesh)]) -> f64 {
    let o = faces.iter().find_map(|(_, _, m)| m.positions.first().copied()).unwrap_or_default();
    let mut v = 0.0;
    for (_, flip, m) in faces {
        let mut s = 0.0;
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.positions[i as usize] - o);
            s += a.dot(b.cross(c));
        }
        v += if *flip { -s } else { s };
    }
    v / 6.0
}

/// Whether a face failed because the chords of its boundary cross in (u,v).
fn is_crossing(r: &Result<FaceMesh, MeshError>) -> bool {
    matches!(r, Err(MeshError::Face { reason, .. }) if reason == CROSSING)
}

/// How many times the edges of faces whose boundary chords cross are discretised again: once
/// without the surfaces' normals, then finer (each time a quarter of the chord and half the
/// angle).
const CROSSING_RETRIES: usize = 4;
/// How many times faces still folded are meshed again on finer edges.
const FOLD_RETRIES: usize = 2;

/// Discretises edges in parallel, each to its bounds from its preparation (`preps`, by edge
/// index), on its surfaces unless `plain_edges` (by edge index), adding the seconds each took
/// to `seconds`.
pub(crate) fn discretize_all(
    model: &Model,
    edges: &[(EdgeId, EdgeBounds)],
    preps: &[EdgePrep],
    plain_edges: &[bool],
    seconds: &mut BTreeMap<EdgeId, f64>,
) -> Vec<Result<EdgePolyline, MeshError>> {
    let timed: Vec<(Result<EdgePolyline, MeshError>, f64)> = edges
        .par_iter()
        .map(|(e, b)| {
            let t = Instant::now();
            let on_surfaces = !plain_edges.get(e.index()).copied().unwrap_or(false);
            let r = match preps.get(e.index()) {
                Some(prep) => discretize_prepared(model, *e, b, prep, on_surfaces),
                None => discretize_edge(model, *e, b, &[]),
            };
            (r, t.elapsed().as_secs_f64())
        })
        .collect();
    timed
        .into_iter()
        .zip(edges)
        .map(|((r, t), (e, _))| {
            *seconds.entry(*e).or_default() += t;
            r
        })
        .collect()
}

/// Puts each discretised edge's polyline in its slot and collects the failures.
fn store_polylines(
    results: Vec<Result<EdgePolyline, MeshError>>,
    polylines: &mut [Option<EdgePolyline>],
    failures: &mut Vec<MeshError>,
) {
    for r in results {
        match r {
            Ok(p) => {
                let i = p.edge.index();
                polylines[i] = Some(p);
            }
            Err(e) => failures.push(e),
        }
    }
}

/// A tessellated item's triangles, wound counter-clockwise seen from outside: a closed item
/// (`TESSELLATED_SOLID`) that encloses negative volume is turned over whole. (The reader has
/// already turned each triangle to agree with the file's normals where it gives them.)
fn orient_tessellated(tm: &nurbs::TriangleMesh) -> Vec<[u32; 3]> {
    let p = |i: u32| tm.positions[i as usize];
    // About a point a triangle uses: an unused one may be a damaged file's, left out.
    let o = tm.triangles.first().map_or(Vec3::ZERO, |t| p(t[0]));
    let volume: f64 = tm.triangles.iter().map(|t| (p(t[0]) - o).dot((p(t[1]) - o).cross(p(t[2]) - o))).sum();
    if tm.is_solid && volume < 0.0 {
        tm.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect()
    } else {
        tm.triangles.clone()
    }
}

/// The finer of two bounds, field by field.
fn finer(a: EdgeBounds, b: EdgeBounds) -> EdgeBounds {
    EdgeBounds {
        chord: a.chord.min(b.chord),
        angle: a.angle.min(b.angle),
        max_edge: match (a.max_edge, b.max_edge) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        },
    }
}

/// Meshes the whole model with one set of options. See [`mesh_parts`].
pub fn mesh_model(model: &Model, options: &MeshOptions) -> Result<ModelMesh, MeshError> {
    let parts: Vec<PartId> = (0..model.parts.len()).map(PartId::from_index).collect();
    mesh_parts(model, &parts, &|_| *options, &|_| {})
}

/// Meshes the given parts, each with its own options (`options_of`), reporting progress. A
/// relative chord is taken of each part's bounding-box diagonal. Edges are discretised once,
/// to the finest bounds of the parts using them; faces mesh in parallel, and a face that fails
/// is reported in its item's mesh without stopping the others. Output is the same whatever the
/// number of threads. To mesh a model more than once, prepare it once and call
/// [`mesh_prepared`].
pub fn mesh_parts(
    model: &Model,
    parts: &[PartId],
    options_of: &(dyn Fn(PartId) -> MeshOptions + Sync),
    progress: &(dyn Fn(MeshProgress) + Sync),
) -> Result<ModelMesh, MeshError> {
    // On one worker, preparation included (see `mesh_prepared`).
    rayon::scope(|_| {
        let t = Instant::now();
        let prepared = Prepared::for_parts(model, parts);
        let prepare_s = t.elapsed().as_secs_f64();
        let mut out = mesh_prepared(model, &prepared, parts, options_of, progress)?;
        out.timings.prepare_s = prepare_s;
        Ok(out)
    })
}

/// [`mesh_parts`] with the tolerance-independent work already done ([`Prepared`], made from this
/// model): the result is the same as `mesh_parts` gives, and what `prepared` holds is not redone.
pub fn mesh_prepared(
    model: &Model,
    prepared: &Prepared,
    parts: &[PartId],
    options_of: &(dyn Fn(PartId) -> MeshOptions + Sync),
    progress: &(dyn Fn(MeshProgress) + Sync),
) -> Result<ModelMesh, MeshError> {
    // The whole call runs on one of the thread pool's workers (in place when called from one).
    // Each parallel section entered from outside the pool waits for a worker to wake (64–180 µs
    // measured here), and a call has at least three (edges, faces, welding): 0.2–0.5 ms (on
    // assembly_parts, one part re-tessellated alone went from 1.34 and 1.28 to 1.20 and 1.13
    // of its share of the whole, medians of two alternating runs). From inside, the sections
    // cost no wake-up. `options_of` and `progress` are called on workers.
    rayon::scope(|_| mesh_in_pool(model, prepared, parts, options_of, progress))
}

/// [`mesh_prepared`], on a worker of the thread pool.
fn mesh_in_pool(
    model: &Model,
    prepared: &Prepared,
    parts: &[PartId],
    options_of: &(dyn Fn(PartId) -> MeshOptions + Sync),
    progress: &(dyn Fn(MeshProgress) + Sync),
) -> Result<ModelMesh, MeshError> {
    let topo = &model.topology;
    // Bounds per part, then per face and per edge (the finest of the parts using them).
    let mut plan: Vec<(PartId, MeshOptions, EdgeBounds, Cow<'_, crate::prepare::PartPrep>)> =
        Vec::with_capacity(parts.len());
    for &p in parts {
        let o = options_of(p);
        o.validate()?;
        let prep = prepared.part(model, p);
        let chord = o.absolute_chord(prep.diagonal);
        plan.push((p, o, EdgeBounds { chord, angle: o.angle, max_edge: o.max_edge }, prep));
    }
    let mut face_bounds: BTreeMap<FaceId, (EdgeBounds, f64)> = BTreeMap::new();
    for (_, _, b, prep) in &plan {
        for f in prep.faces() {
            let e = face_bounds.entry(f).or_insert((*b, prep.diagonal));
            e.0 = finer(e.0, *b);
            e.1 = e.1.max(prep.diagonal);
        }
    }
    let mut edge_bounds: BTreeMap<EdgeId, EdgeBounds> = BTreeMap::new();
    for (f, (b, _)) in &face_bounds {
        for e in topo.face_edges(*f) {
            let eb = edge_bounds.entry(e).or_insert(*b);
            *eb = finer(*eb, *b);
        }
    }
    let t0 = Instant::now();
    let edges: Vec<(EdgeId, EdgeBounds)> = edge_bounds.iter().map(|(e, b)| (*e, *b)).collect();
    let mut polylines: Vec<Option<EdgePolyline>> = vec![None; topo.edges.len()];
    let mut out = ModelMesh::default();
    let mut edge_seconds: BTreeMap<EdgeId, f64> = BTreeMap::new();
    // Every edge's preparation, with its surfaces over the whole model, not only over the parts
    // meshed: an edge is discretised the same whichever of its parts is meshed.
    let preps = prepared.edges(model);
    // Per edge, sampled to its curve alone (see the crossing retries below).
    let mut plain_edges = vec![false; topo.edges.len()];
    store_polylines(
        discretize_all(model, &edges, &preps, &plain_edges, &mut edge_seconds),
        &mut polylines,
        &mut out.edge_failures,
    );
    out.timings.edges_s = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let faces: Vec<(FaceId, (EdgeBounds, f64))> = face_bounds.into_iter().collect();
    let total = faces.len();
    let done = AtomicUsize::new(0);
    let step = (total / 200).max(1);
    let mesh_with = |(f, (b, scale)): &(FaceId, (EdgeBounds, f64)), polylines: &[Option<EdgePolyline>], tips| {
        let t = Instant::now();
        let r = mesh_face_isolated(model, *f, prepared.face(*f, *scale), polylines, b, *scale, tips);
        (r, t.elapsed().as_secs_f64())
    };
    let mesh_one = |face: &(FaceId, (EdgeBounds, f64)), polylines: &[Option<EdgePolyline>]| {
        mesh_with(face, polylines, Tips::AsSampled)
    };
    let mut meshed: Vec<(Result<FaceMesh, MeshError>, f64)> = faces
        .par_iter()
        .map(|face| {
            let r = mesh_one(face, &polylines);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if d % step == 0 || d == total {
                progress(MeshProgress { done: d, total });
            }
            r
        })
        .collect();
    // Faces whose boundary chords cross in (u,v): their edges are discretised finer and every
    // face using one of them is meshed again, so that shared edges stay shared.
    let edges_of_faces: Vec<Vec<EdgeId>> = faces.iter().map(|(f, _)| topo.face_edges(*f).collect()).collect();
    for _ in 0..CROSSING_RETRIES {
        let crossing: Vec<usize> = (0..faces.len()).filter(|&i| is_crossing(&meshed[i].0)).collect();
        if crossing.is_empty() {
            break;
        }
        // First the face's edges sampled to their curves alone, the surfaces' normals left out
        // (`edge_twist`): samples added for the turn of a surface can cross a boundary close
        // beside them (a sliver of `occt_bug32596`'s face #161, a few µm wide, met none before).
        // Then finer. Which faces take which is decided before any edge changes.
        let curved = |e: &EdgeId| {
            !plain_edges.get(e.index()).copied().unwrap_or(true)
                && preps.get(e.index()).is_some_and(|p| !p.surfaces.is_empty())
        };
        let to_curves: Vec<bool> = crossing.iter().map(|&i| edges_of_faces[i].iter().any(curved)).collect();
        let mut changed: BTreeMap<EdgeId, EdgeBounds> = BTreeMap::new();
        let mut to_plain: Vec<EdgeId> = Vec::new();
        for (&i, &to_curve) in crossing.iter().zip(&to_curves) {
            for &e in &edges_of_faces[i] {
                if to_curve {
                    if let (true, Some(b)) = (curved(&e), edge_bounds.get(&e)) {
                        changed.entry(e).or_insert(*b);
                        to_plain.push(e);
                    }
                } else if let (Some(b), std::collections::btree_map::Entry::Vacant(slot)) =
                    (edge_bounds.get_mut(&e), changed.entry(e))
                {
                    *b = b.refined();
                    slot.insert(*b);
                }
            }
        }
        for e in to_plain {
            plain_edges[e.index()] = true;
        }
        let changed: Vec<(EdgeId, EdgeBounds)> = changed.into_iter().collect();
        // A failed edge keeps its coarser polyline; the failure is reported.
        store_polylines(
            discretize_all(model, &changed, &preps, &plain_edges, &mut edge_seconds),
            &mut polylines,
            &mut out.edge_failures,
        );
        let redo: Vec<usize> = (0..faces.len())
            .filter(|&i| edges_of_faces[i].iter().any(|e| changed.binary_search_by_key(e, |c| c.0).is_ok()))
            .collect();
        let again: Vec<(Result<FaceMesh, MeshError>, f64)> =
            redo.par_iter().map(|&i| mesh_one(&faces[i], &polylines)).collect();
        for (i, (r, t)) in redo.into_iter().zip(again) {
            meshed[i] = (r, meshed[i].1 + t);
        }
    }
    // Faces whose chords still cross: a last resort, their tangent tips straightened
    // (`tangent_tips`). They keep that in the fold retries.
    let tips: Vec<Tips> =
        meshed.iter().map(|(r, _)| if is_crossing(r) { Tips::Straightened } else { Tips::AsSampled }).collect();
    let straighten: Vec<usize> = (0..faces.len()).filter(|&i| tips[i] == Tips::Straightened).collect();
    let again: Vec<(Result<FaceMesh, MeshError>, f64)> =
        straighten.par_iter().map(|&i| mesh_with(&faces[i], &polylines, Tips::Straightened)).collect();
    for (i, (r, t)) in straighten.into_iter().zip(again) {
        meshed[i] = (r, meshed[i].1 + t);
    }
    // Faces still folded: meshed again on finer edges where that folds less (see `fold_retry`).
    let mut given_up = std::collections::BTreeSet::new();
    for _ in 0..FOLD_RETRIES {
        let taken = retry_folded(
            model,
            &edges_of_faces,
            &mut given_up,
            &mut meshed,
            EdgeState {
                polylines: &mut polylines,
                bounds: &mut edge_bounds,
                preps: &preps,
                plain_edges: &plain_edges,
                seconds: &mut edge_seconds,
            },
            &|i, pl| mesh_with(&faces[i], pl, tips[i]),
        );
        if taken == 0 {
            break;
        }
    }
    let by_face: BTreeMap<FaceId, &Result<FaceMesh, MeshError>> =
        faces.iter().map(|(f, _)| *f).zip(meshed.iter().map(|(r, _)| r)).collect();
    let face_seconds: BTreeMap<FaceId, f64> =
        faces.iter().map(|(f, _)| *f).zip(meshed.iter().map(|(_, t)| *t)).collect();
    let mut slow: Vec<(FaceId, f64)> = face_seconds.iter().map(|(f, t)| (*f, *t)).collect();
    slow.sort_by(|a, b| b.1.total_cmp(&a.1));
    slow.truncate(SLOWEST_KEPT);
    out.slowest_faces = slow;
    out.timings.faces_s = t1.elapsed().as_secs_f64();

    let meshing_seconds: Vec<f64> = plan
        .iter()
        .map(|(_, _, _, prep)| {
            let mut faces: Vec<FaceId> = prep.faces().collect();
            faces.sort();
            faces.dedup();
            let mut edges: Vec<EdgeId> = faces.iter().flat_map(|f| model.topology.face_edges(*f)).collect();
            edges.sort();
            edges.dedup();
            faces.iter().filter_map(|f| face_seconds.get(f)).sum::<f64>()
                + edges.iter().filter_map(|e| edge_seconds.get(e)).sum::<f64>()
        })
        .collect();
    let t2 = Instant::now();
    let welded: Vec<(PartMesh, f64)> = plan
        .par_iter()
        .map(|(p, o, b, prep)| {
            let t = Instant::now();
            let part = &model.parts[p.index()];
            let items = part
                .items
                .iter()
                .enumerate()
                .map(|(i, item)| {
                    let groups = &prep.items[i];
                    let closed = groups.first().is_some_and(|g| g.outward.is_some());
                    let mesh = match item.kind {
                        ShapeKind::Mesh(m) => {
                            let tm = &topo.meshes[m.index()];
                            crease_normals(&tm.positions, &orient_tessellated(tm), o.crease_angle)
                        }
                        _ => {
                            let mut ok = Vec::with_capacity(groups.iter().map(|g| g.faces.len()).sum());
                            let mut failures = Vec::new();
                            for group in groups {
                                let start = ok.len();
                                let mut complete = true;
                                for (f, flip) in &group.faces {
                                    match by_face.get(f) {
                                        Some(Ok(m)) => ok.push((*f, *flip, m)),
                                        Some(Err(e)) => {
                                            complete = false;
                                            failures.push((*f, e.clone()));
                                        }
                                        None => complete = false,
                                    }
                                }
                                // A complete closed shell that encloses its volume the wrong way
                                // (an exporter's inverted shell or void) is turned over whole.
                                if let (true, Some(outward)) = (complete, group.outward) {
                                    let v = signed_volume(&ok[start..]);
                                    let scale = ok[start..]
                                        .iter()
                                        .flat_map(|(_, _, m)| m.positions.iter())
                                        .fold(nurbs::BBox::default(), |mut b, p| {
                                            b.add(*p);
                                            b
                                        })
                                        .diagonal();
                                    let closed = is_closed_in_keys(&ok[start..]);
                                    if closed && v.abs() > 1e-9 * scale.powi(3) && (v > 0.0) != outward {
                                        for e in &mut ok[start..] {
                                            e.1 = !e.1;
                                        }
                                    }
                                }
                            }
                            let mut sm = weld(&ok, o.crease_angle);
                            sm.failures = failures;
                            if let ShapeKind::Shell(s) = item.kind {
                                sm.shell = Some(s);
                            }
                            sm
                        }
                    };
                    let closed = closed || matches!(item.kind, ShapeKind::Mesh(m) if topo.meshes[m.index()].is_solid);
                    ItemMesh { item: i, kind: item.kind, closed, mesh }
                })
                .collect();
            (PartMesh { part: *p, options: *o, chord: b.chord, items }, t.elapsed().as_secs_f64())
        })
        .collect();
    out.part_seconds = welded.iter().zip(&meshing_seconds).map(|((_, w), m)| w + m).collect();
    out.parts = welded.into_iter().map(|(pm, _)| pm).collect();
    out.timings.weld_s = t2.elapsed().as_secs_f64();
    Ok(out)
}
