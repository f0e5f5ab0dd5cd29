//! Line plots (SVG and PNG) of sweeps, frequency responses and time histories.
//!
//! Built on `plotters` with the SVG and bitmap backends only. PNG text is rendered with a
//! bundled DejaVu Sans font through `ab_glyph`, so no system fontconfig is needed.

use anyhow::{Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// How a series is drawn (the paper's figures use solid, dotted, dashed and dash-dot lines).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineKind {
    /// Continuous line.
    Solid,
    /// Short dashes.
    Dotted,
    /// Long dashes.
    Dashed,
    /// Long dashes with wider gaps (dash-dot stand-in).
    DashDot,
    /// No line: a cross at every point (e.g. sweep points whose optimization did not converge).
    Markers,
}

/// One curve.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// `(x, y)` points; a non-finite point (e.g. `(NaN, NaN)`) breaks a line into pieces
    /// (a missing or infinite value is never bridged).
    pub points: Vec<(f64, f64)>,
    /// Line kind.
    pub kind: LineKind,
}

/// One panel: axes, labels and curves.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The curves.
    pub series: Vec<Series>,
}

/// A figure: panels laid out on a grid of `cols` columns.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Panels, row by row.
    pub panels: Vec<Panel>,
    /// Columns of the grid.
    pub cols: usize,
}

const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static FONT_ONCE: Once = Once::new();

fn register_font() {
    FONT_ONCE.call_once(|| {
        // The bundled font is a valid TTF; if registration failed, text would be missing from
        // PNGs only (SVG text needs no font), so the error is not fatal.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

const COLORS: [RGBColor; 6] = [
    RGBColor(0, 90, 181),
    RGBColor(220, 50, 32),
    RGBColor(0, 140, 70),
    RGBColor(120, 60, 160),
    RGBColor(230, 140, 0),
    RGBColor(60, 60, 60),
];

impl Figure {
    fn size(&self) -> (u32, u32) {
        let cols = self.cols.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        (520 * cols as u32, 380 * rows as u32)
    }

    /// The figure as an SVG document.
    pub fn svg(&self) -> Result<Vec<u8>> {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, self.size()).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        Ok(svg.into_bytes())
    }

    /// The figure as a PNG image (rendered and encoded in memory).
    pub fn png(&self) -> Result<Vec<u8>> {
        use image::ImageEncoder;
        let (w, h) = self.size();
        let mut rgb = vec![0u8; 3 * w as usize * h as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        let mut png = Vec::new();
        image::codecs::png::PngEncoder::new(&mut png)
            .write_image(&rgb, w, h, image::ColorType::Rgb8)
            .context("encoding PNG")?;
        Ok(png)
    }

    /// Writes the figure as SVG through [`crate::output::write_atomic`] (atomic for regular
    /// files; symbolic links followed, special files written in place, inputs refused).
    pub fn write_svg(&self, path: &Path) -> Result<()> {
        crate::output::write_atomic(path, &self.svg()?)
    }

    /// Writes the figure as PNG through [`crate::output::write_atomic`] (as [`Figure::write_svg`]).
    pub fn write_png(&self, path: &Path) -> Result<()> {
        crate::output::write_atomic(path, &self.png()?)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        // Text layout needs font metrics in both backends.
        register_font();
        root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
        let cols = self.cols.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        let areas = root.split_evenly((rows, cols));
        for (panel, area) in self.panels.iter().zip(areas.iter()) {
            draw_panel(panel, area).map_err(|e| anyhow::anyhow!("panel `{}`: {e}", panel.title))?;
        }
        Ok(())
    }
}

fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { (1e-3, 1.0) } else { (0.0, 1.0) };
    }
    if log {
        (lo / 1.2, hi * 1.2)
    } else {
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else {
            0.5 * lo.abs().max(1e-12)
        };
        (lo - pad, hi + pad)
    }
}

/// A tick label with at most 6 significant digits: `1e-4`, not the binary noise
/// `9.999999999999999e-5` that the default formatter prints for log-scale ticks.
fn tick_label(v: &f64) -> String {
    vehicle_models::format_sig(*v, 6)
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
) -> std::result::Result<(), Box<dyn std::error::Error + 'static>>
where
    DB::ErrorType: 'static,
{
    let xs = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0));
    let ys = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1));
    let (x0, x1) = range(xs, panel.log_x);
    let (y0, y1) = range(ys, panel.log_y);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(panel.x_label.as_str())
                .y_desc(panel.y_label.as_str())
                .x_label_formatter(&tick_label)
                .y_label_formatter(&tick_label)
                .label_style(("sans-serif", 14))
                .draw()?;
            for (i, s) in panel.series.iter().enumerate() {
                let color = COLORS[i % COLORS.len()];
                let style = ShapeStyle::from(&color).stroke_width(2);
                // A non-finite point breaks the line (a missing or unstable value is never
                // bridged by a segment); markers skip it.
                let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
                for &(x, y) in &s.points {
                    if x.is_finite() && y.is_finite() {
                        if let Some(r) = runs.last_mut() {
                            r.push((x, y));
                        }
                    } else if runs.last().is_some_and(|r| !r.is_empty()) {
                        runs.push(Vec::new());
                    }
                }
                let marker = s.kind == LineKind::Markers;
                for (k, pts) in runs.into_iter().enumerate() {
                    let anno = match s.kind {
                        LineKind::Markers => chart.draw_series(
                            pts.into_iter()
                                .map(|p| Cross::new(p, 6, style.stroke_width(2))),
                        )?,
                        LineKind::Solid => chart.draw_series(LineSeries::new(pts, style))?,
                        LineKind::Dotted => {
                            chart.draw_series(DashedLineSeries::new(pts, 3, 4, style))?
                        }
                        LineKind::Dashed => {
                            chart.draw_series(DashedLineSeries::new(pts, 10, 5, style))?
                        }
                        LineKind::DashDot => {
                            chart.draw_series(DashedLineSeries::new(pts, 14, 9, style))?
                        }
                    };
                    // One legend entry per series: on its first piece.
                    if k > 0 {
                        continue;
                    }
                    anno.label(s.label.clone()).legend(move |(x, y)| {
                        let path = if marker {
                            // A cross drawn as one polyline.
                            vec![
                                (x + 5, y - 5),
                                (x + 15, y + 5),
                                (x + 10, y),
                                (x + 5, y + 5),
                                (x + 15, y - 5),
                            ]
                        } else {
                            vec![(x, y), (x + 20, y)]
                        };
                        PathElement::new(path, ShapeStyle::from(&color).stroke_width(2))
                    });
                }
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()?;
        }};
    }
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(panel.title.as_str(), ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(65);
    match (panel.log_x, panel.log_y) {
        (false, false) => body!(builder.build_cartesian_2d(x0..x1, y0..y1)?),
        (true, false) => body!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?),
        (false, true) => body!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?),
        (true, true) => {
            body!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?)
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Log-scale ticks print as short numbers: the default formatter wrote `0.00001` as
    /// `9.999999999999999e-6` (binary noise of `10^-5`).
    #[test]
    fn log_ticks_have_no_binary_noise() {
        let panel = Panel {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            log_x: true,
            log_y: true,
            series: vec![Series {
                label: "s".into(),
                points: (0..50)
                    .map(|i| {
                        let x = 10f64.powf(-6.0 + 0.1 * i as f64);
                        (x, x * 3.0)
                    })
                    .collect(),
                kind: LineKind::Solid,
            }],
        };
        let svg = String::from_utf8(
            Figure {
                panels: vec![panel],
                cols: 1,
            }
            .svg()
            .unwrap(),
        )
        .unwrap();
        // Text elements are `<text ...>\nLABEL\n</text>`.
        let labels: Vec<&str> = svg
            .split("<text")
            .skip(1)
            .filter_map(|t| t.split_once('>').map(|(_, rest)| rest))
            .filter_map(|t| t.split("</text>").next())
            .map(str::trim)
            .collect();
        assert!(labels.contains(&"0.0001"), "{labels:?}");
        for l in &labels {
            assert!(l.len() <= 8, "tick label `{l}` is not short");
        }
    }

    /// A non-finite point breaks a line: one polyline per finished piece, none across the gap
    /// (a partial sweep's figure never joins two finished chunks).
    #[test]
    fn a_non_finite_point_breaks_the_line() {
        let svg_of = |points: Vec<(f64, f64)>| {
            let panel = Panel {
                title: "t".into(),
                x_label: "x".into(),
                y_label: "y".into(),
                log_x: false,
                log_y: false,
                series: vec![Series {
                    label: "s".into(),
                    points,
                    kind: LineKind::Solid,
                }],
            };
            String::from_utf8(
                Figure {
                    panels: vec![panel],
                    cols: 1,
                }
                .svg()
                .unwrap(),
            )
            .unwrap()
        };
        let joined = svg_of(vec![(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (3.0, 3.0)]);
        let broken = svg_of(vec![
            (0.0, 0.0),
            (1.0, 1.0),
            (f64::NAN, f64::NAN),
            (2.0, 2.0),
            (3.0, 3.0),
        ]);
        let count = |s: &str| s.matches("<polyline").count();
        assert_eq!(count(&broken), count(&joined) + 1, "{broken}");
    }
}
