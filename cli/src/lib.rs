//! `cadto3d` — STEP to game-engine meshes. This facade is the one crate an embedder needs: it
//! re-exports the reader, the model, the mesher and the writers, and offers [`convert`] (what
//! `cadto3d convert` does) and [`summarize`] (what `cadto3d info` prints).
//!
//! UVs are not implemented yet.
//!
//! # Example
//! ```
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let step = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/bracket.step"))?;
//! let read = cadto3d::read(&step)?;
//! let summary = cadto3d::summarize(&read);
//! assert!(summary.faces > 0);
//! assert_eq!(summary.schema, cadto3d::INFO_SCHEMA);
//! # Ok(())
//! # }
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]
#![deny(rustdoc::broken_intra_doc_links)]

mod convert;
mod scene_build;
mod summary;

pub use convert::{
    convert, convert_with_progress, report, write_scene, ConvertError, Converted, FailureReport, Format, Options,
    PartReport, PhaseTimes, Progress, Report, REPORT_SCHEMA,
};
pub use export;
pub use mesher;
pub use nurbs;
pub use scene_build::build_scene;
pub use step_parser::{read, read_with, ParseError, ReadOptions, ReadReport, StepModel, Warning};
pub use summary::{
    summarize, BoxSummary, ColourSummary, LayerSummary, NodeSummary, PartSummary, Summary, UnitsSummary,
    WarningSummary, INFO_SCHEMA,
};
