//! A real editor as the client: headless Neovim (Debian's 0.7.2 works) opens a `.nsv`
//! file with an error through `nsvlac lsp`, and the diagnostic must arrive with the right
//! range; through the plugin in `editors/nvim` (filetype, syntax, LSP set-up), the quick
//! fix is applied and the buffer formatted. Skipped, with a notice, when `nvim` is not
//! installed (CI installs it and sets `NSVLA_REQUIRE_NVIM`, so there it cannot skip).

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
    run_nvim(name, text, PROBE, &[], &["DIAGNOSTICS", "NONE"])
}

/// Run headless Neovim on `text` saved as `name` with `script` (Lua) and `extra` arguments
/// before `-c`; the first stdout line starting with one of `markers`, or `None` when nvim
/// is not installed.
fn run_nvim(
    name: &str,
    text: &str,
    script: &str,
    extra: &[&str],
    markers: &[&str],
) -> Option<String> {
    if Command::new("nvim")
        .arg("--version")
        .stdout(Stdio::null())
        .status()
        .is_err()
    {
        // CI sets NSVLA_REQUIRE_NVIM: there a missing editor fails instead of skipping.
        assert!(
            std::env::var_os("NSVLA_REQUIRE_NVIM").is_none(),
            "NSVLA_REQUIRE_NVIM is set but nvim is not installed"
        );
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
    std::fs::write(dir.join("probe.lua"), script).unwrap();
    let mut child = Command::new("nvim")
        .args(["--headless", "--clean"])
        .args(extra)
        .args(["-c", "luafile probe.lua", name])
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
        .find(|l| markers.iter().any(|m| l.starts_with(m)))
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

/// The plugin's test: filetype and syntax from `editors/nvim`, its `setup()` attaching the
/// server, then what a user does: wait for the diagnostic, ask for the code actions at it,
/// apply the preferred quick fix, format the buffer (`formatting_sync`), and read the text.
const PLUGIN_SESSION: &str = r#"
local function out(s) io.stdout:write(s .. "\n") end
require('nsvla').setup({ cmd = vim.split(os.getenv("LSP_CMD"), " ") })
local ft, syn = vim.bo.filetype, vim.b.current_syntax
local ok = vim.wait(15000, function() return #vim.diagnostic.get(0) > 0 end, 50)
if not ok then out("RESULT no diagnostic; filetype=" .. ft); vim.cmd("qa!") end
local d = vim.diagnostic.get(0)[1]
local code = d.code or (d.user_data and d.user_data.lsp and d.user_data.lsp.code)
vim.api.nvim_win_set_cursor(0, { d.lnum + 1, d.col })
local params = vim.lsp.util.make_range_params()
params.context = { diagnostics = vim.lsp.diagnostic.get_line_diagnostics() }
local responses = vim.lsp.buf_request_sync(0, "textDocument/codeAction", params, 10000) or {}
local titles, applied = {}, 0
for _, r in pairs(responses) do
  for _, a in ipairs(r.result or {}) do
    table.insert(titles, a.title)
    if a.isPreferred and a.edit then
      vim.lsp.util.apply_workspace_edit(a.edit, "utf-16")
      applied = applied + 1
    end
  end
end
if vim.lsp.buf.format then vim.lsp.buf.format({ timeout_ms = 10000 }) else vim.lsp.buf.formatting_sync(nil, 10000) end
local text = table.concat(vim.api.nvim_buf_get_lines(0, 0, -1, false), "\\n")
out("RESULT filetype=" .. ft .. " syntax=" .. tostring(syn) .. " code=" .. tostring(code)
  .. " actions=" .. table.concat(titles, ";") .. " applied=" .. applied .. " text=" .. text)
vim.cmd("qa!")
"#;

#[test]
fn neovim_applies_the_quick_fix_and_formats_the_buffer_through_the_plugin() {
    let plugin = concat!(env!("CARGO_MANIFEST_DIR"), "/editors/nvim");
    let rtp = format!("set runtimepath^={plugin}");
    let Some(line) = run_nvim(
        "toy.nsv",
        "type  Mug :Thing\ncategory mug_toy: Grasable {\n    noun \"toy mug\"\n}\n",
        PLUGIN_SESSION,
        &["--cmd", &rtp],
        &["RESULT"],
    ) else {
        return;
    };
    assert_eq!(
        line,
        "RESULT filetype=nsv syntax=nsv code=E0803 actions=did you mean: `Graspable` applied=1 \
         text=type Mug: Thing\\ncategory mug_toy: Graspable {\\n  noun \"toy mug\"\\n}",
    );
}
