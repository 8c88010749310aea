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

#[test]
fn neovim_receives_the_diagnostic_with_its_range() {
    if Command::new("nvim")
        .arg("--version")
        .stdout(Stdio::null())
        .status()
        .is_err()
    {
        eprintln!("NOTICE: nvim is not installed; skipping the Neovim LSP test (`apt-get install neovim`)");
        return;
    }
    let dir = std::env::temp_dir().join(format!("nsvlac-nvim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Only ASCII before the error: Neovim 0.7 reports columns in bytes, the server in
    // UTF-16 units, and they agree on ASCII.
    std::fs::write(
        dir.join("kitchen.nsv"),
        "type Mug: Thing\ncategory mug: Grasable\n",
    )
    .unwrap();
    std::fs::write(dir.join("probe.lua"), PROBE).unwrap();
    let mut child = Command::new("nvim")
        .args([
            "--headless",
            "--clean",
            "-c",
            "luafile probe.lua",
            "kitchen.nsv",
        ])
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
        .unwrap_or("");
    assert!(
        line.starts_with("DIAGNOSTICS 1:14-1:22 unknown type `Grasable`"),
        "got: {stdout:?}\nstderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        line.matches(" | ").count(),
        0,
        "one diagnostic expected: {line}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
