//! The plots, drawn with plotters and the bundled DejaVu Sans font (so they render the same on
//! any machine): a run's trajectories, snapshots and metrics, and a scene's fuzzy systems
//! ([`plot_controllers`]).

use std::path::Path;
use std::sync::Once;

use bevy::math::Vec2;
use bevy_fuzzy_swarm::report::RunOutput;
use bevy_fuzzy_swarm::scene::{Motion, ObstacleSpec, SwarmScene};
use plotters::prelude::*;

mod controllers;
mod space;

pub use controllers::plot_controllers;
pub use space::plot_trajectories_3d;

pub(crate) const FONT: &str = "sans-serif";
static REGISTER_FONT: Once = Once::new();

pub(crate) fn register_font() {
    REGISTER_FONT.call_once(|| {
        let bytes = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
        // The bundled font is valid; if registration failed, text would be missing, not wrong.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, bytes);
    });
}

/// What a plot function returns.
pub type PlotResult = Result<(), Box<dyn std::error::Error>>;

/// The whole drawing area of a plot's backend.
pub(crate) type Canvas<DB> = DrawingArea<DB, plotters::coord::Shift>;

/// A plot's file format: PNG (drawn with the bundled font) or SVG (text as text, in the
/// viewer's sans-serif).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum PlotFormat {
    /// `.png`.
    #[default]
    Png,
    /// `.svg`.
    Svg,
}

impl PlotFormat {
    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            PlotFormat::Png => "png",
            PlotFormat::Svg => "svg",
        }
    }

    /// The format a plot's path asks for: SVG where it ends in `.svg`, PNG otherwise.
    pub fn of(path: &Path) -> PlotFormat {
        match path.extension() {
            Some(e) if e.eq_ignore_ascii_case("svg") => PlotFormat::Svg,
            _ => PlotFormat::Png,
        }
    }
}

/// `on_canvas!(path, size, draw(args..))` calls `draw(canvas, args..)` on a `size` canvas that
/// writes to `path`, in the format its extension names ([`PlotFormat::of`]).
macro_rules! on_canvas {
    ($path:expr, $size:expr, $draw:ident($($arg:expr),* $(,)?)) => {{
        let (path, size): (&std::path::Path, (u32, u32)) = ($path, $size);
        $crate::plots::register_font();
        match $crate::plots::PlotFormat::of(path) {
            $crate::plots::PlotFormat::Svg => {
                $draw(plotters::prelude::SVGBackend::new(path, size).into_drawing_area(), $($arg),*)
            }
            $crate::plots::PlotFormat::Png => {
                $draw(plotters::prelude::BitMapBackend::new(path, size).into_drawing_area(), $($arg),*)
            }
        }
    }};
}
pub(crate) use on_canvas;

/// A legend names this many series at most; past it, the first `LEGEND_MAX - 1` and one
/// line saying how many more there are.
pub(crate) const LEGEND_MAX: usize = 12;

/// The series a legend names one by one, out of `n`, and the closing line for the rest.
pub(crate) fn legend_entries(n: usize, what: &str) -> (usize, Option<String>) {
    if n <= LEGEND_MAX {
        (n, None)
    } else {
        let named = LEGEND_MAX - 1;
        (named, Some(format!("and {} more {what}", n - named)))
    }
}

/// Tick labels an axis of `pixels` holds without their numbers running into each other
/// (one per 90 pixels, between 2 and 10).
pub(crate) fn label_count(pixels: u32) -> usize {
    (pixels / 90).clamp(2, 10) as usize
}

/// The drawing area of a `w × h` field whose longer side is `long` pixels, the shorter one
/// in proportion (at least `long / 4`, so a strip of a field stays legible), plus `extra`
/// pixels each way for captions and labels.
pub(crate) fn field_canvas(w: f32, h: f32, long: u32, extra: (u32, u32)) -> (u32, u32) {
    let (w, h) = (w.max(1e-3), h.max(1e-3));
    let short = |ratio: f32| ((long as f32 * ratio).round() as u32).max(long / 4);
    let (pw, ph) = if w >= h { (long, short(h / w)) } else { (short(w / h), long) };
    (pw + extra.0, ph + extra.1)
}

/// Draws the closing legend line for the series not named (a grey bar).
fn legend_rest<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf32, plotters::coord::types::RangedCoordf32>,
    >,
    rest: Option<String>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    if let Some(rest) = rest {
        let grey = RGBColor(150, 150, 150);
        chart
            .draw_series(std::iter::empty::<PathElement<(f32, f32)>>())?
            .label(rest)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], grey.filled()));
    }
    Ok(())
}

/// Closes a legend: the line for the series not named ([`legend_rest`]), then the box of
/// labels in `font` points.
fn finish_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf32, plotters::coord::types::RangedCoordf32>,
    >,
    rest: Option<String>,
    font: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    legend_rest(chart, rest)?;
    chart
        .configure_series_labels()
        .label_font((FONT, font))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
}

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
            &ObstacleSpec::Circle { center, radius, .. } => (0..48)
                .map(|k| {
                    let a = k as f32 * std::f32::consts::TAU / 48.0;
                    (center.0 + radius * a.cos(), center.1 + radius * a.sin())
                })
                .collect(),
            &ObstacleSpec::Rect { center, size, angle, .. } => {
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
            ObstacleSpec::Polygon(points, _) => points.clone(),
        };
        // A moving obstacle where it starts, lighter, and its patrol's loop.
        let style = match o.motion() {
            Motion::Fixed => grey,
            Motion::Patrol { .. } => RGBColor(200, 200, 200).filled(),
        };
        chart.draw_series(std::iter::once(Polygon::new(polygon, style)))?;
        if let Motion::Patrol { points, .. } = o.motion() {
            let start = o.reference();
            let ring = std::iter::once(start).chain(points.iter().copied()).chain([start]);
            let line = RGBColor(120, 120, 120).stroke_width(1);
            chart.draw_series(std::iter::once(PathElement::new(ring.collect::<Vec<_>>(), line)))?;
        }
    }
    Ok(())
}

/// `trajectories.png`: the field, each swarm's paths in its colour, ■ at starts, ● at the
/// final positions, ★ at the goals, obstacles in grey (a moving one lighter, where it starts,
/// with its patrol's loop) (the paper's Figures 7 and 8).
pub fn plot_trajectories(path: &Path, scene: &SwarmScene, run: &RunOutput) -> PlotResult {
    let (w, h) = scene.world.size;
    let size = field_canvas(w, h, 820, (100, 90));
    on_canvas!(path, size, trajectories(size, scene, run))
}

fn trajectories<DB: DrawingBackend>(
    root: Canvas<DB>,
    size: (u32, u32),
    scene: &SwarmScene,
    run: &RunOutput,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    let (w, h) = scene.world.size;
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{}: trajectories", scene.name), (FONT, 22))
        .margin(12)
        .margin_right(28)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0f32..w, 0f32..h)?;
    chart
        .configure_mesh()
        .label_style((FONT, 13))
        .x_labels(label_count(size.0 - 100))
        .y_labels(label_count(size.1 - 90))
        .disable_mesh()
        .draw()?;
    let (named, rest) = legend_entries(scene.swarms.len(), "swarms");
    draw_obstacles(&mut chart, scene)?;
    // Every robot's path, from the run's thinned copy.
    for (k, (swarm, robots)) in scene.swarms.iter().zip(&run.recording.paths).enumerate() {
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
        let goal =
            chart.draw_series(std::iter::once(Polygon::new(star(swarm.goal, 18.0), c.filled())))?;
        if k < named {
            goal.label(swarm.name.clone())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
        }
    }
    finish_legend(&mut chart, rest, 14)?;
    root.present()?;
    Ok(())
}

/// `snapshots.png`: the swarms at five times of the run, side by side.
pub fn plot_snapshots(path: &Path, scene: &SwarmScene, run: &RunOutput) -> PlotResult {
    let (w, h) = scene.world.size;
    let n = run.recording.snapshots.len().max(1);
    let (pw, ph) = field_canvas(w, h, 300, (46, 54));
    on_canvas!(path, (pw * n as u32, ph), snapshots((pw, ph), scene, run))
}

fn snapshots<DB: DrawingBackend>(
    root: Canvas<DB>,
    (pw, ph): (u32, u32),
    scene: &SwarmScene,
    run: &RunOutput,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    let (w, h) = scene.world.size;
    let n = run.recording.snapshots.len().max(1);
    root.fill(&WHITE)?;
    for (panel, (t, swarms)) in root.split_evenly((1, n)).iter().zip(&run.recording.snapshots) {
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("t = {t:.1} s"), (FONT, 16))
            .margin(8)
            .x_label_area_size(20)
            .y_label_area_size(30)
            .build_cartesian_2d(0f32..w, 0f32..h)?;
        chart
            .configure_mesh()
            .label_style((FONT, 10))
            .x_labels(label_count(pw - 46))
            .y_labels(label_count(ph - 54))
            .disable_mesh()
            .draw()?;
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
    let swarms: Vec<(String, [u8; 3])> =
        scene.swarms.iter().map(|s| (s.name.clone(), s.color)).collect();
    plot_metrics_series(path, &swarms, &run.recording.series)
}

/// [`plot_metrics`] of any run: its swarms' names and colours, and its recorded
/// `(t, clearance, distortion per swarm)` series (a 3-D run's too).
pub fn plot_metrics_series(
    path: &Path,
    swarms: &[(String, [u8; 3])],
    series: &Series,
) -> PlotResult {
    on_canvas!(path, (900, 700), metrics(swarms, series))
}

/// A run's recorded `(t, inter-swarm clearance, distortion per swarm)`.
pub type Series = [(f32, Option<f32>, Vec<f32>)];

fn metrics<DB: DrawingBackend>(
    root: Canvas<DB>,
    swarms: &[(String, [u8; 3])],
    series: &Series,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(350);
    let t_end = series.last().map_or(1.0, |s| s.0).max(1e-3);
    let clearance: Vec<(f32, f32)> = series.iter().filter_map(|s| s.1.map(|c| (s.0, c))).collect();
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

    let d_max = series.iter().flat_map(|s| s.2.iter().copied()).fold(0.05f32, f32::max).min(1e6);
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
    let (named, rest) = legend_entries(swarms.len(), "swarms");
    for (s, (name, rgb)) in swarms.iter().enumerate() {
        let c = color(*rgb);
        let line = chart.draw_series(LineSeries::new(
            series.iter().filter_map(|x| x.2.get(s).map(|&d| (x.0, d))),
            c.stroke_width(2),
        ))?;
        if s < named {
            line.label(name.clone())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], c.stroke_width(2)));
        }
    }
    finish_legend(&mut chart, rest, 13)?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legends_name_a_dozen_and_count_the_rest() {
        assert_eq!(legend_entries(1, "swarms"), (1, None));
        assert_eq!(legend_entries(12, "swarms"), (12, None));
        assert_eq!(legend_entries(250, "swarms"), (11, Some("and 239 more swarms".into())));
    }

    #[test]
    fn canvases_keep_the_fields_shape_and_tick_labels_fit_their_axis() {
        register_font();
        for (w, h) in [(1200.0, 1200.0), (5000.0, 3000.0), (800.0, 4000.0), (20000.0, 500.0)] {
            // The trajectories' canvas and a snapshot panel, with their label fonts.
            for (long, extra, font) in [(820, (100, 90), 13), (300, (46, 54), 10)] {
                let (pw, ph) = field_canvas(w, h, long, extra);
                let (aw, ah) = (pw - extra.0, ph - extra.1);
                assert_eq!(aw.max(ah), long);
                let ratio = (aw as f32 / ah as f32) / (w / h);
                if (w / h).max(h / w) <= 4.0 {
                    assert!((ratio - 1.0).abs() < 0.01, "{w}×{h}: {aw}×{ah}");
                }
                for (axis, range) in [(aw, w), (ah, h)] {
                    let n = label_count(axis);
                    let widest = (FONT, font).into_font().box_size(&format!("{range}")).unwrap().0;
                    let room = axis as f32 / n as f32;
                    assert!(
                        room >= 1.5 * widest as f32,
                        "{w}×{h}: {n} labels of {widest} px on {axis} px"
                    );
                }
            }
        }
    }
}
