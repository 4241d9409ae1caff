//! `mesher` — tessellation of [`nurbs`] B-rep models.
//!
//! **Status: meshes whole models.** [`mesh_parts`] (and [`mesh_model`]) discretise every edge
//! once within the chordal and angular bounds of [`MeshOptions`], so that all faces sharing an
//! edge share its points; mesh every face in parallel in its metric-scaled (u,v) domain with
//! spade's constrained Delaunay (poles, seamless periodic loops and natural boundaries
//! included), refined to the bounds against the exact surface, with the triangles that still
//! fold over it mended (diagonal swaps, collapses, finer edges); and weld one mesh per solid,
//! shell or face by topological identity, with exact normals split at creases. A face that fails
//! is reported with its entity, surface type and reason. What does not depend on the tolerances
//! is prepared once ([`Prepared`]) and reused by [`mesh_prepared`], so a model re-meshes with
//! other options (per part, per level of detail) without redoing it. See ARCHITECTURE.md for
//! what still fails.
//!
//! # Example
//! ```
//! use mesher::{discretize_edges, MeshOptions, Quality};
//! # fn main() -> Result<(), mesher::MeshError> {
//! let model = nurbs::Model::default();
//! let edges = discretize_edges(&model, &MeshOptions::preset(Quality::High))?;
//! assert!(edges.polylines.is_empty() && edges.failures.is_empty());
//! # Ok(())
//! # }
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]
#![deny(rustdoc::broken_intra_doc_links)]

mod distance;
mod edge_collapse;
mod edge_prep;
mod edge_sampler;
mod edge_twist;
mod error;
mod face_domain;
mod face_mesh;
mod fold_retry;
mod memo;
mod model_mesh;
mod natural_boundary;
mod needles;
mod options;
mod prepare;
mod shell_mesh;
mod side_points;
mod tangent_tips;
mod unfold;

pub use edge_sampler::{discretize_edge, edge_range, EdgeBounds, EdgePolyline};
pub use error::MeshError;
pub use model_mesh::{
    mesh_model, mesh_parts, mesh_prepared, ItemMesh, MeshProgress, MeshTimings, ModelMesh, PartMesh, SLOWEST_KEPT,
};
pub use options::{Chord, MeshOptions, Quality, DEFAULT_CREASE_DEGREES};
pub use prepare::Prepared;
pub use shell_mesh::{mesh_shell, ShellMesh};
pub use side_points::SidePoint;

use nurbs::EdgeId;
use rayon::prelude::*;

/// The discretisation of every edge of a model.
#[derive(Clone, Debug, Default)]
pub struct EdgeDiscretization {
    /// One polyline per edge that could be discretised, indexed like `model.topology.edges`
    /// (`None` where it failed).
    pub polylines: Vec<Option<EdgePolyline>>,
    /// The edges that failed, with their reasons.
    pub failures: Vec<MeshError>,
    /// The absolute chord used (model units).
    pub chord: f64,
}

/// Discretises every edge of the model in parallel. A relative chord is taken of the model's
/// bounding-box diagonal. One failing edge is reported and does not stop the others.
pub fn discretize_edges(model: &nurbs::Model, options: &MeshOptions) -> Result<EdgeDiscretization, MeshError> {
    options.validate()?;
    let diagonal = model.model_bbox().diagonal();
    let chord = options.absolute_chord(if diagonal > 0.0 { diagonal } else { 1.0 });
    let bounds = EdgeBounds { chord, angle: options.angle, max_edge: options.max_edge };
    let preps = edge_prep::edge_preps(model, &vec![true; model.topology.edges.len()]);
    let results: Vec<Result<EdgePolyline, MeshError>> = preps
        .par_iter()
        .enumerate()
        .map(|(i, prep)| edge_sampler::discretize_prepared(model, EdgeId::from_index(i), &bounds, prep, true))
        .collect();
    let mut out = EdgeDiscretization { chord, ..Default::default() };
    for r in results {
        match r {
            Ok(p) => out.polylines.push(Some(p)),
            Err(e) => {
                out.polylines.push(None);
                out.failures.push(e);
            }
        }
    }
    Ok(out)
}
