//! The sweep's plots: pass rate (with its 95 % interval) and clearance against each numeric
//! varied field, a line per scene × controller × the other fields' values.

use std::path::Path;

use plotters::prelude::*;

use super::merge::Summary;
use crate::plots::{Canvas, FONT, PlotFormat, PlotResult, on_canvas};
use bevy_fuzzy_swarm::plugin::SwarmColor;

/// Series a legend names one by one; past this many it says how many lines there are.
const LEGEND_MAX: usize = 12;

/// One line: its label and points `(x, y, low, high)`.
type Series = (String, Vec<(f64, f64, f64, f64)>);

/// Draws `pass_rate_FIELD.png` and `clearance_FIELD.png` (or `.svg`) for each varied field
/// whose values are all numbers; returns the files written.
pub fn plot_summary(
    dir: &Path,
    summary: &Summary,
    format: PlotFormat,
) -> Result<Vec<String>, Box<dyn std::error::Error>> {
    let ext = format.extension();
    let mut files = Vec::new();
    for (j, field) in summary.vary.iter().enumerate() {
        let numeric = summary.groups.iter().all(|g| g.values[j].parse::<f64>().is_ok());
        if !numeric || summary.groups.is_empty() {
            continue;
        }
        let mut pass: Vec<Series> = Vec::new();
        let mut clearance: Vec<Series> = Vec::new();
        for g in &summary.groups {
            let x: f64 = g.values[j].parse()?;
            let others: Vec<String> = summary
                .vary
                .iter()
                .zip(&g.values)
                .enumerate()
                .filter(|(k, _)| *k != j)
                .map(|(_, (f, v))| format!("{f}={v}"))
                .collect();
            let mut label = format!("{} / {}", g.scene, g.controller);
            if !others.is_empty() {
                label.push_str(&format!(" ({})", others.join(", ")));
            }
            let push =
                |series: &mut Vec<Series>, point| match series.iter_mut().find(|s| s.0 == label) {
                    Some(s) => s.1.push(point),
                    None => series.push((label.clone(), vec![point])),
                };
            let [lo, hi] = g.pass_rate_95;
            push(&mut pass, (x, g.pass_rate, lo, hi));
            if let Some(c) = &g.clearance {
                push(&mut clearance, (x, c.mean, c.min, c.max));
            }
        }
        let slug: String =
            field.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
        let name = format!("pass_rate_{slug}.{ext}");
        draw(
            &dir.join(&name),
            &format!("pass rate (95 % Wilson interval) against {field}"),
            field,
            "pass rate",
            &pass,
            Some((0.0, 1.0)),
        )?;
        files.push(name);
        if !clearance.is_empty() {
            let name = format!("clearance_{slug}.{ext}");
            draw(
                &dir.join(&name),
                &format!("minimum inter-swarm clearance (mean, min to max) against {field}"),
                field,
                "clearance",
                &clearance,
                None,
            )?;
            files.push(name);
        }
    }
    Ok(files)
}

fn draw(
    path: &Path,
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
    y_range: Option<(f64, f64)>,
) -> PlotResult {
    on_canvas!(path, (900, 560), chart(caption, (x_desc, y_desc), series, y_range))
}

fn chart<DB: DrawingBackend>(
    root: Canvas<DB>,
    caption: &str,
    (x_desc, y_desc): (&str, &str),
    series: &[Series],
    y_range: Option<(f64, f64)>,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    let points = series.iter().flat_map(|s| s.1.iter());
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, _, lo, hi) in points {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(lo);
        y1 = y1.max(hi);
    }
    if let Some((lo, hi)) = y_range {
        (y0, y1) = (lo, hi);
    }
    let pad = |a: f64, b: f64| if b > a { (b - a) * 0.05 } else { 1.0 };
    let (px, py) = (pad(x0, x1), pad(y0, y1));
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, (FONT, 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(x0 - px..x1 + px, y0 - py..y1 + py)?;
    chart
        .configure_mesh()
        .label_style((FONT, 13))
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(8)
        .y_labels(8)
        .draw()?;
    let named = series.len() <= LEGEND_MAX;
    for (k, (label, points)) in series.iter().enumerate() {
        let [r, g, b] = SwarmColor::nth(k).0;
        let c = RGBColor(r, g, b);
        let mut points = points.clone();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let line = chart
            .draw_series(LineSeries::new(points.iter().map(|p| (p.0, p.1)), c.stroke_width(2)))?;
        if named || k == 0 {
            let text = if named {
                label.clone()
            } else {
                format!("{} lines (scene / controller)", series.len())
            };
            line.label(text)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], c.stroke_width(2)));
        }
        chart.draw_series(
            points
                .iter()
                .map(|&(x, y, lo, hi)| ErrorBar::new_vertical(x, lo, y, hi, c.filled(), 8)),
        )?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
