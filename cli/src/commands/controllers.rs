//! `fuzzy-swarm controllers`: a scene's fuzzy systems as a table, a picture and, on request,
//! `.fis` / `.fll` files.

use std::path::PathBuf;
use std::process::ExitCode;

use bevy_fuzzy_swarm::report::{controllers_csv, export_controllers, scene_controllers};
use bevy_fuzzy_swarm::scene::DEFAULT_MAX_ROBOTS;
use fuzzy_swarm_cli::plots::{PlotFormat, plot_controllers};
use fuzzy_swarm_cli::scene::AnyScene;
use fuzzy_swarm_cli::write_files;

use super::stem_of;

/// `controllers`' arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scene file (RON).
    scene: PathBuf,
    /// Output folder; writes DIR/STEM/controllers.png (or .svg) and controllers.csv.
    #[arg(long, default_value = "runs")]
    out: PathBuf,
    /// Overwrite files in the output folder that fuzzy-swarm did not write.
    #[arg(long)]
    force: bool,
    /// Also write every system as OWNER-SYSTEM.fis and .fll (MATLAB, fuzzylite).
    #[arg(long)]
    export: bool,
    /// The picture's file format.
    #[arg(long, value_enum, default_value_t = PlotFormat::Png)]
    plot_format: PlotFormat,
}

/// Writes `controllers.csv`, `controllers.png` (and the exports) and prints each system.
pub fn run(Args { scene: path, out, force, export, plot_format }: Args) -> ExitCode {
    // Either dimension's scene: a 3-D one's systems in the plane's types.
    let curves = match AnyScene::load(&path, None, DEFAULT_MAX_ROBOTS, &[]) {
        Ok(AnyScene::Plane(scene)) => Ok(scene_controllers(&scene)),
        Ok(AnyScene::Space(scene)) => {
            let curves = bevy_fuzzy_swarm3d::report::scene_controllers(&scene);
            fuzzy_swarm_cli::space::plane_curves(&curves)
                .map_err(|e| format!("error: {}: {e}", path.display()))
        }
        Err(e) => Err(e.to_string()),
    };
    let curves = match curves {
        Ok(curves) => curves,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let stem = stem_of(&path);
    let written = write_files(&out, &stem, force, |dir| {
        std::fs::write(dir.join("controllers.csv"), controllers_csv(&curves))?;
        if export {
            for (name, text) in export_controllers(&curves) {
                std::fs::write(dir.join(name), text)?;
            }
        }
        let picture = format!("controllers.{}", plot_format.extension());
        plot_controllers(&dir.join(picture), &curves)
            .map_err(|e| std::io::Error::other(e.to_string()))
    });
    match written {
        Ok(dir) => {
            for c in &curves {
                match c.peaks.source() {
                    Some(system) => println!(
                        "{}: {} from `{}` ({:?}, {} sets over [{}, {}], {:?}), a table of {} points",
                        c.owner,
                        c.system,
                        system.name,
                        system.kind,
                        system.input.terms.len(),
                        system.input.range.0,
                        system.input.range.1,
                        system.defuzzifier,
                        c.peaks.input().len()
                    ),
                    None => {
                        let (lo, hi) = c.peaks.domain();
                        println!(
                            "{}: {} {} sets over [{lo}, {hi}]",
                            c.owner,
                            c.system,
                            c.peaks.input().len()
                        );
                    }
                }
            }
            println!("-> {}", dir.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: cannot write the controllers of {}: {e}", path.display());
            ExitCode::from(2)
        }
    }
}
