//! A diagnosis as one self-contained HTML page (`gimbal diagnose --report`): charts as inline
//! SVG, tables, the calibrated parameters for download, the files and the command it came
//! from; its style and script inline, nothing fetched. Written by hand: the chart crates either
//! draw bitmaps (plotters' SVG carries no names or values to read off) or load a JavaScript
//! library of megabytes from the network.

pub mod chart;
mod frf_page;
mod records_page;

use std::fmt::Write;
use std::path::{Path, PathBuf};

use base64::Engine;
use gimbal_diagnose::records::uncertainty::Uncertainty;

pub use frf_page::frf_page;
pub use records_page::records_page;

use crate::records_report::number;

/// The page's style and its script (hover read-out, zoom), inlined.
const STYLE: &str = include_str!("report.css");
const SCRIPT: &str = include_str!("report.js");

/// Text with `& < > "` escaped, for element content and attribute values alike.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

/// Where a page came from: the input files and the command that made it.
pub struct Provenance {
    /// The measurement files (and the baseline's `.ssv`, when given).
    pub files: Vec<PathBuf>,
    /// The command line, quoted as a shell reads it.
    pub command: String,
}

/// A file the page carries for download.
pub struct Download {
    /// Its file name.
    pub name: String,
    /// Its media type.
    pub media_type: &'static str,
    /// What it is, in words.
    pub what: String,
    /// Its contents.
    pub bytes: Vec<u8>,
}

/// A page being built: sections of HTML in order, then where it came from.
pub struct Page {
    title: String,
    body: String,
    /// The provenance section: paths, the command and the downloads, kept as they are when
    /// the body is put in linear units.
    provenance: String,
}

impl Page {
    /// An empty page with its title as the first heading.
    pub fn new(title: &str) -> Self {
        Self {
            title: title.to_string(),
            body: format!("<h1>{}</h1>", escape(title)),
            provenance: String::new(),
        }
    }

    /// A section heading.
    pub fn heading(&mut self, text: &str) {
        let _ = write!(self.body, "<h2>{}</h2>", escape(text));
    }

    /// A paragraph of plain text.
    pub fn paragraph(&mut self, text: &str) {
        let _ = write!(self.body, "<p>{}</p>", escape(text));
    }

    /// A paragraph of plain text marked as a warning or a refusal.
    pub fn alert(&mut self, class: &str, text: &str) {
        let _ = write!(self.body, r#"<p class="{class}">{}</p>"#, escape(text));
    }

    /// HTML as it is.
    pub fn push(&mut self, html: &str) {
        self.body.push_str(html);
    }

    /// A bulleted list of plain-text items, or the sentence `when_empty` when there are none.
    pub fn list(&mut self, class: &str, items: &[String], when_empty: &str) {
        if items.is_empty() {
            self.paragraph(when_empty);
            return;
        }
        let _ = write!(self.body, r#"<ul class="{class}">"#);
        for item in items {
            let _ = write!(self.body, "<li>{}</li>", escape(item));
        }
        self.body.push_str("</ul>");
    }

    /// The sources section: the files linked, the command, the downloads.
    pub fn provenance(&mut self, from: &Provenance, downloads: &[Download]) {
        let out = &mut self.provenance;
        let _ = write!(
            out,
            r#"<h2>Where this page came from</h2><ul class="sources">"#
        );
        for file in &from.files {
            let _ = write!(
                out,
                r#"<li><a href="{}">{}</a></li>"#,
                escape(&file_uri(file)),
                escape(&file.display().to_string())
            );
        }
        let _ = write!(
            out,
            r#"</ul><p>Made by</p><pre class="command">{}</pre>"#,
            escape(&from.command)
        );
        for d in downloads {
            let data = base64::engine::general_purpose::STANDARD.encode(&d.bytes);
            let _ = write!(
                out,
                r#"<p class="download"><a download="{name}" href="data:{};base64,{data}">{name}</a>: {}</p>"#,
                d.media_type,
                escape(&d.what),
                name = escape(&d.name),
            );
        }
    }

    /// The whole document, in linear units when `linear` (a linear axis as its rotary
    /// equivalent: the body's units; not the style, the script, the paths or the downloads).
    pub fn finish(self, linear: bool) -> String {
        let body = if linear {
            crate::diagnose_cmd::in_linear_units(&self.body)
        } else {
            self.body
        };
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{}</title><style>{STYLE}</style></head><body><main>{body}{}</main><footer>gimbal {} diagnosis report</footer><script>{SCRIPT}</script></body></html>\n",
            escape(&self.title),
            self.provenance,
            env!("CARGO_PKG_VERSION")
        )
    }
}

/// `path` made absolute, as a percent-encoded `file:` URI (the one the FMI master gives FMUs).
fn file_uri(path: &Path) -> String {
    let absolute = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    fmi_master::file_uri(&absolute)
}

/// A table: a header row and rows of cells (HTML, escaped by the caller).
pub fn table(class: &str, headers: &[&str], rows: &[Vec<String>]) -> String {
    let mut out = format!(r#"<table class="{class}"><thead><tr>"#);
    for h in headers {
        let _ = write!(out, "<th>{}</th>", escape(h));
    }
    out += "</tr></thead><tbody>";
    for row in rows {
        out += "<tr>";
        for cell in row {
            let _ = write!(out, "<td>{cell}</td>");
        }
        out += "</tr>";
    }
    out + "</tbody></table>"
}

/// A value as the text reports print it, with its exact value and name for a reader.
pub fn value(name: &str, v: f64) -> String {
    format!(
        r#"<span class="value" data-name="{}" data-value="{v}">{}</span>"#,
        escape(name),
        number(v)
    )
}

/// `value` with its 95 % interval from `u`, when `u` has one for `name`.
pub fn with_interval(name: &str, v: f64, u: Option<&Uncertainty>) -> String {
    let interval = u
        .and_then(|u| u.parameters.iter().find(|p| p.name == name))
        .map(|p| {
            format!(
                r#" <span class="interval">[{}, {}]</span>"#,
                number(p.ci95[0]),
                number(p.ci95[1])
            )
        })
        .unwrap_or_default();
    format!("{}{interval}", value(name, v))
}

/// The calibrated values with their intervals, what the data cannot separate, and their
/// correlations as a heat map.
pub fn uncertainty(u: &Uncertainty) -> String {
    let rows: Vec<Vec<String>> = u
        .parameters
        .iter()
        .map(|p| {
            vec![
                format!("<code>{}</code>", escape(&p.name)),
                value(&p.name, p.value),
                format!("[{}, {}]", number(p.ci95[0]), number(p.ci95[1])),
                number(p.std),
                if p.identifiable { "yes" } else { "no" }.to_string(),
            ]
        })
        .collect();
    let mut out = table(
        "calibrated",
        &[
            "parameter",
            "value (SI)",
            "95 % interval",
            "std",
            "identifiable",
        ],
        &rows,
    );
    for n in &u.not_identifiable {
        let _ = write!(out, r#"<p class="warning">{}</p>"#, escape(n));
    }
    let _ = write!(
        out,
        "<p>Condition number {:.1}; the residual carries one independent sample in {:.0}.</p>",
        u.condition_number, u.residual_correlation_samples
    );
    out + &heat_map(u)
}

/// The correlation matrix as a table of coloured cells: blue for −1, white for 0, vermillion
/// for +1 (the palette's colour-blind-safe pair), the value in each cell.
fn heat_map(u: &Uncertainty) -> String {
    if u.parameters.len() < 2 {
        return String::new();
    }
    let mut out = String::from(
        r#"<table class="heatmap"><caption>Correlations of the calibrated values</caption><thead><tr><th></th>"#,
    );
    for (k, p) in u.parameters.iter().enumerate() {
        let _ = write!(out, r#"<th title="{}">{}</th>"#, escape(&p.name), k + 1);
    }
    out += "</tr></thead><tbody>";
    for (k, (p, row)) in u.parameters.iter().zip(&u.correlation).enumerate() {
        let _ = write!(
            out,
            "<tr><th>{} <code>{}</code></th>",
            k + 1,
            escape(&p.name)
        );
        for r in row {
            let (red, green, blue) = diverging(*r);
            let _ = write!(
                out,
                r#"<td style="background:rgb({red},{green},{blue})" title="{r:.4}">{r:.2}</td>"#
            );
        }
        out += "</tr>";
    }
    out + "</tbody></table>"
}

/// White blended towards blue (negative) or vermillion (positive) by |r|.
fn diverging(r: f64) -> (u8, u8, u8) {
    let t = r.clamp(-1.0, 1.0).abs();
    let towards: (f64, f64, f64) = if r < 0.0 {
        (0.0, 114.0, 178.0)
    } else {
        (213.0, 94.0, 0.0)
    };
    let mix = |c: f64| (255.0 + (c - 255.0) * t).round() as u8;
    (mix(towards.0), mix(towards.1), mix(towards.2))
}

/// A page that says why the command failed: a diagnosis that could not run, or one whose files
/// could not be written.
pub fn refusal_page(from: &Provenance, failure: &Failure) -> String {
    let (title, alert, heading) = match failure {
        Failure::Refused(_) => (
            "Diagnosis refused",
            "The diagnosis could not run on this data; nothing below is a result.",
            "What was refused, and why",
        ),
        Failure::Unwritten(_) => (
            "Diagnosis not completed",
            "The diagnosis ran, but the command failed writing what it was asked to write; nothing below is a result of this command.",
            "What could not be written, and why",
        ),
    };
    let (Failure::Refused(message) | Failure::Unwritten(message)) = failure;
    let mut page = Page::new(title);
    page.alert("refused", alert);
    page.heading(heading);
    let _ = write!(page.body, r#"<pre class="error">{}</pre>"#, escape(message));
    page.provenance(from, &[]);
    page.finish(false)
}

/// Why a command that writes a report page failed, with its message.
pub enum Failure {
    /// The input was refused: the diagnosis did not run.
    Refused(String),
    /// The diagnosis ran, but a file it was asked to write (`--write-params`, `--plot`) could not
    /// be written.
    Unwritten(String),
}

/// Write `html` to `path`, whole or not at all.
pub fn write(path: &Path, html: &str) -> Result<(), String> {
    gimbal_sim::output::write_atomically(path, |partial| {
        std::fs::write(partial, html).map_err(|e| format!("{}: {e}", path.display()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_and_uri_keep_text_and_paths_safe() {
        assert_eq!(
            escape(r#"<a href="x">&"#),
            "&lt;a href=&quot;x&quot;&gt;&amp;"
        );
        let uri = file_uri(Path::new("/no such/dir é.csv"));
        assert_eq!(uri, "file:///no%20such/dir%20%C3%A9.csv");
    }

    #[test]
    fn linear_units_change_the_body_not_the_paths_or_downloads() {
        let mut page = Page::new("T");
        page.paragraph("a rate of 2 rad/s");
        let from = Provenance {
            files: vec![PathBuf::from("/data/rad/x.csv")],
            command: "gimbal diagnose /data/rad/x.csv".into(),
        };
        let bytes = base64::engine::general_purpose::STANDARD
            .decode("9rad/+rad/9a")
            .expect("base64");
        let download = Download {
            name: "f".into(),
            media_type: "text/plain",
            what: String::new(),
            bytes,
        };
        page.provenance(&from, &[download]);
        let html = page.finish(true);
        assert!(html.contains("2 m/s"));
        assert!(html.contains("/data/rad/x.csv") && html.contains("base64,9rad/+rad/9a"));
    }

    #[test]
    fn the_heat_map_runs_from_blue_through_white_to_vermillion() {
        assert_eq!(diverging(-1.0), (0, 114, 178));
        assert_eq!(diverging(0.0), (255, 255, 255));
        assert_eq!(diverging(1.0), (213, 94, 0));
    }
}
