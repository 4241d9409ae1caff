//! B-rep topology: vertices, edges, loops, faces, shells, solids, and ready-made triangle meshes.

use crate::ids::{ColourId, CurveId, EdgeId, EntityId, FaceId, ShellId, SurfaceId, VertexId};
use crate::math::Point3;

/// All topological items of a model, shared by every part that uses them.
#[derive(Clone, Debug, Default)]
pub struct Topology {
    /// `VERTEX_POINT`s.
    pub vertices: Vec<Vertex>,
    /// `EDGE_CURVE`s.
    pub edges: Vec<Edge>,
    /// Faces (`ADVANCED_FACE`, `FACE_SURFACE`, faceted faces with `POLY_LOOP`s).
    pub faces: Vec<Face>,
    /// Shells (closed or open).
    pub shells: Vec<Shell>,
    /// Solids.
    pub solids: Vec<Solid>,
    /// AP242 tessellated items, read as ready triangles.
    pub meshes: Vec<TriangleMesh>,
}

/// A topological vertex.
#[derive(Clone, Debug, PartialEq)]
pub struct Vertex {
    /// Source entity.
    pub entity: EntityId,
    /// Its point.
    pub point: Point3,
}

/// An edge: a curve bounded by two vertices.
#[derive(Clone, Debug, PartialEq)]
pub struct Edge {
    /// Source entity.
    pub entity: EntityId,
    /// Start vertex.
    pub start: VertexId,
    /// End vertex.
    pub end: VertexId,
    /// The edge geometry; `None` only for degenerate edges read without a curve.
    pub curve: Option<CurveId>,
    /// True when the edge runs in the curve's direction.
    pub same_sense: bool,
}

/// An edge used by a loop in a given direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientedEdge {
    /// The edge.
    pub edge: EdgeId,
    /// True when the loop traverses the edge from start to end.
    pub orientation: bool,
}

/// A boundary loop of a face.
#[derive(Clone, Debug, PartialEq)]
pub enum Loop {
    /// `EDGE_LOOP`.
    Edges(Vec<OrientedEdge>),
    /// `VERTEX_LOOP`: a degenerate loop at a pole or apex.
    Vertex(VertexId),
    /// `POLY_LOOP`: a polygon (faceted B-rep).
    Poly(Vec<Point3>),
}

/// A face bound: a loop with its orientation.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// Source entity.
    pub entity: EntityId,
    /// The loop.
    pub lp: Loop,
    /// `FACE_BOUND.orientation`.
    pub orientation: bool,
    /// True for `FACE_OUTER_BOUND`.
    pub is_outer: bool,
}

/// A face: a region of a surface bounded by loops.
#[derive(Clone, Debug, PartialEq)]
pub struct Face {
    /// Source entity.
    pub entity: EntityId,
    /// Face name.
    pub name: String,
    /// The face geometry; `None` for a faceted face (planar polygon).
    pub surface: Option<SurfaceId>,
    /// True when the face normal agrees with the surface normal.
    pub same_sense: bool,
    /// Boundary loops.
    pub bounds: Vec<Bound>,
    /// Colour styled directly on this face (overrides the shell's and the solid's).
    pub colour: Option<ColourId>,
}

/// A face used by a shell, possibly reversed (`ORIENTED_FACE`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShellFace {
    /// The face.
    pub face: FaceId,
    /// False when the shell uses the face reversed.
    pub orientation: bool,
}

/// A connected set of faces.
#[derive(Clone, Debug, PartialEq)]
pub struct Shell {
    /// Source entity.
    pub entity: EntityId,
    /// Its faces.
    pub faces: Vec<ShellFace>,
    /// True for `CLOSED_SHELL` (a closed 2-manifold is expected).
    pub is_closed: bool,
    /// Colour styled on the shell.
    pub colour: Option<ColourId>,
}

/// The kind of solid a [`Solid`] was read from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolidKind {
    /// `MANIFOLD_SOLID_BREP`.
    Manifold,
    /// `BREP_WITH_VOIDS`.
    WithVoids,
    /// `FACETED_BREP`.
    Faceted,
}

/// A solid: an outer shell and optional voids.
#[derive(Clone, Debug, PartialEq)]
pub struct Solid {
    /// Source entity.
    pub entity: EntityId,
    /// Solid name.
    pub name: String,
    /// Which entity kind.
    pub kind: SolidKind,
    /// Outer shell.
    pub outer: ShellId,
    /// Void shells (their orientation is reversed: `ORIENTED_CLOSED_SHELL(.F.)`).
    pub voids: Vec<ShellId>,
    /// Colour styled on the solid.
    pub colour: Option<ColourId>,
}

/// Ready triangles from AP242 tessellated geometry (`TRIANGULATED_FACE`, `TESSELLATED_SHELL`, …).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct TriangleMesh {
    /// Source entity.
    pub entity: EntityId,
    /// Name.
    pub name: String,
    /// Vertex positions.
    pub positions: Vec<Point3>,
    /// Triangles as indices into `positions`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Number of STEP faces the mesh came from.
    pub num_faces: u32,
    /// The STEP face each triangle came from, numbered `0..num_faces` in reading order, or
    /// [`TriangleMesh::NO_FACE`] for a triangle of a surface set (a bare triangle soup).
    /// Empty when not known.
    pub face_of_triangle: Vec<u32>,
    /// True for a `TESSELLATED_SOLID` (a closed volume), false for shells and face sets.
    pub is_solid: bool,
    /// Colour.
    pub colour: Option<ColourId>,
}

impl TriangleMesh {
    /// [`TriangleMesh::face_of_triangle`] of a triangle that belongs to no STEP face.
    pub const NO_FACE: u32 = u32::MAX;
}

impl Topology {
    /// Faces of a shell.
    pub fn shell_faces(&self, s: ShellId) -> &[ShellFace] {
        &self.shells[s.index()].faces
    }

    /// The edges bounding a face, loop by loop in loop order (a seam edge comes twice; vertex
    /// and poly loops have none).
    pub fn face_edges(&self, f: FaceId) -> impl Iterator<Item = EdgeId> + '_ {
        self.faces[f.index()].bounds.iter().flat_map(|b| {
            let edges: &[OrientedEdge] = match &b.lp {
                Loop::Edges(es) => es,
                _ => &[],
            };
            edges.iter().map(|oe| oe.edge)
        })
    }
}
