//! The error type of the crate.

/// Why [`unwrap`](crate::unwrap) refused its input or could not build an atlas.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UvError {
    /// A vertex position is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFinitePosition {
        /// Index of the vertex in `UvInput::positions`.
        vertex: usize,
    },
    /// A vertex position is past ±10⁷⁵: a triangle's area from its side lengths (Heron's
    /// formula, a product of four lengths) would overflow.
    #[error("vertex {vertex} has a coordinate past ±1e75")]
    PositionTooLarge {
        /// Index of the vertex in `UvInput::positions`.
        vertex: usize,
    },
    /// A native (u,v) corner is NaN or infinite.
    #[error("native (u,v) of triangle {triangle} is not finite")]
    NonFiniteNativeUv {
        /// Index of the triangle.
        triangle: usize,
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {vertex}, but there are only {num_vertices} vertices")]
    VertexOutOfRange {
        /// Index of the triangle.
        triangle: usize,
        /// The offending vertex index.
        vertex: u32,
        /// Number of vertices in the input.
        num_vertices: usize,
    },
    /// A per-triangle array (`groups`, `native_uv`) does not have one entry per triangle.
    #[error("{what} has {got} entries, expected one per triangle ({expected})")]
    LengthMismatch {
        /// Which array.
        what: &'static str,
        /// Number of triangles.
        expected: usize,
        /// Number of entries given.
        got: usize,
    },
    /// An option is out of its documented range.
    #[error("invalid option {option}: {reason}")]
    InvalidOption {
        /// Name of the field of [`UvOptions`](crate::UvOptions).
        option: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The charts cannot fit into the unit square with the requested padding
    /// (too many charts for the resolution).
    #[error("{num_charts} charts cannot be packed at {resolution}² with {padding} texels of padding")]
    AtlasFull {
        /// Number of charts to pack.
        num_charts: usize,
        /// `UvOptions::resolution`.
        resolution: u32,
        /// `UvOptions::padding`.
        padding: f64,
    },
    /// A broken internal invariant (a bug): reported instead of panicking.
    #[error("internal error: {0}")]
    Internal(String),
}
