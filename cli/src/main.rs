//! `fuzzy-swarm`: run scene files headless (report, trajectories, plots), check them, compare
//! controllers, sweep, and watch a scene in a window. One module per command (`commands/`).

use std::process::ExitCode;
use std::sync::atomic::Ordering;

use clap::{Parser, Subcommand};
use fuzzy_swarm_cli::remove_partial_output;

mod commands;

/// Multi-swarm fuzzy collision avoidance on Rapier rigid bodies.
#[derive(Parser)]
#[command(
    name = "fuzzy-swarm",
    version,
    about,
    after_help = "Exit codes: 0 done; 1 `run --strict` and a verdict did not pass; 2 bad input or \
                  usage; 130 interrupted (Ctrl-C), nothing written.\n\n\
                  Example: fuzzy-swarm run scenes/three_swarms.ron --out runs"
)]
struct Cli {
    /// Show more of the plugin's log (-v info, -vv debug, -vvv trace; RUST_LOG overrides).
    /// Warnings are shown by default.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    /// Print nothing but errors: the commands' own output and the log (RUST_LOG overrides
    /// the log's level).
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

/// Installs a log subscriber writing to stderr: warnings and errors by default, more with
/// `-v`, errors only with `-q`, or what `RUST_LOG` says. (The viewer's own `LogPlugin`
/// installs one of its own.)
fn install_log(verbose: u8, quiet: bool) {
    use bevy::log::tracing_subscriber::{EnvFilter, fmt};
    let level = match quiet {
        true => "error",
        false => ["warn", "info", "debug", "trace"][usize::from(verbose.min(3))],
    };
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(level));
    let _ = fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .without_time()
        .with_target(false)
        .try_init();
}

#[derive(Subcommand)]
enum Command {
    /// Run scenes headless and write report.json, trajectories.csv and plots.
    #[command(
        after_help = "Exit codes: 0 done; 1 --strict and a verdict did not pass; 2 bad input; \
                      130 interrupted.\n\n\
                      Example: fuzzy-swarm run scenes/three_swarms.ron --seed 3 --strict --out runs"
    )]
    Run(commands::run::Args),
    /// Plot and tabulate the scene's fuzzy systems (controllers.png, controllers.csv).
    #[command(
        after_help = "Exit codes: 0 written; 2 bad input or the output cannot be written.\n\n\
                      Example: fuzzy-swarm controllers scenes/three_swarms.ron --out runs --export"
    )]
    Controllers(commands::controllers::Args),
    /// Run every controller on every scene; write compare.md and compare.json.
    #[command(
        after_help = "Exit codes: 0 written; 1 --strict and a run did not pass; 2 bad input or the \
                      output cannot be written.\n\n\
                      Example: fuzzy-swarm compare scenes/*.ron --controllers fuzzy,orca --out runs"
    )]
    Compare(commands::compare::Args),
    /// Watch a scene in a window (needs the `viewer` feature).
    #[command(
        after_help = "Exit codes: 0 closed or screenshot written; 2 bad input, or built without \
                      the `viewer` feature.\n\n\
                      Example: fuzzy-swarm view scenes/three_swarms.ron --speed 4"
    )]
    View(commands::view::Args),
    /// Run a sweep: its scenes × controllers × varied fields × seeds, or one shard of them.
    #[command(
        after_help = "The shard: --shard I/N, else a Slurm job array's SLURM_ARRAY_TASK_ID of \
                      SLURM_ARRAY_TASK_COUNT, else a Kubernetes Indexed Job's JOB_COMPLETION_INDEX \
                      of --shard-count N; with none of these every cell runs and the summary is \
                      merged at the end. Cells already finished in DIR are skipped.\n\n\
                      Exit codes: 0 every cell of the shard has its report; 1 a cell could not \
                      run; 2 bad input or DIR holds another sweep; 130 interrupted (finished \
                      cells stay).\n\n\
                      Example: fuzzy-swarm sweep sweeps/seeds.ron --out sweep --shard 0/4 --jobs 2"
    )]
    Sweep(commands::sweep::Args),
    /// Merge a sweep's cell reports: DIR/summary.csv, DIR/summary.json and plots.
    #[command(
        after_help = "Exit codes: 0 written, every cell there; 1 written, but cells are missing \
                      (listed); 2 DIR is not a sweep's folder or cannot be written.\n\n\
                      Example: fuzzy-swarm merge sweep"
    )]
    Merge(commands::merge::Args),
    /// Validate scenes only (and warn about robots fast enough to cross between steps).
    #[command(
        after_help = "Exit codes: 0 every scene is valid; 2 a scene is not (every problem is \
                      listed with its file, line and field).\n\n\
                      Example: fuzzy-swarm check scenes/*.ron"
    )]
    Check(commands::check::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if !matches!(cli.command, Command::View(_)) {
        install_log(cli.verbose, cli.quiet);
    }
    // Ctrl-C: stop the run; a write in progress is removed so nothing is half-written.
    let _ = ctrlc::set_handler(|| {
        if commands::STOP.swap(true, Ordering::SeqCst) {
            remove_partial_output();
            std::process::exit(130);
        }
        remove_partial_output();
    });
    let quiet = cli.quiet;
    match cli.command {
        Command::Run(mut args) => {
            args.quiet = quiet;
            commands::run::run(args)
        }
        Command::Controllers(args) => commands::controllers::run(args),
        Command::Compare(mut args) => {
            args.quiet = quiet;
            commands::compare::run(args)
        }
        Command::View(args) => commands::view::run(args),
        Command::Sweep(mut args) => {
            args.quiet = quiet;
            commands::sweep::run(args)
        }
        Command::Merge(mut args) => {
            args.quiet = quiet;
            commands::merge::run(args)
        }
        Command::Check(args) => commands::check::run(args),
    }
}
