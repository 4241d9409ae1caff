//! Stitching face meshes into one mesh per shell, solid or face set: vertices are welded by
//! topological identity (a B-rep vertex, the k-th point of an edge's polyline, a cut or pole of
//! the face), never by distance, so a closed shell whose faces all mesh is a closed 2-manifold.
//! Normals are then split where faces meet at more than the crease angle.

use crate::edge_sampler::{EdgeBounds, EdgePolyline};
use crate::face_domain::{surface_prep, Key, SurfacePrep};
use crate::face_mesh::{mesh_face, FaceMesh};
use crate::tangent_tips::Tips;
use crate::MeshError;
use nurbs::{FaceId, Model, ShellId, Vec3};
use rustc_hash::FxHashMap;

/// A triangle mesh of one shape item (a solid, a shell, a face, or a tessellated item).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShellMesh {
    /// The shell, for a mesh of one shell.
    pub shell: Option<ShellId>,
    /// Vertex positions (model units, the part's coordinates). A point where faces meet at a
    /// crease appears once per side of the crease.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals, outward: exact surface normals, averaged only across edges gentler
    /// than the crease angle.
    pub normals: Vec<Vec3>,
    /// Triangles, counter-clockwise seen from outside (the faces' outward side).
    pub triangles: Vec<[u32; 3]>,
    /// The B-rep face of each triangle (empty for tessellated items).
    pub face_of_triangle: Vec<FaceId>,
    /// The face's own surface parameters (u,v) at each triangle corner, in triangle order
    /// (empty for tessellated items): what a UV unwrap can fall back on.
    pub corner_uvs: Vec<[[f64; 2]; 3]>,
    /// The welded vertex of each vertex: vertices split only for normals share it. Triangles
    /// mapped through it form the closed 2-manifold of a closed shell.
    pub welded: Vec<u32>,
    /// Faces that could not be meshed, with the reason.
    pub failures: Vec<(FaceId, MeshError)>,
    /// Faces meshed with a tangent tip of their boundary straightened in (u,v), a last resort
    /// where two of their edges leave a vertex closer together than their chords' sag, so that
    /// the chords cross at every sampling (see ARCHITECTURE.md). Their 3D boundary is the
    /// edges' own.
    pub straightened: Vec<FaceId>,
    /// Largest deviation measured between a triangle and its exact surface (model units).
    pub max_error: f64,
}

impl ShellMesh {
    /// Triangles over welded vertices (see [`ShellMesh::welded`]).
    pub fn welded_triangles(&self) -> Vec<[u32; 3]> {
        self.triangles.iter().map(|t| t.map(|i| self.welded[i as usize])).collect()
    }

    /// Number of welded vertices.
    pub fn welded_count(&self) -> usize {
        self.welded.iter().map(|&w| w as usize + 1).max().unwrap_or(0)
    }

    /// True when every edge of the welded mesh is used by exactly two triangles (a closed
    /// 2-manifold, for a closed shell).
    pub fn is_watertight(&self) -> bool {
        is_every_edge_used_twice(
            self.triangles.iter().map(|t| t.map(|i| self.welded[i as usize])),
            self.triangles.len(),
        )
    }

    /// The position of each welded vertex.
    pub fn welded_positions(&self) -> Vec<Vec3> {
        let mut out = vec![Vec3::ZERO; self.welded_count()];
        for (p, &w) in self.positions.iter().zip(&self.welded) {
            out[w as usize] = *p;
        }
        out
    }
}

/// True when every undirected edge of `triangles` (over any vertex ids: welded vertices, weld
/// keys) is used by exactly two of them, and there is one: they close up into a 2-manifold.
/// `count` is about how many triangles there are.
pub(crate) fn is_every_edge_used_twice<K: Copy + Ord + std::hash::Hash>(
    triangles: impl Iterator<Item = [K; 3]>,
    count: usize,
) -> bool {
    let mut uses: FxHashMap<(K, K), u32> = FxHashMap::default();
    // A closed mesh has 3/2 edges per triangle: reserved, the map is not rehashed as it grows.
    uses.reserve(3 * count / 2 + 1);
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *uses.entry(if a < b { (a, b) } else { (b, a) }).or_default() += 1;
        }
    }
    !uses.is_empty() && uses.values().all(|&n| n == 2)
}

/// Meshes one face, catching a panic inside the triangulation (a library bug on near-degenerate
/// input) so that it fails only this face.
pub(crate) fn mesh_face_isolated(
    model: &Model,
    face: FaceId,
    prep: Option<&Result<SurfacePrep, String>>,
    polylines: &[Option<EdgePolyline>],
    bounds: &EdgeBounds,
    scale: f64,
    tips: Tips,
) -> Result<FaceMesh, MeshError> {
    let f = &model.topology.faces[face.index()];
    let surface =
        f.surface.and_then(|s| model.geometry.surfaces.get(s.index())).map_or("no surface", |s| s.type_name());
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // Prepared once by the caller, or here when it was not.
        let own;
        let prep = match prep {
            Some(p) => p,
            None => {
                own = surface_prep(model, face, scale);
                &own
            }
        };
        mesh_face(model, face, prep.as_ref().map_err(Clone::clone)?, polylines, bounds, scale, tips)
    }));
    let reason = match r {
        Ok(Ok(m)) => match insane_vertex(&m) {
            None => return Ok(m),
            Some(p) => format!(
                "a vertex at {p:?}, or its normal, is past {:e} model units or not finite: damaged geometry",
                nurbs::BBox::MAX_COORDINATE
            ),
        },
        Ok(Err(reason)) => reason,
        Err(_) => "the triangulation panicked".to_string(),
    };
    Err(MeshError::Face { entity: f.entity, surface, reason })
}

/// A position of `m` past [`nurbs::BBox::MAX_COORDINATE`] or not finite, or a position whose
/// normal is not finite. A damaged file's point at 10³⁰⁰ meshed into its faces, and the GLB
/// writer (rightly) refused the whole scene: the faces fail instead, and the rest is written.
fn insane_vertex(m: &FaceMesh) -> Option<Vec3> {
    m.positions.iter().zip(&m.normals).find(|(p, n)| !(nurbs::BBox::is_sane(**p) && n.is_finite())).map(|(p, _)| *p)
}

/// Welds face meshes (each with whether the item uses it reversed) into one mesh, splitting
/// normals at creases sharper than `crease` (radians), and lists the faces whose tips were
/// straightened (the caller sets the failures).
pub(crate) fn weld(faces: &[(FaceId, bool, &FaceMesh)], crease: f64) -> ShellMesh {
    let mut out = ShellMesh::default();
    let mut welded_of: FxHashMap<Key, u32> = FxHashMap::default();
    let mut welded_pos: Vec<Vec3> = Vec::new();
    // Per welded vertex: its normal clusters (normal sum, first normal, output vertex).
    let mut clusters: Vec<Vec<(Vec3, Vec3, u32)>> = Vec::new();
    let cos_crease = crease.cos();
    for &(face, flip, fm) in faces {
        if fm.is_straightened {
            out.straightened.push(face);
        }
        let mut local: Vec<u32> = Vec::with_capacity(fm.keys.len());
        for (i, key) in fm.keys.iter().enumerate() {
            let next = welded_pos.len() as u32;
            let w = *welded_of.entry(*key).or_insert(next);
            if w == next {
                welded_pos.push(fm.positions[i]);
                clusters.push(Vec::new());
            }
            let n = if flip { -fm.normals[i] } else { fm.normals[i] };
            let cl = &mut clusters[w as usize];
            let found = cl.iter_mut().find(|(_, first, _)| first.dot(n) >= cos_crease);
            let v = match found {
                Some((sum, _, v)) => {
                    *sum += n;
                    *v
                }
                None => {
                    let v = out.positions.len() as u32;
                    out.positions.push(welded_pos[w as usize]);
                    out.normals.push(n);
                    out.welded.push(w);
                    cl.push((n, n, v));
                    v
                }
            };
            local.push(v);
        }
        for t in &fm.triangles {
            let mut uv = t.map(|i| {
                let (u, v) = fm.uvs[i as usize];
                [u, v]
            });
            let mut t = t.map(|i| local[i as usize]);
            if flip {
                t.swap(1, 2);
                uv.swap(1, 2);
            }
            out.triangles.push(t);
            out.face_of_triangle.push(face);
            out.corner_uvs.push(uv);
        }
        out.max_error = out.max_error.max(fm.max_error);
    }
    for cl in &clusters {
        for (sum, first, v) in cl {
            out.normals[*v as usize] = sum.try_normalize().unwrap_or(*first);
        }
    }
    out
}

/// Meshes the faces of a shell to the bounds, one after the other; faces that cannot be meshed
/// are reported. (The model-level [`crate::mesh_model`] meshes faces in parallel.) Without the
/// model's retries on finer edges, a face whose boundary chords cross at a tangent tip has the
/// tip straightened at once (see `tangent_tips`).
pub fn mesh_shell(model: &Model, shell: ShellId, polylines: &[Option<EdgePolyline>], bounds: &EdgeBounds) -> ShellMesh {
    let scale = model.model_bbox().diagonal();
    let mut ok: Vec<(FaceId, bool, FaceMesh)> = Vec::new();
    let mut failures = Vec::new();
    for sf in model.topology.shell_faces(shell) {
        match mesh_face_isolated(model, sf.face, None, polylines, bounds, scale, Tips::Straightened) {
            Ok(m) => ok.push((sf.face, !sf.orientation, m)),
            Err(e) => failures.push((sf.face, e)),
        }
    }
    let refs: Vec<(FaceId, bool, &FaceMesh)> = ok.iter().map(|(f, r, m)| (*f, *r, m)).collect();
    let mut mesh = weld(&refs, crate::options::DEFAULT_CREASE_DEGREES.to_radians());
    mesh.shell = Some(shell);
    mesh.failures = failures;
    mesh
}

/// Vertex normals for a triangle soup with shared vertices (a tessellated item without normals):
/// area-weighted face normals, split where triangles meet at more than `crease` (radians).
pub(crate) fn crease_normals(positions: &[Vec3], triangles: &[[u32; 3]], crease: f64) -> ShellMesh {
    let cos_crease = crease.cos();
    let tri_n: Vec<Vec3> = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            (b - a).cross(c - a)
        })
        .collect();
    let mut clusters: Vec<Vec<(Vec3, Vec3, u32)>> = vec![Vec::new(); positions.len()];
    let mut out = ShellMesh::default();
    for (ti, t) in triangles.iter().enumerate() {
        let n = tri_n[ti];
        let unit = n.try_normalize().unwrap_or(Vec3::ZERO);
        let mut nt = [0u32; 3];
        for k in 0..3 {
            let w = t[k] as usize;
            let cl = &mut clusters[w];
            let found = cl.iter_mut().find(|(_, first, _)| first.dot(unit) >= cos_crease || unit == Vec3::ZERO);
            nt[k] = match found {
                Some((sum, _, v)) => {
                    *sum += n;
                    *v
                }
                None => {
                    let v = out.positions.len() as u32;
                    out.positions.push(positions[w]);
                    out.normals.push(unit);
                    out.welded.push(w as u32);
                    cl.push((n, unit, v));
                    v
                }
            };
        }
        out.triangles.push(nt);
    }
    for cl in &clusters {
        for (sum, first, v) in cl {
            out.normals[*v as usize] =
                sum.try_normalize().or(first.try_normalize()).unwrap_or(Vec3::new(0.0, 0.0, 1.0));
        }
    }
    out
}
