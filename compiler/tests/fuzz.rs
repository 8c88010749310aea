//! The fuzzing harness (issue #17): mutational fuzzing of every front end, in-tree, on
//! stable Rust, with corpora seeded from the repository's own fixtures.
//!
//! Targets (one `#[test]` each, so they run in parallel):
//! - `instruction_compiler`: instructions compiled in stdlib's kitchen and LIBERO scenes;
//! - `bddl_reader`: task files imported (`scene::bddl::import`);
//! - `plan_json_reader`: plan files checked (`Session::check_plan`, strict list and IR);
//! - `nsv_parser_and_formatter`: `.nsv` files parsed, lowered and formatted; when a file
//!   parses without errors the formatter must be idempotent and keep its statements and
//!   comments (meaning preserved).
//!
//! Oracles, for every input: no panic; every span inside its source and on char
//! boundaries; a plan exactly when there is no error, valid against the schema, every
//! object argument of every checked step of one of its parameter's types (#17.1); the
//! terminal rendering holds no raw control character (#17.4) and grows linearly with the
//! input (#17.3). Stack overflows abort the process: that fails the test too.
//!
//! Mutations (1 to 8 stacked per input): flip, insert, delete or duplicate bytes, insert a
//! token from the target's dictionary (brackets, keywords, escapes, a BOM, deep nesting),
//! splice two corpus entries, truncate. Feedback: an input whose set of diagnostic codes
//! was not seen before joins the corpus. Iteration `i` of a target is a function of the
//! seed and the inputs before it, so a run is reproducible.
//!
//! Bounds (environment): `NSVLA_FUZZ_SECS` per target (default 2), `NSVLA_FUZZ_ITERS` per
//! target (default 4000), `NSVLA_FUZZ_SEED` (default 17), `NSVLA_FUZZ_SAVE=DIR` writes each
//! input to `DIR/<target>.current` before running it (to catch the input of an abort).
//! CI runs the defaults; a long run, as documented in `README.md`:
//! `NSVLA_FUZZ_SECS=600 NSVLA_FUZZ_ITERS=100000000 cargo test --release -p nsvla-compiler --test fuzz -- --nocapture`.
//! Each target prints its inputs per second.

use nsvla_compiler::diag::render::{to_json, to_text, TextOptions};
use nsvla_compiler::diag::{has_errors, Code, Diagnostic, SourceId, Sources};
use nsvla_compiler::driver::{Compilation, Session};
use nsvla_compiler::ground;
use nsvla_compiler::ir::schema::{self, Form};
use nsvla_compiler::nsv::{self, fmt};
use nsvla_compiler::scene::{bddl, Scene};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeSet;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

mod support;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn env_or<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Files under `dir` (recursively) with extension `ext`, sorted.
fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == ext) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn read_all(paths: &[PathBuf]) -> Vec<Vec<u8>> {
    paths.iter().filter_map(|p| std::fs::read(p).ok()).collect()
}

/// The instruction lines of the compile fixtures, the instruction fixtures and the
/// `(:language ...)` of the LIBERO tasks.
fn instruction_corpus() -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    for p in files(&root().join("compiler/tests/fixtures"), "case") {
        let text = std::fs::read_to_string(p).unwrap_or_default();
        out.extend(
            text.lines()
                .filter_map(|l| l.strip_prefix("instruction:"))
                .map(|l| l.trim().as_bytes().to_vec()),
        );
    }
    for p in files(&root().join("compiler/tests/fixtures/instr"), "txt") {
        let text = std::fs::read_to_string(p).unwrap_or_default();
        out.extend(
            text.lines()
                .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
                .map(|l| l.as_bytes().to_vec()),
        );
    }
    for p in files(&root().join("tests/libero"), "bddl") {
        let text = std::fs::read_to_string(p).unwrap_or_default();
        if let Some(i) = text.find("(:language") {
            let rest = &text[i + "(:language".len()..];
            out.push(
                rest[..rest.find(')').unwrap_or(0)]
                    .trim()
                    .as_bytes()
                    .to_vec(),
            );
        }
    }
    out
}

/// The plans of the compile fixtures, and per LIBERO instruction its IR document and its
/// strict list.
fn plan_corpus(session: &mut Session, scenes: &[Scene]) -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    for p in files(&root().join("compiler/tests/fixtures"), "case") {
        let text = std::fs::read_to_string(p).unwrap_or_default();
        if let Some(i) = text.find("\nplan:\n") {
            out.push(text[i + 7..].as_bytes().to_vec());
        }
    }
    for scene in scenes {
        if let Some(lang) = scene.language.clone() {
            let c = session.compile(&lang, scene);
            if let Some(plan) = c.plan {
                out.push(serde_json::to_vec_pretty(&plan).unwrap());
                // The same plan in the strict list form a VLM emits.
                let strict: Vec<serde_json::Value> = plan
                    .steps
                    .iter()
                    .map(|s| serde_json::json!({"op": s.op, "args": s.args}))
                    .collect();
                out.push(serde_json::to_vec(&strict).unwrap());
            }
        }
    }
    out
}

const COMMON_TOKENS: &[&str] = &[
    "(",
    ")",
    "{",
    "}",
    "[",
    "]",
    "\"",
    ",",
    ";",
    ":",
    "\n",
    " ",
    "\t",
    "\r",
    "\u{1b}]0;x\u{7}",
    "\u{1b}[31m",
    "\u{feff}",
    "\u{202e}",
    "\u{0}",
    "é",
    "🙂",
    "NaN",
    "1e999",
    "-0",
    "18446744073709551616",
    "-9223372036854775809",
    "0.000000000000000000000000000000000000000000001",
    "\u{7f}",
    "\u{85}",
    "\u{2028}",
    "@",
    "#",
];
const INSTRUCTION_TOKENS: &[&str] = &[
    "put",
    "the",
    "mug",
    "on",
    "plate",
    "in",
    "microwave",
    "and",
    "then",
    "it",
    "them",
    "open",
    "close",
    "drawer",
    "top",
    "left",
    "of",
    "both",
    "two",
    "all",
    "not",
    "if",
    "or",
    "pick up",
    "turn on",
    "stove",
    "bowl",
    "between",
    "under",
    "next to",
    "@ @ @ @",
    "\u{1b}",
];
const BDDL_TOKENS: &[&str] = &[
    "(define (problem p)",
    "(:domain robosuite)",
    "(:objects ",
    "(:fixtures ",
    "(:regions ",
    "(:init ",
    "(:goal (And ",
    "(On ",
    "(In ",
    "(Open ",
    " - ",
    "(:target ",
    "(:ranges ((",
    "((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((",
    "(And (And (And (And (And (And (And (And ",
    "0.27499999999999997",
];
const PLAN_TOKENS: &[&str] = &[
    "{\"op\":",
    "\"args\":",
    "\"pick\"",
    "\"open\"",
    "\"place_in\"",
    "\"turn_on\"",
    "\"object\":",
    "\"container\":",
    "\"plate_1\"",
    "\"microwave_1\"",
    "\"kitchen_table\"",
    "\"porcelain_mug_1\"",
    "\"version\": \"nsvla.plan/1\"",
    "\"steps\": [",
    "null",
    "true",
    "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[",
];
const NSV_TOKENS: &[&str] = &[
    "type ", "predicate ", "primitive ", "category ", "scene ", "plan ", "test ", "expect ",
    "pre ", "eff ", "goal ", "when ", "->", "|", "=", "!", "//", "///", "\"s\"", "\"\\q\"",
    "((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((",
];

/// A reproducible mutational fuzzer over one corpus.
struct Fuzzer {
    rng: ChaCha8Rng,
    corpus: Vec<Vec<u8>>,
    tokens: Vec<&'static str>,
    seen: BTreeSet<Vec<Code>>,
}

impl Fuzzer {
    fn new(target: &str, corpus: Vec<Vec<u8>>, tokens: &[&'static str]) -> Fuzzer {
        assert!(!corpus.is_empty(), "{target}: empty seed corpus");
        let seed: u64 = env_or("NSVLA_FUZZ_SEED", 17);
        let salt = target
            .bytes()
            .fold(0u64, |h, b| h.wrapping_mul(31).wrapping_add(b as u64));
        Fuzzer {
            rng: ChaCha8Rng::seed_from_u64(seed ^ salt),
            corpus,
            tokens: COMMON_TOKENS.iter().chain(tokens).copied().collect(),
            seen: BTreeSet::new(),
        }
    }

    fn next_input(&mut self) -> Vec<u8> {
        let mut v = self.corpus[self.rng.random_range(0..self.corpus.len())].clone();
        for _ in 0..self.rng.random_range(1..=8) {
            let at = self.rng.random_range(0..=v.len());
            match self.rng.random_range(0..8) {
                0 if !v.is_empty() => {
                    let i = self.rng.random_range(0..v.len());
                    v[i] ^= 1 << self.rng.random_range(0..8);
                }
                1 => v.insert(at, self.rng.random()),
                2 if at < v.len() => {
                    let end = (at + self.rng.random_range(1..16)).min(v.len());
                    v.drain(at..end);
                }
                3 if at < v.len() => {
                    let end = (at + self.rng.random_range(1..64)).min(v.len());
                    let piece = v[at..end].to_vec();
                    let times = self.rng.random_range(1..4);
                    for _ in 0..times {
                        v.splice(at..at, piece.iter().copied());
                    }
                }
                4 | 5 => {
                    let t = self.tokens[self.rng.random_range(0..self.tokens.len())];
                    v.splice(at..at, t.bytes());
                }
                6 => {
                    let other = &self.corpus[self.rng.random_range(0..self.corpus.len())];
                    let from = self.rng.random_range(0..=other.len());
                    let to = (from + self.rng.random_range(0..256)).min(other.len());
                    v.splice(at..at, other[from..to].iter().copied());
                }
                _ => v.truncate(at),
            }
        }
        v
    }

    /// Keep `input` if it produced a set of codes not seen before.
    fn feedback(&mut self, input: Vec<u8>, diags: &[Diagnostic]) {
        let codes: BTreeSet<Code> = diags.iter().map(|d| d.code).collect();
        if self.seen.insert(codes.into_iter().collect()) && self.corpus.len() < 4000 {
            self.corpus.push(input);
        }
    }
}

/// Run `one` on mutated inputs within the configured bounds; report inputs per second.
fn fuzz(
    target: &str,
    corpus: Vec<Vec<u8>>,
    tokens: &[&'static str],
    mut one: impl FnMut(&str) -> Vec<Diagnostic>,
) {
    let secs: f64 = env_or("NSVLA_FUZZ_SECS", 2.0);
    let iters: u64 = env_or("NSVLA_FUZZ_ITERS", 4000);
    let save = std::env::var_os("NSVLA_FUZZ_SAVE").map(PathBuf::from);
    let mut fz = Fuzzer::new(target, corpus, tokens);
    let start = Instant::now();
    let mut n = 0u64;
    while n < iters && start.elapsed() < Duration::from_secs_f64(secs) {
        let bytes = fz.next_input();
        let text = String::from_utf8_lossy(&bytes).into_owned();
        if let Some(dir) = &save {
            let _ = std::fs::create_dir_all(dir);
            let _ = std::fs::write(dir.join(format!("{target}.current")), &text);
        }
        match catch_unwind(AssertUnwindSafe(|| one(&text))) {
            Ok(diags) => fz.feedback(bytes, &diags),
            Err(_) => {
                let dir = root().join("target/fuzz-failures");
                let _ = std::fs::create_dir_all(&dir);
                let file = dir.join(format!("{target}-{n}.txt"));
                let _ = std::fs::write(&file, &text);
                panic!(
                    "{target}: input {n} broke an oracle; saved to {}",
                    file.display()
                );
            }
        }
        n += 1;
    }
    let took = start.elapsed().as_secs_f64();
    println!(
        "fuzz {target}: {n} inputs in {took:.1} s = {:.0} inputs/s; corpus {}, {} code sets",
        n as f64 / took.max(1e-9),
        fz.corpus.len(),
        fz.seen.len()
    );
}

fn check_span(sources: &Sources, id: SourceId, s: &std::ops::Range<usize>, what: &str) {
    support::spans::check_span(sources.text(id), s, what);
}

/// The oracles every target shares: honest spans, escaped and linear text output, JSON.
fn check_diagnostics(diags: &[Diagnostic], sources: &Sources, input_len: usize) {
    for d in diags {
        for l in d.primary.iter().chain(&d.secondary) {
            check_span(sources, l.source, &l.span, "label");
        }
        for f in &d.fixes {
            check_span(sources, f.source, &f.span, "fix");
        }
    }
    let text = to_text(diags, sources, TextOptions { color: false });
    assert!(
        !text
            .chars()
            .any(|c| c.is_control() && c != '\n' && c != '\t'),
        "raw control character in rendered diagnostics: {text:?}"
    );
    let bound = 64 * 1024 + 400 * input_len + 2048 * diags.len();
    assert!(
        text.len() <= bound,
        "rendered {} bytes for a {input_len}-byte input ({} diagnostics)",
        text.len(),
        diags.len()
    );
    let json = serde_json::to_string(&to_json(diags, sources)).unwrap();
    serde_json::from_str::<serde_json::Value>(&json).unwrap();
}

/// A compilation's own oracles: a plan exactly without errors, schema-valid, well typed.
fn check_compilation(out: &Compilation, session: &Session, scene: Option<&Scene>) {
    assert_eq!(
        out.plan.is_some(),
        !out.has_errors(),
        "plan/error mismatch: {:?}",
        out.diagnostics
    );
    let Some(plan) = &out.plan else { return };
    let value = serde_json::to_value(plan).unwrap();
    let errors = schema::validate(&value, Form::Document);
    assert!(
        errors.is_empty(),
        "emitted plan violates the schema: {errors:?}"
    );
    let (Some(checked), Some(scene)) = (&out.checked, scene) else {
        return;
    };
    for st in &checked.steps {
        let prim = session.vocab.primitive(&st.op).expect("checked op exists");
        for (k, v) in &st.args {
            let p = prim.param(k).expect("checked parameter exists");
            if p.keyword.is_none() {
                let have = ground::types_of(v, scene, &session.vocab);
                assert!(
                    ground::satisfies(&have, &p.types, &session.vocab),
                    "step {} got {v} ({have:?}) for {k}: {:?}",
                    st.op,
                    p.types
                );
            }
        }
    }
}

fn libero_scenes(session: &mut Session, n: usize) -> Vec<Scene> {
    files(&root().join("tests/libero"), "bddl")
        .iter()
        .take(n)
        .filter_map(|p| session.load_scene(p).0)
        .collect()
}

#[test]
fn instruction_compiler() {
    let mut session = Session::new();
    let mut scenes = vec![session.default_scene()];
    scenes.extend(libero_scenes(&mut session, 40).into_iter().step_by(8));
    let base = session.sources.len();
    let mut turn = 0usize;
    fuzz(
        "instruction_compiler",
        instruction_corpus(),
        INSTRUCTION_TOKENS,
        |text| {
            turn += 1;
            let scene = &scenes[turn % scenes.len()];
            let out = session.compile(text, scene);
            check_compilation(&out, &session, Some(scene));
            check_diagnostics(&out.diagnostics, &session.sources, text.len());
            session.sources.truncate(base);
            out.diagnostics
        },
    );
}

#[test]
fn bddl_reader() {
    let mut corpus = read_all(&files(&root().join("tests/libero"), "bddl"));
    corpus.extend(read_all(&files(
        &root().join("compiler/tests/fixtures"),
        "bddl",
    )));
    fuzz("bddl_reader", corpus, BDDL_TOKENS, |text| {
        let mut sources = Sources::new();
        let id = sources.add("fuzz.bddl", text);
        let (scene, diags) = bddl::import(text, id, "fuzz");
        let mut names = BTreeSet::new();
        for e in scene.entities() {
            assert!(names.insert(e.name.clone()), "duplicate entity {}", e.name);
        }
        for a in scene.init.iter().chain(&scene.goal) {
            for arg in &a.args {
                assert!(scene.has_name(arg), "atom {a} names undeclared {arg}");
            }
        }
        check_diagnostics(&diags, &sources, text.len());
        diags
    });
}

#[test]
fn plan_json_reader() {
    let mut session = Session::new();
    let scenes = libero_scenes(&mut session, 40);
    let corpus = plan_corpus(&mut session, &scenes);
    let base = session.sources.len();
    let mut turn = 0usize;
    fuzz("plan_json_reader", corpus, PLAN_TOKENS, |text| {
        turn += 1;
        // Half the inputs against a LIBERO scene, half against the scene they name.
        let scene = (turn % 2 == 0).then(|| &scenes[turn / 2 % scenes.len()]);
        let out = session.check_plan("plan.json", text, scene);
        let used = scene.cloned().or_else(|| {
            out.plan
                .as_ref()
                .and_then(|p| session.builtin_scene(&p.scene))
        });
        check_compilation(&out, &session, used.as_ref());
        check_diagnostics(&out.diagnostics, &session.sources, text.len());
        session.sources.truncate(base);
        out.diagnostics
    });
}

#[test]
fn nsv_parser_and_formatter() {
    let mut corpus = read_all(&files(&root().join("stdlib"), "nsv"));
    corpus.extend(read_all(&files(&root().join("examples"), "nsv")));
    corpus.extend(read_all(&files(&root().join("compiler/tests/nsv"), "nsv")));
    let std = nsvla_compiler::stdlib::get();
    // The session's table holds stdlib's files: a label on a stdlib declaration (the first
    // of a duplicate, a predicate's signature) points there.
    let mut session = Session::new();
    let base = session.sources.len();
    fuzz("nsv_parser_and_formatter", corpus, NSV_TOKENS, |text| {
        session.sources.truncate(base);
        let sources = &mut session.sources;
        let id = sources.add("fuzz.nsv", text);
        let (file, mut diags) = nsv::parse(text, id);
        let (module, d) = nsv::lower(&file, id);
        diags.extend(d);
        diags.extend(nsv::decl::check_against(&module, &std.vocab));
        let mut vocab = std.vocab.clone();
        let _ = vocab.extend(&module);
        let formatted = fmt::format(text);
        if !has_errors(&diags) {
            let once = formatted.unwrap_or_else(|d| panic!("refused a valid file: {d:?}"));
            let twice = fmt::format(&once).unwrap_or_else(|d| panic!("refused its output: {d:?}"));
            assert_eq!(twice, once, "the formatter is not idempotent");
            let (again, d2) = nsv::parse(&once, id);
            assert!(!has_errors(&d2), "formatted text has errors: {d2:?}");
            assert_eq!(
                again.dump(),
                file.dump(),
                "formatting changed the statements"
            );
            let comments = |f: &nsv::syntax::File| -> Vec<String> {
                f.comments.iter().map(|c| c.text.clone()).collect()
            };
            assert_eq!(
                comments(&again),
                comments(&file),
                "formatting lost comments"
            );
        }
        check_diagnostics(&diags, &session.sources, text.len());
        diags
    });
}
