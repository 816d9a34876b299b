//! Progress on a terminal, one rule for every command: bars are drawn only
//! when stderr is a terminal and `CI` is not set (quiet in CI and in
//! pipes), and a named phase bar has one look everywhere.

use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

/// Whether progress should be drawn (unless the user asked for quiet).
pub fn visible(wanted: bool) -> bool {
    wanted && std::io::stderr().is_terminal() && std::env::var_os("CI").is_none()
}

/// Styles `bar` as the bar of the phase `name`: the name, the bar, the
/// percentage and the elapsed time, ticking while the phase works.
pub fn phase_bar(bar: ProgressBar, name: impl Into<std::borrow::Cow<'static, str>>) -> ProgressBar {
    let style = ProgressStyle::with_template("{prefix:>12} [{bar:40}] {percent:>3}% {elapsed_precise}")
        .expect("valid template")
        .progress_chars("=> ");
    bar.set_style(style);
    bar.set_prefix(name);
    bar.enable_steady_tick(Duration::from_millis(250));
    bar
}
