//! Reading traces from CSV text and binding their columns to a mission's signals.
//!
//! Consumes: CSV text (see `docs/trace-format.md`) as one string or a byte stream: a header
//! naming the columns, then one row per sample; a `time` column in seconds, strictly increasing
//! and, when the mission has `Ts`, one sample every `Ts` seconds. Produces: a [`Trace`] and, for a
//! mission, the [`Samples`] its atoms read. Every defect is a [`Diagnostic`] whose label points
//! into the CSV text (byte offsets of the stream), so it renders with the CSV as source.
//!
//! The reader streams: one pass over the lines, each row's cells split in place, and only the
//! columns asked for ([`ReadOptions::columns`], e.g. [`Trace::for_mission`]) parsed into one
//! `Vec<f64>` each, so memory is 8 bytes per kept cell and nothing per row besides. Columns not
//! asked for are never parsed (they may hold text). Echoed cells are cut to
//! [`ECHO_MAX`] characters.
//!
//! Column names: `relay.<output>` for the relay's outputs, `<explorer>.<output>` for an
//! explorer's true position, `<explorer>.est.<output>` for its estimate, `<signal>` for a plain
//! signal, `relay.u.<input>` for a recorded relay input.

use std::collections::{BTreeMap, BTreeSet};
use std::io::BufRead;
use std::sync::Arc;

use super::atoms::{self, Samples};
use crate::diag::{Diagnostic, Diagnostics, Span, codes};
use crate::ir::print::short;
use crate::ir::{Mission, SignalRef};

/// Longest cell text a message quotes, in characters.
pub const ECHO_MAX: usize = 40;

/// Relative tolerance of the `time` column against `k·Ts`, as a fraction of `Ts`.
pub const PERIOD_TOLERANCE: f64 = 1e-3;

/// What [`Trace::read`] keeps and checks.
#[derive(Clone, Debug, Default)]
pub struct ReadOptions {
    /// The columns to parse (besides `time`); `None` parses every column.
    pub columns: Option<BTreeSet<String>>,
    /// The sampling period the `time` column must follow (the mission's `Ts`).
    pub period: Option<f64>,
}

/// A parsed CSV trace: the header, the sample times and the columns that were asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    header: Vec<(String, Span)>,
    header_line: Span,
    len: usize,
    time: Vec<f64>,
    /// Parsed columns by header index: the values, or the first cell that is not a finite number.
    /// Shared with the [`Samples`] made from them ([`Trace::samples`]: no copy).
    columns: BTreeMap<usize, Result<Arc<Vec<f64>>, Diagnostic>>,
}

/// A column being read.
struct Column {
    index: usize,
    name: String,
    values: Result<Vec<f64>, Diagnostic>,
}

impl Trace {
    /// Parses CSV text with every column kept and no period check.
    pub fn parse(text: &str) -> Result<Trace, Diagnostic> {
        Self::read(text.as_bytes(), &ReadOptions::default())
    }

    /// Reads `source` as the trace of `mission`: the columns its atoms read and the relay's
    /// recorded inputs (`relay.u.*`) are kept, and `time` must follow its `Ts` when it has one.
    pub fn for_mission(source: impl BufRead, mission: &Mission) -> Result<Trace, Diagnostic> {
        let mut columns = BTreeSet::new();
        for atom in mission.formulas.atoms() {
            for sig in atoms::signals_of(&atom.kind, &mission.regions) {
                if let Ok(name) = column_name(mission, sig) {
                    columns.insert(name);
                }
            }
        }
        if let Some(r) = &mission.relay {
            columns.extend(
                r.model
                    .inputs
                    .iter()
                    .map(|u| format!("relay.u.{}", u.value)),
            );
        }
        let opts = ReadOptions {
            columns: Some(columns),
            period: mission.params.ts.as_ref().map(|t| t.value),
        };
        Self::read(source, &opts)
    }

    /// Reads CSV from `source` in one pass; checks the shape, the `time` column (increasing,
    /// and on the period if one is given), the uniqueness of names and the UTF-8 of each line.
    pub fn read(source: impl BufRead, opts: &ReadOptions) -> Result<Trace, Diagnostic> {
        let mut lines = Lines::new(source);
        let Some(head) = Header::read(&mut lines)? else {
            return Err(no_header(lines.offset));
        };
        let mut kept: Vec<Column> = head
            .names
            .iter()
            .enumerate()
            .filter(|(i, (n, _))| {
                *i != head.time_col && opts.columns.as_ref().is_none_or(|c| c.contains(n))
            })
            .map(|(i, (n, _))| Column {
                index: i,
                name: n.clone(),
                values: Ok(Vec::new()),
            })
            .collect();
        let mut clock = Clock::new(opts.period);
        while let Some((no, start, body)) = lines.next_line()? {
            let mut next = 0usize;
            let t = head.scan_row(no, start, body, |i, text, cell| {
                while let Some(c) = kept.get_mut(next) {
                    if c.index > i {
                        break;
                    }
                    if c.index == i
                        && let Ok(values) = &mut c.values
                    {
                        match parse_cell(text, &c.name, no, cell) {
                            Ok(v) => values.push(v),
                            Err(d) => c.values = Err(d),
                        }
                    }
                    next += 1;
                }
                Ok(())
            })?;
            clock.tick(t, no)?;
        }
        // The columns grew by doubling: give the slack back (up to half of each column) before
        // the checker allocates its own tables beside them.
        let mut time = clock.times;
        time.shrink_to_fit();
        let columns = kept
            .into_iter()
            .map(|mut c| {
                if let Ok(v) = &mut c.values {
                    v.shrink_to_fit();
                }
                (c.index, c.values.map(Arc::new))
            })
            .collect();
        Ok(Trace {
            header: head.names,
            header_line: head.line,
            len: clock.len,
            time,
            columns,
        })
    }

    /// Number of samples (data rows).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the trace has no data row.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The sample times in seconds.
    pub fn time(&self) -> &[f64] {
        &self.time
    }

    /// The column names in header order.
    pub fn columns(&self) -> impl Iterator<Item = &str> {
        self.header.iter().map(|(n, _)| n.as_str())
    }

    /// E0502 for the column `name` the header lacks: a header name close to it is underlined
    /// as its likely misspelling, else the header line is.
    fn missing_column(&self, name: &str) -> Diagnostic {
        let names = self.header.iter().map(|(n, _)| n.as_str());
        match crate::lower::did_you_mean(name, names) {
            Some(close) => {
                let at = self
                    .header
                    .iter()
                    .find(|(n, _)| n == close)
                    .map_or(self.header_line, |(_, sp)| *sp);
                Diagnostic::error(
                    codes::E0502_MISSING_COLUMN,
                    format!("the trace has no column `{name}`"),
                )
                .with_label(at, format!("did you mean `{name}`?"))
                .with_help(format!(
                    "rename the column `{}` to `{name}` (see docs/trace-format.md)",
                    echo(close)
                ))
            }
            None => Diagnostic::error(
                codes::E0502_MISSING_COLUMN,
                format!("the trace has no column `{name}`"),
            )
            .with_label(self.header_line, format!("header lacks `{name}`"))
            .with_help(format!(
                "add a `{name}` column with one value per sample (see docs/trace-format.md)"
            )),
        }
    }

    /// The values of column `name`: E0502 if the header lacks it, E0504/E0505 for its first
    /// bad cell; a column that was not asked for when reading is a bug of the caller.
    pub fn values(&self, name: &str) -> Result<Vec<f64>, Diagnostic> {
        self.shared(name).map(|v| v.as_ref().clone())
    }

    /// [`Trace::values`] without a copy (the `time` column excepted).
    fn shared(&self, name: &str) -> Result<Arc<Vec<f64>>, Diagnostic> {
        if name == "time" {
            return Ok(Arc::new(self.time.clone()));
        }
        let col = self
            .header
            .iter()
            .position(|(n, _)| n == name)
            .ok_or_else(|| self.missing_column(name))?;
        match self.columns.get(&col) {
            Some(Ok(v)) => Ok(Arc::clone(v)),
            Some(Err(d)) => Err(d.clone()),
            None => Err(atoms::bug(format!("trace column `{name}` was not read"))),
        }
    }

    /// The [`Samples`] of every signal the mission's atoms read (every missing or bad column
    /// reported).
    pub fn samples(&self, mission: &Mission) -> Result<Samples, Diagnostics> {
        let mut wanted = BTreeSet::new();
        for atom in mission.formulas.atoms() {
            wanted.extend(atoms::signals_of(&atom.kind, &mission.regions));
        }
        let mut samples = Samples::new(self.len());
        let mut errors = Diagnostics::new();
        for sig in wanted {
            let name = column_name(mission, sig);
            match name.and_then(|n| self.shared(&n)) {
                Ok(v) => {
                    if let Err(e) = samples.insert_shared(sig, v) {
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
}

/// A diagnostic from a stream whose text is not kept: its labels are moved onto the one line
/// they point into, which comes with it (`None` when it has no label in the stream).
#[derive(Clone, Debug, PartialEq)]
pub struct Located {
    /// The diagnostic, its labels relative to `line`.
    pub diagnostic: Diagnostic,
    /// The line's number (1-based) and text (invalid UTF-8 replaced).
    pub line: Option<Box<(usize, String)>>,
}

impl From<Diagnostic> for Located {
    fn from(diagnostic: Diagnostic) -> Self {
        Located {
            diagnostic,
            line: None,
        }
    }
}

/// A trace read row by row, for monitoring a stream: the header when created, then one sample
/// per [`Rows::next_row`]. Only the columns asked for are parsed, and every defect (a missing
/// column, a bad cell, a ragged row, a time off the clock) is reported as soon as its line is
/// read, with the same codes and byte-offset labels as [`Trace::read`]. Nothing is kept per row.
pub struct Rows<R> {
    lines: Lines<R>,
    head: Header,
    /// For every header column: its slot in a row, when asked for.
    slots: Vec<Option<usize>>,
    names: Vec<String>,
    clock: Clock,
    /// The last row's `time` cell, as written.
    time_text: String,
}

impl<R: BufRead> Rows<R> {
    /// Reads the header of `source`; rows will hold `columns` in that order. E0501 without a
    /// header, E0502 for a missing `time` or a missing column of `columns`, E0507 for a name
    /// given twice; `period` is the mission's `Ts`, which `time` must follow.
    pub fn new(source: R, columns: &[String], period: Option<f64>) -> Result<Self, Located> {
        let mut lines = Lines::new(source);
        let head = match Header::read(&mut lines) {
            Ok(Some(h)) => h,
            Ok(None) => return Err(lines.locate(no_header(lines.offset))),
            Err(d) => return Err(lines.locate(d)),
        };
        let mut slots = vec![None; head.names.len()];
        for (slot, name) in columns.iter().enumerate() {
            match head.names.iter().position(|(n, _)| n == name) {
                Some(i) => slots[i] = Some(slot),
                None => return Err(lines.locate(missing(&head.line, name, "this column"))),
            }
        }
        let mut clock = Clock::new(period);
        clock.keep = false;
        Ok(Self {
            lines,
            head,
            slots,
            names: columns.to_vec(),
            clock,
            time_text: String::new(),
        })
    }

    /// Reads the next sample into `row` (one value per column asked for, in that order) and
    /// returns its time, or `None` at the end of the stream.
    pub fn next_row(&mut self, row: &mut [f64]) -> Result<Option<f64>, Located> {
        self.read_row(row).map_err(|d| self.lines.locate(d))
    }

    fn read_row(&mut self, row: &mut [f64]) -> Result<Option<f64>, Diagnostic> {
        if row.len() != self.names.len() {
            return Err(atoms::bug(format!(
                "a row of {} cells for {} columns",
                row.len(),
                self.names.len()
            )));
        }
        let Some((no, start, body)) = self.lines.next_line()? else {
            return Ok(None);
        };
        let (slots, names, time_col) = (&self.slots, &self.names, self.head.time_col);
        let time_text = &mut self.time_text;
        let t = self.head.scan_row(no, start, body, |i, text, cell| {
            if let Some(Some(slot)) = slots.get(i) {
                row[*slot] = parse_cell(text, &names[*slot], no, cell)?;
            }
            if i == time_col {
                time_text.clear();
                time_text.push_str(text);
            }
            Ok(())
        })?;
        self.clock.tick(t, no)?;
        t.map(|(v, _)| Some(v))
            .ok_or_else(|| atoms::bug(format!("line {no} has no time cell")))
    }

    /// The `time` cell of the last row read, as written (trimmed).
    pub fn time_text(&self) -> &str {
        &self.time_text
    }

    /// Samples read so far.
    pub fn len(&self) -> usize {
        self.clock.len
    }

    /// Whether no sample has been read yet.
    pub fn is_empty(&self) -> bool {
        self.clock.len == 0
    }

    /// The reader underneath (e.g. to see whether its buffer is drained).
    pub fn get_ref(&self) -> &R {
        &self.lines.source
    }
}

/// The lines of a CSV stream with their byte offsets and 1-based numbers; blank lines skipped.
struct Lines<R> {
    source: R,
    buf: Vec<u8>,
    /// Bytes read so far.
    offset: usize,
    /// Lines read so far.
    no: usize,
}

impl<R: BufRead> Lines<R> {
    fn new(source: R) -> Self {
        Self {
            source,
            buf: Vec::new(),
            offset: 0,
            no: 0,
        }
    }

    /// `d` with its labels moved onto the last line read (labels elsewhere are dropped).
    fn locate(&self, mut d: Diagnostic) -> Located {
        if d.labels.is_empty() || self.no == 0 {
            return d.into();
        }
        let start = self.offset - self.buf.len();
        let text = String::from_utf8_lossy(&self.buf)
            .trim_end_matches(['\n', '\r'])
            .to_string();
        d.labels.retain(|l| l.span.start >= start);
        for l in &mut d.labels {
            let mut a = (l.span.start - start).min(text.len());
            let mut b = l.span.end.saturating_sub(start).clamp(a, text.len());
            while !text.is_char_boundary(a) {
                a -= 1;
            }
            while !text.is_char_boundary(b) {
                b += 1;
            }
            l.span = Span::new(a, b);
        }
        Located {
            diagnostic: d,
            line: Some(Box::new((self.no, text))),
        }
    }

    /// The next non-blank line as (line number, start offset, text without its line end).
    fn next_line(&mut self) -> Result<Option<(usize, usize, &str)>, Diagnostic> {
        loop {
            self.buf.clear();
            let offset = self.offset;
            let n = self.source.read_until(b'\n', &mut self.buf).map_err(|e| {
                Diagnostic::error(
                    codes::E0501_EMPTY_TRACE,
                    format!("the trace cannot be read: {e}"),
                )
                .with_label(Span::new(offset, offset), "reading stopped here")
                .with_help("check that the file is readable")
            })?;
            if n == 0 {
                return Ok(None);
            }
            self.no += 1;
            self.offset += n;
            // Blank: only ASCII whitespace (the common case, no UTF-8 pass), or valid UTF-8
            // that trims to nothing.
            let blank = self.buf.iter().all(u8::is_ascii_whitespace)
                || (!self.buf.is_ascii()
                    && std::str::from_utf8(&self.buf).is_ok_and(|l| l.trim().is_empty()));
            if !blank {
                break;
            }
        }
        let (no, start) = (self.no, self.offset - self.buf.len());
        let line = std::str::from_utf8(&self.buf).map_err(|e| {
            let at = start + e.valid_up_to();
            Diagnostic::error(
                codes::E0109_NOT_UTF8,
                format!("line {no} of the trace is not UTF-8 text"),
            )
            .with_label(Span::new(at, at + 1), "invalid byte")
            .with_help("save the trace as UTF-8")
        })?;
        Ok(Some((no, start, line.trim_end_matches(['\n', '\r']))))
    }
}

/// The header of a trace: its names with their spans, the line's span and the `time` column.
struct Header {
    names: Vec<(String, Span)>,
    line: Span,
    time_col: usize,
}

impl Header {
    /// The first non-blank line as the header (`None` for a stream without one).
    fn read<R: BufRead>(lines: &mut Lines<R>) -> Result<Option<Header>, Diagnostic> {
        let Some((_, start, body)) = lines.next_line()? else {
            return Ok(None);
        };
        // A UTF-8 byte-order mark before the header (spreadsheets write one) is skipped.
        let (body, start) = match (start, body.strip_prefix('\u{feff}')) {
            (0, Some(rest)) => (rest, '\u{feff}'.len_utf8()),
            _ => (body, start),
        };
        let (names, line) = header_of(body, start)?;
        let time_col = names
            .iter()
            .position(|(n, _)| n == "time")
            .ok_or_else(|| missing(&line, "time", "the sample times"))?;
        Ok(Some(Header {
            names,
            line,
            time_col,
        }))
    }

    /// Walks the cells of data line `no` (at byte `start`): `cell(i, text, span)` for each, the
    /// row's `time` parsed on the way; E0503 when the count differs from the header's.
    fn scan_row(
        &self,
        no: usize,
        start: usize,
        body: &str,
        mut cell: impl FnMut(usize, &str, Span) -> Result<(), Diagnostic>,
    ) -> Result<Option<(f64, Span)>, Diagnostic> {
        let mut count = 0usize;
        let mut t = None;
        for (i, sp) in cell_spans(body, start).enumerate() {
            count += 1;
            let text = &body[sp.start - start..sp.end - start];
            if i == self.time_col {
                t = Some((parse_cell(text, "time", no, sp)?, sp));
            }
            cell(i, text, sp)?;
        }
        if count != self.names.len() {
            return Err(Diagnostic::error(
                codes::E0503_RAGGED_ROW,
                format!(
                    "line {no} has {count} cells but the header has {}",
                    self.names.len()
                ),
            )
            .with_label(Span::new(start, start + body.len()), "this row")
            .with_help("every row needs one cell per header column"));
        }
        Ok(t)
    }
}

/// The checks of the `time` column: strictly increasing and, with a period, on t₀ + k·Ts.
struct Clock {
    period: Option<f64>,
    first: Option<f64>,
    prev: Option<f64>,
    /// Samples seen.
    len: usize,
    /// Every sample time, when kept ([`Trace::read`]).
    times: Vec<f64>,
    keep: bool,
}

impl Clock {
    fn new(period: Option<f64>) -> Self {
        Self {
            period,
            first: None,
            prev: None,
            len: 0,
            times: Vec::new(),
            keep: true,
        }
    }

    /// Counts one sample with time `t` (at its cell's span), read on line `no`.
    fn tick(&mut self, t: Option<(f64, Span)>, no: usize) -> Result<(), Diagnostic> {
        if let Some((v, sp)) = t {
            if let Some(prev) = self.prev
                && v <= prev
            {
                return Err(Diagnostic::error(
                    codes::E0506_TIME_NOT_INCREASING,
                    format!("time on line {no} is not after the previous sample"),
                )
                .with_label(sp, format!("{v} follows {prev}"))
                .with_help("the `time` column must be strictly increasing"));
            }
            if let (Some(ts), Some(t0)) = (self.period, self.first) {
                let len = self.len;
                let expected = t0 + len as f64 * ts;
                if (v - expected).abs() > PERIOD_TOLERANCE * ts {
                    return Err(Diagnostic::error(
                        codes::E0509_TIME_NOT_ON_PERIOD,
                        format!(
                            "sample {len} on line {no} is at t = {} s, but with Ts = {} s it should be at {} s",
                            short(v),
                            short(ts),
                            short(expected)
                        ),
                    )
                    .with_label(sp, format!("expected {}", short(expected)))
                    .with_help(
                        "the mission's intervals count samples of `Ts` seconds: record one sample every `Ts`, or set `Ts` to the trace's period",
                    ));
                }
            }
            self.first.get_or_insert(v);
            self.prev = Some(v);
            if self.keep {
                self.times.push(v);
            }
        }
        self.len += 1;
        Ok(())
    }
}

fn no_header(len: usize) -> Diagnostic {
    Diagnostic::error(codes::E0501_EMPTY_TRACE, "the trace has no header line")
        .with_label(
            Span::new(0, len),
            "expected a header such as `time,relay.x`",
        )
        .with_help("the first line names the columns, see docs/trace-format.md")
}

/// The header line's names (trimmed) and span; E0507 for a name given twice.
fn header_of(body: &str, start: usize) -> Result<(Vec<(String, Span)>, Span), Diagnostic> {
    let header: Vec<(String, Span)> = cell_spans(body, start)
        .map(|sp| (body[sp.start - start..sp.end - start].to_string(), sp))
        .collect();
    let mut seen: BTreeMap<&str, Span> = BTreeMap::new();
    for (name, sp) in &header {
        if let Some(first) = seen.insert(name.as_str(), *sp) {
            return Err(Diagnostic::error(
                codes::E0507_DUPLICATE_COLUMN,
                format!("column `{}` appears twice in the trace header", echo(name)),
            )
            .with_label(*sp, "second occurrence")
            .with_label(first, "first occurrence")
            .with_help("rename or remove one of the columns"));
        }
    }
    let line = Span::new(start, start + body.len());
    Ok((header, line))
}

fn missing(header_line: &Span, name: &str, what: &str) -> Diagnostic {
    Diagnostic::error(
        codes::E0502_MISSING_COLUMN,
        format!("the trace has no column `{name}`"),
    )
    .with_label(*header_line, format!("header lacks `{name}`"))
    .with_help(format!(
        "add a `{name}` column holding {what} (see docs/trace-format.md)"
    ))
}

/// `text` cut to [`ECHO_MAX`] characters (with `…` when cut).
fn echo(text: &str) -> String {
    match text.char_indices().nth(ECHO_MAX) {
        Some((at, _)) => format!("{}…", &text[..at]),
        None => text.to_string(),
    }
}

/// The cell `text` (at `sp`, on line `no`, of column `name`) as a finite number.
fn parse_cell(text: &str, name: &str, no: usize, sp: Span) -> Result<f64, Diagnostic> {
    let v: f64 = text.parse().map_err(|_| {
        Diagnostic::error(
            codes::E0504_NOT_A_NUMBER,
            format!(
                "cell `{}` of column `{}` on line {no} is not a number",
                echo(text),
                echo(name)
            ),
        )
        .with_label(sp, "expected a decimal number")
        .with_help("cells are numbers such as `1.5`, `-2` or `3e-4`")
    })?;
    if !v.is_finite() {
        return Err(Diagnostic::error(
            codes::E0505_NON_FINITE,
            format!(
                "cell `{}` of column `{}` on line {no} is not finite",
                echo(text),
                echo(name)
            ),
        )
        .with_label(sp, "NaN and infinities are not allowed")
        .with_help("write a finite number or drop the sample"));
    }
    Ok(v)
}

/// The spans of the comma-separated cells of `line` (starting at byte `start`), trimmed.
fn cell_spans(line: &str, start: usize) -> impl Iterator<Item = Span> + '_ {
    let mut offset = start;
    line.split(',').map(move |cell| {
        let lead = cell.len() - cell.trim_start().len();
        let s = offset + lead;
        offset += cell.len() + 1;
        Span::new(s, s + cell.trim().len())
    })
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
    fn time_must_follow_the_period() {
        let opts = |ts| ReadOptions {
            columns: None,
            period: Some(ts),
        };
        let text = "time,x\n0,1\n1,2\n2,3\n";
        assert!(Trace::read(text.as_bytes(), &opts(1.0)).is_ok());
        let err = Trace::read(text.as_bytes(), &opts(0.5)).unwrap_err();
        assert_eq!(err.code, codes::E0509_TIME_NOT_ON_PERIOD);
        assert_eq!(underlined(text, &err), "1");
        assert!(
            err.message.contains("sample 1 on line 3"),
            "{}",
            err.message
        );
        // Six decimals of k * 0.1 stay within the tolerance; an offset start is fine.
        let rounded = "time,x\n5.000000,1\n5.100000,1\n5.200000,1\n5.300000,1\n";
        assert!(Trace::read(rounded.as_bytes(), &opts(0.1)).is_ok());
        let tiny = "time,x\n0,1\n1e-7,1\n2e-7,1\n";
        assert!(Trace::read(tiny.as_bytes(), &opts(1e-7)).is_ok());
    }

    #[test]
    fn only_the_columns_asked_for_are_parsed_and_echoes_are_cut() {
        let opts = ReadOptions {
            columns: Some(["x".to_string()].into_iter().collect()),
            period: None,
        };
        let long = "y".repeat(10_000);
        let text = format!("time,x,note\n0,1,{long}\n1,{long},b\n");
        let t = Trace::read(text.as_bytes(), &opts).unwrap();
        assert_eq!(t.len(), 2);
        let err = t.values("x").unwrap_err();
        assert_eq!(err.code, codes::E0504_NOT_A_NUMBER);
        assert!(err.message.len() < 120, "{}", err.message);
        assert!(
            err.message
                .contains(&format!("`{}…`", "y".repeat(ECHO_MAX)))
        );
        assert_eq!(
            underlined(&text, &err),
            long,
            "the label still spans the whole cell"
        );
        assert_eq!(t.values("note").unwrap_err().code, codes::E0000_BUG);
        assert_eq!(t.values("z").unwrap_err().code, codes::E0502_MISSING_COLUMN);
    }

    #[test]
    fn lines_that_are_not_utf8_are_reported() {
        let bytes = b"time,x\n0,1\n1,\xff\n";
        let err = Trace::read(&bytes[..], &ReadOptions::default()).unwrap_err();
        assert_eq!(err.code, codes::E0109_NOT_UTF8);
        assert_eq!(err.labels[0].span.start, 13);
    }

    #[test]
    fn header_only_is_an_empty_trace() {
        let t = Trace::parse("time,x\n").unwrap();
        assert!(t.is_empty());
        assert!(t.values("x").unwrap().is_empty());
    }
}
