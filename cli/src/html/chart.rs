//! Charts as inline SVG: panels stacked over one shared x axis, each curve a `polyline` with
//! its name, shaded bands, marks and dots, in the PNG plots' palette. The page's script
//! (`report.js`) reads values off the curves under the pointer and zooms on a band of x; the
//! SVG itself shows and prints without it.

use std::fmt::Write;

use super::escape;
use crate::plot::PALETTE;

/// Width of a chart (SVG units; the page scales it to the column).
const WIDTH: f64 = 900.0;
/// Room left of the plots for the y ticks and label, and right of them.
const LEFT: f64 = 78.0;
const RIGHT: f64 = 16.0;
/// Room above the first panel, between panels, and below the last for the x ticks and label.
const TOP: f64 = 10.0;
const GAP: f64 = 22.0;
const BOTTOM: f64 = 46.0;
/// Most points drawn per curve per horizontal unit; more are reduced to each column's extremes.
const POINTS_PER_UNIT: f64 = 1.0;

/// An axis: what it measures and in which unit.
#[derive(Clone, Debug)]
pub struct Axis {
    /// What (e.g. "frequency").
    pub label: String,
    /// Unit as displayed (e.g. "Hz").
    pub unit: String,
    /// Logarithmic scale.
    pub log: bool,
}

impl Axis {
    /// A linear axis.
    pub fn linear(label: &str, unit: &str) -> Self {
        Self {
            label: label.into(),
            unit: unit.into(),
            log: false,
        }
    }

    /// A logarithmic axis.
    pub fn log(label: &str, unit: &str) -> Self {
        Self {
            log: true,
            ..Self::linear(label, unit)
        }
    }

    fn title(&self) -> String {
        format!("{} ({})", self.label, self.unit)
    }
}

/// One curve; the k-th of a panel takes the k-th colour and dash of the PNG plots.
pub struct Line {
    /// Its name, in the legend and the read-out.
    pub label: String,
    /// Its (x, y) points, in increasing x.
    pub points: Vec<(f64, f64)>,
}

/// A shaded range around a curve (the measurement's noise, say).
pub struct Envelope {
    /// Its name.
    pub label: String,
    /// (x, low, high).
    pub points: Vec<(f64, f64, f64)>,
}

/// What a shaded range of x shows; it sets the range's colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BandKind {
    /// Where a model's error lies.
    Error,
    /// What no effect explains.
    Unexplained,
    /// Doubtful data: low coherence, a gap in the sampling.
    Data,
}

impl BandKind {
    /// The legend's entry for every band of this kind (each band's own label is its title).
    fn legend(self) -> &'static str {
        match self {
            Self::Error => "where the baseline's error lies",
            Self::Unexplained => "what no effect explains",
            Self::Data => "doubtful data (low coherence, a gap)",
        }
    }

    fn class(self) -> &'static str {
        match self {
            Self::Error => "band-error",
            Self::Unexplained => "band-unexplained",
            Self::Data => "band-data",
        }
    }
}

/// A shaded range of x.
#[derive(Clone)]
pub struct Band {
    /// What it shows, in words.
    pub label: String,
    /// From, to (x units).
    pub from: f64,
    pub to: f64,
    /// Its kind.
    pub kind: BandKind,
}

/// A labelled vertical line: where a finding acts.
pub struct Mark {
    /// Its label.
    pub label: String,
    /// Where (x units).
    pub at: f64,
}

/// A labelled horizontal line: a limit, a threshold.
pub struct Level {
    /// Its label.
    pub label: String,
    /// Where (y units).
    pub at: f64,
}

/// Marked points on the data: low-coherence points, clipped samples.
pub struct Dots {
    /// What they are.
    pub label: String,
    /// Where.
    pub points: Vec<(f64, f64)>,
}

/// One panel of a chart.
pub struct Panel {
    /// Its y axis.
    pub y: Axis,
    /// Height (SVG units).
    pub height: f64,
    /// Curves, the measurement first.
    pub lines: Vec<Line>,
    /// Shaded ranges around curves.
    pub envelopes: Vec<Envelope>,
    /// Shaded ranges of x.
    pub bands: Vec<Band>,
    /// Vertical marks.
    pub marks: Vec<Mark>,
    /// Horizontal levels.
    pub levels: Vec<Level>,
    /// Marked points.
    pub dots: Vec<Dots>,
    /// Notes written in the panel's corner (a late command, a quantised signal).
    pub notes: Vec<String>,
}

impl Panel {
    /// A panel of `height` with curves only.
    pub fn new(y: Axis, height: f64, lines: Vec<Line>) -> Self {
        Self {
            y,
            height,
            lines,
            envelopes: Vec::new(),
            bands: Vec::new(),
            marks: Vec::new(),
            levels: Vec::new(),
            dots: Vec::new(),
            notes: Vec::new(),
        }
    }
}

/// A chart: a heading, panels over one x axis, a caption.
pub struct Chart {
    /// Its element id.
    pub id: String,
    /// Heading above it.
    pub title: String,
    /// Caption below it.
    pub caption: String,
    /// The shared x axis.
    pub x: Axis,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}

/// A map from data to SVG units on one axis.
#[derive(Clone, Copy)]
struct Scale {
    log: bool,
    lo: f64,
    hi: f64,
    px_lo: f64,
    px_hi: f64,
}

impl Scale {
    fn at(&self, v: f64) -> f64 {
        let (v, lo, hi) = if self.log {
            (v.log10(), self.lo.log10(), self.hi.log10())
        } else {
            (v, self.lo, self.hi)
        };
        self.px_lo + (v - lo) / (hi - lo) * (self.px_hi - self.px_lo)
    }

    /// The attributes the script inverts the map with.
    fn attributes(&self, axis: char) -> String {
        format!(
            r#" data-{axis}log="{}" data-{axis}lo="{}" data-{axis}hi="{}" data-{axis}px0="{:.2}" data-{axis}px1="{:.2}""#,
            u8::from(self.log),
            self.lo,
            self.hi,
            self.px_lo,
            self.px_hi
        )
    }
}

/// The smallest and largest finite (positive, on a log axis) values, padded.
fn extent(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    match (lo.is_finite(), log) {
        (false, true) => (1.0, 10.0),
        (false, false) => (0.0, 1.0),
        (true, true) if hi / lo < 1.0001 => (lo / 2.0, hi * 2.0),
        (true, true) => (lo, hi),
        (true, false) => {
            let pad = ((hi - lo) * 0.05)
                .max(hi.abs().max(lo.abs()) * 1e-6)
                .max(1e-12);
            (lo - pad, hi + pad)
        }
    }
}

/// A step of 1, 2 or 5 times a power of ten near `span / count`.
fn nice_step(span: f64, count: f64) -> f64 {
    let raw = span / count;
    let power = 10f64.powf(raw.log10().floor());
    let mantissa = raw / power;
    power
        * match mantissa {
            m if m < 1.5 => 1.0,
            m if m < 3.5 => 2.0,
            m if m < 7.5 => 5.0,
            _ => 10.0,
        }
}

/// A tick: where, its label, and its rank (0 labelled first; the script labels higher ranks
/// as room allows when zoomed in).
struct Tick {
    value: f64,
    label: String,
    rank: u8,
}

/// Ticks over `lo..hi`: on a log axis 1…9 times each power of ten (1 ranks first, then 2 and
/// 5); on a linear one multiples of a nice step (rank 0), of its half (1) and its tenth (2).
fn ticks(log: bool, lo: f64, hi: f64) -> Vec<Tick> {
    let mut out = Vec::new();
    if log {
        for power in (lo.log10().floor() as i32)..=(hi.log10().ceil() as i32) {
            for k in 1..10 {
                let value = f64::from(k) * 10f64.powi(power);
                if value >= lo * 0.999 && value <= hi * 1.001 {
                    let rank = match k {
                        1 => 0,
                        2 | 5 => 1,
                        _ => 2,
                    };
                    out.push(Tick {
                        value,
                        label: number_label(value),
                        rank,
                    });
                }
            }
        }
        return out;
    }
    let step = nice_step(hi - lo, 6.0);
    let fine = step / 10.0;
    let first = (lo / fine).ceil() as i64;
    let last = (hi / fine).floor() as i64;
    for k in first..=last {
        let value = k as f64 * fine;
        out.push(Tick {
            value,
            label: number_label(value),
            rank: match k % 10 {
                0 => 0,
                5 => 1,
                _ => 2,
            },
        });
    }
    out
}

/// A tick value as short as it reads exactly.
fn number_label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&v.abs()) {
        return format!("{v:.0e}");
    }
    let text = format!("{v:.6}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// `points` with at most two per `columns` of x: each column's first, lowest, highest and last
/// reduced to its lowest and highest, in order, so that an envelope of many samples stays.
fn decimated(points: &[(f64, f64)], x: &Scale, columns: usize) -> Vec<(f64, f64)> {
    let finite = points.iter().filter(|p| p.0.is_finite() && p.1.is_finite());
    if points.len() <= 2 * columns {
        return finite.copied().collect();
    }
    let width = (x.px_hi - x.px_lo) / columns as f64;
    let mut out = Vec::with_capacity(2 * columns + 2);
    // The column being gathered: its index, its lowest and its highest point.
    type Column = (i64, (f64, f64), (f64, f64));
    let mut column: Option<Column> = None;
    let flush = |out: &mut Vec<(f64, f64)>, low: (f64, f64), high: (f64, f64)| {
        if low.0 <= high.0 {
            out.extend([low, high]);
        } else {
            out.extend([high, low]);
        }
    };
    for &p in finite {
        let c = ((x.at(p.0) - x.px_lo) / width).floor() as i64;
        column = match column {
            Some((k, low, high)) if k == c => Some((
                k,
                if p.1 < low.1 { p } else { low },
                if p.1 > high.1 { p } else { high },
            )),
            Some((_, low, high)) => {
                flush(&mut out, low, high);
                Some((c, p, p))
            }
            None => Some((c, p, p)),
        };
    }
    if let Some((_, low, high)) = column {
        flush(&mut out, low, high);
    }
    out.dedup();
    out
}

/// Dash pattern and width of the k-th curve, as in the PNG plots: the first widest and solid,
/// then dashed and solid in turn, each no wider than the one before.
fn stroke(k: usize) -> (String, f64) {
    let width = [3.0, 2.4, 2.0, 1.6].get(k).copied().unwrap_or(1.3);
    let dash = if k % 2 == 1 {
        r#" stroke-dasharray="8 5""#
    } else {
        ""
    };
    (dash.to_string(), width)
}

/// The k-th colour of the palette as `#rrggbb`.
pub fn colour(k: usize) -> String {
    let c = PALETTE[k % PALETTE.len()];
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

impl Chart {
    /// The x extent over every curve of every panel.
    fn x_scale(&self) -> Scale {
        let xs = self
            .panels
            .iter()
            .flat_map(|p| p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.0)));
        let (lo, hi) = extent(xs, self.x.log);
        Scale {
            log: self.x.log,
            lo,
            hi,
            px_lo: LEFT,
            px_hi: WIDTH - RIGHT,
        }
    }

    /// The chart as a `figure`: heading, legend, SVG, caption.
    pub fn render(&self) -> String {
        let x = self.x_scale();
        let height = TOP
            + self.panels.iter().map(|p| p.height).sum::<f64>()
            + GAP * (self.panels.len().saturating_sub(1)) as f64
            + BOTTOM;
        let mut svg = format!(
            r#"<svg class="chart-svg" viewBox="0 0 {WIDTH} {height:.0}" role="img" aria-label="{}" data-quantity="{}" data-unit="{}"{}>"#,
            escape(&self.title),
            escape(&self.x.label),
            escape(&self.x.unit),
            x.attributes('x')
        );
        let mut top = TOP;
        for (k, panel) in self.panels.iter().enumerate() {
            let last = k + 1 == self.panels.len();
            svg += &self.render_panel(panel, &x, top, k, last);
            top += panel.height + GAP;
        }
        svg += "</svg>";
        format!(
            r#"<figure class="chart" id="{id}"><h3>{title}</h3>{legend}<div class="plot">{svg}<div class="readout" hidden></div></div><p class="zoom-hint">Drag across a plot to zoom on a band of {xlabel}; double-click to see it all again.</p><figcaption>{caption}</figcaption></figure>"#,
            id = escape(&self.id),
            title = escape(&self.title),
            legend = self.legend(),
            xlabel = escape(&self.x.label),
            caption = self.caption,
        )
    }

    /// One entry per name over the panels: curves in their style, then shadings and marks.
    fn legend(&self) -> String {
        let mut seen: Vec<String> = Vec::new();
        let mut out = String::from(r#"<ul class="legend">"#);
        for panel in &self.panels {
            for (k, line) in panel.lines.iter().enumerate() {
                if seen.contains(&line.label) {
                    continue;
                }
                seen.push(line.label.clone());
                let (dash, width) = stroke(k);
                let _ = write!(
                    out,
                    r#"<li><svg width="28" height="10"><line x1="0" y1="5" x2="28" y2="5" stroke="{}" stroke-width="{width}"{dash}/></svg>{}</li>"#,
                    colour(k),
                    escape(&line.label)
                );
            }
            // One entry per kind of shading (each band and envelope says its own in its title).
            let swatches = panel
                .envelopes
                .iter()
                .map(|_| ("envelope", "measurement ± noise"))
                .chain(
                    panel
                        .bands
                        .iter()
                        .map(|b| (b.kind.class(), b.kind.legend())),
                )
                .chain(panel.dots.iter().map(|d| ("dots", d.label.as_str())));
            for (class, label) in swatches {
                let key = format!("{class}:{label}");
                if seen.contains(&key) {
                    continue;
                }
                seen.push(key);
                let _ = write!(
                    out,
                    r#"<li><span class="swatch {class}"></span>{}</li>"#,
                    escape(label)
                );
            }
        }
        out + "</ul>"
    }

    fn render_panel(&self, panel: &Panel, x: &Scale, top: f64, index: usize, last: bool) -> String {
        let y_values = panel
            .lines
            .iter()
            .flat_map(|l| l.points.iter().map(|p| p.1))
            .chain(
                panel
                    .envelopes
                    .iter()
                    .flat_map(|e| e.points.iter().flat_map(|p| [p.1, p.2])),
            )
            .chain(panel.levels.iter().map(|l| l.at));
        let (lo, hi) = extent(y_values, false);
        let y = Scale {
            log: false,
            lo,
            hi,
            px_lo: top + panel.height,
            px_hi: top,
        };
        let clip = format!("{}-clip-{index}", self.id);
        let mut out = format!(
            r#"<g class="panel" data-unit="{}" data-quantity="{}"{}>"#,
            escape(&panel.y.unit),
            escape(&panel.y.label),
            y.attributes('y')
        );
        let _ = write!(
            out,
            r#"<clipPath id="{clip}"><rect x="{:.2}" y="{top:.2}" width="{:.2}" height="{:.2}"/></clipPath><rect class="frame" x="{:.2}" y="{top:.2}" width="{:.2}" height="{:.2}"/>"#,
            x.px_lo,
            x.px_hi - x.px_lo,
            panel.height,
            x.px_lo,
            x.px_hi - x.px_lo,
            panel.height
        );
        out += &y_ticks(&y, x, &panel.y);
        let _ = write!(
            out,
            r#"<g clip-path="url(#{clip})"><g class="zoomed">{}</g></g>"#,
            zoomed_content(panel, x, &y)
        );
        out += &x_ticks(x, &y, last.then_some(&self.x));
        out += &mark_labels(panel, x, top);
        for (k, note) in panel.notes.iter().enumerate() {
            let _ = write!(
                out,
                r#"<text class="note" x="{:.2}" y="{:.2}">{}</text>"#,
                x.px_lo + 6.0,
                top + 14.0 + 13.0 * k as f64,
                escape(note)
            );
        }
        out += r#"<line class="cursor" hidden/>"#;
        out + "</g>"
    }
}

/// What zooms with x: grid, bands, envelopes, levels, curves, dots, mark lines.
fn zoomed_content(panel: &Panel, x: &Scale, y: &Scale) -> String {
    let mut out = String::new();
    let (y_top, y_bottom) = (y.px_hi, y.px_lo);
    for t in ticks(x.log, x.lo, x.hi) {
        let px = x.at(t.value);
        let _ = write!(
            out,
            r#"<line class="grid rank{}" x1="{px:.2}" x2="{px:.2}" y1="{y_top:.2}" y2="{y_bottom:.2}"/>"#,
            t.rank
        );
    }
    for b in &panel.bands {
        let (a, c) = (x.at(b.from.min(b.to)), x.at(b.to.max(b.from)));
        let _ = write!(
            out,
            r#"<rect class="band {}" x="{a:.2}" y="{y_top:.2}" width="{:.2}" height="{:.2}"><title>{}</title></rect>"#,
            b.kind.class(),
            (c - a).max(1.0),
            y_bottom - y_top,
            escape(&b.label)
        );
    }
    for e in &panel.envelopes {
        let upper = e.points.iter().map(|p| (p.0, p.2));
        let lower = e.points.iter().rev().map(|p| (p.0, p.1));
        let _ = write!(
            out,
            r#"<polygon class="envelope" points="{}"><title>{}</title></polygon>"#,
            coordinates(upper.chain(lower), x, y),
            escape(&e.label)
        );
    }
    for l in &panel.levels {
        let py = y.at(l.at);
        let _ = write!(
            out,
            r#"<line class="level" x1="{:.2}" x2="{:.2}" y1="{py:.2}" y2="{py:.2}"><title>{}</title></line>"#,
            x.px_lo - 1e4,
            x.px_hi + 1e4,
            escape(&l.label)
        );
    }
    let columns = ((x.px_hi - x.px_lo) * POINTS_PER_UNIT) as usize;
    for (k, line) in panel.lines.iter().enumerate() {
        let (dash, width) = stroke(k);
        let points = decimated(&line.points, x, columns);
        let (drawn, values) = drawn_and_values(&points, x, y);
        let _ = write!(
            out,
            r#"<polyline class="series" data-label="{label}" stroke="{}" stroke-width="{width}"{dash} points="{drawn}" data-xy="{values}"><title>{label}</title></polyline>"#,
            colour(k),
            label = escape(&line.label),
        );
    }
    for d in &panel.dots {
        let mut path = String::new();
        for &(a, b) in &d.points {
            let (px, py) = (x.at(a), y.at(b));
            if px.is_finite() && py.is_finite() {
                let _ = write!(path, "M{px:.2} {py:.2}h0");
            }
        }
        let _ = write!(
            out,
            r#"<path class="dots" d="{path}"><title>{}</title></path>"#,
            escape(&d.label)
        );
    }
    for m in &panel.marks {
        let px = x.at(m.at);
        let _ = write!(
            out,
            r#"<line class="mark" x1="{px:.2}" x2="{px:.2}" y1="{y_top:.2}" y2="{y_bottom:.2}"><title>{}</title></line>"#,
            escape(&m.label)
        );
    }
    out
}

/// A curve's points in SVG units (`x,y x,y …`) and as values (`x y x y …`, exact for the
/// read-out), the same points in both, non-finite ones left out.
fn drawn_and_values(points: &[(f64, f64)], x: &Scale, y: &Scale) -> (String, String) {
    let mut drawn = String::new();
    let mut values = String::new();
    for &(a, b) in points {
        let (px, py) = (x.at(a), y.at(b));
        if px.is_finite() && py.is_finite() {
            let _ = write!(drawn, "{px:.2},{py:.2} ");
            let _ = write!(values, "{} {} ", a as f32, b as f32);
        }
    }
    (drawn.trim_end().to_string(), values.trim_end().to_string())
}

/// `x,y x,y …` in SVG units, non-finite points left out.
fn coordinates(points: impl Iterator<Item = (f64, f64)>, x: &Scale, y: &Scale) -> String {
    let mut out = String::new();
    for (a, b) in points {
        let (px, py) = (x.at(a), y.at(b));
        if px.is_finite() && py.is_finite() {
            let _ = write!(out, "{px:.2},{py:.2} ");
        }
    }
    out.trim_end().to_string()
}

/// The y axis: ticks, labels and title.
fn y_ticks(y: &Scale, x: &Scale, axis: &Axis) -> String {
    let mut out = String::new();
    let step = nice_step(y.hi - y.lo, (y.px_lo - y.px_hi) / 40.0);
    let first = (y.lo / step).ceil() as i64;
    let last = (y.hi / step).floor() as i64;
    for k in first..=last {
        let value = k as f64 * step;
        let py = y.at(value);
        let _ = write!(
            out,
            r#"<line class="grid rank0" x1="{:.2}" x2="{:.2}" y1="{py:.2}" y2="{py:.2}"/><text class="ytick" x="{:.2}" y="{:.2}">{}</text>"#,
            x.px_lo,
            x.px_hi,
            x.px_lo - 5.0,
            py + 4.0,
            number_label(value)
        );
    }
    let middle = (y.px_lo + y.px_hi) / 2.0;
    let _ = write!(
        out,
        r#"<text class="axis-title" transform="translate(16 {middle:.2}) rotate(-90)">{}</text>"#,
        escape(&axis.title())
    );
    out
}

/// The x tick labels (on the last panel only, with the axis title); the script moves them when
/// zoomed and labels as many as there is room for.
fn x_ticks(x: &Scale, y: &Scale, axis: Option<&Axis>) -> String {
    let Some(axis) = axis else {
        return String::new();
    };
    let mut out = String::new();
    let below = y.px_lo + 16.0;
    for t in ticks(x.log, x.lo, x.hi) {
        let _ = write!(
            out,
            r#"<text class="xtick rank{}" data-px="{:.2}" x="{:.2}" y="{below:.2}">{}</text>"#,
            t.rank,
            x.at(t.value),
            x.at(t.value),
            t.label
        );
    }
    let _ = write!(
        out,
        r#"<text class="axis-title" x="{:.2}" y="{:.2}">{}</text>"#,
        (x.px_lo + x.px_hi) / 2.0,
        below + 22.0,
        escape(&axis.title())
    );
    out
}

/// The marks' labels, at the top of the panel; moved by the script with the zoom.
fn mark_labels(panel: &Panel, x: &Scale, top: f64) -> String {
    let mut out = String::new();
    let middle = (x.px_lo + x.px_hi) / 2.0;
    for (k, m) in panel.marks.iter().enumerate() {
        let px = x.at(m.at);
        // Right of the line in the plot's left half, left of it in the right half.
        let (side, offset) = if px < middle {
            ("", 3.0)
        } else {
            (" end", -3.0)
        };
        let _ = write!(
            out,
            r#"<text class="mark-label{side}" data-px="{px:.2}" x="{:.2}" y="{:.2}">{}</text>"#,
            px + offset,
            top + 12.0 + 12.0 * (k % 3) as f64,
            escape(&m.label)
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_rank_decades_first() {
        let t = ticks(true, 0.3, 40.0);
        let labels: Vec<(&str, u8)> = t.iter().map(|t| (t.label.as_str(), t.rank)).collect();
        assert_eq!(labels[0], ("0.3", 2));
        assert!(labels.contains(&("1", 0)) && labels.contains(&("20", 1)));
        assert_eq!(labels.last(), Some(&("40", 2)));
    }

    #[test]
    fn linear_ticks_are_multiples_of_a_nice_step() {
        let t = ticks(false, -0.12, 2.5);
        let major: Vec<&str> = t
            .iter()
            .filter(|t| t.rank == 0)
            .map(|t| t.label.as_str())
            .collect();
        assert_eq!(major, ["0", "0.5", "1", "1.5", "2", "2.5"]);
    }

    #[test]
    fn decimation_keeps_each_columns_extremes_in_order() {
        let x = Scale {
            log: false,
            lo: 0.0,
            hi: 1.0,
            px_lo: 0.0,
            px_hi: 10.0,
        };
        let points: Vec<(f64, f64)> = (0..1000)
            .map(|k| {
                (
                    k as f64 / 999.0,
                    if k == 500 { 9.0 } else { (k % 7) as f64 },
                )
            })
            .collect();
        let out = decimated(&points, &x, 10);
        assert!(out.len() <= 22, "{}", out.len());
        assert!(out.iter().any(|p| p.1 == 9.0), "the spike stays");
        assert!(out.windows(2).all(|w| w[0].0 <= w[1].0), "in order");
    }

    #[test]
    fn a_chart_has_one_polyline_per_curve_and_its_units() {
        let chart = Chart {
            id: "c".into(),
            title: "T".into(),
            caption: String::new(),
            x: Axis::log("frequency", "Hz"),
            panels: vec![Panel::new(
                Axis::linear("gain", "dB"),
                200.0,
                vec![
                    Line {
                        label: "measured".into(),
                        points: vec![(1.0, 0.0), (10.0, -20.0)],
                    },
                    Line {
                        label: "model".into(),
                        points: vec![(1.0, 1.0), (10.0, -19.0)],
                    },
                ],
            )],
        };
        let html = chart.render();
        assert_eq!(html.matches("<polyline class=\"series\"").count(), 2);
        assert!(html.contains("gain (dB)") && html.contains("frequency (Hz)"));
    }
}
