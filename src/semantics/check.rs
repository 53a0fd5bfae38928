//! Trace checking: the verdict of each spec of a mission over a recorded trace.
//!
//! Consumes: a [`Mission`] (formulas already free of `service`) and a [`Trace`] (or [`Samples`]
//! with their times). Produces a [`TraceReport`]: per spec the verdict at index 0 (strongly
//! satisfied / undetermined / strongly violated), the robustness pair, the index at which the
//! verdict was fixed and, for a violation, a witness. It renders as text
//! ([`TraceReport::render_text`]) and serialises to JSON.
//!
//! The fixed index is the smallest k such that the prefix y⁰…y^k already has the final verdict.
//! Strong satisfaction can only appear and weak satisfaction only disappear as a prefix grows
//! (both are monotone in H), so the predicate "prefix k has the final verdict" is monotone in k
//! and a galloping search (k = 0, 1, 3, 7, …, then bisection) finds it with O(log k)
//! evaluations of prefixes of length O(k).

use std::fmt::Write as _;

use super::atoms::Samples;
use super::eval::{Evaluator, Robustness, Verdict, ser_f64};
use super::progress::formula_text;
use super::trace::Trace;
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::{Bound, FormulaId, FormulaKind, Mission, Spec};

/// The result of checking a trace against a mission's specs.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TraceReport {
    /// Number of samples H + 1.
    pub samples: usize,
    /// One entry per checked spec, in source order.
    pub specs: Vec<SpecReport>,
}

/// The result for one spec.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SpecReport {
    /// The spec's name.
    pub name: String,
    /// The verdict at index 0 over the whole trace.
    pub verdict: Verdict,
    /// The robustness pair at index 0.
    pub robustness: Robustness,
    /// Smallest k whose prefix y⁰…y^k has the final verdict (`None` for an empty trace).
    pub fixed_at: Option<usize>,
    /// Time of sample `fixed_at`, when the trace has times.
    #[serde(serialize_with = "ser_opt_f64")]
    pub fixed_time: Option<f64>,
    /// For a violation: where it shows.
    pub witness: Option<Witness>,
}

/// Where a violation shows.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Witness {
    /// Position (0-based) of the violated top-level conjunct, if the spec is a conjunction.
    pub conjunct: Option<usize>,
    /// Text of the violated formula (the conjunct, or the whole spec).
    pub formula: String,
    /// The time index at which it fails: for `G` the first index of its window where the operand
    /// is strongly violated, otherwise the index at which the violation was fixed.
    pub index: usize,
    /// Time of sample `index`, when the trace has times and `index ≤ H`.
    #[serde(serialize_with = "ser_opt_f64")]
    pub time: Option<f64>,
}

fn ser_opt_f64<S: serde::Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(x) => ser_f64(x, s),
        None => s.serialize_none(),
    }
}

/// Checks `trace` against the spec called `spec`, or against every spec when `None`.
pub fn check_trace(
    mission: &Mission,
    trace: &Trace,
    spec: Option<&str>,
) -> Result<TraceReport, Diagnostics> {
    let specs = select(mission, spec)?;
    let samples = trace.samples(mission)?;
    check_samples(mission, &samples, Some(trace.time()), &specs).map_err(Diagnostics::from)
}

/// The specs to check: the one called `name`, or all.
pub fn select<'m>(mission: &'m Mission, name: Option<&str>) -> Result<Vec<&'m Spec>, Diagnostics> {
    match name {
        None => Ok(mission.specs.iter().collect()),
        Some(n) => mission.spec(n).map(|s| vec![s]).ok_or_else(|| {
            let names: Vec<String> = mission
                .specs
                .iter()
                .map(|s| format!("`{}`", s.name.value))
                .collect();
            let help = if names.is_empty() {
                "the mission declares no spec".to_string()
            } else {
                format!("the mission declares {}", names.join(", "))
            };
            Diagnostics::from(
                Diagnostic::error(
                    codes::E0508_UNKNOWN_SPEC,
                    format!("the mission has no spec `{n}`"),
                )
                .with_help(help),
            )
        }),
    }
}

/// Checks `samples` (with their `times`, if known) against `specs`.
pub fn check_samples(
    mission: &Mission,
    samples: &Samples,
    times: Option<&[f64]>,
    specs: &[&Spec],
) -> Result<TraceReport, Diagnostic> {
    let ev = Evaluator::new(&mission.formulas, &mission.regions, samples);
    let time_of = |k: usize| times.and_then(|t| t.get(k).copied());
    let mut out = Vec::with_capacity(specs.len());
    for spec in specs {
        let verdict = ev.verdict(spec.root)?;
        let robustness = ev.robustness(spec.root)?;
        let fixed_at = fixed_index(mission, samples, spec.root, verdict)?;
        let witness = if verdict == Verdict::Violated {
            Some(witness(
                mission,
                &ev,
                spec.root,
                fixed_at.unwrap_or(0),
                &time_of,
            )?)
        } else {
            None
        };
        out.push(SpecReport {
            name: spec.name.value.clone(),
            verdict,
            robustness,
            fixed_at,
            fixed_time: fixed_at.and_then(time_of),
            witness,
        });
    }
    Ok(TraceReport {
        samples: samples.len(),
        specs: out,
    })
}

/// Smallest k such that the prefix y⁰…y^k has the verdict `last` (the whole trace's).
pub fn fixed_index(
    mission: &Mission,
    samples: &Samples,
    root: FormulaId,
    last: Verdict,
) -> Result<Option<usize>, Diagnostic> {
    let n = samples.len();
    if n == 0 {
        return Ok(None);
    }
    if last == Verdict::Undetermined {
        return Ok(Some(0));
    }
    let holds = |k: usize| -> Result<bool, Diagnostic> {
        let prefix = samples.prefix(k + 1);
        let v = Evaluator::new(&mission.formulas, &mission.regions, &prefix).verdict(root)?;
        Ok(v == last)
    };
    let mut lo = 0usize;
    let mut hi = 0usize;
    while !holds(hi)? {
        lo = hi + 1;
        if hi >= n - 1 {
            return Err(super::atoms::bug(
                "the final verdict does not hold on the whole trace".to_string(),
            ));
        }
        hi = (hi * 2 + 1).min(n - 1);
    }
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if holds(mid)? {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    Ok(Some(hi))
}

fn witness(
    mission: &Mission,
    ev: &Evaluator<'_>,
    root: FormulaId,
    fixed: usize,
    time_of: &dyn Fn(usize) -> Option<f64>,
) -> Result<Witness, Diagnostic> {
    let f = &mission.formulas;
    let (conjunct, failing) = match f.kind(root) {
        FormulaKind::And(cs) => {
            let mut found = None;
            for (i, c) in cs.iter().enumerate() {
                if ev.verdict(*c)? == Verdict::Violated {
                    found = Some((Some(i), *c));
                    break;
                }
            }
            found.unwrap_or((None, root))
        }
        _ => (None, root),
    };
    let index = match f.kind(failing) {
        FormulaKind::Always { interval, body } => {
            let s = ev.verdicts(*body)?;
            let last = s.values().len();
            let hi = match interval.hi {
                Bound::Finite(h) => (h as usize).min(last),
                Bound::Unbounded => last,
            };
            (interval.lo as usize..=hi.max(interval.lo as usize))
                .find(|j| s.at(*j) == Verdict::Violated)
                .unwrap_or(fixed)
        }
        _ => fixed,
    };
    Ok(Witness {
        conjunct,
        formula: formula_text(mission, f, failing),
        index,
        time: time_of(index),
    })
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else if x > 0.0 {
        "inf".to_string()
    } else {
        "-inf".to_string()
    }
}

fn at_time(index: usize, t: Option<f64>) -> String {
    match t {
        Some(t) => format!("index {index} (t = {} s)", num(t)),
        None => format!("index {index}"),
    }
}

impl TraceReport {
    /// A human-readable summary, one block per spec.
    pub fn render_text(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "trace: {} samples", self.samples);
        for s in &self.specs {
            let what = match s.verdict {
                Verdict::Satisfied => "strongly satisfied",
                Verdict::Undetermined => "undetermined (weakly satisfied only)",
                Verdict::Violated => "strongly violated",
            };
            let _ = write!(
                out,
                "spec `{}`: {what}, robustness strong {} weak {}",
                s.name,
                num(s.robustness.strong),
                num(s.robustness.weak)
            );
            if let Some(k) = s.fixed_at {
                let _ = write!(out, ", fixed at {}", at_time(k, s.fixed_time));
            }
            out.push('\n');
            if let Some(w) = &s.witness {
                let which = w
                    .conjunct
                    .map_or_else(String::new, |c| format!("conjunct {} ", c + 1));
                let _ = writeln!(
                    out,
                    "  witness: {which}`{}` fails at {}",
                    w.formula,
                    at_time(w.index, w.time)
                );
            }
        }
        out
    }
}
