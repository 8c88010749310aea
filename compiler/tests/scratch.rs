#[path = "support/standin.rs"]
mod standin;
use nsvla_compiler::{diag::{SourceId, Sources, render}, instr};

#[test]
fn scratch() {
    let vocab = standin::vocabulary();
    let text = std::env::var("INSTR").unwrap_or_else(|_| "put the mug on the plate".into());
    for t in text.split('|') {
        let mut sources = Sources::new();
        let id = sources.add("<instruction>", t);
        let (ins, mut diags) = instr::parse(t, id, &vocab.lexicon);
        let (steps, d2) = instr::lower(&ins, &vocab, id);
        diags.extend(d2);
        println!("=== {t}");
        if std::env::var("AST").is_ok() { println!("{}", serde_json::to_string_pretty(&ins).unwrap()); }
        for s in &steps {
            let args: Vec<String> = s.args.iter().map(|a| format!("{}={}", a.slot, match &a.value {
                instr::ast::ArgValue::Np { np } => format!("[{}]", &t[np.span()]),
                instr::ast::ArgValue::Keyword { word, .. } => word.clone(),
                instr::ast::ArgValue::Missing => "?".into(),
            })).collect();
            println!("  {}({})", s.op, args.join(", "));
        }
        print!("{}", render::to_text(&diags, &sources, Default::default()));
    }
    let _ = SourceId(0);
}
