//! The language server answers protocol errors and stays up (issue #17, item 7), through
//! the real binary over stdio: a malformed frame gets -32700, an empty batch or a body
//! without `method` gets -32600 (id null when it has none), a missing, non-numeric or
//! huge `Content-Length` is answered and skipped without exiting or allocating what it
//! claims; each time the next request is served. Also the lifecycle around them:
//! requests before `initialize` and after `shutdown`, `exit` without `shutdown`.

mod common;

use common::lsp::{Client, PATIENCE};
use serde_json::{json, Value};
use std::time::Duration;

fn started(name: &str) -> (Client, std::path::PathBuf) {
    let cache = common::scratch(&format!("lsp-protocol-{name}"));
    let mut c = Client::start(&cache);
    c.initialize();
    (c, cache)
}

/// The next response (not a notification the server sends of its own).
fn next_response(c: &Client) -> Value {
    loop {
        let m = c.recv(PATIENCE).expect("a response in time");
        if m.get("method").is_none() {
            return m;
        }
    }
}

fn assert_error(m: &Value, code: i64, id: Value) {
    assert_eq!(m["error"]["code"], code, "{m}");
    assert_eq!(m["id"], id, "{m}");
    assert!(m["error"]["message"].is_string(), "{m}");
}

/// A request still gets its answer: the server is up and in step with the stream.
fn assert_serves(c: &mut Client) {
    let (r, _) = c.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": "file:///nowhere.nsv"}, "position": {"line": 0, "character": 0}}),
    );
    assert!(r.get("result").is_some(), "{r}");
    assert!(c.alive());
}

#[test]
fn a_malformed_frame_gets_a_parse_error_and_the_next_request_is_served() {
    let (mut c, cache) = started("malformed");
    c.send_raw(b"Content-Length: 5\r\n\r\n{bad}");
    assert_error(&next_response(&c), -32700, Value::Null);
    assert_serves(&mut c);
    assert!(c.shut_down().success());
    let _ = std::fs::remove_dir_all(&cache);
}

#[test]
fn an_empty_batch_and_a_body_without_method_get_invalid_request() {
    let (mut c, cache) = started("invalid");
    c.send_body(b"[]");
    assert_error(&next_response(&c), -32600, Value::Null);
    c.send(json!({"jsonrpc": "2.0", "id": 41, "params": {}}));
    assert_error(&next_response(&c), -32600, json!(41));
    c.send(json!({"jsonrpc": "2.0", "params": {}}));
    assert_error(&next_response(&c), -32600, Value::Null);
    c.send(json!({"jsonrpc": "2.0", "id": "x", "method": 7}));
    assert_error(&next_response(&c), -32600, json!("x"));
    c.send_body(b"42");
    assert_error(&next_response(&c), -32600, Value::Null);
    assert_serves(&mut c);
    assert!(c.shut_down().success());
    let _ = std::fs::remove_dir_all(&cache);
}

#[test]
fn a_missing_or_non_numeric_content_length_is_answered_and_skipped() {
    let (mut c, cache) = started("no-length");
    for frame in [
        &b"Content-Type: application/vscode-jsonrpc\r\n\r\n{\"id\": 1}"[..],
        b"Content-Length: five\r\n\r\n{}",
        b"Content-Length: -3\r\n\r\n{}",
        b"{\"jsonrpc\": \"2.0\", \"id\": 9, \"method\": \"textDocument/hover\"}",
    ] {
        c.send_raw(frame);
        assert_error(&next_response(&c), -32700, Value::Null);
        assert_serves(&mut c);
    }
    assert!(c.shut_down().success());
    let _ = std::fs::remove_dir_all(&cache);
}

/// Peak resident memory of a process (`VmHWM`, kB), on Linux.
fn peak_rss_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[test]
fn a_huge_content_length_is_refused_without_allocating_it() {
    let (mut c, cache) = started("huge");
    let before = peak_rss_kb(c.child.id());
    c.send_raw(b"Content-Length: 99999999999\r\n\r\n{}");
    assert_error(&next_response(&c), -32600, Value::Null);
    assert_serves(&mut c);
    // One within the limit (60 MiB) but never sent: the server waits for the bytes,
    // holding only what came.
    c.send_raw(b"Content-Length: 62914560\r\n\r\n{\"jsonrpc\": \"2.0\"");
    std::thread::sleep(Duration::from_millis(300));
    assert!(c.alive());
    if let (Some(before), Some(after)) = (before, peak_rss_kb(c.child.id())) {
        assert!(
            after < before + 16 * 1024,
            "peak RSS grew from {before} kB to {after} kB"
        );
    }
    // The end of input inside that body: one parse error, then a clean exit.
    c.close_input();
    assert_error(&next_response(&c), -32700, Value::Null);
    let status = c.child.wait().unwrap();
    assert_eq!(status.code(), Some(0), "{status:?}");
    let _ = std::fs::remove_dir_all(&cache);
}

#[test]
fn a_batch_is_answered_request_by_request() {
    let (mut c, cache) = started("batch");
    let hover = |id: i64| {
        json!({"jsonrpc": "2.0", "id": id, "method": "textDocument/hover",
               "params": {"textDocument": {"uri": "file:///nowhere.nsv"}, "position": {"line": 0, "character": 0}}})
    };
    c.send(json!([hover(71), {"jsonrpc": "2.0", "method": "$/setTrace", "params": {"value": "off"}}, hover(72), {"id": 73}]));
    let mut ids: Vec<Value> = (0..3).map(|_| next_response(&c)["id"].clone()).collect();
    ids.sort_by_key(|v| v.as_i64());
    assert_eq!(ids, [json!(71), json!(72), json!(73)]);
    assert_serves(&mut c);
    assert!(c.shut_down().success());
    let _ = std::fs::remove_dir_all(&cache);
}

#[test]
fn requests_before_initialize_are_refused_and_initialize_then_works() {
    let cache = common::scratch("lsp-protocol-early");
    let mut c = Client::start(&cache);
    let (r, _) = c.request("textDocument/hover", json!({}));
    assert_error(&r, -32002, json!(1));
    let init = c.initialize();
    assert!(init["result"]["capabilities"].is_object(), "{init}");
    let (again, _) = c.request("initialize", json!({"capabilities": {}}));
    assert_eq!(again["error"]["code"], -32600, "{again}");
    assert_serves(&mut c);
    assert!(c.shut_down().success());
    let _ = std::fs::remove_dir_all(&cache);
}

#[test]
fn after_shutdown_requests_are_refused_and_exit_without_shutdown_is_status_1() {
    let (mut c, cache) = started("shutdown");
    let (s, _) = c.request("shutdown", Value::Null);
    assert_eq!(s["result"], Value::Null, "{s}");
    let (r, _) = c.request("textDocument/hover", json!({}));
    assert_eq!(r["error"]["code"], -32600, "{r}");
    c.notify("exit", Value::Null);
    assert_eq!(c.child.wait().unwrap().code(), Some(0));

    let (mut c, _) = started("no-shutdown");
    c.notify("exit", Value::Null);
    assert_eq!(c.child.wait().unwrap().code(), Some(1));
    let _ = std::fs::remove_dir_all(&cache);
}
