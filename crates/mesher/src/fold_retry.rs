//! Meshing folded faces again on finer edges. A triangle whose interior corner lies closer to a
//! long boundary side than that side's sag turns over whatever the interior does: the crest of
//! a torus is bounded by a circle, its chords cut inside the circle, and the rows of refinement
//! points beside the crest lie outside them in 3D while inside them in (u,v). Neither splits,
//! swaps nor collapses mend that (`unfold`); a finer boundary does, its sag falling with the
//! square of its sides. So a face still folded after unfolding has its edges discretised finer
//! (`EdgeBounds::refined`), as for crossing boundaries, and every face using one of them is
//! meshed again. Refining only the edges at the folded triangles' corners costs a third of the
//! time this takes, but it leaves `occt_trj8_b1` with 135 folded triangles instead of 4: its
//! folds are mended by the face's other edges.
//!
//! Edges are shared, so the faces meshed again are judged together, in groups joined by the
//! edges made finer. A group keeps the finer edges and its new meshes when it then folds fewer
//! times in all, every face of it that meshed before meshes again, and none of its finer edges
//! failed to discretise; otherwise it keeps what it had, and is not tried again.

use crate::edge_prep::EdgePrep;
use crate::edge_sampler::{EdgeBounds, EdgePolyline};
use crate::face_mesh::FaceMesh;
use crate::model_mesh::discretize_all;
use crate::MeshError;
use nurbs::{EdgeId, Model};
use rayon::prelude::*;
use std::collections::{BTreeMap, BTreeSet};

/// One face meshed (with the seconds it took) from the given polylines, by face index.
pub(crate) type MeshOne<'a> = dyn Fn(usize, &[Option<EdgePolyline>]) -> (Result<FaceMesh, MeshError>, f64) + Sync + 'a;

/// The model's edges as meshing has them: polylines by edge index, the bounds each was
/// discretised to, each one's preparation and whether it is sampled to its curve alone (by edge
/// index), and the seconds spent on each.
pub(crate) struct EdgeState<'a> {
    pub polylines: &'a mut [Option<EdgePolyline>],
    pub bounds: &'a mut BTreeMap<EdgeId, EdgeBounds>,
    pub preps: &'a [EdgePrep],
    pub plain_edges: &'a [bool],
    pub seconds: &'a mut BTreeMap<EdgeId, f64>,
}

/// The triangles a face's mesh leaves folded (none for a face that failed).
fn folds_of(r: &Result<FaceMesh, MeshError>) -> usize {
    r.as_ref().map_or(0, |m| m.folds)
}

/// One round: faces still folded have their edges made finer, and each group of faces that
/// gains by it (see the module's doc) keeps the finer edges and its new meshes. `face_edges[i]`
/// are the edges of the face meshed as `meshed[i]`. Faces in `given_up` (whose group gained
/// nothing in an earlier round; the faces of this round's such groups join it) are not tried
/// again. Returns the number of faces that took new meshes.
pub(crate) fn retry_folded(
    model: &Model,
    face_edges: &[Vec<EdgeId>],
    given_up: &mut BTreeSet<usize>,
    meshed: &mut [(Result<FaceMesh, MeshError>, f64)],
    edges: EdgeState,
    mesh_one: &MeshOne,
) -> usize {
    let EdgeState { polylines, bounds: edge_bounds, preps, plain_edges, seconds: edge_seconds } = edges;
    let mut changed: BTreeMap<EdgeId, EdgeBounds> = BTreeMap::new();
    for (i, r) in meshed.iter().enumerate() {
        if !given_up.contains(&i) && r.0.as_ref().is_ok_and(|m| m.folds > 0) {
            // An edge without a polyline (failed, or a degenerate edge its faces take as its
            // vertex) stays as it is.
            for e in face_edges[i].iter().filter(|e| polylines[e.index()].is_some()) {
                if let Some(b) = edge_bounds.get(e) {
                    changed.insert(*e, b.refined());
                }
            }
        }
    }
    if changed.is_empty() {
        return 0;
    }
    // The faces to mesh again, in groups joined by the edges made finer (union-find).
    let redo: Vec<usize> =
        (0..face_edges.len()).filter(|&i| face_edges[i].iter().any(|e| changed.contains_key(e))).collect();
    let mut parent: Vec<usize> = (0..redo.len()).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let mut first_of_edge: BTreeMap<EdgeId, usize> = BTreeMap::new();
    for (k, &i) in redo.iter().enumerate() {
        for e in face_edges[i].iter().filter(|e| changed.contains_key(e)) {
            let j = *first_of_edge.entry(*e).or_insert(k);
            let (a, b) = (root(&mut parent, j), root(&mut parent, k));
            parent[a.max(b)] = a.min(b);
        }
    }
    // The finer polylines, and the faces meshed on them.
    let edges: Vec<(EdgeId, EdgeBounds)> = changed.iter().map(|(e, b)| (*e, *b)).collect();
    let mut trial = polylines.to_vec();
    let mut edge_failed: BTreeSet<EdgeId> = BTreeSet::new();
    for ((e, _), r) in edges.iter().zip(discretize_all(model, &edges, preps, plain_edges, edge_seconds)) {
        match r {
            Ok(p) => trial[e.index()] = Some(p),
            Err(_) => {
                edge_failed.insert(*e);
            }
        }
    }
    let mut again: Vec<(Option<Result<FaceMesh, MeshError>>, f64)> = redo
        .par_iter()
        .map(|&i| {
            let (r, t) = mesh_one(i, &trial);
            (Some(r), t)
        })
        .collect();
    // Each group: kept when it folds fewer times and meshes as many faces.
    let mut groups: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for k in 0..redo.len() {
        let r = root(&mut parent, k);
        groups.entry(r).or_default().push(k);
    }
    let mut taken = 0;
    for members in groups.values() {
        let before: usize = members.iter().map(|&k| folds_of(&meshed[redo[k]].0)).sum();
        let after: usize = members.iter().map(|&k| again[k].0.as_ref().map_or(0, folds_of)).sum();
        // Every face that meshed before meshes again.
        let still_meshed =
            members.iter().all(|&k| meshed[redo[k]].0.is_err() || again[k].0.as_ref().is_some_and(|r| r.is_ok()));
        let edge_ok = members.iter().flat_map(|&k| face_edges[redo[k]].iter()).all(|e| !edge_failed.contains(e));
        for &k in members {
            meshed[redo[k]].1 += again[k].1;
        }
        if !(edge_ok && after < before && still_meshed) {
            given_up.extend(members.iter().map(|&k| redo[k]));
            continue;
        }
        for &k in members {
            let i = redo[k];
            if let Some(r) = again[k].0.take() {
                meshed[i].0 = r;
            }
            for e in face_edges[i].iter().filter(|e| changed.contains_key(e)) {
                polylines[e.index()] = trial[e.index()].clone();
                edge_bounds.insert(*e, changed[e]);
            }
            taken += 1;
        }
    }
    taken
}
