//! Verdicts and robustness as signals: the value of a spec, and of sub-formulas the user names,
//! at every index j of a trace (`mtlc check --trace T --signal out.csv [--signal-of NAME]`).
//!
//! Consumes: a [`Mission`] (formulas free of `service`), the [`Samples`] of a trace with their
//! times, the checked specs and the `--signal-of` selectors. Produces a [`SignalTable`]: per
//! target its verdict at every j ∈ 0..=H, i.e. whether (y, j) ⊨_S φ and (y, j) ⊨_W φ over the
//! whole trace, and its robustness pair (ρ_S, ρ_W) at j; and the table's CSV text.
//!
//! There is no second semantics: the table is the offline [`Evaluator`]'s signals, which are
//! already computed for every index at once (one backward sweep per node, sliding-window
//! extrema for bounded `F`/`G`/`U`, see [`super::eval`]). [`Evaluator::verdicts_of`] and
//! [`Evaluator::robustness_of`] evaluate the union of the targets' nodes once, so a named
//! sub-formula costs nothing its spec did not already compute. The dispatch over the operators
//! is the evaluator's exhaustive `match` on [`FormulaKind`]: a new operator is a compile error
//! there, not a silently missing case here.
//!
//! Selectors (see `docs/cli.md`): `NAME` is a `let` declaration (or a checked spec), `NAME.K`
//! the K-th top-level conjunct of the checked spec or `let` `NAME` (1-based, as the witness and
//! E0603 count them), and `K` the same for the only checked spec. A formula that is not a
//! conjunction has one top-level conjunct, itself.

use std::fmt::Write as _;
use std::io::{self, Write};

use super::atoms::Samples;
use super::eval::{Evaluator, Robustness, Signal, Verdict};
use crate::diag::{Diagnostic, Span, codes};
use crate::ir::{FormulaId, FormulaKind, Mission, Spec, print};

/// One signal of the table: a spec, a `let` or a top-level conjunct.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Target {
    /// Its name in the CSV header: the spec's or the `let`'s name, or `SPEC.K`.
    pub name: String,
    /// Its formula.
    pub root: FormulaId,
}

/// The specs' targets followed by those the selectors name, each once (a repeated selector, or
/// one naming a checked spec, adds nothing). A bad selector gives its position in `selectors`
/// and an E0510 (unknown name) or E0511 (conjunct out of range, or `K` with several specs)
/// error whose label spans the selector in its own text, so it renders against that text.
pub fn targets(
    mission: &Mission,
    specs: &[&Spec],
    selectors: &[String],
) -> Result<Vec<Target>, (usize, Diagnostic)> {
    let mut out: Vec<Target> = specs
        .iter()
        .map(|s| Target {
            name: s.name.value.clone(),
            root: s.root,
        })
        .collect();
    for (i, sel) in selectors.iter().enumerate() {
        let t = resolve(mission, specs, sel).map_err(|d| (i, d))?;
        let unexpanded = mission
            .formulas
            .post_order(&[t.root])
            .into_iter()
            .any(|id| matches!(mission.formulas.kind(id), FormulaKind::Service(_)));
        if unexpanded {
            return Err((
                i,
                Diagnostic::error(
                    codes::E0510_UNKNOWN_SIGNAL,
                    format!("`--signal-of {sel}`: `{}` uses `service`, and no checked spec does", t.name),
                )
                .with_label(whole(sel), "its `service` is not expanded")
                .with_help("`service` is expanded (with the dwell-time bounds) only for the specs that use it; check such a spec"),
            ));
        }
        if !out.iter().any(|o| o.name == t.name) {
            out.push(t);
        }
    }
    Ok(out)
}

fn whole(text: &str) -> Span {
    Span::new(0, text.len())
}

fn resolve(mission: &Mission, specs: &[&Spec], sel: &str) -> Result<Target, Diagnostic> {
    let (spec, number, at) = match sel.rsplit_once('.') {
        Some((s, k)) if !s.is_empty() && !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()) => {
            (Some(s), k, s.len() + 1)
        }
        _ if !sel.is_empty() && sel.bytes().all(|b| b.is_ascii_digit()) => (None, sel, 0),
        _ => return named(mission, specs, sel),
    };
    let (owner, root) = match spec {
        Some(name) => specs
            .iter()
            .map(|s| (&s.name.value, s.root))
            .chain(mission.lets.iter().map(|l| (&l.name.value, l.root)))
            .find(|(n, _)| *n == name)
            .ok_or_else(|| {
                Diagnostic::error(
                    codes::E0510_UNKNOWN_SIGNAL,
                    format!("`--signal-of {sel}`: no checked spec or `let` is called `{name}`"),
                )
                .with_label(Span::new(0, name.len()), "not a checked spec or a `let`")
                .with_help(spec_list(specs))
            })?,
        None => match specs {
            [one] => (&one.name.value, one.root),
            _ => {
                return Err(Diagnostic::error(
                    codes::E0511_BAD_CONJUNCT,
                    format!(
                        "`--signal-of {sel}`: a bare conjunct number needs exactly one checked spec, and {} are checked",
                        specs.len()
                    ),
                )
                .with_label(whole(sel), "which spec's conjunct?")
                .with_help(format!(
                    "write `SPEC.{sel}` ({}), or check one spec with `--spec`",
                    spec_list(specs)
                )));
            }
        },
    };
    let conjuncts: Vec<FormulaId> = match mission.formulas.kind(root) {
        FormulaKind::And(cs) => cs.clone(),
        _ => vec![root],
    };
    let k = number.parse::<usize>().unwrap_or(0);
    match k.checked_sub(1).and_then(|i| conjuncts.get(i)) {
        Some(root) => Ok(Target {
            name: format!("{owner}.{k}"),
            root: *root,
        }),
        None => Err(Diagnostic::error(
            codes::E0511_BAD_CONJUNCT,
            format!(
                "`--signal-of {sel}`: `{owner}` has {} top-level conjunct{}",
                conjuncts.len(),
                if conjuncts.len() == 1 { "" } else { "s" }
            ),
        )
        .with_label(Span::new(at, sel.len()), "no such conjunct")
        .with_help(format!(
            "conjuncts are counted from 1 to {} (`{owner}` = {})",
            conjuncts.len(),
            print::formula(mission, root)
        ))),
    }
}

fn named(mission: &Mission, specs: &[&Spec], sel: &str) -> Result<Target, Diagnostic> {
    if let Some(l) = mission.lets.iter().find(|l| l.name.value == sel) {
        return Ok(Target {
            name: sel.to_string(),
            root: l.root,
        });
    }
    if let Some(s) = specs.iter().find(|s| s.name.value == sel) {
        return Ok(Target {
            name: sel.to_string(),
            root: s.root,
        });
    }
    let lets = mission.lets.iter().map(|l| l.name.value.as_str());
    let help = match crate::lower::did_you_mean(sel, lets.clone()) {
        Some(s) => format!("did you mean `{s}`?"),
        None => {
            let all: Vec<String> = lets.map(|l| format!("`{l}`")).collect();
            if all.is_empty() {
                "the mission declares no `let`; name a top-level conjunct by its number, e.g. `--signal-of 1`".to_string()
            } else {
                format!(
                    "the `let`s are {}; a top-level conjunct is named by its number, e.g. `--signal-of 1`",
                    all.join(", ")
                )
            }
        }
    };
    Err(Diagnostic::error(
        codes::E0510_UNKNOWN_SIGNAL,
        format!("`--signal-of {sel}`: the mission has no `let` called `{sel}`"),
    )
    .with_label(whole(sel), "not a `let` of the mission")
    .with_help(help))
}

fn spec_list(specs: &[&Spec]) -> String {
    let names: Vec<String> = specs
        .iter()
        .map(|s| format!("`{}`", s.name.value))
        .collect();
    format!("the checked specs are {}", names.join(", "))
}

/// The verdict and robustness signals of some targets over one trace.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalTable {
    /// The targets, in column order.
    pub targets: Vec<Target>,
    /// Per target, the verdict at every index.
    pub verdicts: Vec<Signal<Verdict>>,
    /// Per target, the robustness pair at every index.
    pub robustness: Vec<Signal<Robustness>>,
}

/// Evaluates `targets` over `samples`: two passes over the union of their nodes, one for the
/// verdicts and one for the robustness pair.
pub fn signals(
    mission: &Mission,
    samples: &Samples,
    targets: Vec<Target>,
) -> Result<SignalTable, Diagnostic> {
    let roots: Vec<FormulaId> = targets.iter().map(|t| t.root).collect();
    let ev = Evaluator::new(&mission.formulas, &mission.regions, samples);
    let verdicts = ev.verdicts_of(&roots)?;
    let robustness = ev.robustness_of(&roots)?;
    Ok(SignalTable {
        targets,
        verdicts,
        robustness,
    })
}

/// Bytes of CSV text gathered before each write.
const WRITE_BLOCK: usize = 1 << 16;

impl SignalTable {
    /// Writes the table as CSV: the header `index,time` and four columns per target `NAME`
    /// (`NAME.strong` and `NAME.weak`: 1 if (y, j) ⊨_S φ resp. (y, j) ⊨_W φ, else 0;
    /// `NAME.rho_strong` and `NAME.rho_weak`: ρ_S and ρ_W at j), then one row per sample
    /// j ∈ 0..=H. Numbers are in their shortest round-trip form ([`print::push_number`]; ±∞ as
    /// `inf`, `-inf`), so identical inputs give identical bytes. `times` holds one time per
    /// sample.
    pub fn write_csv(&self, times: &[f64], out: &mut dyn Write) -> io::Result<()> {
        let mut buf = String::from("index,time");
        for t in &self.targets {
            for col in ["strong", "weak", "rho_strong", "rho_weak"] {
                buf.push(',');
                buf.push_str(&t.name);
                buf.push('.');
                buf.push_str(col);
            }
        }
        buf.push('\n');
        let mut last: Vec<[Cell; 2]> = vec![Default::default(); self.targets.len()];
        for (j, time) in times.iter().enumerate() {
            let _ = write!(buf, "{j},");
            print::push_number(&mut buf, *time);
            for ((v, r), [strong, weak]) in
                self.verdicts.iter().zip(&self.robustness).zip(&mut last)
            {
                let v = v.at(j);
                buf.push_str(if v.strong() { ",1" } else { ",0" });
                buf.push_str(if v.weak() { ",1," } else { ",0," });
                let r = r.at(j);
                buf.push_str(strong.text(r.strong));
                buf.push(',');
                buf.push_str(weak.text(r.weak));
            }
            buf.push('\n');
            if buf.len() >= WRITE_BLOCK {
                out.write_all(buf.as_bytes())?;
                buf.clear();
            }
        }
        out.write_all(buf.as_bytes())
    }
}

/// The text of the last value written in one robustness column: windowed extrema repeat from
/// row to row, so a repeated value is copied instead of formatted again.
#[derive(Clone, Debug, Default)]
struct Cell {
    bits: Option<u64>,
    text: String,
}

impl Cell {
    fn text(&mut self, v: f64) -> &str {
        if self.bits != Some(v.to_bits()) {
            self.bits = Some(v.to_bits());
            self.text.clear();
            print::push_number(&mut self.text, v);
        }
        &self.text
    }
}
