//! The training log: one JSON line per training period in `train_log.jsonl` (appended, so
//! that a resumed run continues its log), and the progress bar on a terminal.

use nsvla_compiler::diag::{Code, Diagnostic};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub const LOG_FILE: &str = "train_log.jsonl";

/// One line of `train_log.jsonl`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct LogLine {
    pub epoch: usize,
    pub solver_steps: u64,
    pub classifier_steps: u64,
    pub lr: f64,
    pub train_solver_l2: f64,
    pub train_classifier_ce: Option<f64>,
    pub heldout_solver_l2: Option<f64>,
    pub heldout_classifier_ce: Option<f64>,
    pub heldout_classifier_acc: Option<f64>,
    /// Fraction of held-out decisions where the pointer, run by the classifier every H
    /// steps, equals the demonstration's primitive index.
    pub heldout_pointer_acc: Option<f64>,
    /// The same on the training episodes (reported instead when no episode is held out:
    /// the pointer rollout needs whole episodes).
    #[serde(default)]
    pub train_pointer_acc: Option<f64>,
    pub best: bool,
    pub elapsed_s: f64,
}

impl LogLine {
    /// The progress bar's message for this line.
    pub fn progress_message(&self) -> String {
        format!(
            "l2 {:.4}{}{}",
            self.train_solver_l2,
            self.heldout_solver_l2
                .map(|v| format!(" held {v:.4}"))
                .unwrap_or_default(),
            self.heldout_pointer_acc
                .map(|v| format!(" held ptr {:.2}", v))
                .or_else(|| self
                    .train_pointer_acc
                    .map(|v| format!(" train ptr {:.2}", v)))
                .unwrap_or_default()
        )
    }
}

/// Appends `line` to the log at `path`.
pub fn append_log(path: &Path, line: &LogLine) -> Result<(), Diagnostic> {
    use std::io::Write;
    let text =
        serde_json::to_string(line).map_err(|e| Diagnostic::new(Code::Internal, e.to_string()))?;
    let cannot = |e: std::io::Error| {
        Diagnostic::new(
            Code::IoWrite,
            format!("cannot write `{}`: {e}", path.display()),
        )
    };
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(cannot)?;
    writeln!(f, "{text}").map_err(cannot)
}

/// A progress bar over `epochs` (hidden unless `visible`).
pub fn progress_bar(visible: bool, epochs: usize, done: usize) -> indicatif::ProgressBar {
    let bar = crate::learn::progress::bar(
        visible,
        epochs as u64,
        "{spinner} train [{bar:30}] {pos}/{len} epochs {elapsed_precise} eta {eta} {msg}",
    );
    bar.set_position(done as u64);
    bar
}
