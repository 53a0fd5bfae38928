//! Rendering diagnostics through miette, with the source attached once per file.
//!
//! What the input contributes to the output is made safe first: control characters and bidi
//! overrides in messages, labels, help, file names and echoed source lines are written as
//! visible escapes (`\u{1b}`; labels are moved to match and the location line keeps the
//! original's column), so a mission or trace cannot send escape sequences to the terminal. A
//! labelled line longer than [`EXCERPT_LINE_MAX`] bytes is not echoed: the label's line and
//! column are given instead, so a 50 MB trace cell costs a few lines of output. JSON strings
//! are written by `serde_json`, with DEL, the C1 controls and the bidi characters also
//! escaped (`\u007f`), so every line is valid JSON and none of it acts on a terminal.

use std::borrow::Cow;
use std::fmt;
use std::fmt::Write as _;
use std::io::IsTerminal;

use miette::{
    GraphicalReportHandler, GraphicalTheme, NamedSource, NarratableReportHandler, SourceCode,
};

use super::{Color, ErrorFormat};
use crate::diag::{Diagnostic, Diagnostics};

/// Renders diagnostics in one of the [`ErrorFormat`]s.
#[derive(Clone, Copy, Debug)]
pub struct Renderer {
    format: ErrorFormat,
    color: bool,
    width: usize,
}

impl Renderer {
    /// A renderer for `format`; `color` is resolved against the process's standard error.
    pub fn new(format: ErrorFormat, color: Color) -> Self {
        let color = match color {
            Color::Always => true,
            Color::Never => false,
            Color::Auto => {
                std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none()
            }
        };
        Self {
            format,
            color,
            width: 80,
        }
    }

    /// Renders every diagnostic of `diags` against the source `text` of file `name`.
    pub fn render(&self, diags: &Diagnostics, name: &str, text: &str) -> String {
        let mut out = String::new();
        if self.format == ErrorFormat::Json {
            for d in diags {
                out.push_str(&json(d, name, text));
                out.push('\n');
            }
            return out;
        }
        let safe_name = sanitize(name);
        let mut source: Option<Shown> = None;
        for d in diags {
            let (mut diag, echo) = prepare(d, text);
            let source = match (&source, echo) {
                (Some(s), true) => Some(s),
                (None, true) => {
                    source = Some(Shown::new(safe_name.as_ref(), text));
                    source.as_ref()
                }
                (_, false) => None,
            };
            if let Some(shown) = source {
                for l in &mut diag.labels {
                    l.span =
                        crate::diag::Span::new(shown.shown(l.span.start), shown.shown(l.span.end));
                }
            }
            let with = WithSource {
                diag: &diag,
                source,
            };
            let mut s = String::new();
            let res = match self.format {
                ErrorFormat::Human => {
                    let theme = if self.color {
                        GraphicalTheme::unicode()
                    } else {
                        GraphicalTheme::unicode_nocolor()
                    };
                    GraphicalReportHandler::new_themed(theme)
                        .with_width(self.width)
                        .with_urls(false)
                        .render_report(&mut s, &with)
                }
                _ => NarratableReportHandler::new().render_report(&mut s, &with),
            };
            if res.is_err() {
                s = format!("{}: {}\n", diag.code, diag.message);
            }
            out.push_str(&s);
        }
        out
    }
}

impl Renderer {
    /// Warnings as one line per code (`warning[W0312]: MESSAGE (and 2 more like it; CHECK
    /// shows them)`, the message of the first), for commands whose point is not the analysis
    /// (`emit`, `synth`); `check` is the command that shows them, named by `check`. Errors and
    /// JSON output are rendered in full.
    pub fn render_summary(
        &self,
        diags: &Diagnostics,
        name: &str,
        text: &str,
        check: &str,
    ) -> String {
        if self.format == ErrorFormat::Json || diags.iter().any(Diagnostic::is_error) {
            return self.render(diags, name, text);
        }
        let mut codes: Vec<(crate::diag::Code, &Diagnostic, usize)> = Vec::new();
        for d in diags {
            match codes.iter_mut().find(|(c, _, _)| *c == d.code) {
                Some(entry) => entry.2 += 1,
                None => codes.push((d.code, d, 1)),
            }
        }
        let mut out = String::new();
        for (code, first, n) in codes {
            let more = match n {
                1 => String::new(),
                2 => "and 1 more like it; ".to_string(),
                n => format!("and {} more like it; ", n - 1),
            };
            let _ = writeln!(
                out,
                "warning[{code}]: {} ({more}`{check}` shows the details)",
                sanitize(&first.message)
            );
        }
        out
    }
}

/// Longest source line echoed under a diagnostic, in bytes.
pub const EXCERPT_LINE_MAX: usize = 400;

/// Whether `c` must not reach a terminal as it is: control characters other than line breaks
/// and tabs, and the bidi embedding, override and isolate characters.
fn unsafe_char(c: char) -> bool {
    (c.is_control() && !matches!(c, '\n' | '\t' | '\r'))
        || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// `s` with every unsafe character written as a `\u{..}` escape.
pub fn sanitize(s: &str) -> Cow<'_, str> {
    if !s.chars().any(unsafe_char) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if unsafe_char(c) {
            out.push_str(&c.escape_unicode().to_string());
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// A source as it is echoed: every unsafe character written as its `\u{..}` escape, with the
/// map between offsets in the original and in the shown text.
struct Shown {
    source: NamedSource<String>,
    original: String,
    /// For each escaped character: its offset in the original, the offset of its escape in
    /// the shown text, and the bytes the shown text has gained up to the escape's end.
    escapes: Vec<(usize, usize, usize)>,
}

impl Shown {
    fn new(name: &str, text: &str) -> Self {
        let mut shown = String::with_capacity(text.len());
        let mut escapes = Vec::new();
        for (i, c) in text.char_indices() {
            if unsafe_char(c) {
                let at = shown.len();
                shown.push_str(&c.escape_unicode().to_string());
                escapes.push((i, at, shown.len() - (i + c.len_utf8())));
            } else {
                shown.push(c);
            }
        }
        Self {
            source: NamedSource::new(name, shown),
            original: text.to_owned(),
            escapes,
        }
    }

    /// The shown offset of original offset `at`.
    fn shown(&self, at: usize) -> usize {
        let k = self.escapes.partition_point(|e| e.0 < at);
        k.checked_sub(1)
            .and_then(|k| self.escapes.get(k))
            .map_or(at, |e| at + e.2)
    }

    /// The original offset of shown offset `at` (an escaped character's own for a place
    /// inside its escape).
    fn original(&self, at: usize) -> usize {
        let k = self.escapes.partition_point(|e| e.1 < at);
        match k.checked_sub(1).and_then(|k| self.escapes.get(k)) {
            None => at,
            Some(&(orig, start, gained)) => {
                let end = self.source.inner()[start..]
                    .find('}')
                    .map_or(start, |i| start + i + 1);
                if at >= end { at - gained } else { orig }
            }
        }
    }
}

impl SourceCode for Shown {
    /// The shown text's lines; for a span read alone (miette's location line), the column is
    /// the original's, so `FILE:LINE:COLUMN` points into the file as it is.
    fn read_span<'a>(
        &'a self,
        span: &miette::SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn miette::SpanContents<'a> + 'a>, miette::MietteError> {
        let inner = self
            .source
            .read_span(span, context_lines_before, context_lines_after)?;
        if context_lines_before > 0 || context_lines_after > 0 || self.escapes.is_empty() {
            return Ok(inner);
        }
        let at = self.original(span.offset()).min(self.original.len());
        let line_start = self.original[..at].rfind('\n').map_or(0, |i| i + 1);
        Ok(Box::new(miette::MietteSpanContents::new_named(
            self.source.name().to_owned(),
            inner.data(),
            *inner.span(),
            inner.line(),
            at - line_start,
            inner.line_count(),
        )))
    }
}

/// The line (1-based), column (1-based, in characters) and byte range of the line holding
/// byte `at` of `text`.
fn line_of(text: &str, at: usize) -> (usize, usize, std::ops::Range<usize>) {
    let at = at.min(text.len());
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let end = text[at..].find('\n').map_or(text.len(), |i| at + i);
    let line = text.as_bytes()[..start]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1;
    let column = text
        .get(start..at)
        .map_or(at - start, |s| s.chars().count())
        + 1;
    (line, column, start..end)
}

/// A copy of `d` safe to print, and whether its source lines may be echoed (no labelled line
/// is longer than [`EXCERPT_LINE_MAX`]); when not, the labels' places move into the help.
fn prepare(d: &Diagnostic, text: &str) -> (Diagnostic, bool) {
    let mut out = d.clone();
    out.message = sanitize(&d.message).into_owned();
    out.help = d.help.as_deref().map(|h| sanitize(h).into_owned());
    for l in &mut out.labels {
        l.text = sanitize(&l.text).into_owned();
    }
    let places: Vec<(usize, usize, bool)> = d
        .labels
        .iter()
        .filter(|l| l.span.start <= text.len())
        .map(|l| {
            let (line, column, range) = line_of(text, l.span.start);
            (line, column, range.len() > EXCERPT_LINE_MAX)
        })
        .collect();
    if !places.iter().any(|p| p.2) {
        return (out, true);
    }
    let at: Vec<String> = places
        .iter()
        .zip(&out.labels)
        .map(|((line, column, _), l)| format!("line {line}, column {column}: {}", l.text))
        .collect();
    let note = format!("at {} (the line is too long to show)", at.join("; "));
    out.help = Some(match out.help {
        Some(h) => format!("{h}\n{note}"),
        None => note,
    });
    out.labels.clear();
    (out, false)
}

/// Every diagnostic of `diags` as a JSON value (the objects `--error-format json` prints), for
/// documents that carry their diagnostics (`check --format json` on an invalid file).
pub fn json_values(diags: &Diagnostics, name: &str, text: &str) -> Vec<serde_json::Value> {
    diags
        .iter()
        .filter_map(|d| serde_json::from_str(&json(d, name, text)).ok())
        .collect()
}

/// One diagnostic as a JSON object, in the layout of miette's JSON handler (`filename` only
/// when there is a label; a label's text only when not empty), but with every string escaped by
/// `serde_json`: control characters in a message stay valid JSON. A label's span carries its
/// 1-based `line` and `column` (in characters) in `text` besides the byte offset.
fn json(d: &Diagnostic, name: &str, text: &str) -> String {
    let q = json_string;
    let severity = match d.severity {
        crate::diag::Severity::Advice => "advice",
        crate::diag::Severity::Warning => "warning",
        crate::diag::Severity::Error => "error",
    };
    let mut out = format!(
        "{{\"message\": {},\"code\": {},\"severity\": \"{severity}\",\"causes\": [],",
        q(&d.message),
        q(&format!("mtlc::{}", d.code))
    );
    if let Some(h) = &d.help {
        let _ = write!(out, "\"help\": {},", q(h));
    }
    if !d.labels.is_empty() {
        let _ = write!(out, "\"filename\": {},", q(name));
    }
    out.push_str("\"labels\": [");
    for (i, l) in d.labels.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push('{');
        if !l.text.is_empty() {
            let _ = write!(out, "\"label\": {},", q(&l.text));
        }
        let (line, column, _) = line_of(text, l.span.start);
        let _ = write!(
            out,
            "\"span\": {{\"offset\": {},\"length\": {},\"line\": {line},\"column\": {column}}}}}",
            l.span.start,
            l.span.end.saturating_sub(l.span.start)
        );
    }
    out.push_str("],\"related\": []}");
    out
}

/// `s` as a JSON string: `serde_json` escapes the quote, the backslash and U+0000–U+001F;
/// DEL, the C1 controls and the bidi characters (valid JSON, but live on a terminal) are
/// escaped as `\uXXXX` too.
fn json_string(s: &str) -> String {
    let quoted = serde_json::to_string(s).unwrap_or_else(|_| "\"\"".to_string());
    if !quoted.chars().any(unsafe_char) {
        return quoted;
    }
    let mut out = String::with_capacity(quoted.len() + 8);
    for c in quoted.chars() {
        if unsafe_char(c) {
            let _ = write!(out, "\\u{:04x}", u32::from(c));
        } else {
            out.push(c);
        }
    }
    out
}

/// A diagnostic paired with the source it points into.
struct WithSource<'a> {
    diag: &'a Diagnostic,
    source: Option<&'a Shown>,
}

impl fmt::Debug for WithSource<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.diag, f)
    }
}

impl fmt::Display for WithSource<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self.diag, f)
    }
}

impl std::error::Error for WithSource<'_> {}

impl miette::Diagnostic for WithSource<'_> {
    fn code<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        miette::Diagnostic::code(self.diag)
    }

    fn severity(&self) -> Option<miette::Severity> {
        miette::Diagnostic::severity(self.diag)
    }

    fn help<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        miette::Diagnostic::help(self.diag)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        miette::Diagnostic::labels(self.diag)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        if self.diag.labels.is_empty() {
            return None;
        }
        self.source.map(|s| s as &dyn SourceCode)
    }
}
