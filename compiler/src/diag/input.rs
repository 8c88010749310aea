//! Reading the text files nsvla is given (`.nsv`, `.bddl`, plans, instructions), once
//! for every reader: a file that cannot be read is `E0001` (exit 2); a file whose bytes
//! are not UTF-8 is bad input, `E0004` (exit 1), naming the first bad byte; a leading
//! byte-order mark is dropped, as editors on Windows write one.

use super::{Code, Diagnostic};
use std::path::Path;

/// The UTF-8 byte-order mark.
const BOM: &str = "\u{feff}";

/// Read `path` as text (see the module docs).
pub fn read_source(path: &Path) -> Result<String, Diagnostic> {
    let bytes = std::fs::read(path).map_err(|e| {
        Diagnostic::new(
            Code::IoRead,
            format!("cannot read `{}`: {e}", path.display()),
        )
    })?;
    decode_source(bytes, &path.display().to_string())
}

/// Bytes read from `name` as text: `E0004` if they are not UTF-8, a leading BOM dropped.
pub fn decode_source(bytes: Vec<u8>, name: &str) -> Result<String, Diagnostic> {
    match String::from_utf8(bytes) {
        Ok(mut text) => {
            if text.starts_with(BOM) {
                text.drain(..BOM.len());
            }
            Ok(text)
        }
        Err(e) => {
            let bytes = e.as_bytes();
            let at = e.utf8_error().valid_up_to();
            let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
            Err(Diagnostic::new(
                Code::NotUtf8,
                format!(
                    "`{name}` is not UTF-8 text: byte 0x{:02x} at offset {at} (line {line}) does not decode",
                    bytes[at]
                ),
            )
            .with_help("save the file as UTF-8"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latin1_bytes_are_bad_input_naming_the_byte() {
        let d = decode_source(b"put the caf\xe9 mug".to_vec(), "f").unwrap_err();
        assert_eq!(d.code, Code::NotUtf8);
        assert!(
            d.message.contains("0xe9 at offset 11 (line 1)"),
            "{}",
            d.message
        );
    }

    #[test]
    fn a_leading_byte_order_mark_is_dropped() {
        let t = decode_source(b"\xef\xbb\xbfscene k {}".to_vec(), "f").unwrap();
        assert_eq!(t, "scene k {}");
    }
}
