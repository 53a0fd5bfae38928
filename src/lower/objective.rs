//! Objectives: `objective ..;` and `require ..;` declarations (or the `--objective` and
//! `--require` options) to an [`ir::Objective`] with checked shapes and convexity.
//!
//! The sense is folded into the weights (the IR objective is minimised). Checked here: a relay
//! exists; effort weights (one per input, ≥ 0); Q (states × states) and R (inputs × inputs)
//! symmetric positive semidefinite; effort and quadratic terms minimised and robustness
//! maximised (anything else is not convex, or unbounded); at most one robustness view; a floor
//! ≥ 0 (a plan must satisfy the spec).

use nalgebra::DMatrix;

use super::Ctx;
use crate::diag::{Diagnostic, Diagnostics, Span, codes};
use crate::ir::{self, Floor, Norm, Objective, Spanned, Term, View, Weighted};
use crate::syntax::ast::{self, Decl, NormName, ObjectiveTermKind, WeightMatrix};

/// Relative tolerance of the symmetry and semidefiniteness checks.
const PSD_TOL: f64 = 1e-9;

/// The mission's `objective` and `require` declarations.
pub(super) fn objectives(cx: &mut Ctx, ast: &ast::Mission) {
    let mut objective: Option<&ast::Objective> = None;
    let mut require: Option<&ast::Require> = None;
    for d in &ast.decls {
        match d {
            Decl::Objective(o) => {
                if let Some(prev) = objective {
                    cx.error(twice("objective", o.span, prev.span));
                } else {
                    objective = Some(o);
                }
            }
            Decl::Require(r) => {
                if let Some(prev) = require {
                    cx.error(twice("require", r.span, prev.span));
                } else {
                    require = Some(r);
                }
            }
            _ => {}
        }
    }
    if objective.is_none() && require.is_none() {
        return;
    }
    let terms = match objective {
        Some(o) => cx.objective_terms(o),
        None => Some(vec![default_effort()]),
    };
    let floor = match require {
        Some(r) => cx.floor(r).map(Some),
        None => Some(None),
    };
    let (Some(terms), Some(floor)) = (terms, floor) else {
        return;
    };
    let span = objective.map_or_else(|| require.map_or(Span::default(), |r| r.span), |o| o.span);
    match combine(terms, floor, span) {
        Ok(o) => cx.mission.objective = Some(Spanned::new(o, span)),
        Err(d) => cx.error(d),
    }
}

/// The source text `--objective TEXT` is read from: `objective TEXT;`.
pub fn objective_source(text: &str) -> String {
    format!("objective {text};")
}

/// The source text `--require TEXT` is read from: `require TEXT;`.
pub fn require_source(text: &str) -> String {
    format!("require {text};")
}

/// The objective `declared` (the mission's, or `None`) with its terms replaced by the
/// `objective ..;` declaration in `objective_src` and its floor by the `require ..;` in
/// `require_src`, when given (sources built by [`objective_source`] and [`require_source`];
/// names resolve to the mission's parameters). Errors carry spans into the source they come
/// from, tagged by `true` for `objective_src` and `false` for `require_src`.
pub fn override_objective(
    mission: &ir::Mission,
    declared: Option<&Spanned<Objective>>,
    objective_src: Option<&str>,
    require_src: Option<&str>,
) -> Result<Option<Spanned<Objective>>, (bool, Diagnostics)> {
    let mut terms = declared.map(|o| o.value.terms.clone());
    let mut floor = declared.and_then(|o| o.value.floor);
    let mut span = declared.map_or(Span::default(), |o| o.span);
    if let Some(src) = objective_src {
        let o = snippet(mission, src, |cx, d| match d {
            Decl::Objective(o) => cx.objective_terms(o),
            _ => None,
        })
        .map_err(|d| (true, d))?;
        terms = Some(o);
        span = Span::default();
    }
    if let Some(src) = require_src {
        let f = snippet(mission, src, |cx, d| match d {
            Decl::Require(r) => cx.floor(r),
            _ => None,
        })
        .map_err(|d| (false, d))?;
        floor = Some(f);
    }
    if terms.is_none() && floor.is_none() {
        return Ok(None);
    }
    let terms = terms.unwrap_or_else(|| vec![default_effort()]);
    let tag = objective_src.is_some() || require_src.is_none();
    combine(terms, floor, span)
        .map(|o| Some(Spanned::new(o, span)))
        .map_err(|d| (tag, d.into()))
}

/// Parses `src` (one declaration) and lowers it with `f` in a context that knows the mission's
/// parameters and relay.
fn snippet<T>(
    mission: &ir::Mission,
    src: &str,
    f: impl FnOnce(&mut Ctx, &Decl) -> Option<T>,
) -> Result<T, Diagnostics> {
    let ast = crate::syntax::parse(src)?;
    let mut cx = Ctx::new();
    params_of(&mission.params, &mut cx);
    cx.mission.relay.clone_from(&mission.relay);
    cx.relay_declared = mission.relay.is_some();
    let decl = ast.decls.first();
    let out = match decl {
        Some(d) if ast.decls.len() == 1 => f(&mut cx, d),
        _ => None,
    };
    match out {
        Some(v) if !cx.diags.has_errors() => Ok(v),
        _ if cx.diags.has_errors() => Err(cx.diags),
        _ => Err(Diagnostic::error(
            codes::E0218_UNKNOWN_ITEM,
            "the option does not hold one objective or floor",
        )
        .with_label(Span::new(0, src.len()), "read as this declaration")
        .with_help(
            "write the body of a declaration, e.g. `--objective \"minimize effort(inf)\"` or \
             `--require \"robustness >= 0.1\"`",
        )
        .into()),
    }
}

/// The mission's parameters as named constants.
fn params_of(p: &ir::Params, cx: &mut Ctx) {
    let f = |v: &Option<Spanned<f64>>| v.as_ref().map(|s| s.value);
    let all = [
        ("Ts", f(&p.ts)),
        ("N", p.horizon.as_ref().map(|h| f64::from(h.value))),
        ("k", f(&p.k)),
        ("R", f(&p.comm_radius)),
        ("Rf", f(&p.goal_radius)),
        ("VT", f(&p.v_t)),
        ("eta", f(&p.eta)),
        ("seed", p.seed.as_ref().map(|s| s.value as f64)),
        (
            "max_steps",
            p.max_steps.as_ref().map(|s| f64::from(s.value)),
        ),
    ];
    for (name, v) in all {
        if let Some(v) = v {
            cx.params.insert(name.to_owned(), v);
        }
    }
}

fn default_effort() -> Weighted {
    Weighted {
        weight: 1.0,
        term: Term::Effort {
            norm: Norm::L1,
            weights: Vec::new(),
        },
    }
}

fn twice(what: &str, again: Span, first: Span) -> Diagnostic {
    Diagnostic::error(
        codes::E0217_DUPLICATE_ITEM,
        format!("`{what}` is declared twice"),
    )
    .with_label(again, "declared again here")
    .with_label(first, "first declared here")
    .with_help(format!(
        "a mission has one `{what}`; combine the terms into one declaration"
    ))
}

fn view_of(strong: Option<bool>) -> View {
    if strong == Some(true) {
        View::Strong
    } else {
        View::Weak
    }
}

fn view_name(v: View) -> &'static str {
    match v {
        View::Weak => "weak",
        View::Strong => "strong",
    }
}

/// Checks that the terms and the floor speak of one robustness view.
fn combine(
    terms: Vec<Weighted>,
    floor: Option<Floor>,
    span: Span,
) -> Result<Objective, Diagnostic> {
    let o = Objective { terms, floor };
    let views: Vec<View> = o
        .terms
        .iter()
        .filter_map(|t| match t.term {
            Term::Robustness(v) => Some(v),
            _ => None,
        })
        .chain(o.floor.map(|f| f.view))
        .collect();
    if let Some(w) = views.iter().find(|w| **w != views[0]) {
        return Err(Diagnostic::error(
            codes::E0241_TWO_VIEWS,
            format!(
                "the objective mixes {} and {} robustness",
                view_name(views[0]),
                view_name(*w)
            ),
        )
        .with_label(span, "in this objective")
        .with_help("use one view: `robustness` (weak, the default) or `strong robustness`"));
    }
    Ok(o)
}

impl Ctx {
    fn no_relay(&mut self, span: Span) -> Option<ir::Relay> {
        match self.mission.relay.clone() {
            Some(r) => Some(r),
            None => {
                if !self.relay_declared {
                    self.error(
                        Diagnostic::error(codes::E0221_NO_RELAY, "the mission declares no `relay`")
                            .with_label(span, "an objective of the relay's plan")
                            .with_help("objectives weigh the relay's inputs and states"),
                    );
                }
                None
            }
        }
    }

    /// The terms of an `objective` declaration, sense folded into the weights.
    pub(super) fn objective_terms(&mut self, o: &ast::Objective) -> Option<Vec<Weighted>> {
        let relay = self.no_relay(o.span)?;
        let (n, m) = (relay.model.n_states(), relay.model.n_inputs());
        let mut out = Vec::new();
        let mut ok = true;
        for t in &o.terms {
            let coef = match &t.coefficient {
                Some(e) => self.constant(e),
                None => Some(1.0),
            };
            let term = self.term(&t.kind, n, m);
            let (Some(coef), Some(term)) = (coef, term) else {
                ok = false;
                continue;
            };
            let sign = if t.negated { -1.0 } else { 1.0 };
            let weight = coef * sign * if o.maximize { -1.0 } else { 1.0 };
            let robust = matches!(term, Term::Robustness(_));
            if !weight.is_finite() || (robust && weight > 0.0) || (!robust && weight < 0.0) {
                ok = false;
                let what = if robust {
                    "minimising robustness"
                } else {
                    "maximising effort or a quadratic cost"
                };
                self.error(
                    Diagnostic::error(
                        codes::E0240_NOT_CONVEX,
                        format!("{what} is not a convex objective"),
                    )
                    .with_label(t.span, format!("weight {weight} in a minimisation"))
                    .with_help(
                        "minimise effort and quadratic terms (weights ≥ 0) and maximise \
                         robustness, e.g. `objective minimize effort - robustness;`",
                    ),
                );
                continue;
            }
            out.push(Weighted { weight, term });
        }
        ok.then_some(out)
    }

    fn term(&mut self, kind: &ObjectiveTermKind, n: usize, m: usize) -> Option<Term> {
        match kind {
            ObjectiveTermKind::Effort { norm, weights } => {
                let norm = match norm {
                    None | Some(NormName::One) => Norm::L1,
                    Some(NormName::Two) => Norm::L2,
                    Some(NormName::Inf) => Norm::LInf,
                };
                let weights = match weights {
                    None => Vec::new(),
                    Some(v) => {
                        let w = self.vector(v)?;
                        if w.len() != m {
                            self.error(
                                Diagnostic::error(
                                    codes::E0204_SHAPE,
                                    format!(
                                        "`weights` has {} entries but the relay has {m} inputs",
                                        w.len()
                                    ),
                                )
                                .with_label(v.span, format!("{} entries", w.len()))
                                .with_help("give one weight per relay input, in declaration order"),
                            );
                            return None;
                        }
                        if let Some(i) = w.iter().position(|x| *x < 0.0) {
                            self.error(
                                Diagnostic::error(
                                    codes::E0240_NOT_CONVEX,
                                    format!("effort weight {} is negative", w[i]),
                                )
                                .with_label(v.items[i].span, "negative")
                                .with_help("effort weights must be ≥ 0"),
                            );
                            return None;
                        }
                        w.iter().copied().collect()
                    }
                };
                Some(Term::Effort { norm, weights })
            }
            ObjectiveTermKind::Quadratic { q, r } => {
                let q = self.weight_matrix(q, n, "Q", "states × states");
                let r = self.weight_matrix(r, m, "R", "inputs × inputs");
                Some(Term::Quadratic { q: q?, r: r? })
            }
            ObjectiveTermKind::Robustness { strong } => Some(Term::Robustness(view_of(*strong))),
        }
    }

    /// A symmetric positive semidefinite `size` × `size` matrix.
    fn weight_matrix(
        &mut self,
        w: &WeightMatrix,
        size: usize,
        name: &str,
        meaning: &str,
    ) -> Option<DMatrix<f64>> {
        let (mat, sp) = match w {
            WeightMatrix::Full(m) => (self.matrix(m)?, m.span),
            WeightMatrix::Diag(v) => (DMatrix::from_diagonal(&self.vector(v)?), v.span),
        };
        if mat.shape() != (size, size) {
            self.error(
                Diagnostic::error(
                    codes::E0204_SHAPE,
                    format!(
                        "`{name}` is {}×{} but must be {size}×{size}",
                        mat.nrows(),
                        mat.ncols()
                    ),
                )
                .with_label(sp, format!("{}×{}", mat.nrows(), mat.ncols()))
                .with_help(format!("`{name}` is {meaning}")),
            );
            return None;
        }
        let scale = mat.amax().max(1.0);
        let asym = (&mat - mat.transpose()).amax();
        let min_eig = if asym <= PSD_TOL * scale {
            mat.clone()
                .symmetric_eigenvalues()
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min)
        } else {
            f64::NEG_INFINITY
        };
        if min_eig < -PSD_TOL * scale || !mat.iter().all(|v| v.is_finite()) {
            let why = if asym > PSD_TOL * scale {
                "is not symmetric".to_owned()
            } else {
                format!("has the negative eigenvalue {min_eig:.3e}")
            };
            self.error(
                Diagnostic::error(codes::E0240_NOT_CONVEX, format!("`{name}` {why}"))
                    .with_label(sp, "not positive semidefinite")
                    .with_help(format!(
                        "a quadratic cost needs `{name}` symmetric positive semidefinite"
                    )),
            );
            return None;
        }
        Some(mat)
    }

    /// The floor of a `require` declaration.
    pub(super) fn floor(&mut self, r: &ast::Require) -> Option<Floor> {
        let min = self.constant(&r.min)?;
        if !(min >= 0.0 && min.is_finite()) {
            self.error(
                Diagnostic::error(
                    codes::E0219_BAD_VALUE,
                    format!("a robustness floor must be a finite number ≥ 0, found {min}"),
                )
                .with_label(r.min.span, format!("evaluates to {min}"))
                .with_help("the plan must satisfy the spec; `require robustness >= 0.1;` asks for a margin"),
            );
            return None;
        }
        Some(Floor {
            view: view_of(r.strong),
            min,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::front;

    const RELAY: &str = "relay { states p, v; inputs u; outputs p; time = discrete;
A = [1, 1; 0, 1]; B = [0; 1]; C = [1, 0]; x0 = [0, 0]; bounds inputs in [-1, 1]; }
region g = box(lo [1], hi [2]);
spec s = F[0, 3] (relay in g);
param N = 3;
";

    fn lower(extra: &str) -> Result<ir::Mission, Diagnostics> {
        front(&format!("{RELAY}{extra}")).map(|l| l.mission)
    }

    fn codes_of(d: &Diagnostics) -> Vec<&'static str> {
        d.iter().map(|d| d.code.as_str()).collect()
    }

    #[test]
    fn sense_folds_into_the_weights() {
        let m = lower(
            "objective minimize 2 * effort(inf) + 0.5 * quadratic(Q = diag [1, 0], R = [3]) \
             - (N / 3) * strong robustness; require strong robustness >= 0.25;",
        )
        .unwrap();
        let o = &m.objective.unwrap().value;
        assert_eq!(o.terms.len(), 3);
        assert_eq!(o.terms[0].weight, 2.0);
        assert!(matches!(
            o.terms[0].term,
            Term::Effort {
                norm: Norm::LInf,
                ..
            }
        ));
        match &o.terms[1].term {
            Term::Quadratic { q, r } => {
                assert_eq!(q.diagonal().as_slice(), [1.0, 0.0]);
                assert_eq!(r[(0, 0)], 3.0);
            }
            t => panic!("{t:?}"),
        }
        assert_eq!(o.terms[2].weight, -1.0);
        assert_eq!(o.floor.map(|f| (f.view, f.min)), Some((View::Strong, 0.25)));
        let m = lower("objective maximize robustness;").unwrap();
        let o = &m.objective.unwrap().value;
        assert_eq!(o.terms[0].weight, -1.0);
        assert_eq!(o.robustness_view(), Some(View::Weak));
    }

    #[test]
    fn a_floor_alone_keeps_the_default_effort() {
        let o = lower("require robustness >= 0.1;")
            .unwrap()
            .objective
            .unwrap()
            .value;
        assert!(matches!(
            o.terms[..],
            [Weighted {
                weight: 1.0,
                term: Term::Effort { norm: Norm::L1, .. }
            }]
        ));
        assert_eq!(o.floor.map(|f| f.min), Some(0.1));
    }

    #[test]
    fn bad_objectives_are_reported() {
        for (text, code) in [
            ("objective maximize effort;", "E0240"),
            ("objective minimize robustness;", "E0240"),
            (
                "objective minimize quadratic(Q = [1, 2; 0, 1], R = [1]);",
                "E0240",
            ),
            (
                "objective minimize quadratic(Q = diag [1, -1], R = [1]);",
                "E0240",
            ),
            (
                "objective minimize quadratic(Q = diag [1], R = [1]);",
                "E0204",
            ),
            ("objective minimize effort(1, weights [1, 2]);", "E0204"),
            ("objective minimize effort(1, weights [-1]);", "E0240"),
            (
                "objective minimize effort - strong robustness; require robustness >= 0;",
                "E0241",
            ),
            ("require robustness >= -1;", "E0219"),
            (
                "objective minimize effort; objective minimize effort;",
                "E0217",
            ),
            ("objective minimize x * effort;", "E0201"),
        ] {
            let err = lower(text).expect_err(text);
            assert_eq!(codes_of(&err), [code], "{text}");
        }
    }

    #[test]
    fn options_override_the_declaration_and_read_parameters() {
        let m =
            lower("objective minimize effort(2) - robustness; require robustness >= 0.5;").unwrap();
        let src = objective_source("maximize N * robustness");
        let d = m.objective.as_ref();
        let o = override_objective(&m, d, Some(&src), None)
            .unwrap()
            .unwrap()
            .value;
        assert_eq!(o.terms[0].weight, -3.0);
        assert_eq!(
            o.floor.map(|f| f.min),
            Some(0.5),
            "the declared floor stays"
        );
        let src = require_source("strong robustness >= 0");
        let (tag, err) = override_objective(&m, d, None, Some(&src)).unwrap_err();
        assert!(!tag);
        assert_eq!(codes_of(&err), ["E0241"], "the declared objective is weak");
        let bad = objective_source("minimize effort(3)");
        let (tag, err) = override_objective(&m, d, Some(&bad), None).unwrap_err();
        assert!(tag);
        assert_eq!(codes_of(&err), ["E0101"]);
    }
}
