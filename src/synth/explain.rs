//! Why no plan exists: which of the spec's top-level conjuncts conflict, and from which horizon.
//!
//! Consumes: an analysed mission, the spec whose model the solver proved infeasible, the
//! situation it was encoded at and the options. Produces: a [`Conflict`], found by re-solving
//! (through [`solve_model`], i.e. the public `solve::solve`) the spec with conjuncts dropped — a
//! deletion filter: a conjunct whose removal leaves the rest infeasible is dropped for good, so
//! what remains is infeasible and every proper subset of it is feasible — and then with the
//! remaining conjuncts over shorter horizons (a bisection on N: under weak satisfaction a
//! shorter horizon only drops constraints). Each re-solve only needs a feasible point, so it
//! stops at the first plan; a re-solve that ends without an answer (a limit) abandons the
//! explanation. Each re-solve has at most [`RESOLVE_NODES`] nodes (and no more time than the
//! options' time limit, when one is set), so the explanation is the same on any machine; with
//! HiGHS the node limit is per HiGHS run, and a re-solve HiGHS finds infeasible is two runs
//! (the second with presolve off, `crate::highs`). At most [`MAX_CONJUNCTS`] conjuncts are
//! tried.

use super::solver::{PRESOLVE_RETRIED, Verdict, solve_model};
use super::{EncodeAt, SynthOptions, relay_discrete};
use crate::analysis::Analysed;
use crate::diag::{Diagnostic, Span, codes};
use crate::ir::{FormulaId, FormulaKind, Mission, Origin, SpecId};
use crate::milp::encode::{self, EncodeInput};

/// Most top-level conjuncts an explanation re-solves with (each costs one solve).
pub const MAX_CONJUNCTS: usize = 16;

/// Node limit of each re-solve (a quarter of the default limit of a solve: the re-solves only
/// look for a first plan).
pub const RESOLVE_NODES: u64 = super::DEFAULT_NODE_LIMIT / 4;

/// The result of [`explain`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Conflict {
    /// How many top-level conjuncts the spec has.
    pub of: usize,
    /// The conflicting conjuncts (indices into the spec's top-level conjuncts, and their
    /// nodes), infeasible together while every proper subset is feasible. Empty when the
    /// dynamics and bounds admit no plan at all.
    pub conjuncts: Vec<(usize, FormulaId)>,
    /// The shortest horizon at which they are already infeasible: they cannot all hold over
    /// steps ℓ..ℓ+`horizon`.
    pub horizon: usize,
}

/// The conflict behind the infeasible model of `spec` at `at` with horizon `n`, or `None` when a
/// re-solve gives no answer, the spec has more than [`MAX_CONJUNCTS`] conjuncts, or the model
/// is feasible without any conjunct dropped after all.
pub fn explain(
    analysed: &Analysed,
    spec: SpecId,
    at: &EncodeAt,
    n: usize,
    opts: &SynthOptions,
) -> Option<Conflict> {
    let m = &analysed.mission;
    let root = m.specs.get(spec.index())?.root;
    let all: Vec<FormulaId> = match m.formulas.kind(root) {
        FormulaKind::And(xs) => xs.clone(),
        _ => vec![root],
    };
    if all.len() > MAX_CONJUNCTS {
        return None;
    }
    let opts = SynthOptions {
        rel_gap: 1e9,
        node_limit: opts.node_limit.min(RESOLVE_NODES),
        lns: false,
        solver_log: 0,
        ..opts.clone()
    };
    let feasible = |keep: &[usize], horizon: usize| {
        let parts: Vec<FormulaId> = keep.iter().map(|&k| all[k]).collect();
        feasible_with(analysed, spec, &parts, at, horizon, &opts)
    };
    if !feasible(&[], n)? {
        return Some(Conflict {
            of: all.len(),
            conjuncts: Vec::new(),
            horizon: shortest(n, |h| feasible(&[], h))?,
        });
    }
    let mut keep: Vec<usize> = (0..all.len()).collect();
    if feasible(&keep, n)? {
        return None;
    }
    for k in 0..all.len() {
        if keep.len() == 1 {
            break;
        }
        let trial: Vec<usize> = keep.iter().copied().filter(|&j| j != k).collect();
        if !feasible(&trial, n)? {
            keep = trial;
        }
    }
    let horizon = shortest(n, |h| feasible(&keep, h))?;
    Some(Conflict {
        of: all.len(),
        conjuncts: keep.into_iter().map(|k| (k, all[k])).collect(),
        horizon,
    })
}

/// The smallest h in 1..=n at which `feasible(h)` is false (it is false at n), by bisection;
/// `None` when a re-solve gives no answer.
fn shortest(n: usize, feasible: impl Fn(usize) -> Option<bool>) -> Option<usize> {
    let (mut lo, mut hi) = (1, n);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if feasible(mid)? {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    Some(hi)
}

/// Whether the spec reduced to the conjunction of `parts` has a plan over `horizon` steps
/// (`None`: the solve gave no answer).
fn feasible_with(
    analysed: &Analysed,
    spec: SpecId,
    parts: &[FormulaId],
    at: &EncodeAt,
    horizon: usize,
    opts: &SynthOptions,
) -> Option<bool> {
    let mut mission: Mission = analysed.mission.clone();
    let root = match parts {
        [one] => *one,
        [] => mission
            .formulas
            .add(FormulaKind::True, Span::default(), Origin::Indirect),
        many => mission.formulas.add(
            FormulaKind::And(many.to_vec()),
            Span::default(),
            Origin::Indirect,
        ),
    };
    mission.specs.get_mut(spec.index())?.root = root;
    let (a_d, b_d) = relay_discrete(analysed).ok()?;
    let input = EncodeInput {
        mission: &mission,
        spec,
        a_d,
        b_d,
        step: u32::try_from(at.step).ok()?,
        horizon: Some(u32::try_from(horizon).ok()?),
        x0: &at.x0,
        history: &at.history,
        history_rho: &at.history_rho,
        history_scale: &at.history_scale,
        estimates: &at.estimates,
    };
    let model = match encode::encode(&input, &opts.encode) {
        Ok(e) => e.model,
        Err(d) if d.iter().all(|x| x.code == codes::E0405_VIOLATED) && !d.is_empty() => {
            return Some(false);
        }
        Err(_) => return None,
    };
    match solve_model(&model, opts, None).verdict {
        Verdict::Optimal | Verdict::Feasible => Some(true),
        Verdict::Infeasible => Some(false),
        Verdict::Failed => None,
    }
}

/// E0603 for an infeasible first window, with the conflict: the conjuncts underlined, the
/// horizon from which they conflict, and why a longer horizon cannot help; `presolve_retried`:
/// HiGHS found the model infeasible with and without presolve ([`Solved::presolve_retried`]).
///
/// [`Solved::presolve_retried`]: super::Solved::presolve_retried
pub fn infeasible_diagnostic(
    m: &Mission,
    spec: &str,
    c: &Conflict,
    presolve_retried: bool,
) -> Diagnostic {
    let retried = if presolve_retried {
        PRESOLVE_RETRIED
    } else {
        ""
    };
    let d = Diagnostic::error(
        codes::E0603_INFEASIBLE,
        format!("no plan satisfies `{spec}` over the horizon{retried}"),
    );
    if c.conjuncts.is_empty() {
        return d.with_help(format!(
            "the relay's dynamics, initial state and bounds admit no plan of {} steps even without the spec: check `x0` and the `bounds`",
            c.horizon
        ));
    }
    let mut d = d;
    for (k, f) in &c.conjuncts {
        let text = crate::ir::print::formula(m, *f);
        let what = if c.of > 1 {
            format!("conjunct {} of {}: `{text}`", k + 1, c.of)
        } else {
            format!("`{text}`")
        };
        d = d.with_label(m.formulas.node(*f).span, what);
    }
    let steps = format!("steps 0 to {}", c.horizon);
    let help = match c.conjuncts.len() {
        1 if c.of > 1 => format!(
            "this conjunct alone cannot hold over {steps}, whatever the others say; a longer horizon only adds constraints: relax it, or the input bounds"
        ),
        1 => format!(
            "the spec cannot hold over {steps}; a longer horizon only adds constraints: relax it, or the input bounds"
        ),
        2 => format!(
            "these 2 conjuncts cannot both hold over {steps}, though each can without the other; a longer horizon only adds constraints: relax one of them, or the input bounds"
        ),
        k => format!(
            "these {k} conjuncts cannot all hold over {steps}, though any {} of them can; a longer horizon only adds constraints: relax one of them, or the input bounds",
            k - 1
        ),
    };
    d.with_help(help)
}
