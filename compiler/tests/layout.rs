//! The crate's layout rules (ARCHITECTURE.md, `compiler/`): no two files of `compiler/src`
//! import each other, directly or around a circle, and no source file is longer than 800
//! lines.
//!
//! A file imports another when one of its paths (`use` trees included, test modules
//! written inline left out) names the other's module or an item in it: `crate::a::b`,
//! `super::b`, or `b::...` for a child module `b`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The most lines a source file of the crate may have.
const MAX_LINES: usize = 800;

/// A source file: its module path (`["ground", "describe"]`), its path below `src/`, its
/// text.
struct File {
    module: Vec<String>,
    path: String,
    text: String,
}

fn files() -> Vec<File> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut paths = Vec::new();
    collect(&root, &mut paths);
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let path = p
                .strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            let mut module: Vec<String> = path
                .trim_end_matches(".rs")
                .split('/')
                .map(str::to_string)
                .collect();
            if matches!(module.last().map(String::as_str), Some("mod" | "lib")) {
                module.pop();
            }
            File {
                module,
                path,
                text: std::fs::read_to_string(&p).unwrap(),
            }
        })
        .collect()
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            collect(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The text without line comments and without inline `#[cfg(test)] mod x { ... }` blocks
/// (their `super` is the file itself).
fn code_of(text: &str) -> String {
    let no_comments: String = text
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    let mut out = String::new();
    let mut rest = no_comments.as_str();
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let after = &rest[at..];
        let brace = after.find(['{', ';']).unwrap_or(after.len());
        if !after[..brace].contains("mod ") || after[brace..].starts_with(';') {
            out.push_str(&after[..brace.min(after.len())]);
            rest = &after[brace.min(after.len())..];
            continue;
        }
        let mut depth = 0;
        let mut end = after.len();
        for (i, c) in after.char_indices().skip(brace) {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = i + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

/// `a::{b, c::{d, e}}` as `a::b`, `a::c::d`, `a::c::e`.
fn expand(tree: &str) -> Vec<String> {
    let tree = tree.trim();
    let Some(open) = tree.find('{') else {
        return vec![tree.to_string()];
    };
    let (prefix, inner) = (
        &tree[..open],
        &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())],
    );
    let mut items = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (i, c) in inner.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    items.push(&inner[start..]);
    items
        .into_iter()
        .filter(|i| !i.trim().is_empty())
        .flat_map(|i| expand(i).into_iter().map(|e| format!("{prefix}{e}")))
        .collect()
}

/// Every path of the code that may name a module: `use` trees expanded, and every
/// `a::b::c` written elsewhere.
fn paths_of(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    for stmt in code.split(';') {
        let words: Vec<&str> = stmt.split_whitespace().collect();
        if let Some(i) = words.iter().position(|w| *w == "use") {
            out.extend(expand(&words[i + 1..].join(" ")));
        }
    }
    let bytes = code.as_bytes();
    let ident = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let mut i = 0;
    while i < bytes.len() {
        if ident(bytes[i]) && (i == 0 || (!ident(bytes[i - 1]) && bytes[i - 1] != b':')) {
            let start = i;
            while i < bytes.len()
                && (ident(bytes[i]) || (bytes[i] == b':' && bytes.get(i + 1) == Some(&b':')))
            {
                i += if bytes[i] == b':' { 2 } else { 1 };
            }
            let p = code[start..i].trim_end_matches(':');
            if p.contains("::") {
                out.push(p.to_string());
            }
        } else {
            i += 1;
        }
    }
    out
}

/// The module file a path of module `from` points into, if it is one of the crate's.
fn resolve<'m>(
    from: &[String],
    path: &str,
    modules: &'m BTreeSet<Vec<String>>,
) -> Option<&'m Vec<String>> {
    let segs: Vec<&str> = path
        .split("::")
        .map(|s| s.split(" as ").next().unwrap_or(s).trim())
        .filter(|s| !s.is_empty() && *s != "*")
        .collect();
    let mut base: Vec<String> = from.to_vec();
    let mut rest = &segs[..];
    match segs.first().copied() {
        Some("crate") => {
            base.clear();
            rest = &segs[1..];
        }
        Some("super" | "self") => {
            while let Some(&s) = rest.first().filter(|s| **s == "super" || **s == "self") {
                if s == "super" {
                    base.pop();
                }
                rest = &rest[1..];
            }
        }
        Some(first) => {
            let mut child = from.to_vec();
            child.push(first.to_string());
            if !modules.contains(&child) {
                return None;
            }
        }
        None => return None,
    }
    let mut best = modules.get(&base);
    for s in rest {
        base.push(s.to_string());
        match modules.get(&base) {
            Some(m) => best = Some(m),
            None => break,
        }
    }
    best
}

#[test]
fn no_two_files_of_the_crate_import_each_other_in_a_circle() {
    let files = files();
    let modules: BTreeSet<Vec<String>> = files.iter().map(|f| f.module.clone()).collect();
    let path_of: BTreeMap<&Vec<String>, &str> =
        files.iter().map(|f| (&f.module, f.path.as_str())).collect();
    let mut imports: BTreeMap<&Vec<String>, BTreeSet<&Vec<String>>> = BTreeMap::new();
    for f in &files {
        let deps = paths_of(&code_of(&f.text))
            .iter()
            .filter_map(|p| resolve(&f.module, p, &modules))
            .filter(|m| **m != f.module)
            .collect();
        imports.insert(&f.module, deps);
    }
    // Depth-first search; a back edge closes a circle.
    fn visit<'a>(
        m: &'a Vec<String>,
        imports: &BTreeMap<&'a Vec<String>, BTreeSet<&'a Vec<String>>>,
        state: &mut BTreeMap<&'a Vec<String>, bool>,
        stack: &mut Vec<&'a Vec<String>>,
        circles: &mut Vec<Vec<&'a Vec<String>>>,
    ) {
        state.insert(m, false);
        stack.push(m);
        for d in &imports[m] {
            match state.get(d) {
                None => visit(d, imports, state, stack, circles),
                Some(false) => {
                    let at = stack.iter().position(|x| x == d).unwrap();
                    circles.push(stack[at..].to_vec());
                }
                Some(true) => {}
            }
        }
        stack.pop();
        state.insert(m, true);
    }
    let mut state = BTreeMap::new();
    let mut circles = Vec::new();
    for m in imports.keys() {
        if !state.contains_key(m) {
            visit(m, &imports, &mut state, &mut Vec::new(), &mut circles);
        }
    }
    let shown: Vec<String> = circles
        .iter()
        .map(|c| {
            let mut names: Vec<&str> = c.iter().map(|m| path_of[m]).collect();
            names.push(names[0]);
            names.join(" -> ")
        })
        .collect();
    assert!(shown.is_empty(), "import circles:\n{}", shown.join("\n"));
    // The check sees imports at all: the driver imports the phases.
    let driver = vec!["driver".to_string()];
    assert!(imports[&driver].contains(&vec!["check".to_string()]));
}

#[test]
fn no_source_file_is_longer_than_800_lines() {
    let long: Vec<String> = files()
        .iter()
        .filter(|f| f.text.lines().count() > MAX_LINES)
        .map(|f| format!("{}: {} lines", f.path, f.text.lines().count()))
        .collect();
    assert!(long.is_empty(), "split these by concern: {long:?}");
}
