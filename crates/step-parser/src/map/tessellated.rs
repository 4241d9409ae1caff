//! AP242 tessellated geometry, read as ready triangles.

use super::{deref, real, Ctx, MapResult, Memo};
use crate::arena::{Args, Entity};
use nurbs::{BBox, MeshId, TriangleMesh, Vec3};
use std::collections::HashMap;

/// Where each coordinate list's points start in the mesh, and how many there are.
type CoordBases = HashMap<u32, (u32, u32)>;

/// Types that are tessellated faces (one STEP face each) or surface sets.
const FACE_TYPES: [&str; 4] =
    ["TRIANGULATED_FACE", "COMPLEX_TRIANGULATED_FACE", "TRIANGULATED_SURFACE_SET", "COMPLEX_TRIANGULATED_SURFACE_SET"];

pub(crate) fn is_tessellated_item(e: &Entity<'_, '_>) -> bool {
    e.is("TESSELLATED_SOLID") || e.is("TESSELLATED_SHELL") || FACE_TYPES.iter().any(|t| e.is(t))
}

fn index_list(l: Args<'_, '_>) -> MapResult<Vec<u32>> {
    l.iter()
        .map(|p| {
            p.int().filter(|&i| i >= 1 && i <= u32::MAX as i64).map(|i| i as u32).ok_or_else(|| "bad index".to_string())
        })
        .collect()
}

impl<'r, 'a> Ctx<'r, 'a> {
    pub fn tessellated(&mut self, e: Entity<'r, 'a>) -> MapResult<MeshId> {
        match self.memoized(e, |cx, e| {
            let a = e.args();
            let mut mesh = TriangleMesh {
                entity: e.id(),
                name: a.get(0).and_then(|p| p.string()).unwrap_or_default(),
                ..Default::default()
            };
            mesh.is_solid = e.is("TESSELLATED_SOLID");
            let mut bases = CoordBases::new();
            if e.is("TESSELLATED_SOLID") || e.is("TESSELLATED_SHELL") {
                let list = a.get(1).and_then(|p| p.list()).ok_or("no items")?;
                for p in list.iter() {
                    let fe = deref(Some(p), "tessellated item")?;
                    if FACE_TYPES.iter().any(|t| fe.is(t)) {
                        if let Err(m) = cx.add_tessellated_face(fe, &mut mesh, &mut bases) {
                            cx.warn(fe, format!("tessellated face skipped: {m}"));
                        }
                    }
                }
            } else {
                cx.add_tessellated_face(e, &mut mesh, &mut bases)?;
            }
            cx.model.topology.meshes.push(mesh);
            Ok(Memo::Mesh(cx.model.topology.meshes.len() as u32 - 1))
        })? {
            Memo::Mesh(i) => Ok(MeshId(i)),
            m => Err(format!("{} is not a tessellated item ({m:?})", e.id())),
        }
    }

    fn add_tessellated_face(
        &mut self,
        e: Entity<'r, 'a>,
        mesh: &mut TriangleMesh,
        bases: &mut CoordBases,
    ) -> MapResult<()> {
        let a = e.args();
        let is_face = e.is("TRIANGULATED_FACE") || e.is("COMPLEX_TRIANGULATED_FACE");
        let coords_e = deref(a.get(1), "coordinates")?;
        let (base, num_points) = match bases.get(&coords_e.slot()) {
            Some(&b) => b,
            None => {
                // COORDINATES_LIST(name, npoints, position_coords)
                let cl = coords_e.args().get(2).and_then(|p| p.list()).ok_or("coordinate list missing")?;
                let base = mesh.positions.len() as u32;
                for p in cl.iter() {
                    let c = p.list().ok_or("coordinate is not a list")?;
                    let v: Vec<f64> = c.iter().map(|x| real(Some(x), "coordinate")).collect::<MapResult<_>>()?;
                    if v.len() != 3 {
                        return Err("coordinate is not 3D".into());
                    }
                    mesh.positions.push(Vec3::new(v[0], v[1], v[2]) * self.scale);
                }
                let b = (base, mesh.positions.len() as u32 - base);
                bases.insert(coords_e.slot(), b);
                b
            }
        };
        // Faces: (name, coordinates, pnmax, normals, geometric_link, pnindex, …);
        // surface sets lack geometric_link.
        let pn_at = if is_face { 5 } else { 4 };
        let pnindex = match a.get(pn_at).and_then(|p| p.list()) {
            Some(l) if !l.is_empty() => index_list(l)?,
            _ => Vec::new(),
        };
        let resolve = |i: u32| -> MapResult<u32> {
            let j = if pnindex.is_empty() { i } else { *pnindex.get(i as usize - 1).ok_or("index outside pnindex")? };
            if j > num_points || j == 0 {
                return Err(format!("point index {j} outside {num_points} coordinates"));
            }
            Ok(j - 1)
        };
        let mut tris = Vec::new();
        let complex = e.is("COMPLEX_TRIANGULATED_FACE") || e.is("COMPLEX_TRIANGULATED_SURFACE_SET");
        if complex {
            if let Some(strips) = a.get(pn_at + 1).and_then(|p| p.list()) {
                for s in strips.iter() {
                    let s = index_list(s.list().ok_or("strip is not a list")?)?;
                    for k in 2..s.len() {
                        let (x, y, z) =
                            if k % 2 == 0 { (s[k - 2], s[k - 1], s[k]) } else { (s[k - 1], s[k - 2], s[k]) };
                        tris.push([x, y, z]);
                    }
                }
            }
            if let Some(fans) = a.get(pn_at + 2).and_then(|p| p.list()) {
                for f in fans.iter() {
                    let f = index_list(f.list().ok_or("fan is not a list")?)?;
                    for k in 2..f.len() {
                        tris.push([f[0], f[k - 1], f[k]]);
                    }
                }
            }
        } else {
            let tl = a.get(pn_at + 1).and_then(|p| p.list()).ok_or("triangles missing")?;
            for t in tl.iter() {
                let t = index_list(t.list().ok_or("triangle is not a list")?)?;
                if t.len() != 3 {
                    return Err("triangle without 3 indices".into());
                }
                tris.push([t[0], t[1], t[2]]);
            }
        }
        // The normals (one for the whole face, or one per point index): writers disagree on the
        // winding of strips and lists, the normals say which side is out.
        let normals: Vec<Vec3> = match a.get(3).and_then(|p| p.list()) {
            Some(l) => l
                .iter()
                .filter_map(|n| {
                    let c = n.list()?;
                    let v: Vec<f64> = c.iter().filter_map(|x| x.real()).collect();
                    (v.len() == 3).then(|| Vec3::new(v[0], v[1], v[2]))
                })
                .collect(),
            None => Vec::new(),
        };
        let normal_of = |t: [u32; 3]| -> Option<Vec3> {
            match normals.len() {
                0 => None,
                1 => Some(normals[0]),
                _ => {
                    let at = |i: u32| normals.get((i as usize).checked_sub(1)?).copied();
                    Some(at(t[0])? + at(t[1])? + at(t[2])?)
                }
            }
        };
        let face = if is_face { mesh.num_faces } else { TriangleMesh::NO_FACE };
        // A point past the largest coordinate a box takes in is a damaged file's: one at 10³⁰⁰
        // made the GLB writer refuse the whole scene. Its triangles go, with a warning.
        let mut dropped = 0usize;
        for t0 in tris {
            let t = [resolve(t0[0])?, resolve(t0[1])?, resolve(t0[2])?];
            if !t.iter().all(|&i| BBox::is_sane(mesh.positions[(base + i) as usize])) {
                dropped += 1;
                continue;
            }
            if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                let mut tri = [base + t[0], base + t[1], base + t[2]];
                if let Some(n) = normal_of(t0) {
                    let p = |i: u32| mesh.positions[i as usize];
                    if (p(tri[1]) - p(tri[0])).cross(p(tri[2]) - p(tri[0])).dot(n) < 0.0 {
                        tri.swap(1, 2);
                    }
                }
                mesh.triangles.push(tri);
                mesh.face_of_triangle.push(face);
            }
        }
        mesh.num_faces += u32::from(is_face);
        if dropped > 0 {
            // A solid with triangles left out has a hole.
            mesh.is_solid = false;
            self.warn(
                e,
                format!(
                    "{dropped} triangle{} left out: a point of {} lies past {:e} model units or is not finite",
                    if dropped == 1 { "" } else { "s" },
                    coords_e.id(),
                    BBox::MAX_COORDINATE
                ),
            );
        }
        Ok(())
    }
}
