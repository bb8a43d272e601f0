//! PNG line plots with plotters (one or more panels sharing the time axis).

use std::path::Path;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// Register the TrueType font plotters draws text with (once per process).
fn ensure_font() -> Result<(), String> {
    static FONT_LOADED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    FONT_LOADED
        .get_or_init(|| {
            let bytes = std::fs::read(FONT)
                .map_err(|e| format!("{FONT}: {e} (install fonts-dejavu-core)"))?;
            register_font(
                "sans-serif",
                FontStyle::Normal,
                Box::leak(bytes.into_boxed_slice()),
            )
            .map_err(|_| format!("{FONT}: not a usable TrueType font"))
        })
        .clone()
}

/// The Okabe–Ito palette, distinguishable with every common colour-vision deficiency: black,
/// orange, sky blue, bluish green, vermillion, blue, reddish purple, yellow.
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(204, 121, 167),
    RGBColor(240, 228, 66),
];

/// One curve: legend label and (x, y) points. The k-th curve of a panel is drawn in the k-th
/// colour of [`PALETTE`]; the first (the measurement, or the command) widest and solid below the
/// others, then dashed and solid in turn and each no wider than the one before, so that curves
/// lying on each other all stay visible.
pub struct Series<'a> {
    /// Legend text.
    pub label: &'a str,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

/// A reference line across a panel: a limit, a crossover, a margin.
pub struct Reference<'a> {
    /// Legend text.
    pub label: &'a str,
    /// A horizontal line at this y, or a vertical one at this x when `vertical`.
    pub at: f64,
    /// Whether the line is vertical (constant x).
    pub vertical: bool,
}

/// A panel: y-axis label, its curves and its reference lines.
#[derive(Default)]
pub struct Panel<'a> {
    /// Y-axis label with unit.
    pub y_label: &'a str,
    /// Curves.
    pub series: Vec<Series<'a>>,
    /// Logarithmic x axis (for Bode plots).
    pub log_x: bool,
    /// Dotted grey lines, labelled in the legend.
    pub references: Vec<Reference<'a>>,
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// Degrees with the jumps of more than 180° between neighbours taken out.
pub fn unwrapped(phase_deg: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::with_capacity(phase_deg.len());
    let mut shift = 0.0;
    for (k, &p) in phase_deg.iter().enumerate() {
        if k > 0 && p.is_finite() && phase_deg[k - 1].is_finite() {
            let step = p - phase_deg[k - 1];
            shift -= 360.0 * (step / 360.0).round();
        }
        out.push(p + shift);
    }
    out
}

/// Height of one panel (pixels).
const PANEL_HEIGHT: u32 = 330;

type Area<'b> = DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>;

/// The axes' ranges of `panel`, `(x0, x1, y0, y1)`: its data and references, with headroom
/// above for the legend, which then covers none of the data.
fn extent(panel: &Panel) -> (f64, f64, f64, f64) {
    let xs = || {
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
    };
    let (x0, x1) = if panel.log_x {
        let lo = xs().filter(|x| *x > 0.0).fold(f64::INFINITY, f64::min);
        let hi = xs().fold(0.0, f64::max);
        (lo / 1.05, hi * 1.05)
    } else {
        range(xs())
    };
    let horizontal = panel
        .references
        .iter()
        .filter(|r| !r.vertical)
        .map(|r| r.at);
    let (y0, y1) = range(
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .chain(horizontal),
    );
    let labels = panel
        .references
        .iter()
        .enumerate()
        .filter(|(k, r)| !panel.references[..*k].iter().any(|q| q.label == r.label));
    let lines = (panel.series.len() + labels.count()) as f64;
    let (legend_px, plot_px) = (18.0 * lines + 14.0, PANEL_HEIGHT as f64 - 76.0);
    let y1 = y1 + (y1 - y0) * (legend_px / (plot_px - legend_px)).clamp(0.0, 3.0);
    (x0, x1, y0, y1)
}

/// Draw `panel` into `area` over the x axis called `x_label`.
fn draw_panel(area: &Area, panel: &Panel, x_label: &str) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let (x0, x1, y0, y1) = extent(panel);
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70);
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart.map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(panel.y_label)
                .draw()
                .map_err(|e| err(&e))?;
            for (k, s) in panel.series.iter().enumerate() {
                let color = PALETTE[k % PALETTE.len()].to_rgba();
                let width = [4, 3, 3, 2].get(k).copied().unwrap_or(1);
                let style = color.stroke_width(width);
                let points = s.points.iter().copied().filter(|p| p.1.is_finite());
                let drawn = if k % 2 == 1 {
                    chart.draw_series(DashedLineSeries::new(points, 9, 5, style))
                } else {
                    chart.draw_series(LineSeries::new(points, style))
                };
                drawn
                    .map_err(|e| err(&e))?
                    .label(s.label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(width))
                    });
            }
            let grey = RGBColor(110, 110, 110).stroke_width(1);
            for (k, r) in panel.references.iter().enumerate() {
                let line = if r.vertical {
                    vec![(r.at, y0), (r.at, y1)]
                } else {
                    vec![(x0, r.at), (x1, r.at)]
                };
                let drawn = chart
                    .draw_series(DashedLineSeries::new(line, 3, 4, grey))
                    .map_err(|e| err(&e))?;
                // Lines of one label (a limit and its negative) share one legend entry.
                if !panel.references[..k].iter().any(|q| q.label == r.label) {
                    drawn
                        .label(r.label)
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], grey));
                }
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| err(&e))?;
        }};
    }
    if panel.log_x {
        draw!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1));
    } else {
        draw!(builder.build_cartesian_2d(x0..x1, y0..y1));
    }
    Ok(())
}

/// Draw `panels` stacked vertically into `path`.
pub fn panels(path: &Path, title: &str, x_label: &str, panels: &[Panel]) -> Result<(), String> {
    grid(path, title, &[(x_label, panels)])
}

/// Draw columns of stacked panels side by side into `path`, each column with its x axis's label
/// (one column per record of a diagnosis, say).
pub fn grid(path: &Path, title: &str, columns: &[(&str, &[Panel])]) -> Result<(), String> {
    ensure_font()?;
    gimbal_sim::output::write_atomically(path, |partial| draw_grid(partial, path, title, columns))
}

/// [`grid`] into the file `partial`, errors naming `path`.
fn draw_grid(
    partial: &Path,
    path: &Path,
    title: &str,
    columns: &[(&str, &[Panel])],
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let rows = columns.iter().map(|c| c.1.len()).max().unwrap_or(1).max(1);
    let width = 1000 + 700 * (columns.len().max(1) as u32 - 1);
    let root =
        BitMapBackend::new(partial, (width, PANEL_HEIGHT * rows as u32 + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(title, ("sans-serif", 22))
        .map_err(|e| err(&e))?;
    let cells = root.split_evenly((rows, columns.len().max(1)));
    for (c, (x_label, panels)) in columns.iter().enumerate() {
        for (r, panel) in panels.iter().enumerate() {
            draw_panel(&cells[r * columns.len() + c], panel, x_label).map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))
}
