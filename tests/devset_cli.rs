//! `nsvlac devset --suite FILE` through the real binary, on the fixture suite
//! `tests/language/fixtures/mini.jsonl` (six lines over three scenes: exact, refused, wrong,
//! exact through an alternative, a playtable sentence as a task of its own and the same
//! sentence completed by the scene file's goal): the per-level table, the JSON report with
//! every failing line, exit codes (0 all exact, 1 some line not, 2 a suite that is not
//! well-formed, with `E0001` at the offending lines).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const MINI: &str = "tests/language/fixtures/mini.jsonl";

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn nsvlac(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nsvlac"))
        .args(args)
        .current_dir(repo())
        .env("NO_COLOR", "1")
        // The grammar route only: the semantic route is tested in tests/semantic_route.rs.
        .env("NSVLA_SEMANTIC", "off")
        .output()
        .expect("runs")
}

fn text(o: &[u8]) -> String {
    String::from_utf8_lossy(o).into_owned()
}

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", text(&o.stdout)))
}

fn scratch(name: &str, content: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nsvlac-devset-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join("suite.jsonl");
    std::fs::write(&p, content).unwrap();
    p
}

#[test]
fn a_suite_prints_one_row_per_level_and_one_over_all_lines() {
    let o = nsvlac(&["devset", "--suite", MINI]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    let rows: Vec<Vec<&str>> = out
        .lines()
        .skip_while(|l| !l.starts_with("level"))
        .skip(1)
        .map(|l| l.split_whitespace().collect())
        .collect();
    assert_eq!(rows.len(), 4, "{out}");
    // level, lines, exact, refused, wrong, codes
    assert_eq!(rows[0][..5], ["1", "2", "50.0%", "50.0%", "0.0%"], "{out}");
    assert_eq!(rows[0][5..], ["E0102", "1"], "{out}");
    assert_eq!(rows[1][..5], ["2", "2", "50.0%", "0.0%", "50.0%"], "{out}");
    assert_eq!(rows[2][..5], ["3", "2", "100.0%", "0.0%", "0.0%"], "{out}");
    assert_eq!(
        rows[3][..5],
        ["all", "6", "66.7%", "16.7%", "16.7%"],
        "{out}"
    );
    assert!(out.starts_with(&format!("suite {MINI}: 6 lines")), "{out}");
}

#[test]
fn the_json_report_lists_every_failing_line_with_what_was_expected_and_got() {
    let o = nsvlac(&["devset", "--suite", MINI, "--format", "json"]);
    assert_eq!(o.status.code(), Some(1));
    let v = json(&o);
    assert_eq!(
        (&v["total"], &v["exact"], &v["refused"], &v["wrong"]),
        (&6.into(), &4.into(), &1.into(), &1.into())
    );
    let levels = v["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 4);
    assert_eq!(levels[0]["codes"], serde_json::json!({"E0102": 1}));
    assert_eq!(levels[3]["level"], serde_json::Value::Null);
    let fails = v["failures"].as_array().unwrap();
    let ids: Vec<&str> = fails.iter().map(|f| f["id"].as_str().unwrap()).collect();
    assert_eq!(ids, ["plate.refused", "plate.wrong"]);
    let refused = &fails[0];
    assert_eq!(refused["outcome"], "refused");
    assert_eq!(refused["got"], serde_json::Value::Null);
    assert_eq!(refused["codes"], serde_json::json!(["E0102"]));
    assert_eq!(refused["instruction"], "the bowl and the plate please");
    let wrong = &fails[1];
    assert_eq!(wrong["outcome"], "wrong");
    assert_eq!(
        wrong["got"],
        serde_json::json!([
            "pick akita_black_bowl_1",
            "place_on akita_black_bowl_1 flat_stove_1_cook_region"
        ])
    );
    assert_eq!(
        wrong["expected"],
        serde_json::json!([
            "pick akita_black_bowl_1",
            "place_on akita_black_bowl_1 plate_1"
        ])
    );
}

#[test]
fn failing_lines_are_listed_in_text_only_when_asked() {
    let quiet = text(&nsvlac(&["devset", "--suite", MINI]).stdout);
    assert!(!quiet.contains("REFUSED"), "{quiet}");
    let loud = text(&nsvlac(&["devset", "--suite", MINI, "--failures"]).stdout);
    assert!(
        loud.contains("REFUSED plate.refused [level 1] the bowl and the plate please"),
        "{loud}"
    );
    assert!(
        loud.contains("got:      pick akita_black_bowl_1; place_on akita_black_bowl_1 flat_stove_1_cook_region"),
        "{loud}"
    );
}

#[test]
fn a_suite_whose_every_line_matches_exits_zero() {
    let mini = std::fs::read_to_string(repo().join(MINI)).unwrap();
    let exact: String = mini
        .lines()
        .filter(|l| !l.contains("refused") && !l.contains("wrong"))
        .map(|l| format!("{l}\n"))
        .collect();
    let p = scratch("exact", &exact);
    let o = nsvlac(&[
        "devset",
        "--suite",
        p.to_str().unwrap(),
        "--root",
        repo().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stdout));
    assert!(
        text(&o.stdout).contains("all        4  100.0%"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn a_malformed_suite_is_reported_line_by_line_and_nothing_is_scored() {
    let good = r#"{"id": "a", "scene": "tests/libero/libero_goal/turn_on_the_stove.bddl", "level": 1, "instruction": "turn on the stove", "expect": ["turn_on flat_stove_1"]}"#;
    let bad = [
        good.to_string(),
        "{not json".to_string(),
        good.replace("\"level\": 1", "\"level\": 7")
            .replace("\"a\"", "\"b\""),
        good.to_string(),
        good.replace("\"expect\"", "\"expected\"")
            .replace("\"a\"", "\"c\""),
    ]
    .join("\n");
    let p = scratch("malformed", &bad);
    let o = nsvlac(&["devset", "--suite", p.to_str().unwrap(), "--format", "json"]);
    assert_eq!(o.status.code(), Some(2));
    let v = json(&o);
    let diags = v["diagnostics"].as_array().unwrap();
    let lines: Vec<(String, u64)> = diags
        .iter()
        .map(|d| {
            (
                d["code"].as_str().unwrap().to_string(),
                d["line"].as_u64().unwrap(),
            )
        })
        .collect();
    let e = |l| ("E0001".to_string(), l);
    assert_eq!(lines, [e(2), e(3), e(4), e(5)], "{v}");
    let messages: Vec<&str> = diags
        .iter()
        .map(|d| d["message"].as_str().unwrap())
        .collect();
    assert!(messages[1].contains("level 7"), "{messages:?}");
    assert!(
        messages[2].contains("already used on line 1"),
        "{messages:?}"
    );
    assert!(
        messages[3].contains("unknown field `expected`"),
        "{messages:?}"
    );
    assert!(v.get("levels").is_none());
}

#[test]
fn a_scene_that_does_not_load_stops_the_suite() {
    let line = r#"{"id": "a", "scene": "tests/libero/no_such_task.bddl", "level": 1, "instruction": "turn on the stove", "expect": ["turn_on flat_stove_1"]}"#;
    let p = scratch("noscene", line);
    let o = nsvlac(&["devset", "--suite", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(err.contains("E0001"), "{err}");
    assert!(
        err.contains("scene `tests/libero/no_such_task.bddl` of case `a` does not load"),
        "{err}"
    );
    assert!(text(&o.stdout).is_empty());
}

#[test]
fn an_unreadable_suite_is_a_usage_error_with_json_on_stdout() {
    let o = nsvlac(&[
        "devset",
        "--suite",
        "tests/language/no_such_suite.jsonl",
        "--format",
        "json",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(json(&o)["diagnostics"][0]["code"], "E0001");
}
