//! The LSP base protocol over a byte stream, tolerant of whatever a broken or hostile
//! client sends: the server answers protocol errors and goes on (issue #17, item 7).
//!
//! Framing: a header block (`Name: value` lines, each ending in CRLF or LF, then an empty
//! line), then `Content-Length` bytes of JSON. What goes wrong, and the answer:
//! - a body that is not JSON: `-32700` Parse error, `id` null;
//! - an empty batch, a body that is not an object, an object without `method` (and not a
//!   response), a `method` that is not a string, an `id` that is not a number or a
//!   string: `-32600` Invalid Request, with the message's `id` when it has a usable one,
//!   else `id` null;
//! - a header block without a valid `Content-Length` (missing, not a number), a
//!   malformed header line, a block over [`MAX_HEADER`] bytes: `-32700`, then the reader
//!   *resynchronises*: it skips to the next `Content-Length:` after the start of the bad
//!   block (so the next well-formed frame is served);
//! - a `Content-Length` over [`MAX_BODY`]: `-32600`, and the same resynchronisation (no
//!   allocation of the claimed size; a genuine oversized body is skipped as it arrives);
//! - a non-empty batch: each element is handled as if it came alone (LSP has no batches;
//!   every request in it gets its own answer).
//!
//! Memory is bounded by [`MAX_HEADER`] + [`MAX_BODY`] + one read. [`decode`] and
//! [`FrameReader`] are pure (no threads, no stdio) so that tests and the fuzz target drive
//! them directly; [`stdio`] wires them to standard input and output.

use lsp_server::{Connection, Message, RequestId, Response};
use serde_json::{json, Value};
use std::io::{Read, Write};
use std::thread::JoinHandle;

/// The largest header block accepted (bytes).
pub const MAX_HEADER: usize = 8 * 1024;
/// The largest body accepted (bytes).
pub const MAX_BODY: usize = 64 << 20;

/// JSON-RPC: the body is not JSON.
pub const PARSE_ERROR: i32 = -32700;
/// JSON-RPC: the body is JSON but not a request, notification or response.
pub const INVALID_REQUEST: i32 = -32600;

/// What one frame of the stream holds.
#[derive(Debug)]
pub enum Decoded {
    /// A message for the server.
    Message(Message),
    /// A protocol error: this JSON-RPC error response is sent back as it is.
    Error(Value),
}

/// A JSON-RPC error response (`id` may be null).
pub fn error_response(id: Value, code: i32, message: impl Into<String>) -> Value {
    json!({"jsonrpc": "2.0", "id": id, "error": {"code": code, "message": message.into()}})
}

/// The messages (and protocol errors) of one frame's body.
pub fn decode(body: &[u8]) -> Vec<Decoded> {
    match serde_json::from_slice::<Value>(body) {
        Err(e) => vec![Decoded::Error(error_response(
            Value::Null,
            PARSE_ERROR,
            format!("Parse error: the message is not JSON ({e})"),
        ))],
        Ok(Value::Array(items)) if items.is_empty() => vec![Decoded::Error(error_response(
            Value::Null,
            INVALID_REQUEST,
            "Invalid Request: an empty batch",
        ))],
        Ok(Value::Array(items)) => items.into_iter().filter_map(decode_value).collect(),
        Ok(v) => decode_value(v).into_iter().collect(),
    }
}

/// One JSON value as a message; `None` for a client's response we cannot read (a
/// response is never answered).
fn decode_value(v: Value) -> Option<Decoded> {
    let invalid = |id: Value, what: &str| {
        Some(Decoded::Error(error_response(
            id,
            INVALID_REQUEST,
            format!("Invalid Request: {what}"),
        )))
    };
    let Value::Object(mut o) = v else {
        return invalid(Value::Null, "a message is a JSON object");
    };
    let raw_id = o.remove("id");
    // The id an error can be addressed to: a number or a string, else null.
    let reply_id = match &raw_id {
        Some(id @ (Value::Number(_) | Value::String(_))) => id.clone(),
        _ => Value::Null,
    };
    let id = raw_id
        .clone()
        .and_then(|id| serde_json::from_value::<RequestId>(id).ok());
    match o.remove("method") {
        Some(Value::String(method)) => {
            let params = o.remove("params").unwrap_or(Value::Null);
            match (raw_id, id) {
                (None, _) => Some(Decoded::Message(Message::Notification(
                    lsp_server::Notification { method, params },
                ))),
                (Some(_), Some(id)) => {
                    Some(Decoded::Message(Message::Request(lsp_server::Request {
                        id,
                        method,
                        params,
                    })))
                }
                (Some(_), None) => invalid(reply_id, "`id` must be an integer or a string"),
            }
        }
        Some(_) => invalid(reply_id, "`method` must be a string"),
        None if o.contains_key("result") || o.contains_key("error") => {
            o.insert("id".into(), raw_id.unwrap_or(Value::Null));
            serde_json::from_value::<Response>(Value::Object(o))
                .ok()
                .map(|r| Decoded::Message(Message::Response(r)))
        }
        None => invalid(reply_id, "the message has no `method`"),
    }
}

/// Frames read from a byte stream, with its own buffer (so that a bad header block can be
/// looked at before it is consumed, and skipped past).
pub struct FrameReader<R> {
    src: R,
    buf: Vec<u8>,
    /// Where the unread bytes of `buf` start.
    start: usize,
    eof: bool,
    /// A bad header block was answered: skip past it before the next frame (done then,
    /// not before the answer, which must not wait for more input).
    skip: bool,
}

/// What [`FrameReader::next`] read.
#[derive(Debug, PartialEq)]
pub enum Frame {
    /// A well-framed body (not yet decoded).
    Body(Vec<u8>),
    /// The framing was broken: send this error response; the reader has moved on.
    Error(Value),
}

const READ_CHUNK: usize = 64 * 1024;
const CONTENT_LENGTH: &[u8] = b"content-length:";

impl<R: Read> FrameReader<R> {
    pub fn new(src: R) -> Self {
        FrameReader {
            src,
            buf: Vec::new(),
            start: 0,
            eof: false,
            skip: false,
        }
    }

    fn unread(&self) -> &[u8] {
        &self.buf[self.start..]
    }

    fn consume(&mut self, n: usize) {
        self.start += n;
        if self.start == self.buf.len() {
            self.buf.clear();
            self.start = 0;
        }
    }

    /// Read more bytes; false at the end of the stream. Retries interrupted reads; other
    /// read errors end the stream.
    fn fill(&mut self) -> bool {
        if self.eof {
            return false;
        }
        if self.start > 0 && self.start >= self.buf.len() / 2 {
            self.buf.drain(..self.start);
            self.start = 0;
        }
        let old = self.buf.len();
        self.buf.resize(old + READ_CHUNK, 0);
        loop {
            match self.src.read(&mut self.buf[old..]) {
                Ok(0) => {
                    self.buf.truncate(old);
                    self.eof = true;
                    return false;
                }
                Ok(n) => {
                    self.buf.truncate(old + n);
                    return true;
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(_) => {
                    self.buf.truncate(old);
                    self.eof = true;
                    return false;
                }
            }
        }
    }

    /// The next frame; `None` at the end of the stream (a partial frame there is answered
    /// with one parse error first).
    pub fn next(&mut self) -> Option<Frame> {
        if std::mem::take(&mut self.skip) {
            self.resync();
        }
        // Blank lines between frames are tolerated.
        loop {
            let blank = self
                .unread()
                .iter()
                .take_while(|b| matches!(b, b'\r' | b'\n' | b' ' | b'\t'))
                .count();
            self.consume(blank);
            if !self.unread().is_empty() {
                break;
            }
            if !self.fill() {
                return None;
            }
        }
        let header = loop {
            match parse_header(self.unread()) {
                Header::Incomplete if self.unread().len() > MAX_HEADER => {
                    break Header::Bad("the header block is too long".into())
                }
                Header::Incomplete => {
                    if !self.fill() {
                        return Some(self.truncated("inside a header".into()));
                    }
                }
                Header::Complete { body_at, .. } if body_at > MAX_HEADER => {
                    break Header::Bad("the header block is too long".into())
                }
                h => break h,
            }
        };
        match header {
            Header::Complete { len, body_at } if len <= MAX_BODY as u64 => {
                let len = len as usize;
                while self.unread().len() < body_at + len {
                    if !self.fill() {
                        let came = self.unread().len().saturating_sub(body_at);
                        return Some(self.truncated(format!("{came} bytes into a body of {len}")));
                    }
                }
                let body = self.unread()[body_at..body_at + len].to_vec();
                self.consume(body_at + len);
                Some(Frame::Body(body))
            }
            Header::Complete { len, .. } => {
                self.skip = true;
                Some(Frame::Error(error_response(
                    Value::Null,
                    INVALID_REQUEST,
                    format!("Invalid Request: a body of {len} bytes is over the limit of {MAX_BODY}; skipped to the next header"),
                )))
            }
            Header::Bad(why) => {
                self.skip = true;
                Some(Frame::Error(error_response(
                    Value::Null,
                    PARSE_ERROR,
                    format!("Parse error: {why}; skipped to the next header"),
                )))
            }
            Header::Incomplete => unreachable!("the loop above ends on a complete header"),
        }
    }

    /// The stream ended `where`: what is left is dropped, and answered with one error.
    fn truncated(&mut self, place: String) -> Frame {
        self.consume(self.unread().len());
        Frame::Error(error_response(
            Value::Null,
            PARSE_ERROR,
            format!("Parse error: the stream ended {place}"),
        ))
    }

    /// Skip to the next `Content-Length:` (any case) after the first unread byte.
    fn resync(&mut self) {
        self.consume(1.min(self.unread().len()));
        loop {
            if let Some(at) = find_ci(self.unread(), CONTENT_LENGTH) {
                self.consume(at);
                return;
            }
            // Keep a tail that may be the start of the pattern.
            let keep = CONTENT_LENGTH.len() - 1;
            let n = self.unread().len().saturating_sub(keep);
            self.consume(n);
            if !self.fill() {
                self.consume(self.unread().len());
                return;
            }
        }
    }
}

enum Header {
    /// More bytes are needed.
    Incomplete,
    /// `len` bytes of body start at `body_at`.
    Complete {
        len: u64,
        body_at: usize,
    },
    Bad(String),
}

/// The header block at the start of `bytes`.
fn parse_header(bytes: &[u8]) -> Header {
    let mut at = 0;
    let mut len: Option<u64> = None;
    loop {
        let Some(nl) = bytes[at..].iter().position(|&b| b == b'\n') else {
            // A line that cannot become a header is refused now, not when more comes (a
            // body sent without a header would otherwise wait for the next frame).
            let part = &bytes[at..];
            let name = &part[..part.iter().position(|&b| b == b':').unwrap_or(part.len())];
            if !name.iter().all(|&b| is_token(b) || b == b'\r') {
                return Header::Bad(format!("`{}` is not a header", shown(part)));
            }
            return Header::Incomplete;
        };
        let line = &bytes[at..at + nl];
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        at += nl + 1;
        if line.is_empty() {
            return match len {
                Some(len) => Header::Complete { len, body_at: at },
                None => Header::Bad("the header block has no Content-Length".into()),
            };
        }
        let Some(colon) = line.iter().position(|&b| b == b':') else {
            return Header::Bad(format!("`{}` is not a header", shown(line)));
        };
        let (name, value) = (&line[..colon], &line[colon + 1..]);
        if name.is_empty() || !name.iter().all(|&b| is_token(b)) {
            return Header::Bad(format!("`{}` is not a header", shown(line)));
        }
        if name.eq_ignore_ascii_case(b"content-length") {
            let v = String::from_utf8_lossy(value);
            let v = v.trim();
            match v.parse::<u64>() {
                Ok(n) if v.bytes().all(|b| b.is_ascii_digit()) => len = Some(n),
                _ => {
                    return Header::Bad(format!(
                        "Content-Length `{}` is not a number of bytes",
                        shown(v.as_bytes())
                    ))
                }
            }
        }
    }
}

/// An RFC 7230 token character (header names).
fn is_token(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b"!#$%&'*+-.^_`|~".contains(&b)
}

/// At most 40 characters of a header line, for a message.
fn shown(bytes: &[u8]) -> String {
    let s = String::from_utf8_lossy(bytes);
    let mut out: String = s.chars().take(40).flat_map(char::escape_default).collect();
    if s.chars().count() > 40 {
        out.push_str("...");
    }
    out
}

/// The first position of `pat` (ASCII, lower case) in `hay`, ignoring ASCII case.
fn find_ci(hay: &[u8], pat: &[u8]) -> Option<usize> {
    hay.windows(pat.len())
        .position(|w| w.eq_ignore_ascii_case(pat))
}

/// Write one frame (`body` as JSON) to `out` and flush it.
pub fn write_frame(out: &mut impl Write, body: &[u8]) -> std::io::Result<()> {
    write!(out, "Content-Length: {}\r\n\r\n", body.len())?;
    out.write_all(body)?;
    out.flush()
}

/// A connection over standard input and output with this module's framing, and the
/// writer thread. Two threads: the reader (standard input to the server; protocol errors
/// straight back to standard output) ends at the end of input, and the connection's
/// receiver then disconnects; it is not joined (it may be blocked on standard input when
/// the server exits). The writer (the server's messages to standard output) ends when the
/// connection's sender is dropped, after writing what was sent: join it before exiting.
pub fn stdio() -> (Connection, JoinHandle<()>) {
    let (server, client) = Connection::memory();
    let to_server = client.sender;
    let from_server = client.receiver;
    std::thread::spawn(move || {
        let mut frames = FrameReader::new(std::io::stdin().lock());
        while let Some(frame) = frames.next() {
            let decoded = match frame {
                Frame::Body(body) => decode(&body),
                Frame::Error(e) => vec![Decoded::Error(e)],
            };
            for d in decoded {
                match d {
                    Decoded::Message(m) => {
                        if to_server.send(m).is_err() {
                            return;
                        }
                    }
                    Decoded::Error(e) => {
                        let body = serde_json::to_vec(&e).unwrap_or_default();
                        if write_frame(&mut std::io::stdout().lock(), &body).is_err() {
                            return;
                        }
                    }
                }
            }
        }
    });
    let writer = std::thread::spawn(move || {
        for m in from_server {
            if m.write(&mut std::io::stdout().lock()).is_err() {
                return;
            }
        }
    });
    (server, writer)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(input: &[u8]) -> Vec<Frame> {
        let mut r = FrameReader::new(input);
        std::iter::from_fn(|| r.next()).collect()
    }

    fn code(f: &Frame) -> Option<i64> {
        match f {
            Frame::Error(e) => e["error"]["code"].as_i64(),
            Frame::Body(_) => None,
        }
    }

    const PING: &[u8] = b"Content-Length: 2\r\n\r\n{}";

    #[test]
    fn well_formed_frames_are_read_one_after_another() {
        let input = [PING, b"\r\nContent-Type: x\ncontent-length:3\n\n[1]", PING].concat();
        let got = frames(&input);
        assert_eq!(
            got,
            [
                Frame::Body(b"{}".to_vec()),
                Frame::Body(b"[1]".to_vec()),
                Frame::Body(b"{}".to_vec())
            ]
        );
    }

    #[test]
    fn a_bad_content_length_is_a_parse_error_and_the_next_frame_is_read() {
        for bad in [
            &b"Content-Length: five\r\n\r\n{}"[..],
            b"Content-Type: x\r\n\r\n{}",
            b"Content-Length: -3\r\n\r\n{}",
            b"nonsense\r\n\r\n{}",
            b"{\"jsonrpc\": \"2.0\"}",
        ] {
            let got = frames(&[bad, PING].concat());
            assert_eq!(got.len(), 2, "{:?}: {got:?}", String::from_utf8_lossy(bad));
            assert_eq!(code(&got[0]), Some(-32700));
            assert_eq!(got[1], Frame::Body(b"{}".to_vec()));
        }
    }

    #[test]
    fn a_huge_content_length_is_refused_without_allocating_it() {
        let input = [&b"Content-Length: 99999999999999\r\n\r\n{}"[..], PING].concat();
        let got = frames(&input);
        assert_eq!(code(&got[0]), Some(-32600));
        assert_eq!(got[1], Frame::Body(b"{}".to_vec()));
        // A length past u64 is not a number of bytes.
        let input = [
            &b"Content-Length: 999999999999999999999999\r\n\r\n"[..],
            PING,
        ]
        .concat();
        assert_eq!(code(&frames(&input)[0]), Some(-32700));
    }

    #[test]
    fn a_short_content_length_loses_only_its_own_frame() {
        let body = br#"{"jsonrpc":"2.0","id":1,"method":"x"}"#;
        let input = [&b"Content-Length: 2\r\n\r\n"[..], body, PING].concat();
        let got = frames(&input);
        assert_eq!(got[0], Frame::Body(b"{\"".to_vec()));
        assert_eq!(code(&got[1]), Some(-32700));
        assert_eq!(got[2], Frame::Body(b"{}".to_vec()));
        assert_eq!(got.len(), 3);
    }

    #[test]
    fn a_stream_that_ends_inside_a_frame_gets_one_error() {
        for input in [&b"Content-Length: 10\r\n\r\n{}"[..], b"Content-Len"] {
            let got = frames(input);
            assert_eq!(got.len(), 1);
            assert_eq!(code(&got[0]), Some(-32700));
        }
        assert!(frames(b"\r\n\r\n").is_empty());
    }

    #[test]
    fn an_endless_header_is_cut_at_the_limit() {
        // Without a line end (more than one read), and as one long header line.
        for junk in [
            vec![b'x'; 100_000],
            [&b"X-A: "[..], &[b'a'; 9000], b"\r\n"].concat(),
        ] {
            let got = frames(&[junk, PING.to_vec()].concat());
            assert_eq!(code(&got[0]), Some(-32700), "{got:?}");
            assert_eq!(got[1], Frame::Body(b"{}".to_vec()));
            assert_eq!(got.len(), 2);
        }
    }

    fn error(d: &Decoded) -> (i64, Value) {
        match d {
            Decoded::Error(e) => (e["error"]["code"].as_i64().unwrap(), e["id"].clone()),
            Decoded::Message(m) => panic!("a message: {m:?}"),
        }
    }

    #[test]
    fn bodies_that_are_not_messages_get_json_rpc_errors() {
        assert_eq!(error(&decode(b"{bad}")[0]), (-32700, Value::Null));
        assert_eq!(error(&decode(b"[]")[0]), (-32600, Value::Null));
        assert_eq!(error(&decode(b"5")[0]), (-32600, Value::Null));
        assert_eq!(error(&decode(br#"{"id": 7}"#)[0]), (-32600, json!(7)));
        assert_eq!(
            error(&decode(br#"{"id": "a", "method": 3}"#)[0]),
            (-32600, json!("a"))
        );
        assert_eq!(
            error(&decode(br#"{"id": null, "method": "m"}"#)[0]),
            (-32600, Value::Null)
        );
        assert_eq!(
            error(&decode(br#"{"id": [1], "params": {}}"#)[0]),
            (-32600, Value::Null)
        );
    }

    #[test]
    fn requests_notifications_responses_and_batches_are_messages() {
        let got = decode(
            br#"[{"jsonrpc":"2.0","id":1,"method":"m","params":{"a":1}},
                 {"method":"n"}, {"id":2,"result":null}, {"oops":1}]"#,
        );
        assert_eq!(got.len(), 4);
        let Decoded::Message(Message::Request(r)) = &got[0] else {
            panic!("{got:?}")
        };
        assert_eq!((r.id.clone(), r.method.as_str()), (RequestId::from(1), "m"));
        assert!(matches!(&got[1], Decoded::Message(Message::Notification(n)) if n.method == "n"));
        assert!(matches!(&got[2], Decoded::Message(Message::Response(_))));
        assert_eq!(error(&got[3]), (-32600, Value::Null));
    }
}
