//! A 3-D run's trajectories: the top view (x, y) and the side view (x, z), side by side, each
//! drawn as the plane's `trajectories.png` is.

use std::path::Path;

use bevy::math::{Vec2, Vec3};
use bevy_fuzzy_swarm3d::report::RunOutput;
use bevy_fuzzy_swarm3d::scene::{Motion, ObstacleSpec, SwarmScene};
use plotters::prelude::*;

use super::{
    Canvas, FONT, PlotResult, color, field_canvas, finish_legend, label_count, legend_entries,
    on_canvas, star,
};

/// A projection of space onto a plot: the two axes it keeps, and their names.
#[derive(Clone, Copy)]
struct View {
    axes: [usize; 2],
    name: &'static str,
}

const TOP: View = View { axes: [0, 1], name: "top view (x, y)" };
const SIDE: View = View { axes: [0, 2], name: "side view (x, z)" };

impl View {
    fn of(self, p: Vec3) -> Vec2 {
        Vec2::new(p[self.axes[0]], p[self.axes[1]])
    }
}

/// The pixels of a view's field and the extra room for its caption and labels.
const LONG: u32 = 560;
const EXTRA: (u32, u32) = (90, 90);

/// `trajectories.png` of a 3-D run: the top and the side view, each with the swarms' paths
/// in their colours, ■ at starts, ● at the final positions, ★ at the goals, and the
/// obstacles' outlines in grey (a moving one lighter, with its patrol's loop).
pub fn plot_trajectories_3d(path: &Path, scene: &SwarmScene, run: &RunOutput) -> PlotResult {
    let size = Vec3::from(scene.world.size);
    let panels = [TOP, SIDE].map(|v| {
        let extent = v.of(size);
        field_canvas(extent.x, extent.y, LONG, EXTRA)
    });
    let canvas = (panels[0].0 + panels[1].0, panels[0].1.max(panels[1].1) + 40);
    on_canvas!(path, canvas, trajectories(panels, scene, run))
}

fn trajectories<DB: DrawingBackend>(
    root: Canvas<DB>,
    panels: [(u32, u32); 2],
    scene: &SwarmScene,
    run: &RunOutput,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(&format!("{}: trajectories", scene.name), (FONT, 22))?;
    let (left, right) = root.split_horizontally(panels[0].0);
    for (area, (view, panel)) in [left, right].into_iter().zip([TOP, SIDE].into_iter().zip(panels))
    {
        view_of(&area, view, panel, scene, run, view.axes == TOP.axes)?;
    }
    root.present()?;
    Ok(())
}

fn view_of<DB: DrawingBackend>(
    area: &Canvas<DB>,
    view: View,
    panel: (u32, u32),
    scene: &SwarmScene,
    run: &RunOutput,
    legend: bool,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    let extent = view.of(Vec3::from(scene.world.size));
    let mut chart = ChartBuilder::on(area)
        .caption(view.name, (FONT, 16))
        .margin(12)
        .margin_right(20)
        .x_label_area_size(36)
        .y_label_area_size(54)
        .build_cartesian_2d(0f32..extent.x, 0f32..extent.y)?;
    chart
        .configure_mesh()
        .label_style((FONT, 12))
        .x_labels(label_count(panel.0 - EXTRA.0))
        .y_labels(label_count(panel.1 - EXTRA.1))
        .disable_mesh()
        .draw()?;
    for obstacle in &scene.obstacles {
        let style = match obstacle.motion() {
            Motion::Fixed => RGBColor(150, 150, 150).filled(),
            Motion::Patrol { .. } => RGBColor(200, 200, 200).filled(),
        };
        for outline in outlines(obstacle, view) {
            chart.draw_series(std::iter::once(Polygon::new(outline, style)))?;
        }
        if let Motion::Patrol { points, .. } = obstacle.motion() {
            let start = obstacle.reference();
            let ring = std::iter::once(start).chain(points.iter().copied()).chain([start]);
            let ring: Vec<(f32, f32)> = ring.map(|p| view.of(p.into()).into()).collect();
            let line = RGBColor(120, 120, 120).stroke_width(1);
            chart.draw_series(std::iter::once(PathElement::new(ring, line)))?;
        }
    }
    let (named, rest) = legend_entries(scene.swarms.len(), "swarms");
    for (k, (swarm, robots)) in scene.swarms.iter().zip(&run.recording.paths).enumerate() {
        let c = color(swarm.color);
        for points in robots {
            let points: Vec<(f32, f32)> = points.iter().map(|&p| view.of(p).into()).collect();
            chart.draw_series(LineSeries::new(
                points.iter().copied(),
                c.mix(0.45).stroke_width(1),
            ))?;
            if let (Some(&first), Some(&last)) = (points.first(), points.last()) {
                let r = swarm.robot.radius * 0.6;
                let square = [(first.0 - r, first.1 - r), (first.0 + r, first.1 + r)];
                chart.draw_series(std::iter::once(Rectangle::new(square, c.filled())))?;
                chart.draw_series(std::iter::once(Circle::new(last, 4, c.filled())))?;
            }
        }
        let goal = star(view.of(swarm.goal), 18.0);
        let goal = chart.draw_series(std::iter::once(Polygon::new(goal, c.filled())))?;
        if legend && k < named {
            goal.label(swarm.name.clone())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
        }
    }
    if legend {
        finish_legend(&mut chart, rest, 13)?;
    }
    Ok(())
}

/// An obstacle's outline in a view, as polygons (a box's six faces, whose union is its
/// silhouette).
fn outlines(obstacle: &ObstacleSpec, view: View) -> Vec<Vec<(f32, f32)>> {
    let ring = |center: Vec2, r: f32| -> Vec<(f32, f32)> {
        (0..48)
            .map(|k| {
                let a = k as f32 * std::f32::consts::TAU / 48.0;
                (center + Vec2::from_angle(a) * r).into()
            })
            .collect()
    };
    match *obstacle {
        ObstacleSpec::Sphere { center, radius, .. } => vec![ring(view.of(center.into()), radius)],
        ObstacleSpec::Cylinder { center, radius, height, .. } => {
            let c = Vec3::from(center);
            match view.axes {
                [0, 1] => vec![ring(view.of(c), radius)],
                _ => {
                    let (lo, hi) = (
                        view.of(c) - Vec2::new(radius, height / 2.0),
                        view.of(c) + Vec2::new(radius, height / 2.0),
                    );
                    vec![vec![(lo.x, lo.y), (hi.x, lo.y), (hi.x, hi.y), (lo.x, hi.y)]]
                }
            }
        }
        ObstacleSpec::Box { center, size, rotation, .. } => {
            let turn = ObstacleSpec::turn(rotation);
            let half = Vec3::from(size) / 2.0;
            let corner = |s: [f32; 3]| view.of(Vec3::from(center) + turn * (Vec3::from(s) * half));
            // Each face: the corners with one axis fixed at ±1, in order round the face.
            let mut faces = Vec::new();
            for axis in 0..3 {
                for side in [-1.0, 1.0] {
                    let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
                    let face =
                        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(u, v)| {
                            let mut s = [0.0; 3];
                            (s[axis], s[a], s[b]) = (side, u, v);
                            corner(s).into()
                        });
                    faces.push(face.to_vec());
                }
            }
            faces
        }
    }
}
