//! A real editor as the client: headless Neovim (Debian's 0.7.2 works) opens a `.nsv`
//! file with an error through `nsvlac lsp`, and the diagnostic must arrive with the right
//! range. Skipped, with a notice, when `nvim` is not installed (CI installs it).

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The probe from /work/shared/notes/toolchain.md: start the server named in `$LSP_CMD`,
/// attach it to the buffer, wait up to 10 s for diagnostics and print them (0-based).
const PROBE: &str = r#"
local cmd = vim.split(os.getenv("LSP_CMD"), " ")
local id = vim.lsp.start_client({ cmd = cmd, root_dir = vim.fn.getcwd(), name = "probe" })
vim.lsp.buf_attach_client(0, id)
local ok = vim.wait(10000, function() return #vim.diagnostic.get(0) > 0 end, 50)
local out = {}
for _, d in ipairs(vim.diagnostic.get(0)) do
  table.insert(out, string.format("%d:%d-%d:%d %s", d.lnum, d.col, d.end_lnum, d.end_col, d.message))
end
io.stdout:write((ok and "DIAGNOSTICS " or "NONE ") .. table.concat(out, " | ") .. "\n")
vim.cmd("qa!")
"#;

/// Open `text` as `name` in headless Neovim with `nsvlac lsp` attached; the probe's line
/// (`DIAGNOSTICS ...` or `NONE`), or `None` when nvim is not installed.
fn probe(name: &str, text: &str) -> Option<String> {
    if Command::new("nvim")
        .arg("--version")
        .stdout(Stdio::null())
        .status()
        .is_err()
    {
        eprintln!("NOTICE: nvim is not installed; skipping the Neovim LSP test (`apt-get install neovim`)");
        return None;
    }
    let dir = std::env::temp_dir().join(format!(
        "nsvlac-nvim-{}-{}",
        std::process::id(),
        name.replace('.', "_")
    ));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(name), text).unwrap();
    std::fs::write(dir.join("probe.lua"), PROBE).unwrap();
    let mut child = Command::new("nvim")
        .args(["--headless", "--clean", "-c", "luafile probe.lua", name])
        .current_dir(&dir)
        .env("LSP_CMD", format!("{} lsp", env!("CARGO_BIN_EXE_nsvlac")))
        .env("XDG_CACHE_HOME", dir.join("cache"))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(40) {
            let _ = child.kill();
            panic!("nvim did not finish in 40 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("DIAGNOSTICS") || l.starts_with("NONE"))
        .map(str::to_string)
        .unwrap_or_else(|| {
            format!(
                "no probe line; stdout: {stdout:?}; stderr: {}",
                String::from_utf8_lossy(&out.stderr)
            )
        });
    let _ = std::fs::remove_dir_all(&dir);
    // Shown with `cargo test --test lsp_nvim -- --nocapture`.
    eprintln!("neovim, {name}: {line}");
    Some(line)
}

#[test]
fn neovim_receives_the_diagnostic_with_its_range() {
    // Only ASCII before the error: Neovim 0.7 reports columns in bytes, the server in
    // UTF-16 units, and they agree on ASCII.
    let Some(line) = probe(
        "kitchen.nsv",
        "type Mug: Thing\ncategory mug_toy: Grasable\n",
    ) else {
        return;
    };
    assert!(
        line.starts_with("DIAGNOSTICS 1:18-1:26 unknown type `Grasable`"),
        "got: {line}"
    );
    assert_eq!(
        line.matches(" | ").count(),
        0,
        "one diagnostic expected: {line}"
    );
}

/// The plan checker's error (VAL: an unmet precondition) arrives on the failing step.
#[test]
fn neovim_shows_a_plan_check_error_on_its_step() {
    let text = concat!(
        "plan forgets_to_open {\n",
        "  pick akita_black_bowl_1\n",
        "  place_in akita_black_bowl_1 wooden_cabinet_1_top_region\n",
        "}\n",
    );
    let Some(line) = probe("drawer.nsv", text) else {
        return;
    };
    assert!(
        line.starts_with("DIAGNOSTICS 2:2-2:57 step 2 (place_in akita_black_bowl_1 wooden_cabinet_1_top_region) cannot run: Open(wooden_cabinet_1_top_region) does not hold"),
        "got: {line}"
    );
    assert_eq!(
        line.matches(" | ").count(),
        0,
        "one diagnostic expected: {line}"
    );
}

/// A failing plan test arrives as `E0821` on the expectation that does not hold.
#[test]
fn neovim_shows_a_failing_test_on_its_expectation() {
    let text = concat!(
        "test \"the mug goes on the plate\" {\n",
        "  compile \"put the mug on the plate\"\n",
        "  expect ops pick, place_in\n",
        "}\n",
    );
    let Some(line) = probe("mug.nsv", text) else {
        return;
    };
    assert!(
        line.starts_with(
            "DIAGNOSTICS 2:2-2:27 test \"the mug goes on the plate\" failed: the ops differ"
        ),
        "got: {line}"
    );
    assert_eq!(
        line.matches(" | ").count(),
        0,
        "one diagnostic expected: {line}"
    );
}
