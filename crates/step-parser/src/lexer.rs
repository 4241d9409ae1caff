//! Splitting a Part 21 file into sections and records.
//!
//! One pass over the bytes with `memchr` finds every `;` that ends a record, stepping over
//! strings (`'…'`, with `''` inside) and comments (`/* … */`). Nothing is allocated per token: a
//! record is a byte span of the input.

use crate::error::{Location, ParseError};
use memchr::{memchr, memchr3, memmem};

/// A record's byte span in the file, without its closing `;`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Span {
    /// Offset of the first byte.
    pub start: u32,
    /// Offset one past the last byte.
    pub end: u32,
}

impl Span {
    /// The bytes of this span.
    pub fn of<'a>(&self, bytes: &'a [u8]) -> &'a [u8] {
        &bytes[self.start as usize..self.end as usize]
    }
}

/// The records of a file.
#[derive(Debug, Default)]
pub struct Sections {
    /// Header records (`FILE_DESCRIPTION(…)` etc.).
    pub header: Vec<Span>,
    /// Data records (`#n = …`).
    pub data: Vec<Span>,
}

/// Finds the end of the record starting at `pos`: the offset of its `;`, skipping strings and
/// comments. Returns an error at the start of an unterminated string or comment.
fn record_end(bytes: &[u8], mut pos: usize) -> Result<usize, (usize, &'static str)> {
    loop {
        let Some(rel) = memchr3(b';', b'\'', b'/', &bytes[pos..]) else {
            return Err((pos, "record not terminated by ';'"));
        };
        let i = pos + rel;
        match bytes[i] {
            b';' => return Ok(i),
            b'\'' => pos = string_end(bytes, i).ok_or((i, "unterminated string"))?,
            _ => {
                if bytes.get(i + 1) == Some(&b'*') {
                    pos = comment_end(bytes, i).ok_or((i, "unterminated comment"))?;
                } else {
                    pos = i + 1;
                }
            }
        }
    }
}

/// Given the offset of an opening quote, the offset just past the closing quote.
pub(crate) fn string_end(bytes: &[u8], open: usize) -> Option<usize> {
    let mut p = open + 1;
    loop {
        let q = p + memchr(b'\'', &bytes[p..])?;
        if bytes.get(q + 1) == Some(&b'\'') {
            p = q + 2;
        } else {
            return Some(q + 1);
        }
    }
}

/// Given the offset of `/*`, the offset just past `*/`.
pub(crate) fn comment_end(bytes: &[u8], open: usize) -> Option<usize> {
    memmem::find(&bytes[open + 2..], b"*/").map(|r| open + 2 + r + 2)
}

/// Skips whitespace and comments from `pos`.
pub(crate) fn skip_ws(bytes: &[u8], mut pos: usize) -> usize {
    while pos < bytes.len() {
        match bytes[pos] {
            b' ' | b'\t' | b'\r' | b'\n' | b'\x0c' | 0 => pos += 1,
            b'/' if bytes.get(pos + 1) == Some(&b'*') => match comment_end(bytes, pos) {
                Some(e) => pos = e,
                None => return bytes.len(),
            },
            _ => break,
        }
    }
    pos
}

fn starts_with_keyword(bytes: &[u8], pos: usize, kw: &[u8]) -> bool {
    bytes[pos..].len() >= kw.len() && bytes[pos..pos + kw.len()].eq_ignore_ascii_case(kw)
}

/// Splits the file into header and data records.
pub fn split(bytes: &[u8]) -> Result<Sections, ParseError> {
    if bytes.len() > u32::MAX as usize {
        return Err(ParseError::TooLarge { size: bytes.len() });
    }
    let mut pos = skip_ws(bytes, 0);
    // Tolerate a UTF-8 byte order mark.
    if bytes[pos..].starts_with(&[0xEF, 0xBB, 0xBF]) {
        pos = skip_ws(bytes, pos + 3);
    }
    if !starts_with_keyword(bytes, pos, b"ISO-10303-21") {
        let found = String::from_utf8_lossy(&bytes[pos..bytes.len().min(pos + 24)]).into_owned();
        return Err(ParseError::NotStep { found });
    }
    let mut sections = Sections::default();
    let err = |at: usize, msg: &str| ParseError::Syntax {
        location: LineIndex::new(bytes).location(at as u32),
        entity: None,
        message: msg.to_string(),
    };
    pos = record_end(bytes, pos).map_err(|(at, m)| err(at, m))? + 1;
    #[derive(PartialEq)]
    enum State {
        Top,
        Header,
        Data,
    }
    let mut state = State::Top;
    let mut saw_data = false;
    loop {
        pos = skip_ws(bytes, pos);
        if pos >= bytes.len() {
            break;
        }
        let end = match record_end(bytes, pos) {
            Ok(e) => e,
            Err((at, m)) => {
                // Trailing junk after the last section is tolerated; anything inside a section is not.
                if state == State::Top && saw_data {
                    break;
                }
                return Err(err(at, m));
            }
        };
        let span = Span { start: pos as u32, end: end as u32 };
        let rec = &bytes[pos..end];
        let keyword = |kw: &[u8]| {
            rec.len() >= kw.len()
                && rec[..kw.len()].eq_ignore_ascii_case(kw)
                && rec[kw.len()..].iter().all(|c| c.is_ascii_whitespace())
        };
        match state {
            State::Top => {
                if keyword(b"HEADER") {
                    state = State::Header;
                } else if keyword(b"DATA")
                    || (rec.len() > 4 && rec[..4].eq_ignore_ascii_case(b"DATA") && rec[4] == b'(')
                {
                    state = State::Data;
                    saw_data = true;
                } else if keyword(b"END-ISO-10303-21") {
                    break;
                } else if !keyword(b"ANCHOR") && !keyword(b"REFERENCE") && !keyword(b"SIGNATURE") {
                    return Err(err(pos, "expected HEADER, DATA or END-ISO-10303-21"));
                }
            }
            State::Header | State::Data => {
                if keyword(b"ENDSEC") {
                    state = State::Top;
                } else if state == State::Header {
                    sections.header.push(span);
                } else {
                    sections.data.push(span);
                }
            }
        }
        pos = end + 1;
    }
    if !saw_data {
        return Err(ParseError::NoData);
    }
    Ok(sections)
}

/// Maps byte offsets to line and column. Built once, on the first error or warning.
#[derive(Debug)]
pub struct LineIndex {
    starts: Vec<u32>,
}

impl LineIndex {
    /// Indexes the line starts of `bytes`.
    pub fn new(bytes: &[u8]) -> Self {
        let mut starts = vec![0u32];
        starts.extend(memchr::memchr_iter(b'\n', bytes).map(|i| i as u32 + 1));
        LineIndex { starts }
    }
    /// Line and column of a byte offset.
    pub fn location(&self, offset: u32) -> Location {
        let line = self.starts.partition_point(|&s| s <= offset);
        let start = self.starts[line.saturating_sub(1)];
        Location { line: line as u32, column: offset - start + 1 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_records_skipping_strings_and_comments() -> Result<(), ParseError> {
        let f = b"ISO-10303-21;\nHEADER;\nFILE_NAME('a;b','',(''),(''),'','','');\nENDSEC;\nDATA;\n#1=A('x'';y');/* ; */#2=B(1.);\nENDSEC;\nEND-ISO-10303-21;\n";
        let s = split(f)?;
        assert_eq!(s.header.len(), 1);
        assert_eq!(s.data.len(), 2);
        assert_eq!(s.data[0].of(f), b"#1=A('x'';y')");
        assert_eq!(s.data[1].of(f), b"#2=B(1.)");
        Ok(())
    }

    #[test]
    fn unterminated_string_reports_its_line() {
        let f = b"ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1=A(1.);\n#2=B('oops);\n";
        match split(f) {
            Err(ParseError::Syntax { location, .. }) => assert_eq!(location.line, 6),
            other => panic!("expected a syntax error, got {other:?}"),
        }
    }

    #[test]
    fn line_index_finds_lines() {
        let idx = LineIndex::new(b"ab\ncd\r\nef");
        assert_eq!(idx.location(0), Location { line: 1, column: 1 });
        assert_eq!(idx.location(4), Location { line: 2, column: 2 });
        assert_eq!(idx.location(7), Location { line: 3, column: 1 });
    }
}
