//! Errors of the mesher.

use nurbs::EntityId;

/// Why something could not be tessellated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// Invalid options.
    #[error("invalid mesh options: {0}")]
    BadOptions(String),
    /// An edge could not be discretised.
    #[error("edge {entity}: {reason}")]
    Edge {
        /// The `EDGE_CURVE`.
        entity: EntityId,
        /// Why.
        reason: String,
    },
    /// A face could not be meshed.
    #[error("face {entity} ({surface}): {reason}")]
    Face {
        /// The face entity.
        entity: EntityId,
        /// The STEP type of its surface (`PLANE`, `B_SPLINE_SURFACE_WITH_KNOTS`, …).
        surface: &'static str,
        /// Why.
        reason: String,
    },
}
