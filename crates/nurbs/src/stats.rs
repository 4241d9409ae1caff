//! Counts and boxes per part.

use crate::bounds::face_bbox;
use crate::ids::{FaceId, PartId};
use crate::math::BBox;
use crate::model::{Model, ShapeKind};

/// What one part holds, counted once (not per instance).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PartStats {
    /// Solids.
    pub solids: usize,
    /// Shells, including void shells and shells of solids.
    pub shells: usize,
    /// Faces (B-rep faces plus the STEP faces of tessellated items).
    pub faces: usize,
    /// Triangles of tessellated items.
    pub tessellated_triangles: usize,
    /// Box in the part's coordinates.
    pub bbox: BBox,
}

impl Model {
    /// Faces used by a part's items, in order, with repeats when an item is placed twice.
    pub fn part_faces(&self, part: PartId) -> Vec<FaceId> {
        let topo = &self.topology;
        let mut out = Vec::new();
        for item in &self.parts[part.index()].items {
            let shells: Vec<_> = match item.kind {
                ShapeKind::Solid(s) => {
                    let s = &topo.solids[s.index()];
                    std::iter::once(s.outer).chain(s.voids.iter().copied()).collect()
                }
                ShapeKind::Shell(s) => vec![s],
                ShapeKind::Mesh(_) => Vec::new(),
                ShapeKind::Face(f) => {
                    out.push(f);
                    Vec::new()
                }
            };
            for sh in shells {
                out.extend(topo.shell_faces(sh).iter().map(|f| f.face));
            }
        }
        out
    }

    /// Counts and box of one part (its own items only, not its children).
    pub fn part_stats(&self, part: PartId) -> PartStats {
        let topo = &self.topology;
        let mut st = PartStats::default();
        for item in &self.parts[part.index()].items {
            let mut b = BBox::EMPTY;
            match item.kind {
                ShapeKind::Solid(s) => {
                    st.solids += 1;
                    let s = &topo.solids[s.index()];
                    st.shells += 1 + s.voids.len();
                    for sh in std::iter::once(s.outer).chain(s.voids.iter().copied()) {
                        for f in topo.shell_faces(sh) {
                            st.faces += 1;
                            b.union(&face_bbox(&self.geometry, topo, f.face));
                        }
                    }
                }
                ShapeKind::Shell(sh) => {
                    st.shells += 1;
                    for f in topo.shell_faces(sh) {
                        st.faces += 1;
                        b.union(&face_bbox(&self.geometry, topo, f.face));
                    }
                }
                ShapeKind::Face(f) => {
                    st.faces += 1;
                    b.union(&face_bbox(&self.geometry, topo, f));
                }
                ShapeKind::Mesh(m) => {
                    let m = &topo.meshes[m.index()];
                    st.shells += 1;
                    st.solids += usize::from(m.is_solid);
                    st.faces += m.num_faces as usize;
                    st.tessellated_triangles += m.triangles.len();
                    m.positions.iter().for_each(|&p| b.add(p));
                }
            }
            st.bbox.union(&b.transformed(&item.transform));
        }
        st
    }
}

impl Model {
    /// Box of the whole model over every placed instance, in model units, computed per part and
    /// combined up the assembly graph (never enumerating instances). See [`crate::face_bbox`]
    /// for what a face's box covers.
    pub fn model_bbox(&self) -> BBox {
        let (order, pos, children) = self.assembly_order();
        let mut boxes: Vec<BBox> = vec![BBox::EMPTY; self.parts.len()];
        for &p in &order {
            let mut b = self.part_stats(PartId::from_index(p)).bbox;
            for &oi in &children[p] {
                let o = &self.occurrences[oi];
                let c = o.child.index();
                if pos[c] < pos[p] {
                    b.union(&boxes[c].transformed(&o.transform));
                }
            }
            boxes[p] = b;
        }
        let mut out = BBox::EMPTY;
        for r in &self.roots {
            out.union(&boxes[r.index()]);
        }
        out
    }
}
