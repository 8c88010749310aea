//! STAND-IN until the `nsv` branch's `stdlib::get()` is merged: reads the lexicon
//! statements of stdlib/lexicon.nsv line by line (one statement per line, the subset of
//! grammar/nsv.md §2 that file uses) and declares the primitives' parameters as
//! /work/notes/primitives.md fixes them. Delete this file once stdlib loads.

use nsvla_compiler::vocab::{Frame, FrameItem, Lexicon, Param, Primitive, Vocabulary, WordClass};

fn prim(name: &str, params: &[(&str, &[&str], Option<&[&str]>, &[&str])]) -> Primitive {
    Primitive {
        name: name.into(),
        params: params
            .iter()
            .map(|(n, types, kw, aliases)| Param {
                name: (*n).into(),
                types: types.iter().map(|s| s.to_string()).collect(),
                aliases: aliases.iter().map(|s| s.to_string()).collect(),
                keyword: kw.map(|k| k.iter().map(|s| s.to_string()).collect()),
            })
            .collect(),
        pre: vec![],
        effects: vec![],
        goal: vec![],
        doc: None,
        site: Default::default(),
    }
}

pub fn primitives() -> Vec<Primitive> {
    vec![
        prim("pick", &[("object", &["Graspable"], None, &[])]),
        prim("place_on", &[("object", &["Graspable"], None, &[]), ("support", &["Surface"], None, &[])]),
        prim("place_in", &[("object", &["Graspable"], None, &[]), ("container", &["Container"], None, &["support"])]),
        prim(
            "place_rel",
            &[
                ("object", &["Graspable"], None, &[]),
                ("relation", &[], Some(&["left_of", "right_of", "front_of", "behind", "next_to"]), &[]),
                ("reference", &["Thing"], None, &[]),
                ("target", &["Region"], None, &["support"]),
            ],
        ),
        prim("push_to", &[("object", &["Pushable"], None, &[]), ("target", &["Surface", "Region"], None, &["support"])]),
        prim("open", &[("object", &["Openable"], None, &[])]),
        prim("close", &[("object", &["Openable"], None, &[])]),
        prim("turn_on", &[("object", &["Switchable"], None, &[])]),
        prim("turn_off", &[("object", &["Switchable"], None, &[])]),
        prim("rotate", &[("object", &["Rotatable"], None, &[]), ("direction", &[], Some(&["left", "right"]), &[])]),
    ]
}

fn strings(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = s;
    while let Some(a) = rest.find('"') {
        let after = &rest[a + 1..];
        let Some(b) = after.find('"') else { break };
        out.push(after[..b].to_string());
        rest = &after[b + 1..];
    }
    out
}

pub fn lexicon_from(src: &str, prims: &[Primitive]) -> Lexicon {
    let mut lex = Lexicon::default();
    for line in src.lines() {
        let line = line.trim();
        if line.starts_with("//") || line.is_empty() {
            continue;
        }
        let (head, rest) = line.split_once(' ').unwrap_or((line, ""));
        let class_of = |rest: &str| {
            let (name, phrases) = rest.split_once('=').expect("NAME = phrases");
            WordClass { class: name.trim().into(), phrases: strings(phrases), site: Default::default() }
        };
        match head {
            "verb" => lex.verbs.push(class_of(rest)),
            "relation" => lex.relations.push(class_of(rest)),
            "particle" => lex.particles.push(class_of(rest)),
            "word" => lex.words.push(class_of(rest)),
            "filler" => lex.fillers.extend(strings(rest)),
            "frame" => {
                let (op, pat) = rest.split_once('=').expect("frame OP = pattern");
                let op = op.trim().to_string();
                let mut items = pat.split_whitespace();
                let verb = items.next().expect("frame verb").to_string();
                let prim = prims.iter().find(|p| p.name == op);
                let pattern = items
                    .map(|it| match prim.and_then(|p| p.param(it)) {
                        Some(_) => FrameItem::Slot(it.into()),
                        None => FrameItem::Word(it.into()),
                    })
                    .collect();
                lex.frames.push(Frame { op, verb, pattern, site: Default::default() });
            }
            other => panic!("stand-in lexicon reader: unexpected statement `{other}`"),
        }
    }
    lex
}

pub fn vocabulary() -> Vocabulary {
    let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../stdlib/lexicon.nsv")).expect("stdlib/lexicon.nsv");
    let primitives = primitives();
    let lexicon = lexicon_from(&src, &primitives);
    Vocabulary { primitives, lexicon, ..Default::default() }
}
