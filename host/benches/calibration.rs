//! The full bar calibration at the paper's particle size (D_max = 0.5 mm):
//! `cargo bench -p shatter-host --bench calibration`, extra flags of
//! `shatter calibrate` in `SHATTER_CALIBRATE_ARGS` (e.g. `--only e,wave`).
//! Prints the table, the wall time of every measurement and one JSON line;
//! the outputs go to `target/calibration-bench/`. The specimens are
//! generated once (minutes) and then taken from the specimen cache.

use std::time::Instant;

use shatter_host::cli::calibrate::{CalibrateArgs, json_summary, run, table};

fn main() {
    let extra = std::env::var("SHATTER_CALIBRATE_ARGS").unwrap_or_default();
    let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/calibration-bench");
    let out = out.to_string_lossy().into_owned();
    let mut flags: Vec<&str> = vec!["--quiet", "--out", &out];
    flags.extend(extra.split_whitespace());
    let args = match CalibrateArgs::parse_from(&flags) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let t0 = Instant::now();
    match run(&args) {
        Ok((cal, _)) => {
            print!("{}", table(&cal));
            let w = &cal.wall;
            let f = |v: Option<f64>| v.map_or("-".to_string(), |s| format!("{s:.1} s"));
            println!(
                "wall: specimens {:.1} s, e {}, strength {}, wave {}, contact {}, eigen {}; total {:.1} s",
                w.specimens_s,
                f(w.e_s),
                f(w.strength_s),
                f(w.wave_s),
                f(w.contact_s),
                f(w.eigen_s),
                t0.elapsed().as_secs_f64()
            );
            println!("{}", json_summary(&cal));
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
