//! `fuzzy-swarm merge`: a sweep's cell reports merged into its summary and plots.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use fuzzy_swarm_cli::plots::PlotFormat;
use fuzzy_swarm_cli::sweep::merge;

/// `merge`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// A sweep's output folder.
    dir: PathBuf,
    /// The plots' file format.
    #[arg(long, value_enum, default_value_t = PlotFormat::Png)]
    plot_format: PlotFormat,
    /// Print nothing but errors (the global `-q`/`--quiet`, set before the command runs).
    #[arg(skip)]
    pub(crate) quiet: bool,
}

/// Merges the sweep in `dir`.
pub fn run(Args { dir, plot_format, quiet }: Args) -> ExitCode {
    merge_sweep(&dir, plot_format, quiet)
}

/// Writes the summary of the sweep in `dir` and prints each group's pass rate; exit 1 when
/// cells have no report yet (they are listed).
pub(super) fn merge_sweep(dir: &Path, format: PlotFormat, quiet: bool) -> ExitCode {
    let merged = match merge(dir, format) {
        Ok(merged) => merged,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let s = &merged.summary;
    if !quiet {
        for g in &s.groups {
            let values: Vec<String> =
                s.vary.iter().zip(&g.values).map(|(f, v)| format!(" {f}={v}")).collect();
            println!(
                "{} / {}{}: passed {}/{} ({:.0} %, 95 % CI {:.0}-{:.0} %)",
                g.scene,
                g.controller,
                values.concat(),
                g.passed,
                g.runs,
                100.0 * g.pass_rate,
                100.0 * g.pass_rate_95[0],
                100.0 * g.pass_rate_95[1]
            );
        }
        println!("-> {}: {}", dir.display(), merged.files.join(", "));
    }
    for g in s.groups.iter().filter(|g| g.distinct < g.runs && !quiet) {
        let values: Vec<String> =
            s.vary.iter().zip(&g.values).map(|(f, v)| format!(" {f}={v}")).collect();
        let effect = match g.distinct {
            1 => "the seed has no effect on this scene".to_string(),
            d => format!("only {d} distinct outcomes"),
        };
        eprintln!(
            "warning: {} / {}{}: {} seeds, {effect}; over distinct outcomes it passed {}/{} \
             (95 % CI {:.0}-{:.0} %)",
            g.scene,
            g.controller,
            values.concat(),
            g.runs,
            g.distinct_passed,
            g.distinct,
            100.0 * g.distinct_pass_rate_95[0],
            100.0 * g.distinct_pass_rate_95[1]
        );
    }
    for e in &s.unreadable {
        eprintln!("error: {e}");
    }
    if s.missing.is_empty() {
        ExitCode::SUCCESS
    } else {
        eprintln!(
            "{} of {} cells have no report yet: {}",
            s.missing.len(),
            s.cells,
            s.missing.join(", ")
        );
        ExitCode::from(1)
    }
}
