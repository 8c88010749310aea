//! `nsvlac lsp --stdio` driven over stdio with JSON-RPC, as an editor would: initialize,
//! open a file with an error, diagnostics with the right range, its quick fix, hover,
//! definition (in the file and into stdlib), completion, references, rename, the outline,
//! semantic tokens, folding, formatting, an incremental fix, shutdown and exit.

mod common;

use common::lsp::Client;
use serde_json::{json, Value};

const URI: &str = "file:///project/kitchen.nsv";

/// Line 1 has an unknown type after a string holding `😀` (2 UTF-16 units, 4 bytes) and
/// `é` (1 unit, 2 bytes): the range must count UTF-16 units.
const TEXT: &str = concat!(
    "category tin_mug: Graspable {\n",
    "  noun \"😀é mug\", \"cup\"\n",
    "}\n",
    "category desk: Fixture, Surface\n",
    "primitive wipe(object: Graspable) {\n",
    "  pre Holding(object) hint \"😀é\" when object: Openabel\n",
    "}\n",
    "scene kitchen {\n",
    "  fixture main_table: desk\n",
    "  object mug_1: tin_mug\n",
    "}\n",
    "plan p {\n",
    "  pick mug_1\n",
    "  place_on mug_1 main_table\n",
    "}\n",
    "test \"t\" {\n",
    "  check p\n",
    "}\n",
);

fn pos(line: u32, character: u32) -> Value {
    json!({"line": line, "character": character})
}

#[test]
fn a_full_editing_session() {
    let cache = std::env::temp_dir().join(format!("nsvlac-lsp-test-{}", std::process::id()));
    let mut c = Client::start(&cache);

    let (init, _) = c.request(
        "initialize",
        json!({"processId": null, "rootUri": null, "capabilities": {}}),
    );
    let caps = &init["result"]["capabilities"];
    assert_eq!(
        caps["textDocumentSync"],
        json!({"openClose": true, "change": 2, "save": {"includeText": false}}),
        "{init}"
    );
    assert_eq!(caps["positionEncoding"], "utf-16");
    assert_eq!(caps["hoverProvider"], true);
    assert_eq!(caps["definitionProvider"], true);
    assert_eq!(caps["documentFormattingProvider"], true);
    assert_eq!(
        caps["codeActionProvider"],
        json!({"codeActionKinds": ["quickfix"]})
    );
    assert_eq!(caps["referencesProvider"], true);
    assert_eq!(caps["renameProvider"], json!({"prepareProvider": true}));
    assert_eq!(caps["documentSymbolProvider"], true);
    assert_eq!(caps["foldingRangeProvider"], true);
    assert_eq!(caps["semanticTokensProvider"]["full"], true);
    let legend: Vec<String> = caps["semanticTokensProvider"]["legend"]["tokenTypes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap().to_string())
        .collect();
    c.notify("initialized", json!({}));

    c.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": URI, "languageId": "nsv", "version": 1, "text": TEXT}}),
    );
    let diags = c.next_notification("textDocument/publishDiagnostics");
    assert_eq!(diags["params"]["uri"], URI);
    assert_eq!(diags["params"]["version"], 1);
    let list = diags["params"]["diagnostics"].as_array().unwrap();
    assert_eq!(list.len(), 1, "{list:#?}");
    let d = &list[0];
    assert_eq!(d["code"], "E0803");
    assert_eq!(d["severity"], 1);
    assert_eq!(d["source"], "nsvlac");
    // `  pre Holding(object) hint "😀é" when object: ` is 46 UTF-16 units (49 bytes).
    assert_eq!(
        d["range"],
        json!({"start": pos(5, 46), "end": pos(5, 54)}),
        "{d:#}"
    );
    assert!(
        d["message"]
            .as_str()
            .unwrap()
            .contains("did you mean: `Openable`"),
        "{d:#}"
    );

    // The quick fix of the diagnostic: its one suggestion, preferred.
    let (a, _) = c.request(
        "textDocument/codeAction",
        json!({"textDocument": {"uri": URI}, "range": {"start": pos(5, 50), "end": pos(5, 50)},
               "context": {"diagnostics": [d]}}),
    );
    assert_eq!(
        a["result"],
        json!([{
            "title": "did you mean: `Openable`",
            "kind": "quickfix",
            "diagnostics": [d],
            "edit": {"changes": {URI: [{"range": {"start": pos(5, 46), "end": pos(5, 54)}, "newText": "Openable"}]}},
            "isPreferred": true
        }])
    );

    // References of `mug_1` (declared on line 9, used by the plan on lines 12 and 13).
    let (r, _) = c.request(
        "textDocument/references",
        json!({"textDocument": {"uri": URI}, "position": pos(9, 10), "context": {"includeDeclaration": true}}),
    );
    let lines: Vec<u64> = r["result"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["range"]["start"]["line"].as_u64().unwrap())
        .collect();
    assert_eq!(lines, [9, 12, 13], "{r}");
    // Rename it: every occurrence, in one edit of this document.
    let (p, _) = c.request(
        "textDocument/prepareRename",
        json!({"textDocument": {"uri": URI}, "position": pos(12, 8)}),
    );
    assert_eq!(
        p["result"],
        json!({"start": pos(12, 7), "end": pos(12, 12)})
    );
    let (e, _) = c.request(
        "textDocument/rename",
        json!({"textDocument": {"uri": URI}, "position": pos(12, 8), "newName": "tin_mug_1"}),
    );
    let edits = e["result"]["changes"][URI].as_array().unwrap();
    assert_eq!(edits.len(), 3, "{e}");
    assert!(edits.iter().all(|x| x["newText"] == "tin_mug_1"));
    // A stdlib primitive cannot be renamed: an error the editor shows.
    let (e, _) = c.request(
        "textDocument/rename",
        json!({"textDocument": {"uri": URI}, "position": pos(12, 3), "newName": "grab"}),
    );
    assert!(
        e["error"]["message"]
            .as_str()
            .unwrap()
            .contains("can be renamed"),
        "{e}"
    );

    // The outline: categories, the primitive, the scene with its entities, plan, test.
    let (o, _) = c.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": URI}}),
    );
    let names: Vec<&str> = o["result"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["tin_mug", "desk", "wipe", "kitchen", "p", "t"],
        "{o}"
    );
    let scene = &o["result"][3];
    assert_eq!(scene["kind"], 3, "a namespace");
    let children: Vec<&str> = scene["children"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(children, ["main_table", "mug_1"]);

    // Semantic tokens: the first is `category` (a keyword), the plan's `pick` a method.
    let (t, _) = c.request(
        "textDocument/semanticTokens/full",
        json!({"textDocument": {"uri": URI}}),
    );
    let data: Vec<u64> = t["result"]["data"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(data.len() % 5, 0);
    assert_eq!(&data[..3], &[0, 0, 8]);
    assert_eq!(legend[data[3] as usize], "keyword");
    let (mut line, mut col) = (0, 0);
    let mut pick = None;
    for tok in data.chunks(5) {
        if tok[0] > 0 {
            col = 0;
        }
        line += tok[0];
        col += tok[1];
        if (line, col) == (12, 2) {
            pick = Some(legend[tok[3] as usize].clone());
        }
    }
    assert_eq!(pick.as_deref(), Some("method"));

    // Folds: the blocks of the category, the primitive, the scene, the plan and the test.
    let (f, _) = c.request(
        "textDocument/foldingRange",
        json!({"textDocument": {"uri": URI}}),
    );
    let folds: Vec<(u64, u64)> = f["result"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["startLine"].as_u64().unwrap(),
                r["endLine"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(folds, [(0, 1), (4, 5), (7, 9), (11, 13), (15, 16)], "{f}");

    // Hover on `place_on` (line 13): the primitive's signature and doc.
    let (h, _) = c.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": URI}, "position": pos(13, 4)}),
    );
    let value = h["result"]["contents"]["value"].as_str().unwrap();
    assert!(
        value.contains("primitive place_on(object: Graspable, support: Surface)"),
        "{value}"
    );
    assert!(
        value.contains("Put the held object on a surface."),
        "{value}"
    );
    assert_eq!(
        h["result"]["range"],
        json!({"start": pos(13, 2), "end": pos(13, 10)})
    );

    // Hover on the scene object `mug_1` in a step: category and affordances.
    let (h, _) = c.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": URI}, "position": pos(12, 8)}),
    );
    let value = h["result"]["contents"]["value"].as_str().unwrap();
    assert!(
        value.contains("object mug_1: tin_mug") && value.contains("Graspable"),
        "{value}"
    );

    // Definition of `mug_1` in a step: its declaration in the scene.
    let (d, _) = c.request(
        "textDocument/definition",
        json!({"textDocument": {"uri": URI}, "position": pos(12, 8)}),
    );
    assert_eq!(d["result"]["uri"], URI);
    assert_eq!(
        d["result"]["range"],
        json!({"start": pos(9, 9), "end": pos(9, 14)})
    );

    // Definition of the plan named by the test.
    let (d, _) = c.request(
        "textDocument/definition",
        json!({"textDocument": {"uri": URI}, "position": pos(16, 8)}),
    );
    assert_eq!(
        d["result"]["range"],
        json!({"start": pos(11, 5), "end": pos(11, 6)})
    );

    // Definition of `pick`: into the materialised stdlib file.
    let (d, _) = c.request(
        "textDocument/definition",
        json!({"textDocument": {"uri": URI}, "position": pos(12, 3)}),
    );
    let target = d["result"]["uri"].as_str().unwrap();
    assert!(
        target.starts_with("file://") && target.ends_with("/primitives.nsv"),
        "{d}"
    );
    let path = target.strip_prefix("file://").unwrap();
    let text = std::fs::read_to_string(path).unwrap();
    let r = &d["result"]["range"];
    let line = text
        .lines()
        .nth(r["start"]["line"].as_u64().unwrap() as usize)
        .unwrap();
    let (s, e) = (
        r["start"]["character"].as_u64().unwrap() as usize,
        r["end"]["character"].as_u64().unwrap() as usize,
    );
    assert_eq!(&line[s..e], "pick", "{line}");

    // Completion at the head of a new step: primitive names.
    let (comp, _) = c.request(
        "textDocument/completion",
        json!({"textDocument": {"uri": URI}, "position": pos(13, 2)}),
    );
    let labels: Vec<&str> = comp["result"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["label"].as_str().unwrap())
        .collect();
    assert!(
        labels.contains(&"place_in") && labels.contains(&"rotate"),
        "{labels:?}"
    );
    // After the op: scene objects.
    let (comp, _) = c.request(
        "textDocument/completion",
        json!({"textDocument": {"uri": URI}, "position": pos(12, 7)}),
    );
    let labels: Vec<&str> = comp["result"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["label"].as_str().unwrap())
        .collect();
    assert!(
        labels.contains(&"mug_1") && labels.contains(&"main_table"),
        "{labels:?}"
    );

    // Fix the error with an incremental edit, as editors with range sync send it.
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": URI, "version": 2},
               "contentChanges": [{"range": {"start": pos(5, 46), "end": pos(5, 54)}, "text": "Openable"}]}),
    );
    let diags = c.next_notification("textDocument/publishDiagnostics");
    assert_eq!(diags["params"]["version"], 2);
    assert_eq!(diags["params"]["diagnostics"], json!([]), "{diags:#}");

    // Make it unformatted with a full-text change, then format.
    let ugly = "type  A :Thing\n\n\n\ntype B";
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": URI, "version": 3}, "contentChanges": [{"text": ugly}]}),
    );
    let _ = c.next_notification("textDocument/publishDiagnostics");
    let (f, _) = c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": URI}, "options": {"tabSize": 2, "insertSpaces": true}}),
    );
    assert_eq!(
        f["result"],
        json!([{"range": {"start": pos(0, 0), "end": pos(4, 6)}, "newText": "type A: Thing\n\ntype B\n"}])
    );

    // A request the server does not know gets an error, not a crash.
    let (u, _) = c.request(
        "textDocument/inlayHint",
        json!({"textDocument": {"uri": URI}, "position": pos(0, 0)}),
    );
    assert!(u["error"].is_object());

    let (s, _) = c.request("shutdown", Value::Null);
    assert_eq!(s["result"], Value::Null);
    c.notify("exit", Value::Null);
    let status = c.child.wait().unwrap();
    assert!(status.success(), "{status:?}");
    let _ = std::fs::remove_dir_all(&cache);
}

/// Plans are checked and tests run as the document is edited: a VAL error (`E0401`) on
/// the failing step, a failed expectation (`E0821`) on the `expect` statement; fixing the
/// test clears it.
#[test]
fn plan_checks_and_failing_tests_are_published() {
    let cache = std::env::temp_dir().join(format!("nsvlac-lsp-test-plans-{}", std::process::id()));
    let mut c = Client::start(&cache);
    let _ = c.request(
        "initialize",
        json!({"processId": null, "rootUri": null, "capabilities": {}}),
    );
    c.notify("initialized", json!({}));
    let text = concat!(
        "plan forgets_to_open {\n",
        "  pick akita_black_bowl_1\n",
        "  place_in akita_black_bowl_1 wooden_cabinet_1_top_region\n",
        "}\n",
        "test \"the mug goes on the plate\" {\n",
        "  compile \"put the mug on the plate\"\n",
        "  expect ops pick, place_in\n",
        "}\n",
    );
    c.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": URI, "languageId": "nsv", "version": 1, "text": text}}),
    );
    let diags = c.next_notification("textDocument/publishDiagnostics");
    let list = diags["params"]["diagnostics"].as_array().unwrap();
    let codes: Vec<&str> = list.iter().map(|d| d["code"].as_str().unwrap()).collect();
    assert_eq!(codes, ["E0401", "E0821"], "{list:#?}");
    assert_eq!(
        list[0]["range"],
        json!({"start": pos(2, 2), "end": pos(2, 57)})
    );
    let m = list[0]["message"].as_str().unwrap();
    assert!(
        m.contains("Open(wooden_cabinet_1_top_region) does not hold")
            && m.contains("open it first"),
        "{m}"
    );
    assert_eq!(
        list[1]["range"],
        json!({"start": pos(6, 2), "end": pos(6, 27)})
    );
    let m = list[1]["message"].as_str().unwrap();
    assert!(
        m.contains("the ops differ") && m.contains("+ place_on"),
        "{m}"
    );

    // Correct the expectation: only the plan's error remains.
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": URI, "version": 2},
               "contentChanges": [{"range": {"start": pos(6, 19), "end": pos(6, 27)}, "text": "place_on"}]}),
    );
    let diags = c.next_notification("textDocument/publishDiagnostics");
    let list = diags["params"]["diagnostics"].as_array().unwrap();
    let codes: Vec<&str> = list.iter().map(|d| d["code"].as_str().unwrap()).collect();
    assert_eq!(codes, ["E0401"], "{list:#?}");

    let _ = c.request("shutdown", Value::Null);
    c.notify("exit", Value::Null);
    assert!(c.child.wait().unwrap().success());
    let _ = std::fs::remove_dir_all(&cache);
}
