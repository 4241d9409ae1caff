//! Meshing a shell: faces share the edge polylines, and vertices are welded by topological
//! identity (a B-rep vertex, or the k-th point of an edge's polyline), never by distance. A closed
//! shell whose faces all mesh is therefore a closed 2-manifold.
//!
//! **Status:** planar faces only (they get no interior points, as DESIGN.md asks). Other faces
//! are reported as not meshed yet.

use crate::edge_sampler::EdgePolyline;
use crate::MeshError;
use nurbs::{EdgeId, FaceId, Loop, Model, ShellId, Surface, Vec3, VertexId};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};
use std::collections::HashMap;

/// A mesh of one shell.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShellMesh {
    /// The shell.
    pub shell: Option<ShellId>,
    /// Vertex positions (model units).
    pub positions: Vec<Vec3>,
    /// Triangles, counter-clockwise seen from outside the shell (the faces' outward side).
    pub triangles: Vec<[u32; 3]>,
    /// The B-rep face of each triangle.
    pub face_of_triangle: Vec<FaceId>,
    /// Faces that could not be meshed, with the reason.
    pub failures: Vec<(FaceId, MeshError)>,
}

/// Topological identity of a mesh vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Key {
    Vertex(VertexId),
    EdgePoint(EdgeId, u32),
}

/// A loop as mesh-vertex keys and 3D points, in the loop's direction, without the closing repeat.
fn loop_points(model: &Model, lp: &Loop, polylines: &[Option<EdgePolyline>]) -> Result<Vec<(Key, Vec3)>, String> {
    let topo = &model.topology;
    let mut out: Vec<(Key, Vec3)> = Vec::new();
    match lp {
        Loop::Edges(oes) => {
            for oe in oes {
                let e = &topo.edges[oe.edge.index()];
                let pl = polylines
                    .get(oe.edge.index())
                    .and_then(Option::as_ref)
                    .ok_or_else(|| format!("edge {} has no discretisation", e.entity))?;
                let n = pl.points.len();
                let key = |i: usize| {
                    if i == 0 {
                        Key::Vertex(e.start)
                    } else if i == n - 1 {
                        Key::Vertex(e.end)
                    } else {
                        Key::EdgePoint(oe.edge, i as u32)
                    }
                };
                let idx: Vec<usize> = if oe.orientation { (0..n).collect() } else { (0..n).rev().collect() };
                for (j, &i) in idx.iter().enumerate() {
                    // Each edge contributes all but its last point; the next edge starts there.
                    if j + 1 < idx.len() {
                        out.push((key(i), pl.points[i]));
                    }
                }
            }
        }
        Loop::Vertex(v) => out.push((Key::Vertex(*v), topo.vertices[v.index()].point)),
        Loop::Poly(_) => return Err("faceted faces are not meshed yet".into()),
    }
    Ok(out)
}

/// Even-odd point-in-polygon test against every loop.
fn inside(p: (f64, f64), loops: &[Vec<(f64, f64)>]) -> bool {
    let mut odd = false;
    for l in loops {
        let n = l.len();
        for i in 0..n {
            let (a, b) = (l[i], l[(i + 1) % n]);
            if (a.1 > p.1) != (b.1 > p.1) {
                let x = a.0 + (p.1 - a.1) * (b.0 - a.0) / (b.1 - a.1);
                if x > p.0 {
                    odd = !odd;
                }
            }
        }
    }
    odd
}

/// Triangulates one planar face into `mesh`, welding through `index`.
fn mesh_planar_face(
    model: &Model,
    face: FaceId,
    flip: bool,
    polylines: &[Option<EdgePolyline>],
    index: &mut HashMap<Key, u32>,
    mesh: &mut ShellMesh,
) -> Result<(), String> {
    let f = &model.topology.faces[face.index()];
    let s = f.surface.ok_or("no surface")?;
    let Surface::Plane { frame } = &model.geometry.surfaces[s.index()] else {
        return Err(format!("{} faces are not meshed yet", model.geometry.surfaces[s.index()].type_name()));
    };
    let to_uv = |p: Vec3| {
        let d = p - frame.origin;
        (d.dot(frame.x), d.dot(frame.y))
    };
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> = ConstrainedDelaunayTriangulation::new();
    let mut handle_key: HashMap<usize, Key> = HashMap::new();
    let mut key_pos: HashMap<Key, Vec3> = HashMap::new();
    let mut uv_loops = Vec::new();
    for b in &f.bounds {
        let pts = loop_points(model, &b.lp, polylines)?;
        if pts.len() < 3 {
            continue; // a vertex loop or a degenerate loop bounds no area
        }
        let mut handles = Vec::with_capacity(pts.len());
        for (k, p) in &pts {
            let (u, v) = to_uv(*p);
            let h = cdt.insert(Point2::new(u, v)).map_err(|e| format!("point rejected by the triangulation: {e:?}"))?;
            if let Some(old) = handle_key.insert(h.index(), *k) {
                if old != *k {
                    return Err("two boundary points coincide in the plane".into());
                }
            }
            key_pos.insert(*k, *p);
            handles.push(h);
        }
        for i in 0..handles.len() {
            let (a, b) = (handles[i], handles[(i + 1) % handles.len()]);
            if a == b {
                continue;
            }
            if !cdt.can_add_constraint(a, b) {
                return Err("boundary segments cross in the plane".into());
            }
            cdt.add_constraint(a, b);
        }
        uv_loops.push(pts.iter().map(|(_, p)| to_uv(*p)).collect::<Vec<_>>());
    }
    // The face's outward side: the plane normal, flipped by same_sense and the shell's use.
    let reverse = !f.same_sense ^ flip;
    for tri in cdt.inner_faces() {
        let vs = tri.vertices();
        let uv: Vec<(f64, f64)> = vs.iter().map(|v| (v.position().x, v.position().y)).collect();
        let c = ((uv[0].0 + uv[1].0 + uv[2].0) / 3.0, (uv[0].1 + uv[1].1 + uv[2].1) / 3.0);
        if !inside(c, &uv_loops) {
            continue;
        }
        let mut ids = [0u32; 3];
        for (slot, v) in ids.iter_mut().zip(vs.iter()) {
            let key = *handle_key.get(&v.fix().index()).ok_or("interior point in a planar face")?;
            let next = mesh.positions.len() as u32;
            let id = *index.entry(key).or_insert(next);
            if id == next {
                mesh.positions.push(key_pos[&key]);
            }
            *slot = id;
        }
        if reverse {
            ids.swap(1, 2);
        }
        mesh.triangles.push(ids);
        mesh.face_of_triangle.push(face);
    }
    Ok(())
}

/// Meshes the faces of a shell that can be meshed so far (planar ones).
pub fn mesh_shell(model: &Model, shell: ShellId, polylines: &[Option<EdgePolyline>]) -> ShellMesh {
    let mut mesh = ShellMesh { shell: Some(shell), ..ShellMesh::default() };
    let mut index: HashMap<Key, u32> = HashMap::new();
    for sf in model.topology.shell_faces(shell) {
        let entity = model.topology.faces[sf.face.index()].entity;
        // One face never sinks the shell: on an error, or a panic inside the triangulation (a
        // library bug on near-degenerate input), whatever the face added is rolled back.
        let (np, nt) = (mesh.positions.len(), mesh.triangles.len());
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            mesh_planar_face(model, sf.face, !sf.orientation, polylines, &mut index, &mut mesh)
        }));
        let reason = match r {
            Ok(Ok(())) => continue,
            Ok(Err(reason)) => reason,
            Err(_) => "the triangulation panicked".to_string(),
        };
        mesh.positions.truncate(np);
        mesh.triangles.truncate(nt);
        mesh.face_of_triangle.truncate(nt);
        index.retain(|_, v| (*v as usize) < np);
        mesh.failures.push((sf.face, MeshError::Face { entity, reason }));
    }
    mesh
}
