//! `evroute calibrate`: fit the config to a logged run and print the result.

use std::path::PathBuf;

use evroute::config::Config;
use evroute::pipeline::Progress as _;

use crate::cli::progress::RunProgress;
use crate::{CliResult, Common};

pub(crate) fn calibrate(
    common: &Common,
    config: &Config,
    telemetry: PathBuf,
    sections: Option<PathBuf>,
    fit: Option<String>,
) -> CliResult {
    let started = std::time::Instant::now();
    let keys: Option<Vec<String>> =
        fit.map(|f| f.split(',').map(|k| k.trim().to_string()).collect());
    let out = evroute::calibrate::run(config, &telemetry, sections.as_deref(), keys.as_deref())?;
    let mut progress = RunProgress { common, bar: None };
    for w in &out.warnings {
        progress.warning(w);
    }
    if common.json {
        println!(
            "{}",
            serde_json::to_string(&evroute::calibrate::output::summary_json(config, &out))?
        );
    } else if !common.quiet {
        for line in evroute::calibrate::output::text(config, &out) {
            println!("{line}");
        }
        println!("  in {:.2} s", started.elapsed().as_secs_f64());
        for p in &out.written {
            println!("  wrote {}", p.display());
        }
    }
    Ok(())
}
