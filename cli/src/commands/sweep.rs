//! `fuzzy-swarm sweep`: a sweep's cells, or one shard of them, run in parallel.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;

use fuzzy_swarm_cli::plots::PlotFormat;
use fuzzy_swarm_cli::sweep::{Shard, Sweep};
use indicatif::{ProgressBar, ProgressStyle};

use super::merge::merge_sweep;
use super::{STOP, profile_named};

/// `sweep`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Sweep file (RON).
    sweep: PathBuf,
    /// Output folder: plan.json, cells/ID.json, and (merged) summary.csv, summary.json.
    #[arg(long, default_value = "sweep")]
    out: PathBuf,
    /// Run shard I of N (cell k belongs to shard k mod N).
    #[arg(long, value_parser = Shard::parse)]
    shard: Option<Shard>,
    /// The number of shards, for a Kubernetes Indexed Job (JOB_COMPLETION_INDEX).
    #[arg(long)]
    shard_count: Option<usize>,
    /// Cells run at once, each single-threaded (default: one per core).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run every cell under a profile's defaults: `paper` (the paper's law) or `crate`
    /// (recorded in plan.json as a varied `profile` of one value).
    #[arg(long, value_parser = ["paper", "crate"])]
    profile: Option<String>,
    /// The merged summary's plots' file format (when every cell runs here).
    #[arg(long, value_enum, default_value_t = PlotFormat::Png)]
    plot_format: PlotFormat,
    /// Print nothing but errors (the global `-q`/`--quiet`, set before the command runs).
    #[arg(skip)]
    pub(crate) quiet: bool,
}

/// Runs the shard the arguments or the environment choose (every cell when none does, then
/// merges the summary).
pub fn run(
    Args { sweep: path, out, shard, shard_count, jobs, profile, plot_format, quiet }: Args,
) -> ExitCode {
    let (path, out) = (path.as_path(), out.as_path());
    let loaded = Sweep::load(path).and_then(|s| match profile.as_deref().map(profile_named) {
        Some(profile) => s.with_profile(profile),
        None => Ok(s),
    });
    let sweep = match loaded {
        Ok(sweep) => sweep,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let from_env = match Shard::from_env(shard_count, |name| std::env::var(name).ok()) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if shard.is_none() && from_env.is_none() && shard_count.is_some() {
        eprintln!(
            "error: --shard-count is for a Kubernetes Indexed Job, but JOB_COMPLETION_INDEX is not set"
        );
        return ExitCode::from(2);
    }
    let chosen = shard.or(from_env);
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} cells ({eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_message(sweep.name.clone());
        bar
    });
    let done = |k: usize, n: usize| {
        if let Some(bar) = &bar {
            bar.set_length(n as u64);
            bar.set_position(k as u64);
        }
    };
    let ran = sweep.run_shard(out, chosen.unwrap_or(Shard::ALL), jobs.max(1), Some(&STOP), &done);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let ran = match ran {
        Ok(ran) => ran,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let which = chosen.map_or("all cells".into(), |s| format!("shard {}/{}", s.index, s.count));
    if !quiet {
        println!(
            "{}: {which}: {} cells, {} run, {} finished before -> {}",
            sweep.name,
            ran.owned,
            ran.ran,
            ran.skipped,
            out.display()
        );
    }
    for (id, why) in &ran.failed {
        eprintln!("error: cell {id}: {why}");
    }
    if ran.interrupted || STOP.load(Ordering::SeqCst) {
        eprintln!(
            "interrupted: the finished cells' reports stay in {}",
            out.join("cells").display()
        );
        return ExitCode::from(130);
    }
    if !ran.failed.is_empty() {
        return ExitCode::from(1);
    }
    if chosen.is_none() {
        return merge_sweep(out, plot_format, quiet);
    }
    ExitCode::SUCCESS
}
