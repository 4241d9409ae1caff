//! What meshing needs that does not depend on the tolerances, built once per model and reused by
//! every re-tessellation: per part its shells (faces with the flips the items use them with), its
//! faces and its size; per face its surface's parameter domain, poles and closed directions; per
//! edge the curved surfaces it lies on, its parameter range and its start's feet on those
//! surfaces (`edge_prep`).

use crate::edge_prep::{edge_preps, EdgePrep};
use crate::face_domain::{surface_prep, SurfacePrep};
use nurbs::{FaceId, Model, PartId, ShapeKind};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::sync::OnceLock;

/// The faces of one shell of an item, each with whether the item uses it reversed, and the sign
/// its enclosed volume must have when the shell is closed (`Some(true)`: outward, an outer shell;
/// `Some(false)`: a void, whose faces point into the void, away from the material). An item's
/// first group is its outer shell.
#[derive(Clone, Debug)]
pub(crate) struct ShellGroup {
    pub faces: Vec<(FaceId, bool)>,
    pub outward: Option<bool>,
}

/// The shells of a shape item (none for a tessellated item).
pub(crate) fn shell_groups(model: &Model, kind: ShapeKind) -> Vec<ShellGroup> {
    let topo = &model.topology;
    let group = |s: nurbs::ShellId, flip: bool, outward: bool| ShellGroup {
        faces: topo.shell_faces(s).iter().map(|sf| (sf.face, !sf.orientation ^ flip)).collect(),
        outward: topo.shells[s.index()].is_closed.then_some(outward),
    };
    match kind {
        ShapeKind::Solid(so) => {
            let so = &topo.solids[so.index()];
            std::iter::once(group(so.outer, false, true))
                .chain(so.voids.iter().map(|v| group(*v, true, false)))
                .collect()
        }
        ShapeKind::Shell(s) => vec![group(s, false, true)],
        ShapeKind::Face(f) => vec![ShellGroup { faces: vec![(f, false)], outward: None }],
        ShapeKind::Mesh(_) => Vec::new(),
    }
}

/// The counts of a model's edges, vertices, curves and surfaces.
fn shape_of(model: &Model) -> [usize; 4] {
    let (t, g) = (&model.topology, &model.geometry);
    [t.edges.len(), t.vertices.len(), g.curves.len(), g.surfaces.len()]
}

/// One part, prepared.
#[derive(Clone, Debug)]
pub(crate) struct PartPrep {
    /// The part's bounding-box diagonal (model units), the length a relative chord is taken of.
    pub diagonal: f64,
    /// Per shape item, its shells.
    pub items: Vec<Vec<ShellGroup>>,
}

impl PartPrep {
    /// `model_diagonal` holds the model's bounding-box diagonal (at least 1) once a part
    /// without a box of its own (an assembly's, or one of a single point) has needed it: the
    /// model's box is every part's box again, and `assembly_parts`' 7 assemblies each measured
    /// it (4.7 % of its conversion's instructions).
    fn new(model: &Model, part: PartId, model_diagonal: &OnceLock<f64>) -> PartPrep {
        let diag = model.part_stats(part).bbox.diagonal();
        let diagonal = if diag.is_finite() && diag > 0.0 {
            diag
        } else {
            *model_diagonal.get_or_init(|| model.model_bbox().diagonal().max(1.0))
        };
        let items = model.parts[part.index()].items.iter().map(|i| shell_groups(model, i.kind)).collect();
        PartPrep { diagonal, items }
    }

    /// The part's faces (a face in several shells of the part comes once per shell).
    pub fn faces(&self) -> impl Iterator<Item = FaceId> + '_ {
        self.items.iter().flatten().flat_map(|g| g.faces.iter().map(|(f, _)| *f))
    }
}

/// The tolerance-independent preparation of a model's parts: build it once with
/// [`Prepared::new`] and pass it to every [`crate::mesh_prepared`] call, so that re-tessellating
/// (the whole model, one part, a level of detail) does not redo it. Parts and faces it does not
/// cover are prepared on the fly.
#[derive(Clone, Debug, Default)]
pub struct Prepared {
    parts: BTreeMap<PartId, PartPrep>,
    faces: BTreeMap<FaceId, (f64, Result<SurfacePrep, String>)>,
    /// Per edge (by index), over the whole model: its surfaces, range and start's feet.
    edges: Vec<EdgePrep>,
    /// The model's counts of edges, vertices, curves and surfaces: a `Prepared` of another
    /// model is not taken for this one's (its edges' ranges would be on other curves).
    shape: [usize; 4],
}

impl Prepared {
    /// Prepares every part of the model (faces in parallel).
    pub fn new(model: &Model) -> Prepared {
        let parts: Vec<PartId> = (0..model.parts.len()).map(PartId::from_index).collect();
        Prepared::for_parts(model, &parts)
    }

    /// Prepares the given parts only.
    pub fn for_parts(model: &Model, parts: &[PartId]) -> Prepared {
        let parts: BTreeMap<PartId, PartPrep> = {
            let model_diagonal = OnceLock::new();
            parts.par_iter().map(|&p| (p, PartPrep::new(model, p, &model_diagonal))).collect()
        };
        // A face used by several parts is prepared at the largest of their sizes.
        let mut scale: BTreeMap<FaceId, f64> = BTreeMap::new();
        for pp in parts.values() {
            for f in pp.faces() {
                let s = scale.entry(f).or_insert(pp.diagonal);
                *s = s.max(pp.diagonal);
            }
        }
        let scale: Vec<(FaceId, f64)> = scale.into_iter().collect();
        let faces = scale.par_iter().map(|&(f, s)| (f, (s, surface_prep(model, f, s)))).collect();
        // The edges of those faces.
        let mut wanted = vec![false; model.topology.edges.len()];
        for e in scale.iter().flat_map(|&(f, _)| model.topology.face_edges(f)) {
            if let Some(w) = wanted.get_mut(e.index()) {
                *w = true;
            }
        }
        Prepared { parts, faces, edges: edge_preps(model, &wanted), shape: shape_of(model) }
    }

    /// True when the part was prepared.
    pub fn covers(&self, part: PartId) -> bool {
        self.parts.contains_key(&part)
    }

    /// A part's preparation, made now when it was not prepared.
    pub(crate) fn part(&self, model: &Model, part: PartId) -> std::borrow::Cow<'_, PartPrep> {
        match self.parts.get(&part) {
            Some(p) => std::borrow::Cow::Borrowed(p),
            None => std::borrow::Cow::Owned(PartPrep::new(model, part, &OnceLock::new())),
        }
    }

    /// Per edge (by index), its preparation, made now when not prepared (a default `Prepared`,
    /// or one of a model of other counts of edges, vertices, curves or surfaces).
    pub(crate) fn edges(&self, model: &Model) -> std::borrow::Cow<'_, [EdgePrep]> {
        if self.shape == shape_of(model) {
            std::borrow::Cow::Borrowed(&self.edges)
        } else {
            std::borrow::Cow::Owned(edge_preps(model, &[]))
        }
    }

    /// A face's surface preparation when it was prepared at `scale`.
    pub(crate) fn face(&self, face: FaceId, scale: f64) -> Option<&Result<SurfacePrep, String>> {
        self.faces.get(&face).filter(|(s, _)| *s == scale).map(|(_, p)| p)
    }
}
