//! Rendering diagnostics through miette, with the source attached once per file.

use std::fmt;
use std::io::IsTerminal;

use miette::{
    GraphicalReportHandler, GraphicalTheme, JSONReportHandler, NamedSource,
    NarratableReportHandler, SourceCode,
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
        let source = NamedSource::new(name, text.to_string());
        let mut out = String::new();
        for d in diags {
            let with = WithSource {
                diag: d,
                source: &source,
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
                ErrorFormat::Plain => NarratableReportHandler::new().render_report(&mut s, &with),
                ErrorFormat::Json => {
                    let r = JSONReportHandler::new().render_report(&mut s, &with);
                    s.push('\n');
                    r
                }
            };
            if res.is_err() {
                s = format!("{}: {}\n", d.code, d.message);
            }
            out.push_str(&s);
        }
        out
    }
}

/// A diagnostic paired with the source it points into.
struct WithSource<'a> {
    diag: &'a Diagnostic,
    source: &'a NamedSource<String>,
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
        (!self.diag.labels.is_empty()).then_some(self.source as &dyn SourceCode)
    }
}
