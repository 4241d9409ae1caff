//! Errors and warnings of the reader.

use nurbs::EntityId;
use std::fmt;

/// A position in the file: 1-based line and column (in bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Location {
    /// 1-based line.
    pub line: u32,
    /// 1-based byte column.
    pub column: u32,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}, column {}", self.line, self.column)
    }
}

/// A fatal reading error: the file cannot be read as a STEP file at all.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ParseError {
    /// The file does not start with `ISO-10303-21;`.
    #[error("not a STEP file: it does not start with ISO-10303-21 ({found})")]
    NotStep {
        /// What the first bytes were.
        found: String,
    },
    /// A syntax error in the data or header section.
    #[error("syntax error at {location}{}: {message}", entity.map(|e| format!(" in {e}")).unwrap_or_default())]
    Syntax {
        /// Where.
        location: Location,
        /// The entity instance being read, when known.
        entity: Option<EntityId>,
        /// What was wrong.
        message: String,
    },
    /// Two records share one instance name.
    #[error("duplicate entity {entity} at {location} (first defined at {first})")]
    DuplicateEntity {
        /// The repeated `#n`.
        entity: EntityId,
        /// Where the repeat is.
        location: Location,
        /// Where the first definition is.
        first: Location,
    },
    /// The file has no `DATA;` section.
    #[error("no DATA section found")]
    NoData,
    /// Files over 4 GiB are not supported (offsets are 32-bit).
    #[error("file is {size} bytes; files over 4 GiB are not supported")]
    TooLarge {
        /// File size.
        size: usize,
    },
}

/// A non-fatal problem: the named item was skipped or approximated; the rest was read.
#[derive(Clone, Debug, PartialEq)]
pub struct Warning {
    /// The entity concerned.
    pub entity: EntityId,
    /// Its line in the file (0 when unknown).
    pub line: u32,
    /// The entity's type name.
    pub entity_type: String,
    /// What happened.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {} (line {}): {}", self.entity, self.entity_type, self.line, self.message)
    }
}
