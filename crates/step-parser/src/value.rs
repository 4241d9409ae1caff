//! Parameter values of a record, parsed into a flat, allocation-free pre-order encoding.
//!
//! A record becomes a run of [`Value`]s in a shared vector: a simple record `#1=NAME(a,b)` is
//! `Typed{NAME}` followed by the argument `List`; a complex record `#1=(A(..)B(..))` is a
//! `List` of such `Typed` parts. A `List` or `Typed` value records where its subtree ends, so
//! siblings are found by skipping subtrees. Strings and names are spans of the input bytes.

use crate::lexer::{skip_ws, string_end, Span};

/// One parameter value (16 bytes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// `$`: not provided.
    Null,
    /// `*`: derived.
    Derived,
    /// An integer.
    Int(i64),
    /// A real.
    Real(f64),
    /// `#n`.
    Ref(u64),
    /// A string, between (not including) its quotes, escapes undecoded.
    Str(Span),
    /// An enumeration `.NAME.`, without the dots.
    Enum(Span),
    /// A binary `"…"`, without the quotes.
    Binary(Span),
    /// A list of `len` values; its subtree ends before index `end`.
    List {
        /// Number of direct children.
        len: u32,
        /// One past the last value of the subtree.
        end: u32,
    },
    /// A typed parameter or an entity part: `NAME(…)`, followed directly by its `len`
    /// parameters (no separate list value, which saves 16 bytes per record).
    Typed {
        /// The type name.
        name: Name,
        /// Number of parameters.
        len: u16,
        /// One past the last value of the subtree.
        end: u32,
    },
}

/// A type name's position in the input (names are at most 64 KiB long).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Name {
    start: u32,
    len: u16,
}

impl Name {
    /// The name's bytes.
    pub fn of<'a>(&self, bytes: &'a [u8]) -> &'a [u8] {
        &bytes[self.start as usize..self.start as usize + self.len as usize]
    }
}

/// A parse failure at a byte offset.
pub(crate) type ValueError = (usize, &'static str);

/// Parses the body of a data record (`#n = …` without the `;`), appending its values to `out`.
/// Returns the instance number.
pub(crate) fn parse_record(bytes: &[u8], span: Span, out: &mut Vec<Value>) -> Result<u64, ValueError> {
    let end = span.end as usize;
    let mut p = span.start as usize;
    if bytes.get(p) != Some(&b'#') {
        return Err((p, "expected '#' to start an entity instance"));
    }
    p += 1;
    let (id, np) = parse_uint(bytes, p, end).ok_or((p, "expected an instance number after '#'"))?;
    p = skip_ws(bytes, np);
    if p >= end || bytes[p] != b'=' {
        return Err((p, "expected '=' after the instance name"));
    }
    p = skip_ws(bytes, p + 1);
    let mut parser = Parser { bytes, end, out };
    p = if bytes.get(p) == Some(&b'(') {
        // Complex instance: a list of NAME(args) parts.
        let at = parser.begin_list();
        let mut q = skip_ws(bytes, p + 1);
        let mut n = 0u32;
        while q < end && bytes[q] != b')' {
            q = parser.typed(q)?;
            n += 1;
            q = skip_ws(bytes, q);
        }
        if q >= end {
            return Err((q, "complex instance not closed by ')'"));
        }
        if n == 0 {
            return Err((q, "empty complex instance"));
        }
        parser.end_list(at, n);
        q + 1
    } else {
        parser.typed(p)?
    };
    let p = skip_ws(bytes, p);
    if p < end {
        return Err((p, "unexpected text after the entity"));
    }
    Ok(id)
}

/// Parses a header record `NAME(args)`.
pub(crate) fn parse_header_record(bytes: &[u8], span: Span, out: &mut Vec<Value>) -> Result<(), ValueError> {
    let mut parser = Parser { bytes, end: span.end as usize, out };
    let p = parser.typed(span.start as usize)?;
    if skip_ws(bytes, p) < span.end as usize {
        return Err((p, "unexpected text after the header entity"));
    }
    Ok(())
}

fn parse_uint(bytes: &[u8], mut p: usize, end: usize) -> Option<(u64, usize)> {
    let start = p;
    let mut v: u64 = 0;
    while p < end && bytes[p].is_ascii_digit() {
        v = v.checked_mul(10)?.checked_add(u64::from(bytes[p] - b'0'))?;
        p += 1;
    }
    (p > start).then_some((v, p))
}

fn is_name_start(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_'
}

fn is_name_char(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_' || c == b'-'
}

struct Parser<'a, 'o> {
    bytes: &'a [u8],
    end: usize,
    out: &'o mut Vec<Value>,
}

impl Parser<'_, '_> {
    fn begin_list(&mut self) -> usize {
        self.out.push(Value::List { len: 0, end: 0 });
        self.out.len() - 1
    }

    fn end_list(&mut self, at: usize, len: u32) {
        self.out[at] = Value::List { len, end: self.out.len() as u32 };
    }

    /// `NAME ( params )` at `p`; returns the offset after `)`.
    fn typed(&mut self, p: usize) -> Result<usize, ValueError> {
        let (b, end) = (self.bytes, self.end);
        if p >= end || !is_name_start(b[p]) {
            return Err((p, "expected an entity or type name"));
        }
        let mut q = p + 1;
        while q < end && is_name_char(b[q]) {
            q += 1;
        }
        let name = Name { start: p as u32, len: u16::try_from(q - p).map_err(|_| (p, "type name too long"))? };
        let at = self.out.len();
        self.out.push(Value::Typed { name, len: 0, end: 0 });
        let q = skip_ws(b, q);
        if q >= end || b[q] != b'(' {
            return Err((q, "expected '(' after a type name"));
        }
        let (q, n) = self.params(q)?;
        let len = u16::try_from(n).map_err(|_| (p, "more than 65535 parameters"))?;
        self.out[at] = Value::Typed { name, len, end: self.out.len() as u32 };
        Ok(q)
    }

    /// `( params )` at `p` (which holds `(`) as a `List`; returns the offset after `)`.
    fn list(&mut self, p: usize) -> Result<usize, ValueError> {
        let at = self.begin_list();
        let (q, n) = self.params(p)?;
        self.end_list(at, n);
        Ok(q)
    }

    /// The parameters of `( params )` at `p`, appended; returns the offset after `)` and the count.
    fn params(&mut self, p: usize) -> Result<(usize, u32), ValueError> {
        let (b, end) = (self.bytes, self.end);
        let mut q = skip_ws(b, p + 1);
        let mut n = 0u32;
        if q < end && b[q] == b')' {
            return Ok((q + 1, 0));
        }
        loop {
            q = self.param(q)?;
            n += 1;
            q = skip_ws(b, q);
            if q >= end {
                return Err((q, "list not closed by ')'"));
            }
            match b[q] {
                b',' => q = skip_ws(b, q + 1),
                b')' => break,
                _ => return Err((q, "expected ',' or ')' in a list")),
            }
        }
        Ok((q + 1, n))
    }

    fn param(&mut self, p: usize) -> Result<usize, ValueError> {
        let (b, end) = (self.bytes, self.end);
        if p >= end {
            return Err((p, "expected a parameter"));
        }
        match b[p] {
            b'$' => {
                self.out.push(Value::Null);
                Ok(p + 1)
            }
            b'*' => {
                self.out.push(Value::Derived);
                Ok(p + 1)
            }
            b'#' => {
                let (id, q) = parse_uint(b, p + 1, end).ok_or((p, "expected an instance number after '#'"))?;
                self.out.push(Value::Ref(id));
                Ok(q)
            }
            b'\'' => {
                let q = string_end(b, p).filter(|&q| q <= end).ok_or((p, "unterminated string"))?;
                self.out.push(Value::Str(Span { start: p as u32 + 1, end: q as u32 - 1 }));
                Ok(q)
            }
            b'"' => {
                let q = p + 1 + memchr::memchr(b'"', &b[p + 1..end]).ok_or((p, "unterminated binary"))?;
                self.out.push(Value::Binary(Span { start: p as u32 + 1, end: q as u32 }));
                Ok(q + 1)
            }
            b'(' => self.list(p),
            b'.' if b.get(p + 1).is_some_and(|c| is_name_start(*c)) => {
                let mut q = p + 1;
                while q < end && is_name_char(b[q]) {
                    q += 1;
                }
                if q >= end || b[q] != b'.' {
                    return Err((p, "enumeration not closed by '.'"));
                }
                self.out.push(Value::Enum(Span { start: p as u32 + 1, end: q as u32 }));
                Ok(q + 1)
            }
            c if c.is_ascii_digit() || c == b'-' || c == b'+' || c == b'.' => self.number(p),
            c if is_name_start(c) => self.typed(p),
            _ => Err((p, "unexpected character in a parameter")),
        }
    }

    fn number(&mut self, p: usize) -> Result<usize, ValueError> {
        let (b, end) = (self.bytes, self.end);
        let mut q = p;
        if b[q] == b'-' || b[q] == b'+' {
            q += 1;
        }
        let digits_start = q;
        while q < end && b[q].is_ascii_digit() {
            q += 1;
        }
        let int_end = q;
        let mut is_real = false;
        if q < end && b[q] == b'.' {
            is_real = true;
            q += 1;
            while q < end && b[q].is_ascii_digit() {
                q += 1;
            }
        }
        if q < end && (b[q] == b'E' || b[q] == b'e') {
            is_real = true;
            q += 1;
            if q < end && (b[q] == b'-' || b[q] == b'+') {
                q += 1;
            }
            let e = q;
            while q < end && b[q].is_ascii_digit() {
                q += 1;
            }
            if q == e {
                return Err((p, "malformed exponent"));
            }
        }
        if q == digits_start || (int_end == digits_start && q == digits_start + 1) {
            return Err((p, "malformed number"));
        }
        if !is_real {
            if let Some((v, _)) = parse_uint(b, digits_start, int_end) {
                let v = i64::try_from(v).ok().map(|v| if b[p] == b'-' { -v } else { v });
                if let Some(v) = v {
                    self.out.push(Value::Int(v));
                    return Ok(q);
                }
            }
        }
        // A trailing '.' with no digits ("1.") and a leading '+' are both fine for fast-float.
        let text = &b[p..q];
        let v: f64 = fast_float2::parse(text).map_err(|_| (p, "malformed real"))?;
        self.out.push(Value::Real(v));
        Ok(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<(u64, Vec<Value>), ValueError> {
        let b = s.as_bytes();
        let mut out = Vec::new();
        let id = parse_record(b, Span { start: 0, end: b.len() as u32 }, &mut out)?;
        Ok((id, out))
    }

    #[test]
    fn value_is_sixteen_bytes() {
        assert_eq!(std::mem::size_of::<Value>(), 16);
    }

    #[test]
    fn simple_record() -> Result<(), ValueError> {
        let (id, v) = parse("#12 = CARTESIAN_POINT ( 'p', (1., -2.5E-3, 3) )")?;
        assert_eq!(id, 12);
        assert!(matches!(v[0], Value::Typed { len: 2, end: 6, .. }));
        assert!(matches!(v[1], Value::Str(_)));
        assert_eq!(v[2], Value::List { len: 3, end: 6 });
        assert_eq!(v[3], Value::Real(1.0));
        assert_eq!(v[4], Value::Real(-2.5e-3));
        assert_eq!(v[5], Value::Int(3));
        Ok(())
    }

    #[test]
    fn complex_typed_enum_null_derived() -> Result<(), ValueError> {
        let (_, v) = parse("#1=(A(.T.,$)B(*,LENGTH_MEASURE(2.),#5)/* c */)")?;
        assert_eq!(v[0], Value::List { len: 2, end: v.len() as u32 });
        assert!(v.contains(&Value::Null));
        assert!(v.contains(&Value::Derived));
        assert!(v.contains(&Value::Ref(5)));
        assert!(v.contains(&Value::Real(2.0)));
        Ok(())
    }

    #[test]
    fn rejects_garbage() {
        assert!(parse("#1=A(1,,2)").is_err());
        assert!(parse("#1=A(1").is_err());
        assert!(parse("#1 A(1)").is_err());
        assert!(parse("#1=A(.T)").is_err());
        assert!(parse("#1=A(1.E)").is_err());
        assert!(parse("#1=A(-)").is_err());
    }
}
