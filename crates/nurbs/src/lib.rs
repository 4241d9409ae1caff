//! `nurbs` — cadto3d's geometry kernel and B-rep model types.
//!
//! # Main types
//! - [`Model`]: everything read from a STEP file: [`Header`], [`Units`], [`Geometry`]
//!   (curves and surfaces), [`Topology`] (vertices, edges, faces, shells, solids, ready meshes),
//!   [`Part`]s with their shape items, assembly [`Occurrence`]s, [`Colour`]s and [`Layer`]s.
//! - [`Curve`] and [`Surface`]: closed sets of the ISO 10303-42 geometry kinds.
//! - [`Vec3`], [`Frame`], [`Transform`], [`BBox`]: the f64 vocabulary.
//! - Evaluation on [`Geometry`]: [`Geometry::curve_point`] (point, first and second derivative),
//!   [`Geometry::curve_domain`], [`Geometry::curvature_bound`]; [`Geometry::surface_point`]
//!   (point, first and second partials, unit normal), [`Geometry::surface_domain`] (periods and
//!   collapsed boundaries), [`Geometry::metric_scale`]; and point inversion,
//!   [`Geometry::invert_surface`] / [`Geometry::invert_curve`] with [`InversionOptions`].
//!   The evaluation matches OpenCascade's to ~1e-15 of the model size on every surface and curve
//!   kind of the test corpus (`tests/tests/kernel_vs_occt.rs`).
//!
//! # Conventions
//! - Right-handed frames; a [`Frame`] is an `AXIS2_PLACEMENT_3D` with `x` made perpendicular
//!   to `z` and `y = z × x`.
//! - All angles are radians. The reader converts angle-valued parameters (cone semi-angles,
//!   trimming parameters of circles and ellipses) from the file's plane-angle unit.
//! - Lengths are in the model's length unit, [`Units::length`]; the reader scales every
//!   representation to it. [`Unit::si_factor`] gives metres per model unit.
//! - Parameterisations follow ISO 10303-42 for every entity; each variant's doc gives its formula.
//!   Cylinder, cone, sphere and torus are periodic in u with period 2π.
//! - A pcurve is a [`Curve`] in its surface's (u,v) plane stored with z = 0.
//! - Parameters are ISO 10303-42's, which differ from OpenCascade's in places: a `LINE`'s
//!   parameter is scaled by its vector's magnitude (OCCT: arc length); a cone's v runs along the
//!   axis (OCCT: along the generatrix); an extrusion's v is scaled by the vector's magnitude
//!   (OCCT: unit direction); a composite curve gives each segment a unit interval.
//! - Normals are `normalize(S_u × S_v)`, before any face's `same_sense`; they are defined at
//!   poles and apexes too (closed forms, or the limit a step inside the domain).
//! - Trimmed and bounded surfaces evaluate their basis at the same (u, v); their domain is the
//!   trim box.
//! - B-spline knot vectors are stored expanded (each knot repeated by its multiplicity).
//! - Ids are typed ([`FaceId`], [`EntityId`], …); the `EntityId` of every item names its `#n`.
//! - Tolerances are always parameters; the crate has no global epsilon.
//!
//! # Example
//! ```
//! use nurbs::{Model, Part, PartId, ShapeItem, ShapeKind, Transform};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut model = Model::default();
//! model.parts.push(Part { name: "bracket".into(), ..Part::default() });
//! model.roots.push(PartId(0));
//! let instances = model.instances();
//! assert_eq!(instances.len(), 1);
//! assert!(instances[0].transform.is_identity());
//! # let _ = (ShapeItem { kind: ShapeKind::Solid(nurbs::SolidId(0)), transform: Transform::IDENTITY, invisible: false },);
//! # Ok(())
//! # }
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]
#![deny(rustdoc::broken_intra_doc_links)]

mod bounds;
mod bspline_basis;
mod bspline_eval;
mod curve;
mod curve_eval;
mod eval_error;
mod ids;
mod inversion;
mod math;
mod model;
mod open_edges;
mod stats;
mod surface;
mod surface_eval;
mod topology;

#[cfg(test)]
mod eval_tests;

pub use bounds::{edge_bbox, face_bbox};
pub use curve::{BSplineCurve, CompositeSegment, Curve, Pcurve, SurfaceCurve};
pub use curve_eval::{CurveDomain, CurvePoint};
pub use eval_error::EvalError;
pub use ids::{ColourId, CurveId, EdgeId, EntityId, FaceId, MeshId, PartId, ShellId, SolidId, SurfaceId, VertexId};
pub use inversion::{CurveInversion, InversionOptions, SurfaceInversion};
pub use math::{BBox, Frame, Point3, Transform, Vec3};
pub use model::{
    Colour, Header, Instance, Layer, Model, Occurrence, Part, ShapeItem, ShapeKind, Unit, Units, MAX_INSTANCES,
};
pub use stats::PartStats;
pub use surface::{BSplineSurface, Surface};
pub use surface_eval::{MetricScale, SurfaceDomain, SurfacePoint};
pub use topology::{
    Bound, Edge, Face, Loop, OrientedEdge, Shell, ShellFace, Solid, SolidKind, Topology, TriangleMesh, Vertex,
};

/// All curves and surfaces of a model. Items refer to each other by [`CurveId`] / [`SurfaceId`].
#[derive(Clone, Debug, Default)]
pub struct Geometry {
    /// Curves (3D, and 2D pcurves with z = 0).
    pub curves: Vec<Curve>,
    /// Source entity of each curve.
    pub curve_entities: Vec<EntityId>,
    /// Surfaces.
    pub surfaces: Vec<Surface>,
    /// Source entity of each surface.
    pub surface_entities: Vec<EntityId>,
}
