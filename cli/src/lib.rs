//! `cadto3d` — STEP to game-engine meshes. This facade is the one crate an embedder needs: it
//! re-exports the reader, the model, the mesher and the writers, and offers [`convert`] (what
//! `cadto3d convert` does), [`Document`] (a file read once and tessellated any number of times,
//! per part, per level of detail, with [`Settings`]) and [`summarize`] (what `cadto3d info`
//! prints).
//!
//! Conversions carry a UV atlas per part mesh (TEXCOORD_0, [`uv`]) unless it is switched off.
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
mod document;
mod part_uv;
mod scene_build;
mod settings;
mod summary;

pub use convert::{
    convert, convert_document, convert_with_progress, report, write_scene, ConvertError, Converted, FailureReport,
    Format, LevelReport, Options, PartReport, PhaseTimes, Progress, Report, REPORT_SCHEMA,
};
pub use document::{assembly_paths, Document, MeshedPart, Tessellation};
pub use export;
pub use mesher;
pub use nurbs;
pub use part_uv::UvReport;
pub use scene_build::{build_scene, build_scene_with_uvs, SceneWithUvs};
pub use settings::{
    unit_in_metres, ChartRule, ChartRuleKind, ChordSetting, Length, PartSettings, Resolved, Resolver, Rule, Settings,
    SettingsError, UvLayout,
};
pub use step_parser::{read, read_with, ParseError, ReadOptions, ReadReport, StepModel, Warning};
pub use summary::{
    summarize, BoxSummary, ColourSummary, LayerSummary, NodeSummary, PartSummary, Summary, UnitsSummary,
    WarningSummary, INFO_SCHEMA,
};
pub use uv;
