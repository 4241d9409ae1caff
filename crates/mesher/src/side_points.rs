//! A mesh with points added on its triangles' sides and its triangles split at them (what a UV
//! atlas asks for to cut a rod's needles apart: `uv::refine`). A point lies on a side, so the
//! surface, and its deviation from the exact one, stay as they were.

use crate::shell_mesh::ShellMesh;
use rustc_hash::FxHashMap;

/// A point on the side from vertex `a` to vertex `b` of a mesh, at `a + t (b − a)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SidePoint {
    /// One end (a vertex of the mesh).
    pub a: u32,
    /// The other end.
    pub b: u32,
    /// The parameter from `a` to `b`, in (0, 1).
    pub t: f64,
}

impl ShellMesh {
    /// The mesh with its triangles replaced by `triangles`, each a piece of the triangle
    /// `parent[i]` with the same winding, over the mesh's vertices (below its vertex count `n`)
    /// and `points` (vertex `n + j` is `points[j]`, whose ends are corners of the parents that
    /// use it). A point's position and normal are interpolated along its side (the normal
    /// normalised), its native (u,v) from its parent's corners, and points at the same place on
    /// one welded side (vertices split for normals) share a welded vertex. A piece that is its
    /// parent keeps the parent's (u,v). Faces, failures, straightened faces and the measured error
    /// are kept.
    /// Returns `None` when the pieces do not fit: a parent or a vertex out of range, or a point
    /// whose ends are not corners of a parent that uses it.
    pub fn with_side_points(&self, points: &[SidePoint], triangles: &[[u32; 3]], parent: &[u32]) -> Option<ShellMesh> {
        let n = self.positions.len() as u32;
        if triangles.len() != parent.len() {
            return None;
        }
        let mut out = ShellMesh {
            triangles: Vec::with_capacity(triangles.len()),
            face_of_triangle: Vec::with_capacity(if self.face_of_triangle.is_empty() { 0 } else { triangles.len() }),
            corner_uvs: Vec::with_capacity(if self.corner_uvs.is_empty() { 0 } else { triangles.len() }),
            ..self.clone()
        };
        // Output vertex per point, welded vertex per (welded ends, parameter).
        let mut vertex_of: Vec<Option<u32>> = vec![None; points.len()];
        let mut welded_of: FxHashMap<(u32, u32, u64), u32> = FxHashMap::default();
        let mut next_welded = self.welded_count() as u32;
        for (&tri, &p) in triangles.iter().zip(parent) {
            let pt = *self.triangles.get(p as usize)?;
            let ends_in_parent =
                |v: u32| v < n || points.get((v - n) as usize).is_some_and(|s| pt.contains(&s.a) && pt.contains(&s.b));
            if !tri.iter().all(|&v| ends_in_parent(v)) {
                return None;
            }
            if let Some(cuv) = self.corner_uvs.get(p as usize) {
                let corner = |v: u32| pt.iter().position(|&c| c == v).map(|k| cuv[k]);
                let uv = if tri == pt {
                    *cuv
                } else {
                    let mut uv = [[0.0; 2]; 3];
                    for (k, &v) in tri.iter().enumerate() {
                        uv[k] = match v.checked_sub(n) {
                            None => corner(v)?,
                            Some(j) => {
                                let s = points[j as usize];
                                let (a, b) = (corner(s.a)?, corner(s.b)?);
                                [a[0] + (b[0] - a[0]) * s.t, a[1] + (b[1] - a[1]) * s.t]
                            }
                        };
                    }
                    uv
                };
                out.corner_uvs.push(uv);
            }
            if let Some(&f) = self.face_of_triangle.get(p as usize) {
                out.face_of_triangle.push(f);
            }
            let mut piece = [0u32; 3];
            for (k, &v) in tri.iter().enumerate() {
                let Some(j) = v.checked_sub(n) else {
                    piece[k] = v;
                    continue;
                };
                piece[k] = match vertex_of[j as usize] {
                    Some(id) => id,
                    None => {
                        let s = points[j as usize];
                        let (a, b) = (s.a as usize, s.b as usize);
                        let (pa, pb) = (self.positions[a], self.positions[b]);
                        let (na, nb) = (self.normals[a], self.normals[b]);
                        out.positions.push(pa + (pb - pa) * s.t);
                        out.normals.push((na * (1.0 - s.t) + nb * s.t).try_normalize().unwrap_or(na));
                        let key = (self.welded[a], self.welded[b], s.t.to_bits());
                        let w = *welded_of.entry(key).or_insert_with(|| {
                            next_welded += 1;
                            next_welded - 1
                        });
                        out.welded.push(w);
                        let id = (out.positions.len() - 1) as u32;
                        vertex_of[j as usize] = Some(id);
                        id
                    }
                };
            }
            out.triangles.push(piece);
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nurbs::Vec3;

    /// A closed tetrahedron whose vertex 3 is split for normals into 3 and 4 (the face 1-2-4
    /// uses the copy).
    fn tetrahedron() -> ShellMesh {
        let p =
            [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1.0)];
        ShellMesh {
            positions: vec![p[0], p[1], p[2], p[3], p[3]],
            normals: vec![Vec3::new(0.0, 0.0, 1.0); 5],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 4]],
            corner_uvs: vec![[[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]]; 4],
            welded: vec![0, 1, 2, 3, 3],
            ..ShellMesh::default()
        }
    }

    #[test]
    fn points_on_a_side_and_its_copy_weld_and_keep_the_shell_closed() {
        let m = tetrahedron();
        assert!(m.is_watertight());
        // The side 1-3 at a third: once on the triangle [0, 1, 3], once on [1, 2, 4] over
        // the copy 4 of vertex 3.
        let points = [SidePoint { a: 1, b: 3, t: 1.0 / 3.0 }, SidePoint { a: 1, b: 4, t: 1.0 / 3.0 }];
        let triangles = [[0, 2, 1], [0, 1, 5], [0, 5, 3], [0, 3, 2], [1, 2, 6], [6, 2, 4]];
        let parent = [0, 1, 1, 2, 3, 3];
        let r = m.with_side_points(&points, &triangles, &parent).expect("fits");
        assert!(r.is_watertight());
        assert_eq!(r.positions[5], r.positions[6]);
        assert_eq!(r.welded[5], r.welded[6]);
        assert_eq!(r.welded_count(), 5);
        // The unsplit triangle keeps its (u,v); the point's is a third of the way along its
        // side in its parent's (u,v): corner 1 at (0,1), corner 3 at (1,0).
        assert_eq!(r.corner_uvs[0], m.corner_uvs[0]);
        let uv = r.corner_uvs[1][2];
        assert!((uv[0] - 1.0 / 3.0).abs() < 1e-12 && (uv[1] - 2.0 / 3.0).abs() < 1e-12, "{uv:?}");
    }

    #[test]
    fn pieces_that_do_not_fit_their_parents_are_refused() {
        let m = tetrahedron();
        let points = [SidePoint { a: 1, b: 3, t: 0.5 }];
        // The point's ends are not corners of triangle 0.
        assert!(m.with_side_points(&points, &[[0, 2, 5]], &[0]).is_none());
        assert!(m.with_side_points(&points, &[[0, 2, 1]], &[9]).is_none());
        assert!(m.with_side_points(&points, &[[0, 2, 7]], &[0]).is_none());
    }
}
