//! Reading traces from CSV text and binding their columns to a mission's signals.
//!
//! Consumes: CSV text (see `docs/trace-format.md`): a header naming the columns, then one row per
//! sample; a `time` column in seconds, strictly increasing. Produces: a [`Trace`] (cells kept as
//! spans into the text) and, for a mission, the [`Samples`] its atoms read. Every defect is a
//! [`Diagnostic`] whose label points into the CSV text, so it renders with the CSV as source.
//!
//! Column names: `relay.<output>` for the relay's outputs, `<explorer>.<output>` for an
//! explorer's true position, `<explorer>.est.<output>` for its estimate, `<signal>` for a plain
//! signal. Columns the mission does not read are ignored (their cells are never parsed).

use std::collections::{BTreeMap, BTreeSet};

use super::atoms::{self, Samples};
use crate::diag::{Diagnostic, Diagnostics, Span, codes};
use crate::ir::{Mission, SignalRef};

/// A parsed CSV trace: header names and cell spans, numbers parsed on demand.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    text: String,
    header: Vec<(String, Span)>,
    header_line: Span,
    /// Cell spans, row by row; every row has `header.len()` cells.
    rows: Vec<Vec<Span>>,
    /// Line number (1-based) of each row.
    lines: Vec<usize>,
    time: Vec<f64>,
}

impl Trace {
    /// Parses CSV text; checks the shape, the `time` column and the uniqueness of names.
    pub fn parse(text: &str) -> Result<Trace, Diagnostic> {
        let mut lines = Vec::new();
        let mut start = 0;
        for (no, raw) in text.split_inclusive('\n').enumerate() {
            let body = raw.trim_end_matches(['\n', '\r']);
            if !body.trim().is_empty() {
                lines.push((no + 1, start, body));
            }
            start += raw.len();
        }
        let Some(&(_, hstart, hbody)) = lines.first() else {
            return Err(Diagnostic::error(
                codes::E0501_EMPTY_TRACE,
                "the trace has no header line",
            )
            .with_label(
                Span::new(0, text.len()),
                "expected a header such as `time,relay.x`",
            )
            .with_help("the first line names the columns, see docs/trace-format.md"));
        };
        let header: Vec<(String, Span)> = cells(hbody, hstart)
            .into_iter()
            .map(|sp| (text[sp.start..sp.end].to_string(), sp))
            .collect();
        let header_line = Span::new(hstart, hstart + hbody.len());
        let mut seen: BTreeMap<&str, Span> = BTreeMap::new();
        for (name, sp) in &header {
            if let Some(first) = seen.insert(name.as_str(), *sp) {
                return Err(Diagnostic::error(
                    codes::E0507_DUPLICATE_COLUMN,
                    format!("column `{name}` appears twice in the trace header"),
                )
                .with_label(*sp, "second occurrence")
                .with_label(first, "first occurrence")
                .with_help("rename or remove one of the columns"));
            }
        }
        let mut rows = Vec::with_capacity(lines.len().saturating_sub(1));
        let mut numbers = Vec::with_capacity(lines.len().saturating_sub(1));
        for &(no, lstart, body) in &lines[1..] {
            let row = cells(body, lstart);
            if row.len() != header.len() {
                return Err(Diagnostic::error(
                    codes::E0503_RAGGED_ROW,
                    format!(
                        "line {no} has {} cells but the header has {}",
                        row.len(),
                        header.len()
                    ),
                )
                .with_label(Span::new(lstart, lstart + body.len()), "this row")
                .with_help("every row needs one cell per header column"));
            }
            rows.push(row);
            numbers.push(no);
        }
        let mut trace = Trace {
            text: text.to_string(),
            header,
            header_line,
            rows,
            lines: numbers,
            time: Vec::new(),
        };
        let col = trace
            .column_index("time")
            .ok_or_else(|| trace.missing("time", "the sample times"))?;
        let time = trace.parse_column(col)?;
        for (i, w) in time.windows(2).enumerate() {
            if w[1] <= w[0] {
                let sp = trace.rows[i + 1][col];
                return Err(Diagnostic::error(
                    codes::E0506_TIME_NOT_INCREASING,
                    format!(
                        "time on line {} is not after the previous sample",
                        trace.lines[i + 1]
                    ),
                )
                .with_label(sp, format!("{} follows {}", w[1], w[0]))
                .with_help("the `time` column must be strictly increasing"));
            }
        }
        trace.time = time;
        Ok(trace)
    }

    /// Number of samples (data rows).
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the trace has no data row.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The sample times in seconds.
    pub fn time(&self) -> &[f64] {
        &self.time
    }

    /// The column names in header order.
    pub fn columns(&self) -> impl Iterator<Item = &str> {
        self.header.iter().map(|(n, _)| n.as_str())
    }

    /// The CSV text (the source the diagnostics' spans point into).
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The values of column `name`, parsed and checked.
    pub fn values(&self, name: &str) -> Result<Vec<f64>, Diagnostic> {
        let col = self
            .column_index(name)
            .ok_or_else(|| self.missing(name, "this column"))?;
        self.parse_column(col)
    }

    /// The [`Samples`] of every signal the mission's atoms read.
    pub fn samples(&self, mission: &Mission) -> Result<Samples, Diagnostics> {
        let mut wanted = BTreeSet::new();
        for atom in mission.formulas.atoms() {
            wanted.extend(atoms::signals_of(&atom.kind, &mission.regions));
        }
        let mut samples = Samples::new(self.len());
        let mut errors = Diagnostics::new();
        for sig in wanted {
            let name = column_name(mission, sig);
            match name.and_then(|n| self.values(&n)) {
                Ok(v) => {
                    if let Err(e) = samples.insert(sig, v) {
                        errors.push(e);
                    }
                }
                Err(e) => errors.push(e),
            }
        }
        if errors.is_empty() {
            Ok(samples)
        } else {
            Err(errors)
        }
    }

    fn column_index(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|(n, _)| n == name)
    }

    fn missing(&self, name: &str, what: &str) -> Diagnostic {
        Diagnostic::error(
            codes::E0502_MISSING_COLUMN,
            format!("the trace has no column `{name}`"),
        )
        .with_label(self.header_line, format!("header lacks `{name}`"))
        .with_help(format!(
            "add a `{name}` column holding {what} (see docs/trace-format.md)"
        ))
    }

    fn parse_column(&self, col: usize) -> Result<Vec<f64>, Diagnostic> {
        let name = &self.header[col].0;
        let mut out = Vec::with_capacity(self.rows.len());
        for (row, no) in self.rows.iter().zip(&self.lines) {
            let sp = row[col];
            let cell = &self.text[sp.start..sp.end];
            let v: f64 = cell.parse().map_err(|_| {
                Diagnostic::error(
                    codes::E0504_NOT_A_NUMBER,
                    format!("cell `{cell}` of column `{name}` on line {no} is not a number"),
                )
                .with_label(sp, "expected a decimal number")
                .with_help("cells are numbers such as `1.5`, `-2` or `3e-4`")
            })?;
            if !v.is_finite() {
                return Err(Diagnostic::error(
                    codes::E0505_NON_FINITE,
                    format!("cell `{cell}` of column `{name}` on line {no} is not finite"),
                )
                .with_label(sp, "NaN and infinities are not allowed")
                .with_help("write a finite number or drop the sample"));
            }
            out.push(v);
        }
        Ok(out)
    }
}

/// The spans of the comma-separated cells of `line` (starting at byte `start`), trimmed.
fn cells(line: &str, start: usize) -> Vec<Span> {
    let mut out = Vec::new();
    let mut offset = start;
    for cell in line.split(',') {
        let lead = cell.len() - cell.trim_start().len();
        let trimmed = cell.trim();
        let s = offset + lead;
        out.push(Span::new(s, s + trimmed.len()));
        offset += cell.len() + 1;
    }
    out
}

/// The CSV column holding `sig` for `mission` (see the module docs).
pub fn column_name(mission: &Mission, sig: SignalRef) -> Result<String, Diagnostic> {
    let unknown = |what: String| atoms::bug(format!("signal {what} does not exist in the mission"));
    let output = |outs: &[crate::ir::Spanned<String>], k: usize| {
        outs.get(k)
            .map(|o| o.value.clone())
            .ok_or_else(|| unknown(format!("output {k}")))
    };
    match sig {
        SignalRef::Relay(k) => {
            let relay = mission
                .relay
                .as_ref()
                .ok_or_else(|| unknown("relay".to_string()))?;
            Ok(format!("relay.{}", output(&relay.model.outputs, k)?))
        }
        SignalRef::Est(e, k) | SignalRef::True(e, k) => {
            let x = mission
                .explorers
                .get(e.index())
                .ok_or_else(|| unknown(format!("explorer {}", e.0)))?;
            let model = mission
                .models
                .get(x.model.index())
                .ok_or_else(|| unknown(format!("model {}", x.model.0)))?;
            let out = output(&model.outputs, k)?;
            Ok(if matches!(sig, SignalRef::Est(..)) {
                format!("{}.est.{out}", x.name.value)
            } else {
                format!("{}.{out}", x.name.value)
            })
        }
        SignalRef::Plain(id) => mission
            .signals
            .get(id.index())
            .map(|s| s.name.value.clone())
            .ok_or_else(|| unknown(format!("plain signal {}", id.0))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn underlined(text: &str, d: &Diagnostic) -> String {
        let sp = d.labels[0].span;
        text[sp.start..sp.end].to_string()
    }

    #[test]
    fn parses_header_rows_and_time() {
        let text = "time, x ,note\n0,1.5,a\r\n0.5,-2,b\n\n1,3e-1,c\n";
        let t = Trace::parse(text).unwrap();
        assert_eq!(t.len(), 3);
        assert_eq!(t.time(), [0.0, 0.5, 1.0]);
        assert_eq!(t.values("x").unwrap(), [1.5, -2.0, 0.3]);
        assert_eq!(t.columns().collect::<Vec<_>>(), ["time", "x", "note"]);
        let err = t.values("note").unwrap_err();
        assert_eq!(err.code, codes::E0504_NOT_A_NUMBER);
        assert_eq!(underlined(text, &err), "a");
    }

    #[test]
    fn defects_are_labelled_in_the_csv() {
        let cases: [(&str, codes::Code, &str); 6] = [
            ("", codes::E0501_EMPTY_TRACE, ""),
            ("x\n1\n", codes::E0502_MISSING_COLUMN, "x"),
            ("time,x\n0,1\n1\n", codes::E0503_RAGGED_ROW, "1"),
            ("time,x\n0,1\nzz,2\n", codes::E0504_NOT_A_NUMBER, "zz"),
            (
                "time,x\n0,1\n1,2\n1,3\n",
                codes::E0506_TIME_NOT_INCREASING,
                "1",
            ),
            ("time,x,x\n0,1,2\n", codes::E0507_DUPLICATE_COLUMN, "x"),
        ];
        for (text, code, under) in cases {
            let err = Trace::parse(text).unwrap_err();
            assert_eq!(err.code, code, "{text:?}");
            assert_eq!(underlined(text, &err), under, "{text:?}");
            assert!(err.help.is_some());
            assert!(err.message.contains("line") || code != codes::E0504_NOT_A_NUMBER);
        }
        let t = Trace::parse("time,x\n0,NaN\n1,inf\n").unwrap();
        let err = t.values("x").unwrap_err();
        assert_eq!(err.code, codes::E0505_NON_FINITE);
        assert!(err.message.contains("line 2"), "{}", err.message);
        let err = Trace::parse("time\nnan\n").unwrap_err();
        assert_eq!(err.code, codes::E0505_NON_FINITE);
    }

    #[test]
    fn header_only_is_an_empty_trace() {
        let t = Trace::parse("time,x\n").unwrap();
        assert!(t.is_empty());
        assert!(t.values("x").unwrap().is_empty());
    }
}
