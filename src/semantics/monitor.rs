//! Online monitoring: the verdict of specs at every index of a growing trace, each reported once.
//!
//! Consumes: an [`ir::Mission`](crate::ir::Mission) (formulas free of `service`), the specs to
//! monitor, and samples appended one row at a time (one value per signal the specs read, in
//! [`Monitor::columns`] order) or read from a CSV stream ([`monitor_csv`]). Produces
//! [`Decided`] rows: for each index j, in index order, the verdict of every spec at j, i.e.
//! (y, j) ⊨ φ over the trace seen so far, reported as soon as it is strongly satisfied or
//! strongly violated for every spec (by monotonicity in the trace length it then never
//! changes), and at [`Monitor::finish`] for the indices still undetermined.
//!
//! There is no second semantics: a poll runs the offline [`Evaluator`] over the retained
//! samples, from the oldest undecided index b to the newest k. The operators look only forward
//! (F, G, U with intervals in [0, ∞); a spec with a past operator is refused, E0513), so the verdict at j ≥ b over y^b…y^k is the verdict at j
//! over y⁰…y^k. The property test in `tests/semantics.rs` checks the streamed verdicts against
//! the offline evaluator at every index, for every way of cutting the stream into polls.
//!
//! Memory: for a bounded formula (necessary length L(φ) finite) every index j ≤ k − L(φ) is
//! decided after a poll at k (its windows lie inside the trace), so at most L(φ) samples stay
//! retained, plus the rows appended since the last poll: memory is O(L(φ)), whatever the trace
//! length. An unbounded formula keeps every sample from its oldest undecided index on (for
//! `G p` while p holds, the whole stream), and each poll re-evaluates those; [`Monitor::due`]
//! spaces polls once that tail is long, so that the total work stays linear in the samples read.

use std::io::{self, BufReader, Read, Write};

use super::atoms::{self, Samples, bug};
use super::eval::{Evaluator, Verdict};
use super::trace::{Located, Rows, column_name};
use crate::analysis::horizon::{Horizon, necessary_length};
use crate::diag::{Diagnostic, codes};
use crate::ir::{FormulaId, Formulas, Mission, Region, SignalRef, Spec};

/// Decided indices of one poll: `first`, `first + 1`, … with one verdict per spec each.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Decided {
    /// The first index reported.
    pub first: usize,
    /// Number of specs (verdicts per index).
    pub specs: usize,
    /// Row-major: the verdict of spec s at index `first + i` is `verdicts[i * specs + s]`.
    pub verdicts: Vec<Verdict>,
}

impl Decided {
    /// Number of indices reported.
    pub fn len(&self) -> usize {
        self.verdicts.len().checked_div(self.specs).unwrap_or(0)
    }

    /// Whether no index is reported.
    pub fn is_empty(&self) -> bool {
        self.verdicts.is_empty()
    }

    /// (index, one verdict per spec) for every reported index, in order.
    pub fn rows(&self) -> impl Iterator<Item = (usize, &[Verdict])> + '_ {
        self.verdicts
            .chunks(self.specs.max(1))
            .enumerate()
            .map(|(i, v)| (self.first + i, v))
    }
}

/// An online monitor of one or more specs of a mission (see the module docs).
#[derive(Clone, Debug)]
pub struct Monitor {
    formulas: Formulas,
    regions: Vec<Region>,
    roots: Vec<FormulaId>,
    names: Vec<String>,
    signals: Vec<SignalRef>,
    columns: Vec<String>,
    length: Horizon,
    /// Retained samples per signal; index `base` is at offset `head` of every column.
    data: Vec<Vec<f64>>,
    head: usize,
    base: usize,
    /// Samples held (from `base` on).
    held: usize,
    /// Rows appended since the last evaluation.
    pending: usize,
    /// Most samples ever retained at once.
    peak: usize,
}

impl Monitor {
    /// A monitor of `specs` of `mission` (whose `service` the analysis has expanded).
    pub fn new(mission: &Mission, specs: &[&Spec]) -> Result<Monitor, Diagnostic> {
        let mut signals = Vec::new();
        let roots: Vec<FormulaId> = specs.iter().map(|s| s.root).collect();
        for spec in specs {
            let past = mission
                .formulas
                .post_order(&[spec.root])
                .into_iter()
                .find(|id| mission.formulas.kind(*id).is_past());
            if let Some(id) = past {
                return Err(Diagnostic::error(
                    codes::E0513_PAST_NOT_MONITORED,
                    format!(
                        "spec `{}` looks back in time, which the online monitor does not support",
                        spec.name.value
                    ),
                )
                .with_label(mission.formulas.node(id).span, "a past-time operator")
                .with_help(
                    "the monitor forgets decided samples; check the recorded trace with `mtlc check --trace` instead",
                ));
            }
        }
        for id in mission.formulas.post_order(&roots) {
            if let crate::ir::FormulaKind::Atom(a) = mission.formulas.kind(id) {
                signals.extend(atoms::signals_of(
                    &mission.formulas.atom(*a).kind,
                    &mission.regions,
                ));
            }
        }
        signals.sort();
        signals.dedup();
        let columns = signals
            .iter()
            .map(|s| column_name(mission, *s))
            .collect::<Result<Vec<_>, _>>()?;
        let length = roots.iter().fold(Horizon::Finite(0), |acc, r| {
            acc.max(necessary_length(&mission.formulas, *r))
        });
        Ok(Monitor {
            formulas: mission.formulas.clone(),
            regions: mission.regions.clone(),
            roots,
            names: specs.iter().map(|s| s.name.value.clone()).collect(),
            data: vec![Vec::new(); signals.len()],
            signals,
            columns,
            length,
            head: 0,
            base: 0,
            held: 0,
            pending: 0,
            peak: 0,
        })
    }

    /// The names of the monitored specs, in verdict order.
    pub fn specs(&self) -> &[String] {
        &self.names
    }

    /// The trace columns a row holds, in order (names as in `docs/trace-format.md`).
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The largest necessary length L(φ) of the monitored specs.
    pub fn necessary_length(&self) -> Horizon {
        self.length
    }

    /// The most samples a poll leaves retained: L(φ) for bounded specs, `None` for unbounded.
    pub fn bound(&self) -> Option<u64> {
        match self.length {
            Horizon::Finite(l) => Some(l),
            Horizon::Unbounded => None,
        }
    }

    /// The oldest index not reported yet (= the number of indices reported).
    pub fn next_index(&self) -> usize {
        self.base
    }

    /// Samples appended so far.
    pub fn len(&self) -> usize {
        self.base + self.retained()
    }

    /// Whether no sample has been appended.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Samples held now (from [`Monitor::next_index`] on).
    pub fn retained(&self) -> usize {
        self.held
    }

    /// Most samples held at once so far (after an append, before the poll that follows).
    pub fn peak_retained(&self) -> usize {
        self.peak
    }

    /// Whether a poll now is worth its cost: some row was appended since the last one, and
    /// either at most [`Monitor::SMALL`] samples are held or the new rows are at least a quarter
    /// of those held (so a growing tail, which only unbounded formulas have, is re-read a
    /// bounded number of times and the total work stays linear).
    pub fn due(&self) -> bool {
        self.pending > 0
            && (self.retained() <= Self::SMALL || self.pending.saturating_mul(4) >= self.retained())
    }

    /// Samples held below which every poll is due (see [`Monitor::due`]).
    pub const SMALL: usize = 1 << 16;

    /// Appends one sample (one finite value per [`Monitor::columns`] entry) without evaluating.
    /// E0503 for a row of the wrong length, E0505 for a value that is not finite.
    pub fn append(&mut self, row: &[f64]) -> Result<(), Diagnostic> {
        if row.len() != self.signals.len() {
            return Err(Diagnostic::error(
                codes::E0503_RAGGED_ROW,
                format!(
                    "sample {} has {} values but the monitor reads {} columns",
                    self.len(),
                    row.len(),
                    self.signals.len()
                ),
            )
            .with_help(format!(
                "give one value per column, in this order: {}",
                self.column_list()
            )));
        }
        if let Some(k) = row.iter().position(|v| !v.is_finite()) {
            return Err(Diagnostic::error(
                codes::E0505_NON_FINITE,
                format!(
                    "value {} of column `{}` in sample {} is not finite",
                    row[k],
                    self.columns[k],
                    self.len()
                ),
            )
            .with_help("write a finite number or drop the sample"));
        }
        for (col, v) in self.data.iter_mut().zip(row) {
            col.push(*v);
        }
        self.pending += 1;
        self.held += 1;
        self.peak = self.peak.max(self.retained());
        Ok(())
    }

    /// Appends one sample and polls: the indices this sample decided (maybe none).
    pub fn push(&mut self, row: &[f64]) -> Result<Decided, Diagnostic> {
        self.append(row)?;
        self.poll()
    }

    /// Evaluates the retained samples and reports every index decided for all specs, oldest
    /// first, up to the first one still undetermined for some spec.
    pub fn poll(&mut self) -> Result<Decided, Diagnostic> {
        if self.pending == 0 {
            return Ok(self.decided(Vec::new()));
        }
        self.pending = 0;
        let signals = self.evaluate()?;
        let n = self.retained();
        let count = signals
            .iter()
            .map(|s| {
                s.iter()
                    .take(n)
                    .take_while(|v| **v != Verdict::Undetermined)
                    .count()
            })
            .min()
            .unwrap_or(n);
        let out = self.decided(interleave(&signals, count));
        self.drop_front(count);
        Ok(out)
    }

    /// Ends the stream: every index not reported yet with its verdict over the whole trace
    /// (undetermined where the trace is too short to decide).
    pub fn finish(mut self) -> Result<Decided, Diagnostic> {
        let signals = self.evaluate()?;
        let n = self.retained();
        let out = self.decided(interleave(&signals, n));
        self.drop_front(n);
        Ok(out)
    }

    fn decided(&self, verdicts: Vec<Verdict>) -> Decided {
        Decided {
            first: self.base,
            specs: self.roots.len(),
            verdicts,
        }
    }

    /// The verdict signal of every root over the retained samples (index 0 = `base`).
    fn evaluate(&self) -> Result<Vec<Vec<Verdict>>, Diagnostic> {
        let n = self.retained();
        let mut samples = Samples::new(n);
        for (sig, col) in self.signals.iter().zip(&self.data) {
            samples.insert(*sig, col[self.head..].to_vec())?;
        }
        let ev = Evaluator::new(&self.formulas, &self.regions, &samples);
        self.roots
            .iter()
            .map(|r| ev.verdicts(*r).map(|s| s.values().to_vec()))
            .collect()
    }

    /// Forgets the `count` oldest retained samples (the columns are compacted when at least
    /// half of them is forgotten, so each sample is moved O(1) times).
    fn drop_front(&mut self, count: usize) {
        self.base += count;
        self.held -= count;
        self.head += count;
        let len = self.data.first().map_or(0, Vec::len);
        if self.head * 2 >= len {
            for col in &mut self.data {
                col.drain(..self.head);
            }
            self.head = 0;
        }
    }

    fn column_list(&self) -> String {
        if self.columns.is_empty() {
            return "(none)".to_string();
        }
        self.columns
            .iter()
            .map(|c| format!("`{c}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The first `count` verdicts of every signal, row-major.
fn interleave(signals: &[Vec<Verdict>], count: usize) -> Vec<Verdict> {
    let mut out = Vec::with_capacity(count * signals.len());
    for i in 0..count {
        out.extend(signals.iter().map(|s| s[i]));
    }
    out
}

/// What [`monitor_csv`] saw.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StreamSummary {
    /// Samples read.
    pub samples: usize,
    /// Per spec: (satisfied, undetermined, violated) counts over all indices.
    pub counts: Vec<(usize, usize, usize)>,
    /// Most samples held at once.
    pub peak_retained: usize,
    /// Indices reported before the end of the stream (the rest came at the end).
    pub decided_online: usize,
}

/// Capacity of the stream's read buffer: one poll at most per buffer's worth of rows.
const READ_BUFFER: usize = 256 * 1024;

/// Monitors the CSV stream `source` (header first, see `docs/trace-format.md`) against
/// `specs` and writes `index,time,<spec>…` rows to `out` as the indices are decided, the
/// undetermined rest at the end. A poll happens whenever the read buffer is drained (no more
/// input is waiting) and [`Monitor::due`], and `out` is flushed after it, so a live stream gets
/// its verdicts as soon as its rows arrive (for a tail of more than [`Monitor::SMALL`] samples,
/// once a quarter more have arrived). The output depends
/// only on the input (not on how it arrives). Errors in the input stop the stream with the
/// diagnostic (its labels are byte offsets of the stream); rows written before stay written.
pub fn monitor_csv<R: Read>(
    source: R,
    mission: &Mission,
    specs: &[&Spec],
    out: &mut dyn Write,
) -> io::Result<Result<StreamSummary, Located>> {
    let mut monitor = match Monitor::new(mission, specs) {
        Ok(m) => m,
        Err(d) => return Ok(Err(d.into())),
    };
    let period = mission.params.ts.as_ref().map(|t| t.value);
    let reader = BufReader::with_capacity(READ_BUFFER, source);
    let mut rows = match Rows::new(reader, monitor.columns(), period) {
        Ok(r) => r,
        Err(d) => return Ok(Err(d)),
    };
    let mut header = String::from("index,time");
    for name in monitor.specs() {
        header.push(',');
        header.push_str(name);
    }
    writeln!(out, "{header}")?;
    let mut sink = Sink::new(out, specs.len());
    let mut row = vec![0.0; monitor.columns().len()];
    let mut decided_online = 0usize;
    loop {
        if rows.get_ref().buffer().is_empty() && monitor.due() {
            let d = match monitor.poll() {
                Ok(d) => d,
                Err(e) => return Ok(Err(e.into())),
            };
            decided_online += d.len();
            sink.write(&d)?;
            sink.out.flush()?;
        }
        match rows.next_row(&mut row) {
            Ok(Some(_)) => {
                sink.time(rows.time_text());
                if let Err(e) = monitor.append(&row) {
                    return Ok(Err(e.into()));
                }
            }
            Ok(None) => break,
            Err(e) => return Ok(Err(e)),
        }
    }
    let samples = monitor.len();
    let peak_retained = monitor.peak_retained();
    let d = match monitor.finish() {
        Ok(d) => d,
        Err(e) => return Ok(Err(e.into())),
    };
    sink.write(&d)?;
    Ok(Ok(StreamSummary {
        samples,
        counts: sink.counts,
        peak_retained,
        decided_online,
    }))
}

/// The output side of [`monitor_csv`]: the `time` texts of the indices not written yet (as the
/// input wrote them) and the verdict counts.
struct Sink<'o> {
    out: &'o mut dyn Write,
    /// Concatenated `time` texts; the pending one of index `base + i` starts at `starts[i]`.
    text: String,
    starts: std::collections::VecDeque<usize>,
    counts: Vec<(usize, usize, usize)>,
    line: Vec<u8>,
}

impl Sink<'_> {
    fn new(out: &mut dyn Write, specs: usize) -> Sink<'_> {
        Sink {
            out,
            text: String::new(),
            starts: std::collections::VecDeque::new(),
            counts: vec![(0, 0, 0); specs],
            line: Vec::new(),
        }
    }

    fn time(&mut self, t: &str) {
        self.starts.push_back(self.text.len());
        self.text.push_str(t);
    }

    /// Writes the rows of `d` in one write.
    fn write(&mut self, d: &Decided) -> io::Result<()> {
        self.line.clear();
        for (j, verdicts) in d.rows() {
            let start = self
                .starts
                .pop_front()
                .ok_or_else(|| io::Error::other(bug(format!("no time for index {j}")).message))?;
            let end = self.starts.front().copied().unwrap_or(self.text.len());
            push_decimal(&mut self.line, j);
            self.line.push(b',');
            self.line
                .extend_from_slice(&self.text.as_bytes()[start..end]);
            for (v, c) in verdicts.iter().zip(&mut self.counts) {
                match v {
                    Verdict::Satisfied => c.0 += 1,
                    Verdict::Undetermined => c.1 += 1,
                    Verdict::Violated => c.2 += 1,
                }
                self.line.push(b',');
                self.line.extend_from_slice(v.as_str().as_bytes());
            }
            self.line.push(b'\n');
        }
        // Forget the written texts once they are at least half of the store.
        if let Some(&first) = self.starts.front()
            && first * 2 >= self.text.len()
        {
            self.text.drain(..first);
            self.starts.iter_mut().for_each(|s| *s -= first);
        } else if self.starts.is_empty() {
            self.text.clear();
        }
        self.out.write_all(&self.line)
    }
}

/// Appends the decimal digits of `n`.
fn push_decimal(out: &mut Vec<u8>, mut n: usize) {
    let mut digits = [0u8; 20];
    let mut k = digits.len();
    loop {
        k -= 1;
        digits[k] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    out.extend_from_slice(&digits[k..]);
}
