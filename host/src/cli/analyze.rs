//! `shatter analyze DIR`: its flags; the work is
//! [`crate::analysis::folder::run`].

use std::path::PathBuf;

use crate::analysis::folder::{self, FolderPlan};
use crate::analysis::{Analysis, AnalysisConfig};

/// The arguments of `shatter analyze`.
#[derive(Clone, Debug, clap::Args)]
pub struct AnalyzeArgs {
    /// A run folder (`shatter impact --out`) or a folder of run folders.
    pub dir: PathBuf,
    /// Analysis settings as JSON (keys of `AnalysisConfig`; missing keys
    /// keep their defaults).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Where `analysis.json` and the plots go (default: DIR).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Skip the plots.
    #[arg(long)]
    pub no_plots: bool,
}

impl AnalyzeArgs {
    /// The plan these flags ask for, with the `--config` file read.
    pub fn plan(&self) -> Result<FolderPlan, String> {
        let config = self.config.as_deref().map_or_else(|| Ok(AnalysisConfig::default()), AnalysisConfig::load)?;
        Ok(FolderPlan { dir: self.dir.clone(), config, out: self.out.clone(), plots: !self.no_plots })
    }
}

/// Runs `shatter analyze`: returns the analysis and the files written.
pub fn run(args: &AnalyzeArgs) -> Result<(Analysis, Vec<PathBuf>), String> {
    folder::run(&args.plan()?)
}
