//! `controllers.png`: a scene's fuzzy systems as a picture.

use std::path::Path;

use bevy_fuzzy_swarm::report::{ControllerCurve, sample_inputs};
use plotters::prelude::*;

use super::{Canvas, FONT, PlotResult, on_canvas};

/// `controllers.png`: for each system, its input sets (as in the paper's Figures 1, 3 and 5)
/// above its transfer curve `f(u)`.
pub fn plot_controllers(path: &Path, curves: &[ControllerCurve]) -> PlotResult {
    let columns = curves.len().max(1);
    on_canvas!(path, (380 * columns as u32, 600), controllers(curves))
}

fn controllers<DB: DrawingBackend>(root: Canvas<DB>, curves: &[ControllerCurve]) -> PlotResult
where
    DB::ErrorType: 'static,
{
    let columns = curves.len().max(1);
    root.fill(&WHITE)?;
    for (area, c) in root.split_evenly((1, columns)).iter().zip(curves) {
        let (top, bottom) = area.split_vertically(280);
        let u = sample_inputs(&c.peaks);
        let (a, b) = (u[0], u[u.len() - 1]);
        let title = format!("{} · {}", c.owner, c.system);
        let mut sets = ChartBuilder::on(&top)
            .caption(format!("{title}: input sets"), (FONT, 15))
            .margin(8)
            .x_label_area_size(24)
            .y_label_area_size(36)
            .build_cartesian_2d(a..b, 0f32..1.05)?;
        sets.configure_mesh().label_style((FONT, 11)).y_desc("μ").draw()?;
        match c.peaks.source() {
            Some(system) => {
                for (k, term) in system.input.terms.iter().enumerate() {
                    let colour = Palette99::pick(k).to_rgba();
                    sets.draw_series(LineSeries::new(
                        u.iter().map(|&x| (x, term.shape.membership(f64::from(x)) as f32)),
                        colour.stroke_width(2),
                    ))?;
                }
            }
            None => {
                for (k, set) in c.peaks.sets().enumerate() {
                    let colour = Palette99::pick(k).to_rgba();
                    sets.draw_series(LineSeries::new(
                        u.iter().map(|&x| (x, set.degree(x))),
                        colour.stroke_width(2),
                    ))?;
                }
            }
        }
        let (lo, hi) = u
            .iter()
            .map(|&x| c.peaks.eval(x))
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), y| (lo.min(y), hi.max(y)));
        let pad = ((hi - lo) * 0.08).max(1e-3);
        let mut curve = ChartBuilder::on(&bottom)
            .caption(format!("{title}: f(u)"), (FONT, 15))
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(44)
            .build_cartesian_2d(a..b, (lo - pad)..(hi + pad))?;
        curve.configure_mesh().label_style((FONT, 11)).x_desc("u").draw()?;
        curve.draw_series(LineSeries::new(
            u.iter().map(|&x| (x, c.peaks.eval(x))),
            BLACK.stroke_width(2),
        ))?;
        if c.peaks.source().is_none() {
            curve.draw_series(
                c.peaks
                    .input()
                    .iter()
                    .zip(c.peaks.output())
                    .map(|(&x, &y)| Circle::new((x, y), 3, RED.filled())),
            )?;
        }
    }
    root.present()?;
    Ok(())
}
