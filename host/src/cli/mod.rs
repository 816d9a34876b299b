//! The `shatter` command line, the top floor of the house: one file per
//! command ([`impact`], [`sweep`], [`bench`](mod@bench), [`specimen`],
//! [`calibrate`], [`analyze`], [`report`], [`defaults`](mod@defaults)), each turning its flags into the plain
//! request or plan of a driver and printing what the driver returns; the
//! run flags that `impact` and `sweep` share are [`impact::RunArgs`]. No
//! other wing imports this one.
//!
//! `shatter impact` runs a specimen against the plate (the main job; a
//! built-in small default without arguments), `shatter sweep` runs impacts
//! over velocities and realizations, `shatter analyze` analyses run folders,
//! `shatter report` writes a self-contained HTML page of a run or a sweep,
//! `shatter specimen` generates a specimen by the paper's recipe
//! (docs/model.md, "Specimen"), `shatter calibrate` measures its
//! macroscopic properties and `shatter bench` times a fixed number of impact
//! steps; `shatter defaults` prints every default. Errors are one line on stderr (`error: ...`) and a non-zero exit
//! status; nothing panics on bad input.
//!
//! clap shows the doc comments of the argument structs, their fields and
//! value enums as `--help`: they are plain text (no intra-doc links, no
//! escaped brackets), which `host/tests/cli_help.rs` checks.

pub mod analyze;
pub mod bench;
pub mod calibrate;
pub mod defaults;
pub mod impact;
pub mod report;
pub mod specimen;
pub mod sweep;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use analyze::AnalyzeArgs;
use bench::BenchArgs;
use calibrate::CalibrateArgs;
use defaults::DefaultsArgs;
use impact::ImpactArgs;
use report::ReportArgs;
use specimen::SpecimenArgs;
use sweep::SweepArgs;

#[derive(Parser, Debug)]
#[command(name = "shatter", version, about = "Bonded-sphere DEM of impact fragmentation (Wittel et al. 2008)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Drop a specimen on the plate and analyse its fragments (the main job;
    /// without arguments: the built-in small default).
    Impact(ImpactArgs),
    /// Time a fixed number of steps of an impact from its first plate
    /// contact (deterministic: the state hash is the same for any thread
    /// count).
    Bench(BenchArgs),
    /// Analyse a run folder or a folder of runs: fragment masses against
    /// velocity, F(m) with power-law and Eq. 7/8 fits, Q3(s), g(theta).
    Analyze(AnalyzeArgs),
    /// Write report.html for a run or a sweep folder: the summary, the
    /// energy ledger, the damage profile, every picture (inlined) and links
    /// to the data files; opens in any browser without a network.
    Report(ReportArgs),
    /// Run impacts at every (velocity, realization) pair in parallel into
    /// one folder (resumable), then analyse it.
    Sweep(SweepArgs),
    /// Generate a specimen: lattice, compaction, Delaunay beams, stiffening,
    /// reset and trim (docs/model.md, "Specimen").
    Specimen(SpecimenArgs),
    /// Measure the specimen's macroscopic properties (E, nu, strength,
    /// density, p-wave speed, contact time, omega_max dt) against the
    /// paper's Table 1 (docs/model.md, "Calibration").
    Calibrate(CalibrateArgs),
    /// Print every default a user can set (the model's parameters, the
    /// readings, the specimen recipe's, the calibration targets), read from
    /// its one definition: the table of docs/model.md, "Parameters".
    Defaults(DefaultsArgs),
}

/// The `shatter` command: parses the command line, runs the command and
/// prints its result; an error is one line on stderr and a non-zero exit
/// status.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                let _ = e.print();
                return ExitCode::from(2);
            }
            // clap's message without its usage block: the first line, and
            // the next when the first only announces it (missing arguments).
            let text = e.render().to_string();
            let mut lines = text.lines().filter(|l| !l.trim().is_empty());
            let line = lines.next().unwrap_or("error: bad arguments");
            match lines.next().filter(|_| line.ends_with(':')) {
                Some(next) => eprintln!("{line} {}", next.trim()),
                None => eprintln!("{line}"),
            }
            return ExitCode::from(2);
        }
    };
    let result = match &cli.command {
        Command::Specimen(args) => specimen::run(args),
        Command::Analyze(args) => analyze::run(args).map(|(a, files)| {
            print!("{}", crate::analysis::folder::table(&a));
            for f in files {
                println!("wrote {}", f.display());
            }
        }),
        Command::Report(args) => report::run(args).map(|files| {
            for f in files {
                println!("wrote {}", f.display());
            }
        }),
        Command::Bench(args) => crate::bench::run(&args.plan())
            .map(|r| {
                if args.json {
                    println!("{}", serde_json::to_string(&r).unwrap_or_default());
                } else {
                    print!("{}", r.table());
                }
            })
            .map_err(|e| e.to_string()),
        Command::Sweep(args) => match &args.action {
            Some(action) => sweep::act(action).map(|text| print!("{text}")),
            None if args.slurm => {
                args.plan().and_then(|p| crate::sweep::run_slurm(&p, &args.slurm_args)).map(|s| print!("{}", s.table()))
            }
            None => args.plan().and_then(|p| crate::sweep::run(&p)).and_then(|r| {
                print!("{}", r.table());
                if r.failed.is_empty() {
                    Ok(())
                } else {
                    Err(format!(
                        "{} of {} runs failed; run the same command again to retry them",
                        r.failed.len(),
                        r.total
                    ))
                }
            }),
        },
        Command::Defaults(args) => defaults::run(args).map(|text| print!("{text}")),
        Command::Calibrate(args) => calibrate::run(args)
            .map(|(c, files)| {
                if args.json {
                    println!("{}", calibrate::json_summary(&c));
                } else {
                    print!("{}", calibrate::table(&c));
                    for f in files {
                        println!("wrote {}", f.display());
                    }
                }
            })
            .map_err(|e| e.to_string()),
        Command::Impact(args) => impact::run(args).map(|s| print!("{}", s.table())).map_err(|e| e.to_string()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", e.replace('\n', " "));
            ExitCode::FAILURE
        }
    }
}
