//! The progress bar of the commands that work through captures or folds: shown only when
//! standard error is a terminal, so that logs and tests see none.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// A bar over `len` steps of `unit` (`captures`, `folds`), or `None` off a terminal.
pub fn bar(len: usize, unit: &str) -> Option<ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let b = ProgressBar::new(len as u64);
        if let Ok(style) = ProgressStyle::with_template(&format!(
            "{{bar:30}} {{pos}}/{{len}} {unit} {{msg}} [{{elapsed}}]"
        )) {
            b.set_style(style);
        }
        b
    })
}
