//! What both CSV readers of the toolkit (the monitor log, [`crate::monitor_log`],
//! and the profile, [`crate::profile`]) check in the text itself, beside
//! the values: a field that runs over a line end, a file saved as UTF-16,
//! and how a bad field is quoted in a message.
//!
//! A quote that opens a field and is never closed makes a CSV reader take
//! everything after it, to the end of the file, as one field. In a column
//! that the reader ignores, that would silently drop the rest of a log (and
//! with it, say, a jam). Neither file has any use for a field over several
//! lines, so a field holding a line end is refused, at the line where its
//! quote opens (the line of its record).

/// The most characters of a field that a message quotes; a longer field is
/// cut there, with an ellipsis.
pub const QUOTE_MAX_CHARS: usize = 40;

/// `field` for a message: as text (invalid UTF-8 replaced), control
/// characters escaped (`\t`, `\u{0}`), cut after [`QUOTE_MAX_CHARS`]
/// characters with an ellipsis, so a message stays one short line.
pub fn quote_field(field: &[u8]) -> String {
    let text = String::from_utf8_lossy(field);
    let mut out = String::new();
    for (n, c) in text.chars().enumerate() {
        if n == QUOTE_MAX_CHARS {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// The index of the first field of `record` that holds a line end (CR or
/// LF): a quoted field that runs on past its line, most likely a quote
/// that is never closed.
pub fn line_spanning_field(record: &csv::ByteRecord) -> Option<usize> {
    if !record.as_slice().iter().any(|&b| b == b'\n' || b == b'\r') {
        return None;
    }
    record
        .iter()
        .position(|f| f.iter().any(|&b| b == b'\n' || b == b'\r'))
}

/// What a message says of a field that runs over a line end.
pub const LINE_SPANNING: &str = "a quote opens this field and is not closed on its line \
                                 (a field may not run over several lines)";

/// Whether the header record `header` says the file is UTF-16 text: a
/// UTF-16 byte-order mark (`FF FE`, `FE FF`) at its start, or NUL bytes
/// (the high bytes of ASCII characters in UTF-16).
pub fn is_utf16(header: &csv::ByteRecord) -> bool {
    let first = header.get(0).unwrap_or(b"");
    first.starts_with(b"\xFF\xFE")
        || first.starts_with(b"\xFE\xFF")
        || header.as_slice().contains(&0)
}

/// What a message says of a UTF-16 file (or a UTF-32 one: its marks are
/// those of UTF-16 and more NUL bytes, and it is told the same way).
pub const UTF16: &str = "the file is UTF-16 or UTF-32 text (a byte-order mark, or NUL bytes \
                         in the header); save it as UTF-8";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_field_is_cut_and_control_characters_escaped() {
        assert_eq!(quote_field(b"0.1x"), "0.1x");
        assert_eq!(quote_field(b""), "");
        let long = "9".repeat(300);
        let q = quote_field(long.as_bytes());
        assert_eq!(q, format!("{}…", "9".repeat(40)));
        assert_eq!(quote_field(&long.as_bytes()[..40]), "9".repeat(40));
        assert_eq!(quote_field(b"a\tb\0"), "a\\tb\\u{0}");
        assert_eq!(quote_field(b"\xFFx"), "\u{FFFD}x");
    }

    fn records(text: &[u8]) -> Vec<csv::ByteRecord> {
        csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_reader(text)
            .byte_records()
            .map(Result::unwrap)
            .collect()
    }

    #[test]
    fn a_field_over_a_line_end_is_found() {
        let r = records(b"a,b,\"open\nc,d\n");
        assert_eq!(r.len(), 1);
        assert_eq!(line_spanning_field(&r[0]), Some(2));
        let r = records(b"a,\"x\r\ny\",z\n");
        assert_eq!(line_spanning_field(&r[0]), Some(1));
        let r = records(b"a,\"q,q\",\"\"\"\"\nb,c,d\n");
        assert!(r.iter().all(|r| line_spanning_field(r).is_none()));
    }

    #[test]
    fn utf16_is_told_from_its_marks() {
        let utf16le: Vec<u8> = "\u{feff}time_s,x\n"
            .encode_utf16()
            .flat_map(u16::to_le_bytes)
            .collect();
        let utf16be: Vec<u8> = "time_s,x\n"
            .encode_utf16()
            .flat_map(u16::to_be_bytes)
            .collect();
        for text in [utf16le, utf16be] {
            assert!(is_utf16(&records(&text)[0]), "{text:?}");
        }
        assert!(!is_utf16(&records("\u{feff}time_s,x\n".as_bytes())[0]));
        assert!(!is_utf16(&records(b"time_s,x\n")[0]));
    }
}
