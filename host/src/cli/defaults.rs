//! `shatter defaults`: its flags; the table is [`crate::defaults`].

/// The arguments of `shatter defaults`.
#[derive(Clone, Debug, clap::Args)]
pub struct DefaultsArgs {
    /// Print JSON (a list of rows) instead of the Markdown table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `shatter defaults`: the table of every default, as text.
pub fn run(args: &DefaultsArgs) -> Result<String, String> {
    if args.json {
        serde_json::to_string_pretty(&crate::defaults::all()).map(|s| s + "\n").map_err(|e| e.to_string())
    } else {
        Ok(crate::defaults::markdown())
    }
}
