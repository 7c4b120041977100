//! `evroute`: the command line over the library. Argument parsing, output and
//! errors only; all work is done by `evroute::*`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use evroute::config::Config;

// The binary's own modules, in src/cli/ (the library does not see them).
mod cli {
    pub(crate) mod calibrate;
    pub(crate) mod commands;
    pub(crate) mod progress;
}

/// What a subcommand returns: anyhow's error, with its context chain, is
/// the binary's alone (the library has one error enum).
type CliResult = anyhow::Result<()>;

use cli::commands::{ingest, optimize, run_all, sections, simulate, synth, validate};

#[derive(Parser, Debug)]
#[command(
    name = "evroute",
    version,
    about = "From LIDAR survey and road centerline to an electric vehicle design",
    long_about = "evroute drapes a road centerline on airborne LIDAR, cuts the road into constant \
sections, simulates an electric vehicle over them and optimizes its design with NSGA-II.\n\n\
Without a subcommand it runs the whole pipeline (`evroute run`)."
)]
struct Cli {
    #[command(flatten)]
    common: Common,
    #[command(subcommand)]
    command: Option<Command>,
}

/// Options accepted before and after the subcommand (both are merged: `--set`
/// values add up, later ones win).
#[derive(Args, Debug, Clone, Default)]
struct Common {
    /// Pipeline configuration file [default: pipeline.toml].
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override a config key, e.g. --set vehicle.cg_height_m=0.35 (repeatable; value is TOML).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Print the stage's summary as one JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// Print nothing but errors (and --json output).
    #[arg(short, long)]
    quiet: bool,
    /// Print more detail.
    #[arg(short, long)]
    verbose: bool,
}

impl Common {
    fn merge(mut self, later: &Common) -> Common {
        if later.config.is_some() {
            self.config = later.config.clone();
        }
        self.sets.extend(later.sets.iter().cloned());
        self.json |= later.json;
        self.quiet |= later.quiet;
        self.verbose |= later.verbose;
        self
    }

    fn config_path(&self) -> PathBuf {
        self.config
            .clone()
            .unwrap_or_else(|| "pipeline.toml".into())
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run every stage (survey → design), reusing unchanged ones.
    Run {
        /// Redo every stage.
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        common: Common,
    },
    /// Make a synthetic survey with known truth from a section table.
    Synth {
        /// Number of points (default: synth.density_pts_m2 over the corridor).
        #[arg(long)]
        points: Option<u64>,
        #[command(flatten)]
        common: Common,
    },
    /// Read point clouds and the centerline, drape it: out/profile.csv.
    Ingest {
        #[command(flatten)]
        common: Common,
    },
    /// Cut the draped profile into sections: out/sections.csv.
    Sections {
        #[command(flatten)]
        common: Common,
    },
    /// Simulate the vehicle over a section table: out/trace.csv, out/summary.json.
    Simulate {
        /// Section table to simulate (default: track.sections).
        #[arg(long)]
        sections: Option<PathBuf>,
        #[command(flatten)]
        common: Common,
    },
    /// Optimize the design with NSGA-II: out/pareto.csv, out/design.toml, out/design_trace.csv.
    Optimize {
        /// Section table (default: track.sections).
        #[arg(long)]
        sections: Option<PathBuf>,
        #[command(flatten)]
        common: Common,
    },
    /// Score extracted sections against a reference table.
    Validate {
        /// Reference table (default: sections.reference).
        #[arg(long)]
        reference: Option<PathBuf>,
        #[command(flatten)]
        common: Common,
    },
    /// Write out/report.html.
    Report {
        #[command(flatten)]
        common: Common,
    },
    /// Fit grip, drag, rolling resistance and the driver's limits to a logged
    /// run: out/calibrated.toml, out/calibration.json, .csv and .svg.
    Calibrate {
        /// The log: CSV with distance or time and speed (units in the header), or GPX.
        #[arg(long)]
        telemetry: PathBuf,
        /// Section table of the road (default: track.sections).
        #[arg(long)]
        sections: Option<PathBuf>,
        /// Keys to fit, comma-separated (default: calibrate.fit).
        #[arg(long, value_name = "KEY,KEY")]
        fit: Option<String>,
        #[command(flatten)]
        common: Common,
    },
}

impl Command {
    fn common(&self) -> &Common {
        match self {
            Command::Run { common, .. }
            | Command::Synth { common, .. }
            | Command::Ingest { common }
            | Command::Sections { common }
            | Command::Simulate { common, .. }
            | Command::Optimize { common, .. }
            | Command::Validate { common, .. }
            | Command::Report { common }
            | Command::Calibrate { common, .. } => common,
        }
    }

    fn name(&self) -> &'static str {
        match self {
            Command::Run { .. } => "run",
            Command::Synth { .. } => "synth",
            Command::Ingest { .. } => "ingest",
            Command::Sections { .. } => "sections",
            Command::Simulate { .. } => "simulate",
            Command::Optimize { .. } => "optimize",
            Command::Validate { .. } => "validate",
            Command::Report { .. } => "report",
            Command::Calibrate { .. } => "calibrate",
        }
    }
}

fn main() -> ExitCode {
    // A panic inside the LAS/LAZ decoders on corrupt bytes is turned into an
    // error naming the file (survey::las::guard_decoder); do not also print
    // it as if evroute had crashed.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !evroute::survey::las::decoder_guard_active() {
            default_hook(info);
        }
    }));
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let command = cli.command.unwrap_or(Command::Run {
        force: false,
        common: Common::default(),
    });
    let common = cli.common.merge(command.common());
    let config = Config::load(&common.config_path(), &common.sets)?;
    // A stage command run on its own may use other settings or inputs than
    // the pipeline: the next `evroute run` must redo that stage, not reuse it.
    let stage = match command {
        // calibrate writes no stage's output.
        Command::Run { .. } | Command::Calibrate { .. } => None,
        ref other => Some(other.name()),
    };
    let done = match command {
        Command::Run { force, .. } => run_all(&common, &config, force),
        Command::Simulate { sections, .. } => simulate(&common, &config, sections),
        Command::Optimize { sections, .. } => optimize(&common, &config, sections),
        Command::Ingest { .. } => ingest(&common, &config),
        Command::Synth { points, .. } => synth(&common, &config, points),
        Command::Sections { .. } => sections(&common, &config),
        Command::Validate { reference, .. } => validate(&common, &config, reference),
        Command::Calibrate {
            telemetry,
            sections,
            fit,
            ..
        } => cli::calibrate::calibrate(&common, &config, telemetry, sections, fit),
        Command::Report { .. } => {
            let written = evroute::report::run(&config)?;
            if !common.quiet {
                for p in &written {
                    println!("  wrote {}", p.display());
                }
            }
            Ok(())
        }
    };
    if let (Ok(()), Some(stage)) = (&done, stage)
        && let Err(e) = evroute::pipeline::forget(&config.project.out_dir, &[stage])
    {
        // The stage's own outputs are written; only the run's record is stale.
        eprintln!(
            "warning: {e}; the next `evroute run` may reuse this stage's output: use `evroute run --force`"
        );
    }
    done
}
