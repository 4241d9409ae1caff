//! Errors of evaluation and inversion.

use crate::ids::{CurveId, SurfaceId};

/// Why a curve or surface could not be evaluated or a point not inverted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// An id outside the geometry tables.
    #[error("curve {0:?} does not exist")]
    NoCurve(CurveId),
    /// An id outside the geometry tables.
    #[error("surface {0:?} does not exist")]
    NoSurface(SurfaceId),
    /// References nest deeper than any real model (a cycle in hand-built geometry).
    #[error("geometry references nest too deeply")]
    TooDeep,
    /// A parameter or point that is NaN or infinite.
    #[error("non-finite input")]
    NotFinite,
    /// The curve or surface has no usable definition (zero-length composite, degenerate B-spline).
    #[error("degenerate geometry: {0}")]
    Degenerate(&'static str),
}
