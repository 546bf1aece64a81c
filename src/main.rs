//! `honker`: the command line. With no arguments it runs the paper's case.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use honker::app::{compare, jobs, paper, terrain_cmd};
use honker::input::scenario::Scenario;

#[derive(Parser)]
#[command(
    name = "honker",
    version,
    about = "Honker 2000 with magnetorheological dampers: simulate, compare, generate terrain"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// The paper's case: passive vs wheel-load, figures to --out (the default job).
    Paper {
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// The paper's field tests predicted: the off-road sections calibrated on the stock
    /// vehicle, the front-only MR dampers run on them, printed beside the paper's figures.
    Field {
        /// The folder holding field-1.toml, field-1-leaf.toml, field-2.toml, field-2-leaf.toml.
        #[arg(long, default_value = "assets/scenarios")]
        scenarios: PathBuf,
        /// Output folder for field-tests.png and .svg.
        #[arg(long, default_value = "out/field")]
        out: PathBuf,
    },
    /// Run one scenario with one controller.
    Run {
        /// Scenario file (TOML).
        #[arg(long)]
        scenario: PathBuf,
        /// Controller: passive, wheel-load, clipped-lq, mpc, nmpc, soft, firm, skyhook,
        /// groundhook, hybrid, or replay (a command file, `--commands`).
        #[arg(long, default_value = "wheel-load")]
        controller: String,
        /// The command file `--controller replay` plays (CSV `t_s,current_fl_a,..,current_rr_a`;
        /// `honker bound` writes one).
        #[arg(long)]
        commands: Option<PathBuf>,
        /// Vehicle model: reference (7-DOF), rapier (the URDF Honker stepped by rapier) or bevy
        /// (the same through MrdPlugin in a headless bevy app).
        #[arg(long, default_value = "reference")]
        model: String,
        /// Output folder for summary.json and timeseries.csv.
        #[arg(long, default_value = "out/run")]
        out: PathBuf,
        /// Set a scenario key, `KEY=VALUE` (dotted key, TOML value), e.g.
        /// `--set dampers.lag=false`; repeatable.
        #[arg(long = "set", value_parser = parse_set_arg)]
        set: Vec<(String, toml::Value)>,
        /// The time series' file, `.csv` or `.parquet` (default OUT/timeseries.csv).
        #[arg(long, conflicts_with = "no_timeseries")]
        timeseries: Option<PathBuf>,
        /// Keep one step in N in the time series.
        #[arg(long, default_value_t = 1)]
        record_every: usize,
        /// Write no time series (summary.json only).
        #[arg(long)]
        no_timeseries: bool,
    },
    /// Bring a real damper: synthetic bench records, a law fitted to bench records, its plots.
    Damper {
        #[command(subcommand)]
        command: DamperCommand,
    },
    /// Generate a road and write it as CSV, OpenCRG or 16-bit PNG (by the output's extension).
    Terrain(terrain_cmd::TerrainArgs),
    /// Run a sweep file in parallel (`honker sweep FILE --out DIR`), or merge shards
    /// (`honker sweep merge DIR... --out DIR`).
    #[command(args_conflicts_with_subcommands = true)]
    Sweep {
        #[command(subcommand)]
        merge: Option<SweepCommand>,
        /// Sweep file (TOML).
        file: Option<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        /// Run only the I-th of N disjoint parts, as `I/N` (1-based).
        #[arg(long)]
        shard: Option<String>,
        /// Worker threads, 1 to 1024 (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Keep each run's time series under OUT/runs/.
        #[arg(long)]
        timeseries: bool,
    },
    /// An FMI 3.0 co-simulation FMU of a scenario's controller (`fmu controller`).
    Fmu {
        #[command(subcommand)]
        what: FmuCommand,
    },
    /// The best admissible damper command found with the whole road known (an upper bound on
    /// the lowest mean W these dampers allow), by whole-run optimisation with exact gradients;
    /// to --out/bound.json and --out/commands.csv.
    Bound {
        /// Scenario file (TOML).
        #[arg(long)]
        scenario: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/bound")]
        out: PathBuf,
        /// Longest hold of each damper's command, ms.
        #[arg(long, default_value_t = 5.0)]
        block_ms: f64,
        /// Solver iterations from each start.
        #[arg(long, default_value_t = honker::app::bound::BoundOptions::default().iterations)]
        iterations: usize,
        /// A command file to start a third search from (a `commands.csv` of an earlier bound, or
        /// a controller's commands from elsewhere).
        #[arg(long)]
        start: Option<PathBuf>,
        /// Set a scenario key, `KEY=VALUE` (dotted key, TOML value); repeatable.
        #[arg(long = "set", value_parser = parse_set_arg)]
        set: Vec<(String, toml::Value)>,
    },
    /// Run a CI suite against its baseline: exit 0 when every case passes, 1 when one
    /// regresses, 2 on bad input.
    Ci {
        /// Suite file (TOML).
        suite: PathBuf,
        /// Baseline folder (one summary per case).
        #[arg(long)]
        baseline: PathBuf,
        /// Write JUnit XML here.
        #[arg(long)]
        junit: Option<PathBuf>,
        /// Write a Markdown summary table here.
        #[arg(long)]
        summary: Option<PathBuf>,
        /// Write the baseline from this run instead of comparing with it.
        #[arg(long)]
        update_baseline: bool,
    },
    /// Tune a controller's gains or weights on a training set (a tune file), check them on a
    /// validation set, write OUT/tuned.toml for a scenario's `[controller] include`.
    Tune {
        /// Tune file (TOML).
        file: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/tune")]
        out: PathBuf,
        /// `w` (mean W) or `w+aw=L` (mean W + L a_w, both as fractions of passive's).
        #[arg(long, default_value = "w")]
        objective: String,
        /// Worker threads, 1 to 1024 (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Run several controllers on one scenario and draw them side by side.
    Compare {
        /// Scenario file (TOML).
        #[arg(long)]
        scenario: PathBuf,
        /// Controllers, comma-separated.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "passive,soft,firm,skyhook,groundhook,hybrid,wheel-load,clipped-lq,mpc"
        )]
        controllers: Vec<String>,
        /// Vehicle model.
        #[arg(long, default_value = "reference")]
        model: String,
        /// Output folder.
        #[arg(long, default_value = "out/compare")]
        out: PathBuf,
        /// Add the bound (`honker bound`'s search, a minute or more): its column and mark.
        #[arg(long)]
        bound: bool,
        /// Set a scenario key, `KEY=VALUE` (dotted key, TOML value), e.g.
        /// `--set dampers.lag=false`; repeatable.
        #[arg(long = "set", value_parser = parse_set_arg)]
        set: Vec<(String, toml::Value)>,
        /// Each controller's time series (OUT/<controller>/timeseries.csv) as `csv` or `parquet`.
        #[arg(long, default_value = "csv", value_parser = ["csv", "parquet"], conflicts_with = "no_timeseries")]
        timeseries_format: String,
        /// Keep one step in N in each controller's time series.
        #[arg(long, default_value_t = 1)]
        record_every: usize,
        /// Write no time series (the summaries, compare.json and the figures only).
        #[arg(long)]
        no_timeseries: bool,
    },
}

#[derive(Subcommand)]
enum DamperCommand {
    /// Synthetic bench records from a damper file: sinusoidal strokes of every amplitude and
    /// frequency at every current, CSV `t_s,x_m,current_a,force_n,v_mps`.
    Bench {
        /// Damper file, or a shipped damper's name (paper-sim, hardware-like, bingham, ...).
        damper: String,
        /// The bench file to write.
        #[arg(long)]
        out: PathBuf,
        /// Currents, A (comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "0,0.5,1,1.5,2")]
        currents: Vec<f64>,
        /// Stroke amplitudes, mm (comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "10,25")]
        amplitudes_mm: Vec<f64>,
        /// Stroke frequencies, Hz (comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "0.5,1.5,3")]
        frequencies_hz: Vec<f64>,
        /// Whole cycles per stroke.
        #[arg(long, default_value_t = 2)]
        cycles: usize,
        /// Sample interval, ms.
        #[arg(long, default_value_t = 1.0)]
        dt_ms: f64,
        /// Force noise, a fraction of each stroke's RMS force (0.01 is 1 %).
        #[arg(long, default_value_t = 0.0)]
        noise: f64,
        /// Seed of the noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Fit a damper law to bench records (CSV `t_s,x_m,current_a,force_n`, optional `v_mps`);
    /// write the damper file, and `fit.json` beside it with the force errors.
    Fit {
        /// Bench records.
        bench: PathBuf,
        /// The law: two-parameter, bingham or map.
        #[arg(long)]
        law: String,
        /// Bench records left out of the fit, to measure the fitted law on.
        #[arg(long)]
        hold_out: Option<PathBuf>,
        /// The damper file to write (a map's CSV goes beside it).
        #[arg(long)]
        out: PathBuf,
    },
    /// Draw a damper's force against velocity and displacement per current, over bench records
    /// when given (PNG and SVG).
    Plot {
        /// Damper file, or a shipped damper's name.
        damper: String,
        /// Bench records to draw beside the law.
        #[arg(long)]
        bench: Option<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "out/damper")]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum FmuCommand {
    /// The controller with the scenario's dampers, coil lag and sensors: sensors in, coil
    /// currents and damper forces out, one communication step per controller step.
    Controller {
        /// Scenario file (TOML); its dampers and URDF by shipped name or absolute path.
        #[arg(long)]
        scenario: PathBuf,
        /// Controller name.
        #[arg(long, default_value = "clipped-lq")]
        controller: String,
        /// The FMU to write (`.fmu`).
        #[arg(long, default_value = "out/mrd.fmu")]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Join shard folders into one runs.csv.
    Merge {
        /// Shard output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
    },
}

/// Most worker threads `--threads` may ask for: far above any machine's cores that a sweep uses
/// well, and below what starting them would cost (100 000 threads did not start in a minute).
const MAX_THREADS: usize = 1024;

/// The worker pool of `sweep` and `tune`: `--threads` if given (1 to [`MAX_THREADS`]), else one
/// thread a core.
fn worker_threads(threads: Option<usize>) -> Result<(), honker::Error> {
    if let Some(n) = threads {
        if !(1..=MAX_THREADS).contains(&n) {
            return Err(honker::Error::Usage(format!(
                "--threads: must be from 1 to {MAX_THREADS}, found {n}"
            )));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| honker::Error::Usage(format!("--threads: {e}")))?;
    }
    Ok(())
}

fn tune(
    file: &std::path::Path,
    out: &std::path::Path,
    objective: &str,
    threads: Option<usize>,
) -> Result<(), honker::Error> {
    worker_threads(threads)?;
    let objective = honker::app::tune::Objective::parse(objective)?;
    let t = honker::app::tune::Tune::load(file)?;
    let r = honker::app::tune::run(&t, objective, out)?;
    for (k, v) in &r.values {
        println!("{k} = {v:.4e}");
    }
    println!(
        "mean W / passive: training {:.3} -> {:.3}, validation {:.3} -> {:.3} (defaults -> tuned)",
        r.train_default.0, r.train_tuned.0, r.validate_default.0, r.validate_tuned.0
    );
    println!(
        "a_w / passive:    training {:.3} -> {:.3}, validation {:.3} -> {:.3}",
        r.train_default.1, r.train_tuned.1, r.validate_default.1, r.validate_tuned.1
    );
    println!(
        "{} evaluations; wrote {}/tuned.toml, tune.json, evaluations.csv",
        r.evaluations,
        out.display()
    );
    Ok(())
}

/// The scenario file with the `--set` keys written in; an error in one of them says so.
fn load_with_set(
    path: &std::path::Path,
    set: &[(String, toml::Value)],
) -> Result<Scenario, honker::input::scenario::ScenarioError> {
    Scenario::load_with(path, set).map_err(|mut e| {
        if set.iter().any(|(k, _)| *k == e.field) {
            e.message = format!("{} (set by --set)", e.message);
        }
        e
    })
}

fn parse_set_arg(s: &str) -> Result<(String, toml::Value), String> {
    honker::input::scenario::parse_set(s)
}

fn parse_shard(s: &str) -> Result<(usize, usize), honker::Error> {
    let bad =
        || honker::Error::Usage(format!("--shard: expected I/N with 1 <= I <= N, found `{s}`"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) =
        (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if i == 0 || n == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

fn sweep(
    file: Option<PathBuf>,
    out: PathBuf,
    shard: Option<String>,
    threads: Option<usize>,
    timeseries: bool,
) -> Result<(), honker::Error> {
    let file =
        file.ok_or_else(|| honker::Error::Usage("honker sweep: give a sweep file".into()))?;
    let shard = shard.as_deref().map(parse_shard).transpose()?;
    worker_threads(threads)?;
    let s = honker::input::sweep::Sweep::load(&file)?;
    let start = std::time::Instant::now();
    let n = honker::input::sweep::run(&s, &out, shard, timeseries)?;
    println!(
        "{n} runs in {:.1} s; wrote {}/runs.csv",
        start.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

/// The system's allocator, with mimalloc for over-aligned blocks ([`honker::allocator`]).
#[global_allocator]
static ALLOCATOR: honker::allocator::Allocator = honker::allocator::Allocator;

fn main() -> ExitCode {
    // `honker ... | head`: the reader's end closing stops the process quietly, as it stops any
    // Unix tool, instead of `println!` panicking on the broken pipe.
    sigpipe::reset();
    let cli = Cli::parse();
    // A bad progress interval is refused before any work, as a bad flag is.
    if let Err(e) = honker::app::progress::interval_from_env() {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let result = match cli.command.unwrap_or(Command::Paper { out: PathBuf::from("out") }) {
        Command::Ci { suite, baseline, junit, summary, update_baseline } => {
            // A suite's verdict is its exit code: 0 all pass, 1 a gate failed, 2 bad input.
            return match honker::app::ci::main(
                &suite,
                &baseline,
                junit.as_ref(),
                summary.as_ref(),
                update_baseline,
            ) {
                Ok(true) => ExitCode::SUCCESS,
                Ok(false) => ExitCode::from(1),
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            };
        }
        command => dispatch(command),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// Every command but `ci`.
fn dispatch(command: Command) -> Result<(), honker::Error> {
    match command {
        Command::Paper { out } => paper::paper_case(&out).map(|_| ()),
        Command::Field { scenarios, out } => honker::app::field::main(&scenarios, &out).map(|_| ()),
        Command::Fmu { what: FmuCommand::Controller { scenario, controller, out } } => {
            honker::app::fmu::controller_fmu(&scenario, &controller, &out)
        }
        Command::Run {
            scenario,
            controller,
            commands,
            model,
            out,
            set,
            timeseries,
            record_every,
            no_timeseries,
        } => {
            let ts = jobs::TimeSeriesOptions {
                path: timeseries,
                every: record_every,
                off: no_timeseries,
                progress: true,
            };
            run(&scenario, &set, &controller, commands.as_deref(), &model, &out, &ts)
        }
        Command::Damper { command } => damper(command),
        Command::Terrain(args) => terrain_cmd::terrain(&args),
        Command::Sweep { merge: Some(SweepCommand::Merge { dirs, out }), .. } => {
            honker::input::sweep::merge(&dirs, &out)
                .map(|n| println!("merged {n} runs into {}/runs.csv", out.display()))
        }
        Command::Sweep { merge: None, file, out, shard, threads, timeseries } => {
            sweep(file, out, shard, threads, timeseries)
        }
        Command::Ci { .. } => unreachable!("main runs suites itself"),
        Command::Tune { file, out, objective, threads } => tune(&file, &out, &objective, threads),
        Command::Bound { scenario, out, set, block_ms, iterations, start } => {
            bound(&scenario, &set, block_ms, iterations, start.as_deref(), &out)
        }
        Command::Compare {
            scenario,
            controllers,
            model,
            out,
            set,
            bound,
            timeseries_format,
            record_every,
            no_timeseries,
        } => {
            let s = load_with_set(&scenario, &set)?;
            let ts = jobs::TimeSeriesOptions {
                path: Some(format!("timeseries.{timeseries_format}").into()),
                every: record_every,
                off: no_timeseries,
                progress: false,
            };
            compare::compare(&s, &controllers, &model, &out, bound, &ts)?;
            println!(
                "wrote {0}/w_bars.png, {0}/w.png, {0}/currents.png and per-controller runs",
                out.display()
            );
            Ok(())
        }
    }
}

/// `honker damper`: bench records, a fit, plots.
fn damper(command: DamperCommand) -> Result<(), honker::Error> {
    use honker::app::{damper_cmd, damper_fit};
    match command {
        DamperCommand::Bench {
            damper,
            out,
            currents,
            amplitudes_mm,
            frequencies_hz,
            cycles,
            dt_ms,
            noise,
            seed,
        } => {
            let (_, law) = damper_cmd::load_law(&damper)?;
            let o = damper_cmd::BenchOptions {
                currents_a: currents,
                amplitudes_m: amplitudes_mm.iter().map(|a| a * 1e-3).collect(),
                frequencies_hz,
                cycles,
                dt_s: dt_ms * 1e-3,
                noise,
                seed,
            };
            let rows = damper_cmd::bench(&law, &o)?;
            std::fs::write(&out, damper_cmd::bench_csv(&rows))
                .map_err(|e| honker::Error::Output(format!("{}: {e}", out.display())))?;
            println!("wrote {} ({} rows)", out.display(), rows.len());
            Ok(())
        }
        DamperCommand::Fit { bench, law, hold_out, out } => {
            if !damper_fit::FIT_LAWS.contains(&law.as_str()) {
                return Err(honker::Error::Usage(format!(
                    "--law: `{law}` is not one of {}",
                    damper_fit::FIT_LAWS.join(", ")
                )));
            }
            let rows = damper_cmd::read_bench(&bench)?;
            let held = hold_out.as_deref().map(damper_cmd::read_bench).transpose()?;
            let report = damper_fit::fit(&rows, &law, held.as_deref(), &out)?;
            damper_fit::print_report(&report);
            println!("wrote {} and fit.json beside it", out.display());
            Ok(())
        }
        DamperCommand::Plot { damper, bench, out } => {
            let (name, law) = damper_cmd::load_law(&damper)?;
            let rows = bench.as_deref().map(damper_cmd::read_bench).transpose()?;
            let files = damper_cmd::plot(&law, &name, rows.as_deref(), &out)?;
            let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
            println!("wrote {} (and SVG beside each)", names.join(", "));
            Ok(())
        }
    }
}

/// `honker bound`: the options checked, the bound solved and written.
fn bound(
    scenario: &std::path::Path,
    set: &[(String, toml::Value)],
    block_ms: f64,
    iterations: usize,
    start: Option<&std::path::Path>,
    out: &std::path::Path,
) -> Result<(), honker::Error> {
    let start = match start {
        Some(p) => Some((
            format!("--start {}", p.display()),
            std::sync::Arc::new(mrd::control::CommandSeries::load(p)?),
        )),
        None => None,
    };
    let opts = honker::app::bound::BoundOptions { block_s: block_ms * 1e-3, iterations, start };
    jobs::bound(&load_with_set(scenario, set)?, &opts, out)
}

/// `honker run`: one run, its summary printed and written.
fn run(
    scenario: &std::path::Path,
    set: &[(String, toml::Value)],
    controller: &str,
    commands: Option<&std::path::Path>,
    model: &str,
    out: &std::path::Path,
    ts: &jobs::TimeSeriesOptions,
) -> Result<(), honker::Error> {
    let mut s = load_with_set(scenario, set)?;
    if let Some(path) = commands {
        if controller != "replay" {
            return Err(honker::Error::Usage(format!(
                "--commands: only `--controller replay` plays a command file (not `{controller}`)"
            )));
        }
        let series = mrd::control::CommandSeries::load(path)?;
        s.commands = Some(std::sync::Arc::new(series));
    }
    let opts = jobs::RunOptions { out: Some(out), timeseries: ts.clone(), ..Default::default() };
    let summary = jobs::run(&s, controller, model, opts)?;
    jobs::print_table(std::slice::from_ref(&summary));
    let series = match (ts.off, &ts.path) {
        (true, _) => String::new(),
        (false, Some(p)) => format!(" and {}", p.display()),
        (false, None) => format!(" and {}/timeseries.csv", out.display()),
    };
    println!("wrote {}/summary.json{series}", out.display());
    Ok(())
}
