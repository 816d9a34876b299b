//! The `shatter` command line: [`shatter_host::cli`].

use std::process::ExitCode;

fn main() -> ExitCode {
    shatter_host::cli::main()
}
