//! Decoding of Part 21 strings: `''`, `\\`, `\X\hh`, `\X2\…\X0\`, `\X4\…\X0\`, `\S\c`, `\P?\`.
//! Raw bytes that are not valid UTF-8 are read as ISO 8859-1, so no file is ever rejected for
//! its strings.

/// Decodes the bytes between a string's quotes.
pub fn decode_string(raw: &[u8]) -> String {
    if !raw.iter().any(|&c| c == b'\\' || c == b'\'' || c >= 0x80) {
        // Pure ASCII without escapes: the common case.
        return String::from_utf8_lossy(raw).into_owned();
    }
    let mut out = String::with_capacity(raw.len());
    let mut i = 0;
    // Raw (unescaped) byte run start, flushed as UTF-8 or Latin-1.
    let mut run = Vec::new();
    let flush = |run: &mut Vec<u8>, out: &mut String| {
        if run.is_empty() {
            return;
        }
        match std::str::from_utf8(run) {
            Ok(s) => out.push_str(s),
            Err(_) => out.extend(run.iter().map(|&b| b as char)),
        }
        run.clear();
    };
    while i < raw.len() {
        let c = raw[i];
        if c == b'\'' && raw.get(i + 1) == Some(&b'\'') {
            run.push(b'\'');
            i += 2;
            continue;
        }
        if c != b'\\' {
            run.push(c);
            i += 1;
            continue;
        }
        let rest = &raw[i..];
        if rest.starts_with(b"\\\\") {
            run.push(b'\\');
            i += 2;
        } else if rest.len() >= 5 && rest[1..3].eq_ignore_ascii_case(b"X\\") {
            match hex_byte(&rest[3..5]) {
                Some(b) => {
                    flush(&mut run, &mut out);
                    out.push(b as char); // ISO 8859-1 code point
                    i += 5;
                }
                None => {
                    run.push(c);
                    i += 1;
                }
            }
        } else if rest.len() >= 4
            && (rest[1..4].eq_ignore_ascii_case(b"X2\\") || rest[1..4].eq_ignore_ascii_case(b"X4\\"))
        {
            let width = if rest[2] == b'2' { 4 } else { 8 };
            flush(&mut run, &mut out);
            let mut j = 4;
            while j + width <= rest.len() && !rest[j..].starts_with(b"\\X0\\") && !rest[j..].starts_with(b"\\x0\\") {
                let cp = std::str::from_utf8(&rest[j..j + width]).ok().and_then(|h| u32::from_str_radix(h, 16).ok());
                match cp {
                    Some(cp) => {
                        out.push(char::from_u32(cp).unwrap_or(char::REPLACEMENT_CHARACTER));
                        j += width;
                    }
                    None => break,
                }
            }
            if rest[j..].len() >= 4 && rest[j..j + 4].eq_ignore_ascii_case(b"\\X0\\") {
                j += 4;
            }
            i += j;
        } else if rest.len() >= 4 && rest[1..3].eq_ignore_ascii_case(b"S\\") {
            flush(&mut run, &mut out);
            out.push(char::from(rest[3].wrapping_add(128)));
            i += 4;
        } else if rest.len() >= 4 && rest[1..2].eq_ignore_ascii_case(b"P") && rest[3] == b'\\' {
            // Code page switch (\PA\ = ISO 8859-1, …): 8859-1 is assumed for \S\ in any case.
            i += 4;
        } else if rest.len() >= 3 && rest[1..3].eq_ignore_ascii_case(b"N\\") {
            out.push('\n');
            i += 3;
        } else {
            run.push(c);
            i += 1;
        }
    }
    flush(&mut run, &mut out);
    out
}

fn hex_byte(h: &[u8]) -> Option<u8> {
    std::str::from_utf8(h).ok().and_then(|s| u8::from_str_radix(s, 16).ok())
}

#[cfg(test)]
mod tests {
    use super::decode_string as d;

    #[test]
    fn escapes() {
        assert_eq!(d(b"it''s"), "it's");
        assert_eq!(d(b"a\\\\b"), "a\\b");
        assert_eq!(d(b"\\X\\E9t\\X\\E9"), "été");
        assert_eq!(d(b"\\X2\\041F0440\\X0\\!"), "Пр!");
        assert_eq!(d(b"\\X4\\0001F600\\X0\\"), "\u{1F600}");
        assert_eq!(d(b"\\S\\i"), "é");
        assert_eq!(d(b"\\PA\\x"), "x");
    }

    #[test]
    fn raw_bytes_never_fail() {
        assert_eq!(d("ü".as_bytes()), "ü");
        assert_eq!(d(b"\xfc\xe4"), "üä");
        assert_eq!(d(b"\\X2\\04"), "04");
        assert_eq!(d(b"\\"), "\\");
    }
}
