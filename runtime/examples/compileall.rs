use nsvla_compiler::driver::Session;
fn main() {
    let mut files = vec![];
    for d in std::fs::read_dir("tests/libero").unwrap() { let d = d.unwrap().path(); if d.is_dir() { for f in std::fs::read_dir(&d).unwrap() { files.push(f.unwrap().path()); } } }
    files.sort();
    for f in files {
        let mut s = Session::new();
        let (scene, _d) = s.load_scene(&f);
        let Some(scene) = scene else { println!("LOAD FAIL {f:?}"); continue };
        let instr = scene.language.clone().unwrap_or_default();
        let out = s.compile(&instr, &scene);
        match &out.plan {
            Some(p) => println!("OK {:60} {}", scene.id.chars().take(60).collect::<String>(), p.steps.iter().map(|st| format!("{}({})", st.op, st.args.values().map(|v| v.as_str().unwrap_or("")).collect::<Vec<_>>().join(","))).collect::<Vec<_>>().join(" ; ")),
            None => println!("ERR {:60} {}", scene.id.chars().take(60).collect::<String>(), out.diagnostics.iter().filter(|d| d.is_error()).map(|d| format!("{}: {}", d.code, d.message)).collect::<Vec<_>>().join(" | ")),
        }
    }
}
