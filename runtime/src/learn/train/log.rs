//! The training log: one JSON line per training period in `train_log.jsonl` (a member of
//! the run's set, rewritten whole with each period's commit, so that a resumed run
//! continues its log from the last committed period), and the progress bar on a terminal.

use nsvla_compiler::diag::{Code, Diagnostic};
use serde::{Deserialize, Serialize};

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

/// `line` as a line of the log (with its newline).
pub fn log_line(line: &LogLine) -> Result<String, Diagnostic> {
    serde_json::to_string(line)
        .map(|t| t + "\n")
        .map_err(|e| Diagnostic::new(Code::Internal, e.to_string()))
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
