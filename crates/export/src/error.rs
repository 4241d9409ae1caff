//! Errors of the writers.

/// Why a scene could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The scene refers to something it does not hold.
    #[error("invalid scene: {0}")]
    InvalidScene(String),
    /// The output would exceed a format limit (a GLB is at most 4 GiB).
    #[error("output too large: {0}")]
    TooLarge(String),
    /// Serialising the glTF JSON failed.
    #[error("glTF JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// Writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}
