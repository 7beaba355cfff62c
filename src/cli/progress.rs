//! The progress bar of `sweep` on the terminal (indicatif): points done, rate and ETA on
//! stderr, hidden with `--quiet` or when stderr is not a terminal. The library's sweep reports
//! through its [`Progress`] trait and knows nothing of terminals.

use graspopt::run::sweep::Progress;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::ops::Deref;

/// A progress bar the sweep advances.
pub struct Bar(ProgressBar);

impl Deref for Bar {
    type Target = ProgressBar;
    fn deref(&self) -> &ProgressBar {
        &self.0
    }
}

impl Progress for Bar {
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }
}

/// The progress bar of `total` points (hidden when `quiet` or when stderr is not a terminal).
pub fn progress_bar(total: u64, quiet: bool) -> Bar {
    if quiet || !std::io::stderr().is_terminal() {
        return Bar(ProgressBar::with_draw_target(
            Some(total),
            ProgressDrawTarget::hidden(),
        ));
    }
    let bar = ProgressBar::new(total);
    let style = ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {wide_bar} {human_pos}/{human_len} points  {per_sec}  ETA {eta}",
    )
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    Bar(bar)
}
