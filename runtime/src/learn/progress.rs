//! The one progress bar of training and evaluation: hidden unless the caller asks for it
//! (stderr is a terminal), drawn with a template of the caller's words.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar over `len` units, drawn with `template` (an `indicatif` template; the default
/// style if it does not parse).
pub fn bar(visible: bool, len: u64, template: &str) -> ProgressBar {
    let bar = if visible {
        ProgressBar::new(len)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}
