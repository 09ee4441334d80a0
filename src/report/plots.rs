//! The run's plots, drawn with plotters and the bundled DejaVu Sans font (so they render the
//! same on any machine).

use std::path::Path;
use std::sync::Once;

use bevy::math::Vec2;
use plotters::prelude::*;

use super::RunOutput;
use crate::scene::{ObstacleSpec, SwarmScene};

pub(crate) const FONT: &str = "sans-serif";
static REGISTER_FONT: Once = Once::new();

pub(crate) fn register_font() {
    REGISTER_FONT.call_once(|| {
        let bytes = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
        // The bundled font is valid; if registration failed, text would be missing, not wrong.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, bytes);
    });
}

/// What a plot function returns.
pub type PlotResult = Result<(), Box<dyn std::error::Error>>;

fn color(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

fn star(center: Vec2, r: f32) -> Vec<(f32, f32)> {
    (0..10)
        .map(|k| {
            let a = std::f32::consts::FRAC_PI_2 + k as f32 * std::f32::consts::PI / 5.0;
            let rr = if k % 2 == 0 { r } else { r * 0.45 };
            (center.x + rr * a.cos(), center.y + rr * a.sin())
        })
        .collect()
}

fn draw_obstacles<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf32, plotters::coord::types::RangedCoordf32>,
    >,
    scene: &SwarmScene,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let grey = RGBColor(150, 150, 150).filled();
    for o in &scene.obstacles {
        let polygon: Vec<(f32, f32)> = match o {
            &ObstacleSpec::Circle { center, radius } => (0..48)
                .map(|k| {
                    let a = k as f32 * std::f32::consts::TAU / 48.0;
                    (center.0 + radius * a.cos(), center.1 + radius * a.sin())
                })
                .collect(),
            &ObstacleSpec::Rect { center, size, angle } => {
                let rot = Vec2::from_angle(angle.to_radians());
                [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                    .iter()
                    .map(|&(sx, sy)| {
                        let p = Vec2::from(center)
                            + rot.rotate(Vec2::new(sx * size.0, sy * size.1) / 2.0);
                        (p.x, p.y)
                    })
                    .collect()
            }
            ObstacleSpec::Polygon(points) => points.clone(),
        };
        chart.draw_series(std::iter::once(Polygon::new(polygon, grey)))?;
    }
    Ok(())
}

/// `trajectories.png`: the field, each swarm's paths in its colour, ■ at starts, ● at the
/// final positions, ★ at the goals, obstacles in grey (the paper's Figures 7 and 8).
pub fn plot_trajectories(path: &Path, scene: &SwarmScene, run: &RunOutput) -> PlotResult {
    register_font();
    let (w, h) = scene.world.size;
    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{}: trajectories", scene.name), (FONT, 22))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(0f32..w, 0f32..h)?;
    chart.configure_mesh().label_style((FONT, 13)).disable_mesh().draw()?;
    draw_obstacles(&mut chart, scene)?;
    // Every robot's path, from the run's thinned copy.
    for (swarm, robots) in scene.swarms.iter().zip(&run.recording.paths) {
        let c = color(swarm.color);
        for points in robots {
            chart.draw_series(LineSeries::new(
                points.iter().map(|p| (p.x, p.y)),
                c.mix(0.45).stroke_width(1),
            ))?;
            if let (Some(first), Some(last)) =
                (points.first().map(|p| (p.x, p.y)), points.last().map(|p| (p.x, p.y)))
            {
                let r = swarm.robot.radius * 0.6;
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(first.0 - r, first.1 - r), (first.0 + r, first.1 + r)],
                    c.filled(),
                )))?;
                chart.draw_series(std::iter::once(Circle::new(last, 4, c.filled())))?;
            }
        }
        chart
            .draw_series(std::iter::once(Polygon::new(star(swarm.goal, 18.0), c.filled())))?
            .label(swarm.name.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// `snapshots.png`: the swarms at five times of the run, side by side.
pub fn plot_snapshots(path: &Path, scene: &SwarmScene, run: &RunOutput) -> PlotResult {
    register_font();
    let (w, h) = scene.world.size;
    let n = run.recording.snapshots.len().max(1);
    let root = BitMapBackend::new(path, (340 * n as u32, 380)).into_drawing_area();
    root.fill(&WHITE)?;
    for (panel, (t, swarms)) in root.split_evenly((1, n)).iter().zip(&run.recording.snapshots) {
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("t = {t:.1} s"), (FONT, 16))
            .margin(8)
            .x_label_area_size(20)
            .y_label_area_size(30)
            .build_cartesian_2d(0f32..w, 0f32..h)?;
        chart.configure_mesh().label_style((FONT, 10)).disable_mesh().draw()?;
        draw_obstacles(&mut chart, scene)?;
        for (swarm, positions) in scene.swarms.iter().zip(swarms) {
            let c = color(swarm.color);
            chart.draw_series(positions.iter().map(|p| Circle::new((p.x, p.y), 2, c.filled())))?;
            chart.draw_series(std::iter::once(Polygon::new(star(swarm.goal, 28.0), c.filled())))?;
        }
    }
    root.present()?;
    Ok(())
}

/// `metrics.png`: the minimum inter-swarm clearance and each swarm's formation distortion
/// over time.
pub fn plot_metrics(path: &Path, scene: &SwarmScene, run: &RunOutput) -> PlotResult {
    register_font();
    let root = BitMapBackend::new(path, (900, 700)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(350);
    let t_end = run.recording.series.last().map_or(1.0, |s| s.0).max(1e-3);
    let clearance: Vec<(f32, f32)> =
        run.recording.series.iter().filter_map(|s| s.1.map(|c| (s.0, c))).collect();
    let c_max = clearance.iter().map(|c| c.1).fold(1.0f32, f32::max).min(1e6);
    let c_min = clearance.iter().map(|c| c.1).fold(0.0f32, f32::min).max(-1e6);
    let mut chart = ChartBuilder::on(&top)
        .caption("minimum inter-swarm clearance (capped at the clearance horizon)", (FONT, 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0f32..t_end, c_min..c_max * 1.05)?;
    chart.configure_mesh().label_style((FONT, 12)).x_desc("time (s)").y_desc("gap").draw()?;
    chart.draw_series(LineSeries::new(clearance, BLACK.stroke_width(2)))?;
    chart.draw_series(LineSeries::new([(0.0, 0.0), (t_end, 0.0)], RED.stroke_width(1)))?;

    let d_max = run
        .recording
        .series
        .iter()
        .flat_map(|s| s.2.iter().copied())
        .fold(0.05f32, f32::max)
        .min(1e6);
    let mut chart = ChartBuilder::on(&bottom)
        .caption(
            "formation distortion (RMS, relative to the shape at the settling time)",
            (FONT, 18),
        )
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0f32..t_end, 0f32..d_max * 1.05)?;
    chart.configure_mesh().label_style((FONT, 12)).x_desc("time (s)").draw()?;
    for (s, swarm) in scene.swarms.iter().enumerate() {
        let c = color(swarm.color);
        chart
            .draw_series(LineSeries::new(
                run.recording.series.iter().filter_map(|x| x.2.get(s).map(|&d| (x.0, d))),
                c.stroke_width(2),
            ))?
            .label(swarm.name.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
