//! `step-parser` — a fast, lenient reader of ISO 10303-21 (STEP) files: AP203, AP214 and the
//! geometry of AP242, producing the [`nurbs`] model.
//!
//! # Stages
//! 1. [`lexer`]: one `memchr` pass splits the file into header and data records, stepping over
//!    strings and comments; records are byte spans of the input, nothing is copied.
//! 2. The entity arena: records are decoded in parallel (rayon) into compact 16-byte
//!    values (numbers, references, spans of strings) and indexed by instance number.
//! 3. Mapping: units, geometry, topology, the assembly tree and colours become a
//!    [`nurbs::Model`]. Unknown entities are counted in the [`ReadReport`] and kept as
//!    [`RawRecord`]s; an item that cannot be mapped is skipped with a [`Warning`].
//!
//! A malformed file fails with [`ParseError`], which names the line, column and `#id`.
//! No input makes the reader panic.
//!
//! # Example
//! ```
//! # fn main() -> Result<(), step_parser::ParseError> {
//! let step = br#"ISO-10303-21;
//! HEADER; FILE_DESCRIPTION((''),'2;1'); FILE_NAME('p','',(''),(''),'','',''); FILE_SCHEMA(('AUTOMOTIVE_DESIGN')); ENDSEC;
//! DATA;
//! #1=CARTESIAN_POINT('',(0.,0.,0.));
//! #2=VERTEX_POINT('',#1);
//! #3=SPHERICAL_SURFACE('',#4,5.);
//! #4=AXIS2_PLACEMENT_3D('',#1,$,$);
//! #5=VERTEX_LOOP('',#2);
//! #6=FACE_OUTER_BOUND('',#5,.T.);
//! #7=ADVANCED_FACE('',(#6),#3,.T.);
//! #8=CLOSED_SHELL('',(#7));
//! #9=MANIFOLD_SOLID_BREP('ball',#8);
//! #10=ADVANCED_BREP_SHAPE_REPRESENTATION('',(#9),#11);
//! #11=(GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNIT_ASSIGNED_CONTEXT((#12))
//!      REPRESENTATION_CONTEXT('',''));
//! #12=(LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.));
//! ENDSEC;
//! END-ISO-10303-21;
//! "#;
//! let read = step_parser::read(step)?;
//! assert_eq!(read.model.header.schemas, ["AUTOMOTIVE_DESIGN"]);
//! assert_eq!(read.model.units.length.si_factor, 1e-3);
//! assert_eq!(read.model.topology.faces.len(), 1);
//! assert_eq!(read.model.instances().len(), 1);
//! # Ok(())
//! # }
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]
#![deny(rustdoc::broken_intra_doc_links)]

mod arena;
mod error;
mod header;
pub mod lexer;
mod map;
mod report;
mod string;
mod value;

pub use arena::{Arena, Args, Entity, Param, SkippedRecord};
pub use error::{Location, ParseError, Warning};
pub use report::{RawRecord, ReadReport};
pub use string::decode_string;
pub use value::Value;

use std::time::{Duration, Instant};

/// A read STEP file: the model and what the reader saw.
#[derive(Clone, Debug)]
pub struct StepModel {
    /// The model.
    pub model: nurbs::Model,
    /// Counts, unsupported entities and warnings.
    pub report: ReadReport,
    /// Time spent per stage.
    pub timings: Timings,
}

/// Wall-clock time of each reading stage.
#[derive(Clone, Copy, Debug, Default)]
pub struct Timings {
    /// Splitting into records.
    pub lex: Duration,
    /// Decoding records into the arena.
    pub arena: Duration,
    /// Building the model.
    pub model: Duration,
}

/// Options of [`read_with`].
#[derive(Clone, Copy, Debug)]
pub struct ReadOptions {
    /// Decode records on all rayon threads (default `true`).
    pub parallel: bool,
    /// Fail on the first malformed data record (default `false`: skip it with a warning that
    /// names its line, column and `#id`, and read the rest).
    pub strict: bool,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions { parallel: true, strict: false }
    }
}

impl ReadOptions {
    /// Sets [`ReadOptions::parallel`].
    pub fn with_parallel(mut self, parallel: bool) -> Self {
        self.parallel = parallel;
        self
    }
    /// Sets [`ReadOptions::strict`].
    pub fn with_strict(mut self, strict: bool) -> Self {
        self.strict = strict;
        self
    }
}

/// Reads a STEP file from its bytes.
pub fn read(bytes: &[u8]) -> Result<StepModel, ParseError> {
    read_with(bytes, &ReadOptions::default())
}

/// Reads a STEP file with options.
pub fn read_with(bytes: &[u8], options: &ReadOptions) -> Result<StepModel, ParseError> {
    let t0 = Instant::now();
    let sections = lexer::split(bytes)?;
    let t1 = Instant::now();
    let header = header::read_header(bytes, &sections.header)?;
    let arena = arena::build_arena(bytes, &sections.data, options.parallel, options.strict)?;
    let t2 = Instant::now();
    let (model, mut warnings) = map::map_model(&arena, header);
    let skipped = arena.skipped().iter().map(|s| Warning {
        entity: s.entity.unwrap_or_default(),
        line: s.location.line,
        entity_type: String::new(),
        message: format!("malformed record skipped at {}: {}", s.location, s.message),
    });
    warnings.splice(0..0, skipped);
    let report = report::count(&arena, bytes.len(), warnings);
    let t3 = Instant::now();
    Ok(StepModel { model, report, timings: Timings { lex: t1 - t0, arena: t2 - t1, model: t3 - t2 } })
}

/// Splits and decodes the records only (the lexer + arena stages), returning the number of
/// entities. This is what the throughput benchmark measures.
pub fn decode_only(bytes: &[u8], parallel: bool) -> Result<usize, ParseError> {
    let sections = lexer::split(bytes)?;
    let arena = arena::build_arena(bytes, &sections.data, parallel, false)?;
    Ok(arena.len())
}
