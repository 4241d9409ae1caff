//! The header section: `FILE_DESCRIPTION`, `FILE_NAME`, `FILE_SCHEMA`.

use crate::arena::{build_arena_from_header, Param};
use crate::error::ParseError;
use crate::lexer::Span;
use nurbs::Header;

fn strings(p: Option<Param<'_, '_>>) -> Vec<String> {
    match p {
        Some(p) => match p.list() {
            Some(l) => l.iter().filter_map(|q| q.string()).collect(),
            None => p.string().into_iter().collect(),
        },
        None => Vec::new(),
    }
}

fn string(p: Option<Param<'_, '_>>) -> String {
    p.and_then(|p| p.string()).unwrap_or_default()
}

/// Reads the header records. Unknown header entities are ignored.
pub fn read_header(bytes: &[u8], spans: &[Span]) -> Result<Header, ParseError> {
    let arena = build_arena_from_header(bytes, spans)?;
    let mut h = Header::default();
    for e in arena.iter() {
        let a = e.args();
        match e.type_name().to_ascii_uppercase().as_str() {
            "FILE_DESCRIPTION" => h.description = strings(a.get(0)),
            "FILE_NAME" => {
                h.file_name = string(a.get(0));
                h.time_stamp = string(a.get(1));
                h.author = strings(a.get(2));
                h.organization = strings(a.get(3));
                h.preprocessor_version = string(a.get(4));
                h.originating_system = string(a.get(5));
                h.authorization = string(a.get(6));
            }
            "FILE_SCHEMA" => h.schemas = strings(a.get(0)),
            _ => {}
        }
    }
    Ok(h)
}
