//! Fuzz target of the language server's message loop (issue #17): random and mutated
//! frames through the real binary over stdio. The seed corpus is real client traffic
//! (`tests/fuzz/lsp/neovim-0.7.2-session.lsp`, recorded from headless Neovim 0.7.2
//! editing `examples/03_closed_drawer.nsv`; `more-requests.jsonl` adds the requests that
//! Neovim did not send); each case mutates a seed at the JSON level (values, keys, ids,
//! methods, positions, batches), at the byte level (flips, cuts, insertions) or at the
//! framing level (no header, a bad, huge, short or long `Content-Length`, odd headers,
//! garbage), and is followed by a probe request. Asserted for every case: the server is
//! still running, the probe is answered, every request of the case that has an id
//! (integer or string) is answered with a result or an error before the probe, and a body
//! that is not JSON or an empty batch gets at least one error. At the end the server
//! shuts down with status 0.
//!
//! Bounded and deterministic by default: 300 cases from seed 17 (the same frames on every
//! run). Longer runs:
//!
//! ```sh
//! NSVLA_FUZZ_SECS=600 NSVLA_FUZZ_SEED=5 NSVLA_LSP_BIN=target/release/nsvlac \
//!   cargo test --test lsp_fuzz -- --nocapture
//! ```
//!
//! `NSVLA_FUZZ_SECS` runs cases until that many seconds have passed, `NSVLA_FUZZ_ITERS`
//! bounds the number of cases (300 by default, unbounded when only a time is given),
//! `NSVLA_FUZZ_SEED` changes the seed (the names are those of the compiler's harness),
//! `NSVLA_LSP_BIN` fuzzes another build of the server (the test's own by default). The
//! rate (messages per second, probes included) and the error codes seen are printed.

mod common;

use common::lsp::Client;
use proptest::prelude::Rng;
use proptest::test_runner::{RngAlgorithm, TestRng};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const DEFAULT_CASES: usize = 300;
const DEFAULT_SEED: u64 = 17;

/// Methods a mutation may put in a message (never `exit` or `shutdown`: they end the
/// session by design).
const METHODS: &[&str] = &[
    "textDocument/hover",
    "textDocument/definition",
    "textDocument/completion",
    "textDocument/formatting",
    "textDocument/codeAction",
    "textDocument/references",
    "textDocument/prepareRename",
    "textDocument/rename",
    "textDocument/documentSymbol",
    "textDocument/semanticTokens/full",
    "textDocument/foldingRange",
    "textDocument/didOpen",
    "textDocument/didChange",
    "textDocument/didClose",
    "textDocument/didSave",
    "workspace/didChangeWatchedFiles",
    "initialize",
    "initialized",
    "$/cancelRequest",
    "$/setTrace",
    "workspace/symbol",
    "",
    "textDocument/",
];

/// The corpus: message bodies from the recorded session and the JSON lines, without
/// `exit` and `shutdown`.
fn seeds() -> Vec<Value> {
    let dir = common::repo().join("tests/fuzz/lsp");
    let session = std::fs::read(dir.join("neovim-0.7.2-session.lsp")).unwrap();
    let mut bodies = Vec::new();
    let mut rest = &session[..];
    while let Some(end) = rest.windows(4).position(|w| w == b"\r\n\r\n") {
        let header = std::str::from_utf8(&rest[..end]).unwrap();
        let len: usize = header
            .strip_prefix("Content-Length: ")
            .and_then(|v| v.parse().ok())
            .expect("the recording is framed");
        let body = &rest[end + 4..end + 4 + len];
        bodies.push(serde_json::from_slice::<Value>(body).unwrap());
        rest = &rest[end + 4 + len..];
    }
    let lines = std::fs::read_to_string(dir.join("more-requests.jsonl")).unwrap();
    bodies.extend(
        lines
            .lines()
            .map(|l| serde_json::from_str::<Value>(l).unwrap()),
    );
    bodies.retain(|b| !ends_session(b));
    assert!(bodies.len() >= 15, "the corpus is smaller than expected");
    bodies
}

fn ends_session(v: &Value) -> bool {
    let one = |m: &Value| matches!(m["method"].as_str(), Some("exit" | "shutdown"));
    match v {
        Value::Array(items) => items.iter().any(one),
        v => one(v),
    }
}

/// What the server must do with one case.
#[derive(Debug, Default)]
struct Expect {
    /// Ids of requests that must be answered.
    ids: Vec<Value>,
    /// At least this many error responses.
    errors: usize,
}

/// The expectation for a body the server reads as one frame.
fn expect_of(body: &[u8]) -> Expect {
    let Ok(v) = serde_json::from_slice::<Value>(body) else {
        return Expect {
            ids: vec![],
            errors: 1,
        };
    };
    let items = match v {
        Value::Array(items) if items.is_empty() => {
            return Expect {
                ids: vec![],
                errors: 1,
            }
        }
        Value::Array(items) => items,
        v => vec![v],
    };
    let ids = items
        .iter()
        .filter(|m| m["method"].is_string())
        .filter_map(|m| match m.get("id") {
            Some(id @ (Value::Number(_) | Value::String(_))) => Some(id.clone()),
            _ => None,
        })
        .collect();
    Expect { ids, errors: 0 }
}

struct Gen {
    rng: TestRng,
    seeds: Vec<Value>,
}

impl Gen {
    fn new(seed: u64, seeds: Vec<Value>) -> Gen {
        let mut bytes = [0u8; 32];
        bytes[..8].copy_from_slice(&seed.to_le_bytes());
        Gen {
            rng: TestRng::from_seed(RngAlgorithm::ChaCha, &bytes),
            seeds,
        }
    }

    fn below(&mut self, n: usize) -> usize {
        (self.rng.next_u64() % n.max(1) as u64) as usize
    }

    fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }

    fn seed(&mut self) -> Value {
        let i = self.below(self.seeds.len());
        self.seeds[i].clone()
    }

    fn random_value(&mut self) -> Value {
        match self.below(12) {
            0 => Value::Null,
            1 => json!(true),
            2 => json!(-1),
            3 => json!(u64::MAX),
            4 => json!(1.5e300),
            5 => json!(""),
            6 => json!("\u{0}\u{1b}]0;x\u{7}😀\u{feff}é"),
            7 => json!([]),
            8 => json!({}),
            9 => json!("file:///does/not/exist.nsv"),
            10 => json!({"line": u32::MAX, "character": -3}),
            _ => json!(self.pick(METHODS).to_string()),
        }
    }

    /// `f` applied to a random node of `v` (a walk of up to 5 steps down).
    fn at_random_node(&mut self, v: &mut Value, f: &mut dyn FnMut(&mut Gen, &mut Value)) {
        let depth = self.below(6);
        self.walk(v, depth, f);
    }

    fn walk(&mut self, v: &mut Value, depth: usize, f: &mut dyn FnMut(&mut Gen, &mut Value)) {
        let len = match &*v {
            Value::Object(o) => o.len(),
            Value::Array(a) => a.len(),
            _ => 0,
        };
        if depth == 0 || len == 0 {
            return f(self, v);
        }
        let i = self.below(len);
        let child = match v {
            Value::Object(o) => o.values_mut().nth(i),
            Value::Array(a) => a.get_mut(i),
            _ => None,
        };
        if let Some(child) = child {
            self.walk(child, depth - 1, f);
        }
    }

    fn json_mutation(&mut self) -> Value {
        let mut v = self.seed();
        match self.below(9) {
            0 => {}
            1 => self.at_random_node(&mut v, &mut |g, n| *n = g.random_value()),
            2 => self.at_random_node(&mut v, &mut |g, n| {
                if let Value::Object(o) = n {
                    if !o.is_empty() {
                        let i = g.below(o.len());
                        let k = o.keys().nth(i).cloned().unwrap_or_default();
                        o.remove(&k);
                    }
                }
            }),
            3 => v["method"] = json!(self.pick(METHODS).to_string()),
            4 => {
                let ids = [
                    Value::Null,
                    json!(-1),
                    json!(1.5),
                    json!(1u64 << 40),
                    json!("an id"),
                    json!([]),
                    json!({}),
                    json!(true),
                    json!(self.below(1000)),
                ];
                v["id"] = self.pick(&ids).clone();
            }
            5 => {
                let n = self.below(4);
                v = Value::Array((0..n).map(|_| self.seed()).collect());
            }
            6 => {
                if let Value::Object(o) = &mut v {
                    o.remove("method");
                }
            }
            7 => {
                let p = self.random_value();
                v["params"]["position"] = p;
            }
            _ => {
                let t = self.random_value();
                v["params"]["textDocument"]["text"] = t;
            }
        }
        v
    }

    fn byte_mutation(&mut self, mut body: Vec<u8>) -> Vec<u8> {
        match self.below(3) {
            0 => {
                for _ in 0..1 + self.below(4) {
                    let i = self.below(body.len());
                    body[i] ^= 1 << self.below(8);
                }
            }
            1 => body.truncate(self.below(body.len())),
            _ => {
                let at = self.below(body.len() + 1);
                let junk: Vec<u8> = (0..1 + self.below(8))
                    .map(|_| self.rng.next_u64() as u8)
                    .collect();
                body.splice(at..at, junk);
            }
        }
        body
    }

    /// One case: the bytes to send and what the server must do with them.
    fn case(&mut self) -> (Vec<u8>, Expect) {
        let v = loop {
            let v = self.json_mutation();
            if !ends_session(&v) {
                break v;
            }
        };
        let mut body = serde_json::to_vec(&v).unwrap();
        if self.below(4) == 0 {
            body = self.byte_mutation(body);
            if serde_json::from_slice::<Value>(&body).is_ok_and(|v| ends_session(&v)) {
                return self.case();
            }
        }
        let framed = |header: &str, body: &[u8]| [header.as_bytes(), body].concat();
        let broken = Expect {
            ids: vec![],
            errors: 1,
        };
        match self.below(24) {
            // Framing errors: the body is never read as one.
            // (Blank bytes between frames are skipped silently.)
            0 if body.iter().all(|b| b" \t\r\n".contains(b)) => (body, Expect::default()),
            0 => (body.clone(), broken),
            1 => (framed("Content-Length: 12x\r\n\r\n", &body), broken),
            2 => (
                framed("Content-Length: 99999999999999\r\n\r\n", &body),
                broken,
            ),
            3 => {
                let mut junk: Vec<u8> = (0..1 + self.below(64))
                    .map(|_| self.rng.next_u64() as u8)
                    .collect();
                junk[0] = b'#';
                (junk, broken)
            }
            // A short or a long Content-Length: the server reads a prefix, or the body
            // and padding.
            4 if !body.is_empty() => {
                let len = self.below(body.len());
                let h = format!("Content-Length: {len}\r\n\r\n");
                (framed(&h, &body), expect_of(&body[..len]))
            }
            5 => {
                let pad = vec![b'x'; 1 + self.below(8)];
                let read = [&body[..], &pad].concat();
                let h = format!("Content-Length: {}\r\n\r\n", read.len());
                (framed(&h, &read), expect_of(&read))
            }
            // Headers a client may send.
            6 => {
                let h = format!(
                    "content-length: {}\nContent-Type: application/vscode-jsonrpc; charset=utf-8\n\n",
                    body.len()
                );
                (framed(&h, &body), expect_of(&body))
            }
            _ => {
                let h = format!("Content-Length: {}\r\n\r\n", body.len());
                (framed(&h, &body), expect_of(&body))
            }
        }
    }
}

fn env_u64(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

#[test]
fn the_server_answers_every_request_of_random_and_mutated_frames_and_stays_up() {
    let seed = env_u64("NSVLA_FUZZ_SEED").unwrap_or(DEFAULT_SEED);
    let budget = env_u64("NSVLA_FUZZ_SECS").map(Duration::from_secs);
    let iters = env_u64("NSVLA_FUZZ_ITERS")
        .map(|n| n as usize)
        .unwrap_or(match budget {
            Some(_) => usize::MAX,
            None => DEFAULT_CASES,
        });
    let bin = std::env::var_os("NSVLA_LSP_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_nsvlac")));
    let cache = common::scratch("lsp-fuzz");
    let corpus = seeds();
    let open = corpus
        .iter()
        .find(|m| m["method"] == "textDocument/didOpen")
        .cloned()
        .expect("the corpus opens a document");
    let mut gen = Gen::new(seed, corpus);
    let mut c = Client::start_with(Path::new(&bin), &cache);
    c.initialize();
    c.send(open);

    let start = Instant::now();
    let (mut cases, mut messages, mut answered) = (0usize, 0usize, 0usize);
    let mut by_code = std::collections::BTreeMap::<i64, usize>::new();
    loop {
        if cases >= iters || budget.is_some_and(|b| start.elapsed() >= b) {
            break;
        }
        let (bytes, expect) = gen.case();
        let probe = json!(format!("probe-{cases}"));
        c.send_raw(&bytes);
        c.send(
            json!({"jsonrpc": "2.0", "id": probe, "method": "textDocument/hover",
            "params": {"textDocument": {"uri": "file:///tmp/edcap/doc.nsv"},
                       "position": {"line": 0, "character": 0}}}),
        );
        let seen = c.until_response(&probe);
        assert!(c.alive(), "case {cases}: the server exited");
        let responses: Vec<&Value> = seen.iter().filter(|m| m.get("method").is_none()).collect();
        for r in &responses {
            assert!(
                r.get("result").is_some() != r.get("error").is_some(),
                "case {cases}: not a response (one of result and error): {r}"
            );
        }
        for id in &expect.ids {
            assert!(
                responses[..responses.len() - 1]
                    .iter()
                    .any(|r| &r["id"] == id),
                "case {cases}: request {id} was not answered; sent {:?}; saw {seen:#?}",
                String::from_utf8_lossy(&bytes)
            );
        }
        let errors = responses.iter().filter(|r| r["error"].is_object()).count();
        for r in &responses {
            if let Some(code) = r["error"]["code"].as_i64() {
                *by_code.entry(code).or_default() += 1;
            }
        }
        assert!(
            errors >= expect.errors,
            "case {cases}: no error for {:?}; saw {seen:#?}",
            String::from_utf8_lossy(&bytes)
        );
        cases += 1;
        messages += 2;
        answered += responses.len();
    }
    let took = start.elapsed().as_secs_f64();
    eprintln!(
        "lsp fuzz: seed {seed}, {cases} cases, {messages} messages in {took:.2} s ({:.0} messages/s), {answered} responses, errors by code {by_code:?}; server {}",
        messages as f64 / took,
        bin.display()
    );
    let status = c.shut_down();
    assert!(status.success(), "{status:?}");
    let _ = std::fs::remove_dir_all(&cache);
}
