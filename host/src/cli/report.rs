//! `shatter report DIR`: its flags; the work is [`crate::report::write`].

use std::path::PathBuf;

/// The arguments of `shatter report`.
#[derive(Clone, Debug, clap::Args)]
pub struct ReportArgs {
    /// A run folder (`shatter impact --out`) or a sweep folder (`shatter
    /// sweep --out`; run `shatter analyze` on it first for its plots).
    pub dir: PathBuf,
}

/// Runs `shatter report`: returns the pages written.
pub fn run(args: &ReportArgs) -> Result<Vec<PathBuf>, String> {
    crate::report::write(&args.dir)
}
