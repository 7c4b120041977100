//! `evroute`: the command line over the library. Argument parsing, output and
//! errors only; all work is done by `evroute::*`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use evroute::config::Config;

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
            | Command::Report { common } => common,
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
        Command::Run { .. } => None,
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
        Command::Report { .. } => {
            let written = evroute::report::run(&config)?;
            if !common.quiet {
                for p in &written {
                    println!("  wrote {}", p.display());
                }
            }
            Ok(())
        }
        #[allow(unreachable_patterns)]
        other => anyhow::bail!(
            "`evroute {}` is not implemented yet; every other stage, and `evroute run`, works today",
            other.name()
        ),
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

fn simulate(common: &Common, config: &Config, sections: Option<PathBuf>) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let out = evroute::sim::stage::run(config, sections.as_deref())?;
    for w in &out.warnings {
        eprintln!("warning: {w}");
    }
    for v in &out.violations {
        eprintln!("warning: {v}");
    }
    let s = &out.summary;
    if common.json {
        println!("{}", serde_json::to_string(s)?);
    } else if !common.quiet {
        println!(
            "simulate: {} sections, {:.1} m in {:.1} ms",
            out.sections,
            out.length_m,
            started.elapsed().as_secs_f64() * 1e3
        );
        println!("  t_final_s         {:.6}", s.t_final_s);
        println!("  e_c_kwh           {:.6}", s.e_c_kwh);
        println!("  e_b_kwh           {:.6}", s.e_b_kwh);
        println!("  time_error_s      {:.6}", s.time_error_s);
        println!("  energy_error_kwh  {:.6}", s.energy_error_kwh);
        println!("  v_max_reached_kmh {:.3}", s.v_max_reached_kmh);
        for p in &out.written {
            println!("  wrote {}", p.display());
        }
    }
    Ok(())
}

fn progress_bar(common: &Common, len: u64, what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if common.quiet || common.json || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{what} {{bar:30}} {{pos}}/{{len}} {{msg}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

fn optimize(common: &Common, config: &Config, sections: Option<PathBuf>) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let bar = progress_bar(
        common,
        config.optimization.max_generations as u64,
        "generations",
    );
    let out = evroute::opt::stage::run(config, sections.as_deref(), |stats, best| {
        bar.set_position(stats.generation as u64);
        bar.set_message(format!(
            "front {} feasible {} best E {}",
            stats.front_size,
            stats.feasible,
            best.map_or("-".to_string(), |b| format!("{b:.4}"))
        ));
    })?;
    bar.finish_and_clear();
    let s = &out.summary;
    if !s.feasible && !common.quiet {
        eprintln!(
            "warning: no design meets t_ref = {} s with enough usable energy (formulation \"{}\")",
            config.driving.reference_time_s,
            format!("{:?}", config.optimization.formulation).to_lowercase()
        );
        if let Some((x, t, e)) = &out.closest {
            let vars: Vec<String> = out
                .keys
                .iter()
                .zip(x)
                .map(|(k, v)| format!("{k} = {v:.4}"))
                .collect();
            eprintln!(
                "         closest design: {} -> t_final {t:.3} s, e_c {e:.4} kWh",
                vars.join(", ")
            );
        }
    }
    if common.json {
        println!("{}", serde_json::to_string(s)?);
    } else if !common.quiet {
        println!(
            "optimize: {} generations, {} simulations ({} designs repeated, not re-simulated) in {:.2} s, stopped by {}",
            s.generations,
            s.evaluations,
            s.reused_evaluations,
            started.elapsed().as_secs_f64(),
            s.stop_reason
        );
        println!("  pareto_size     {}", s.pareto_size);
        println!("  battery_mass_kg {:.4}", s.battery_mass_kg);
        println!("  gear_ratio      {:.4}", s.gear_ratio);
        println!("  t_final_s       {:.6}", s.t_final_s);
        println!("  e_c_kwh         {:.6}", s.e_c_kwh);
        println!("  feasible        {}", s.feasible);
        for p in &out.written {
            println!("  wrote {}", p.display());
        }
    }
    Ok(())
}

fn ingest(common: &Common, config: &Config) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let mut progress = RunProgress { common, bar: None };
    let out = evroute::survey::stage::run(config, |step| {
        use evroute::pipeline::Progress as _;
        match step {
            evroute::survey::stage::IngestStep::Tile { index, count } => {
                progress.tile(index, count)
            }
            evroute::survey::stage::IngestStep::Drape { done, count } => {
                progress.drape(done, count)
            }
            evroute::survey::stage::IngestStep::Warning(w) => progress.warning(&w),
        }
    })?;
    if let Some(b) = progress.bar.take() {
        b.finish_and_clear();
    }
    let s = &out.summary;
    if common.json {
        println!("{}", serde_json::to_string(s)?);
    } else if !common.quiet {
        println!(
            "ingest: {} tiles read, {} skipped, {} points, {} in the corridor, {} ground; {} stations over {:.1} m ({} filled) in {:.2} s",
            s.tiles_read,
            s.tiles_skipped,
            s.points_read,
            s.points_kept,
            s.ground_points,
            s.stations,
            s.length_m,
            s.filled_stations,
            started.elapsed().as_secs_f64()
        );
        println!("  crs {}", s.crs);
        for p in &out.written {
            println!("  wrote {}", p.display());
        }
    }
    Ok(())
}

fn synth(common: &Common, config: &Config, points: Option<u64>) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let out = evroute::synth::run(config, points)?;
    let s = &out.summary;
    if common.json {
        println!("{}", serde_json::to_string(s)?);
    } else if !common.quiet {
        println!(
            "synth: {} points in {} tiles along {:.1} m, centerline of {} vertices, in {:.2} s -> {}",
            s.points,
            s.tiles,
            s.length_m,
            s.centerline_vertices,
            started.elapsed().as_secs_f64(),
            s.out_dir
        );
        if common.verbose {
            for p in &out.written {
                println!("  wrote {}", p.display());
            }
        }
    }
    Ok(())
}

fn sections(common: &Common, config: &Config) -> anyhow::Result<()> {
    let (s, written) = evroute::track::sections_stage::run(config)?;
    if common.json {
        println!("{}", serde_json::to_string(&s)?);
    } else if !common.quiet {
        println!(
            "sections: {} sections ({} straights) over {:.1} m",
            s.sections, s.straights, s.length_m
        );
        for p in &written {
            println!("  wrote {}", p.display());
        }
    }
    Ok(())
}

fn validate(common: &Common, config: &Config, reference: Option<PathBuf>) -> anyhow::Result<()> {
    let (r, d) = evroute::validate::run(config, reference.as_deref())?;
    if common.json {
        println!("{}", serde_json::to_string(&r)?);
    } else if !common.quiet {
        println!(
            "validate: {} extracted sections against {} reference sections",
            r.n_extracted, r.n_reference
        );
        println!(
            "  boundary F1 {:.3} (precision {:.3}, recall {:.3}) at ±5 m",
            r.boundary_f1, r.boundary_precision, r.boundary_recall
        );
        println!(
            "  boundary offset median {:.2} m, p90 {:.2} m",
            r.boundary_offset_median_m, d.boundary_offset_p90_m
        );
        println!(
            "  radius rel. error median {}; slope error median {:.4}; z RMSE {:.3} m",
            r.radius_error_text(false),
            r.slope_err_median,
            r.z_rmse_m
        );
        println!(
            "  t_final {:+.3} %, e_c {:+.3} % against the reference",
            100.0 * r.t_final_rel_diff,
            100.0 * r.e_c_rel_diff
        );
        println!(
            "  (extracted chainage scaled by {:.5} to the reference length)",
            d.chainage_scale
        );
        if common.verbose {
            let missed: Vec<String> = d
                .boundaries
                .iter()
                .filter(|b| b.kind == evroute::validate::MatchKind::Missed)
                .filter_map(|b| b.reference_m.map(|r| format!("{r:.1}")))
                .collect();
            if !missed.is_empty() {
                println!("  missed reference boundaries (m): {}", missed.join(", "));
            }
        }
        println!(
            "  wrote {} (every boundary: matched, missed, extra)",
            config
                .project
                .out_dir
                .join(evroute::validate::BOUNDARIES_FILE)
                .display()
        );
    }
    Ok(())
}

/// Terminal progress for `run`: bars for tiles and generations, one line per stage.
struct RunProgress<'a> {
    common: &'a Common,
    bar: Option<indicatif::ProgressBar>,
}

impl RunProgress<'_> {
    fn bar(&mut self, len: u64, what: &str) -> &indicatif::ProgressBar {
        if self.bar.as_ref().is_none_or(|b| b.length() != Some(len)) {
            if let Some(b) = self.bar.take() {
                b.finish_and_clear();
            }
            self.bar = Some(progress_bar(self.common, len, what));
        }
        self.bar.as_ref().expect("set")
    }
}

impl evroute::pipeline::Progress for RunProgress<'_> {
    fn tile(&mut self, i: usize, n: usize) {
        self.bar(n as u64, "tiles").set_position(i as u64);
    }
    fn drape(&mut self, done: usize, count: usize) {
        self.bar(count as u64, "stations").set_position(done as u64);
    }
    fn generation(&mut self, g: usize, max: usize) {
        self.bar(max as u64, "generations").set_position(g as u64);
    }
    fn warning(&mut self, message: &str) {
        if self.common.quiet {
            return;
        }
        match &self.bar {
            Some(b) => b.suspend(|| eprintln!("warning: {message}")),
            None => eprintln!("warning: {message}"),
        }
    }
    fn stage(&mut self, line: &evroute::pipeline::StageLine) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        if !self.common.quiet && !self.common.json {
            let tag = if line.cached { " (cached)" } else { "" };
            println!(
                "{:9}{tag} {} [{:.2} s]",
                line.stage, line.summary, line.seconds
            );
        }
    }
}

fn run_all(common: &Common, config: &Config, force: bool) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let mut progress = RunProgress { common, bar: None };
    let lines = evroute::pipeline::run(config, force, &mut progress)?;
    if common.json {
        let v: Vec<serde_json::Value> = lines
            .iter()
            .map(|l| serde_json::json!({"stage": l.stage, "cached": l.cached, "summary": l.summary, "seconds": l.seconds}))
            .collect();
        println!("{}", serde_json::to_string(&v)?);
    } else if !common.quiet {
        println!(
            "run: {} stages in {:.2} s; outputs in {} (open {}/report.html)",
            lines.len(),
            started.elapsed().as_secs_f64(),
            config.project.out_dir.display(),
            config.project.out_dir.display()
        );
    }
    Ok(())
}
