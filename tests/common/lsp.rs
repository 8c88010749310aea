//! A language-server client over stdio for the tests, as an editor speaks to `nsvlac lsp
//! --stdio`: framed JSON-RPC out ([`Client::send`], or any bytes with
//! [`Client::send_raw`]), and the server's frames read back on a thread.

use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::time::Duration;

/// How long a test waits for an answer before it fails.
pub const PATIENCE: Duration = Duration::from_secs(20);

pub struct Client {
    pub child: Child,
    stdin: Option<ChildStdin>,
    rx: Receiver<Value>,
    next_id: i64,
}

/// The server's output as frames (it is well-formed: the server writes it).
fn read_frames(stdout: impl Read, tx: std::sync::mpsc::Sender<Value>) {
    let mut r = BufReader::new(stdout);
    loop {
        let mut len = None;
        loop {
            let mut line = String::new();
            if r.read_line(&mut line).unwrap_or(0) == 0 {
                return;
            }
            let line = line.trim_end();
            if line.is_empty() {
                break;
            }
            if let Some(v) = line.strip_prefix("Content-Length: ") {
                len = v.parse::<usize>().ok();
            }
        }
        let mut buf = vec![0; len.expect("the server frames with Content-Length")];
        if r.read_exact(&mut buf).is_err() {
            return;
        }
        let v = serde_json::from_slice(&buf).expect("the server writes JSON");
        if tx.send(v).is_err() {
            return;
        }
    }
}

impl Client {
    /// Start `nsvlac lsp --stdio` (its stdlib cache in `cache`).
    pub fn start(cache: &Path) -> Client {
        Client::start_with(Path::new(env!("CARGO_BIN_EXE_nsvlac")), cache)
    }

    /// Start the server binary `bin` (e.g. a release build).
    pub fn start_with(bin: &Path, cache: &Path) -> Client {
        let mut child = Command::new(bin)
            .args(["lsp", "--stdio"])
            .env("XDG_CACHE_HOME", cache)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("starts");
        let stdin = child.stdin.take().unwrap();
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = channel();
        std::thread::spawn(move || read_frames(stdout, tx));
        Client {
            child,
            stdin: Some(stdin),
            rx,
            next_id: 1,
        }
    }

    /// `initialize` (no client capabilities) and `initialized`; returns the result.
    pub fn initialize(&mut self) -> Value {
        let (init, _) = self.request(
            "initialize",
            json!({"processId": null, "rootUri": null, "capabilities": {}}),
        );
        self.notify("initialized", json!({}));
        init
    }

    /// Write bytes as they are.
    pub fn send_raw(&mut self, bytes: &[u8]) {
        let stdin = self.stdin.as_mut().expect("input is open");
        stdin.write_all(bytes).expect("the server reads");
        stdin.flush().expect("the server reads");
    }

    /// Close the server's standard input (the end of the stream).
    pub fn close_input(&mut self) {
        self.stdin = None;
    }

    /// Frame `body` and send it.
    pub fn send_body(&mut self, body: &[u8]) {
        let mut frame = format!("Content-Length: {}\r\n\r\n", body.len()).into_bytes();
        frame.extend_from_slice(body);
        self.send_raw(&frame);
    }

    pub fn send(&mut self, v: Value) {
        self.send_body(v.to_string().as_bytes());
    }

    pub fn notify(&mut self, method: &str, params: Value) {
        self.send(json!({"jsonrpc": "2.0", "method": method, "params": params}));
    }

    /// The next message from the server, if one comes within `wait`.
    pub fn recv(&self, wait: Duration) -> Option<Value> {
        match self.rx.recv_timeout(wait) {
            Ok(v) => Some(v),
            Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => None,
        }
    }

    /// Messages until the response with id `id` (returned last); panics after
    /// [`PATIENCE`] without it.
    pub fn until_response(&self, id: &Value) -> Vec<Value> {
        let mut seen = Vec::new();
        loop {
            let m = self
                .recv(PATIENCE)
                .unwrap_or_else(|| panic!("no response to {id} in time; saw {seen:#?}"));
            let done = m.get("method").is_none() && &m["id"] == id;
            seen.push(m);
            if done {
                return seen;
            }
        }
    }

    /// Send a request and wait for its response (notifications on the way are returned too).
    pub fn request(&mut self, method: &str, params: Value) -> (Value, Vec<Value>) {
        let id = json!(self.next_id);
        self.next_id += 1;
        self.send(json!({"jsonrpc": "2.0", "id": id, "method": method, "params": params}));
        let mut seen = self.until_response(&id);
        let response = seen.pop().expect("the response is last");
        (response, seen)
    }

    pub fn next_notification(&mut self, method: &str) -> Value {
        loop {
            let m = self.recv(PATIENCE).expect("a notification in time");
            if m["method"] == method {
                return m;
            }
        }
    }

    /// Whether the server process is still running.
    pub fn alive(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    /// `shutdown`, then `exit`; the server's exit status.
    pub fn shut_down(mut self) -> std::process::ExitStatus {
        let (s, _) = self.request("shutdown", Value::Null);
        assert_eq!(s["result"], Value::Null, "{s}");
        self.notify("exit", Value::Null);
        self.child.wait().expect("the server ends")
    }
}
