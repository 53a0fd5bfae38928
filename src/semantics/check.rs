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
use super::eval::{Evaluator, Robustness, Verdict};
use super::progress::progress;
use super::trace::Trace;
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::{Bound, FormulaId, FormulaKind, Mission, Spec, print};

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
    #[serde(serialize_with = "crate::ir::print::ser_opt_number")]
    pub fixed_time: Option<f64>,
    /// For a violation: where it shows.
    pub witness: Option<Witness>,
}

/// Where a violation shows.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Witness {
    /// Position of the violated top-level conjunct, if the spec is a conjunction: 1-based, as in
    /// the text (`conjunct 2`) and in E0603's `conjunct 2 of 3`, so JSON and text give one number.
    pub conjunct: Option<usize>,
    /// Text of the violated formula (the conjunct, or the whole spec).
    pub formula: String,
    /// The time index at which it fails: for `G` the first index of its window where the operand
    /// is strongly violated, otherwise the index at which the violation was fixed.
    pub index: usize,
    /// Time of sample `index`, when the trace has times and `index ≤ H`.
    #[serde(serialize_with = "crate::ir::print::ser_opt_number")]
    pub time: Option<f64>,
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

/// The text of `mtlc debug progress --trace t.csv --at ℓ`: for each selected spec, [φ]^ℓ_0 from
/// the first ℓ + 1 samples (all of them when the trace is shorter), one line per spec.
pub fn debug_progress(
    mission: &Mission,
    trace: &Trace,
    spec: Option<&str>,
    at: usize,
) -> Result<String, Diagnostics> {
    let specs = select(mission, spec)?;
    let samples = trace.samples(mission)?;
    let history = samples.prefix(at.saturating_add(1));
    let mut out = String::new();
    let _ = writeln!(
        out,
        "history: {} of {} samples",
        history.len(),
        samples.len()
    );
    for s in specs {
        let r = progress(&mission.formulas, &mission.regions, &history, s.root)?;
        let _ = writeln!(out, "spec `{}`: {}", s.name.value, r.to_text(mission));
    }
    Ok(out)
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
                    found = Some((Some(i + 1), *c));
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
        formula: print::formula(mission, failing),
        index,
        time: time_of(index),
    })
}

fn num(x: f64) -> String {
    if x == 0.0 {
        // Also −0 (a negated tie), which `{x}` would print with its sign.
        "0".to_string()
    } else if x.is_finite() {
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
                    .map_or_else(String::new, |c| format!("conjunct {c} "));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::Span;
    use crate::ir::{AtomKind, Cmp, Interval, Origin, Signal, SignalId, SignalRef, Spanned};

    fn mission() -> Mission {
        let mut m = Mission::default();
        for name in ["x", "y"] {
            m.signals.push(Signal {
                name: Spanned::new(name.to_string(), Span::default()),
            });
        }
        let f = &mut m.formulas;
        let sp = Span::default();
        let atom = |f: &mut crate::ir::Formulas, s: u32, cmp, rhs| {
            let a = f.add_atom(
                AtomKind::Linear {
                    terms: vec![(SignalRef::Plain(SignalId(s)), 1.0)],
                    cmp,
                    rhs,
                },
                sp,
            );
            f.add(FormulaKind::Atom(a), sp, Origin::Direct)
        };
        let x_pos = atom(f, 0, Cmp::Gt, 0.0);
        let y_big = atom(f, 1, Cmp::Ge, 1.0);
        let g = f.add(
            FormulaKind::Always {
                interval: Interval::unbounded(0),
                body: x_pos,
            },
            sp,
            Origin::Direct,
        );
        let ev = f.add(
            FormulaKind::Eventually {
                interval: Interval::bounded(0, 2),
                body: y_big,
            },
            sp,
            Origin::Direct,
        );
        let both = f.add(FormulaKind::And(vec![ev, g]), sp, Origin::Direct);
        for (name, root) in [("reach", ev), ("safe", both)] {
            m.specs.push(Spec {
                name: Spanned::new(name.to_string(), sp),
                root,
                span: sp,
            });
        }
        m
    }

    const CSV: &str = "time,x,y,extra\n0,1,0,a\n0.5,1,1,b\n1,2,0,c\n1.5,-1,0,d\n2,3,0,e\n";

    #[test]
    fn reports_verdicts_fixed_indices_and_witnesses() {
        let m = mission();
        let t = Trace::parse(CSV).unwrap();
        let r = check_trace(&m, &t, None).unwrap();
        assert_eq!(r.samples, 5);
        let reach = &r.specs[0];
        assert_eq!(reach.verdict, Verdict::Satisfied);
        assert_eq!(reach.fixed_at, Some(1), "y >= 1 first at index 1");
        assert_eq!(reach.fixed_time, Some(0.5));
        assert_eq!(reach.robustness.strong, 0.0, "a tie at y = 1");
        let safe = &r.specs[1];
        assert_eq!(safe.verdict, Verdict::Violated);
        assert_eq!(safe.fixed_at, Some(3));
        let w = safe.witness.as_ref().unwrap();
        assert_eq!((w.conjunct, w.index, w.time), (Some(2), 3, Some(1.5)));
        assert_eq!(w.formula, "G x > 0");
        let text = r.render_text();
        assert!(text.contains("spec `safe`: strongly violated"), "{text}");
        assert!(text.contains("witness: conjunct 2 `G x > 0` fails at index 3"));
        let json = serde_json::to_string(&r).unwrap();
        assert!(json.contains("\"verdict\":\"violated\""), "{json}");
        assert!(json.contains("\"conjunct\":2"), "{json}");
        assert!(json.contains("\"strong\":\"-inf\""), "{json}");
    }

    #[test]
    fn undetermined_is_fixed_at_zero_and_unknown_specs_are_errors() {
        let m = mission();
        let t = Trace::parse("time,x,y\n0,1,0\n1,1,0\n").unwrap();
        let r = check_trace(&m, &t, Some("reach")).unwrap();
        assert_eq!(r.specs.len(), 1);
        assert_eq!(r.specs[0].verdict, Verdict::Undetermined);
        assert_eq!(r.specs[0].fixed_at, Some(0));
        let err = check_trace(&m, &t, Some("nope")).unwrap_err();
        let d = err.iter().next().unwrap();
        assert_eq!(d.code, codes::E0508_UNKNOWN_SPEC);
        assert!(d.help.as_deref().unwrap().contains("`reach`, `safe`"));
    }

    #[test]
    fn debug_progress_prints_residuals() {
        let m = mission();
        let t = Trace::parse(CSV).unwrap();
        let text = debug_progress(&m, &t, Some("safe"), 0).unwrap();
        assert_eq!(
            text,
            "history: 1 of 5 samples\nspec `safe`: F@1..2 {y >= 1} & G@1 {x > 0}\n"
        );
        let text = debug_progress(&m, &t, None, 99).unwrap();
        assert!(text.contains("spec `safe`: false"), "{text}");
    }

    #[test]
    fn missing_columns_are_all_reported() {
        let m = mission();
        let t = Trace::parse("time,z\n0,1\n").unwrap();
        let err = check_trace(&m, &t, None).unwrap_err();
        let codes: Vec<_> = err.iter().map(|d| d.code).collect();
        assert_eq!(codes, [codes::E0502_MISSING_COLUMN; 2]);
        assert!(err.iter().any(|d| d.message.contains("`y`")));
    }
}
