//! Formulas: `let` and `spec` declarations to the formula arena.

use super::eval::{unknown_component, wrong_kind};
use super::{Ctx, Kind};
use crate::diag::{Diagnostic, Span, codes};
use std::collections::BTreeSet;

use crate::ir::{self, AtomKind, FormulaId, FormulaKind as K, Origin, ServiceForm, walk};
use crate::syntax::ast::{self, Decl, Formula, FormulaKind};

/// Tolerance when deciding whether seconds divide into whole steps.
const STEP_EPS: f64 = 1e-9;

/// Deepest formula accepted, counted in nodes from the root to an atom through every `let`.
pub const MAX_FORMULA_DEPTH: u32 = 1_000;
/// Largest formula accepted, counted as a tree: a `let` counts at each of its uses.
pub const MAX_FORMULA_SIZE: u64 = 1_000_000;
/// Longest past reach accepted: [`ir::past_extension`] of a formula, the sum of the past windows'
/// upper bounds along its deepest nesting. The checker evaluates every signal over that many
/// indices past the trace.
pub const MAX_PAST_REACH: u64 = 1_000_000;
/// A `&`/`|` operand that is itself a junction with at most this many operands (e.g. from a
/// `let`) is spliced into its parent; longer ones stay one operand, so a chain of `let`s that
/// each add one conjunct costs linear, not quadratic, memory.
const SPLICE_MAX: usize = 64;

/// Lowers every `let` and `spec`, in source order.
pub(super) fn specs(cx: &mut Ctx, ast: &ast::Mission) {
    for d in &ast.decls {
        match d {
            Decl::Let { name, formula, .. } => match cx.formula(formula) {
                Some(id) if cx.within_budget(id, name, "let") => {
                    if cx
                        .names
                        .get(&name.name)
                        .is_some_and(|e| e.span == name.span)
                    {
                        cx.lets.insert(name.name.clone(), id);
                        cx.mission.lets.push(ir::Let {
                            name: ir::Spanned::new(name.name.clone(), name.span),
                            root: id,
                        });
                    }
                }
                _ => {
                    cx.failed.insert(name.name.clone());
                }
            },
            Decl::Spec {
                name,
                formula,
                span,
            } => {
                if let Some(root) = cx.formula(formula)
                    && cx.within_budget(root, name, "spec")
                    && cx
                        .names
                        .get(&name.name)
                        .is_some_and(|e| e.span == name.span)
                {
                    cx.mission.specs.push(ir::Spec {
                        name: ir::Spanned::new(name.name.clone(), name.span),
                        root,
                        span: *span,
                    });
                }
            }
            _ => {}
        }
    }
}

impl Ctx {
    /// Whether the formula `id` declared as `name` fits [`MAX_FORMULA_DEPTH`] and
    /// [`MAX_FORMULA_SIZE`]; reports E0225 otherwise. Measured incrementally: each node once.
    fn within_budget(&mut self, id: FormulaId, name: &ast::Ident, what: &str) -> bool {
        let m = walk::measure(&self.mission.formulas, id, &mut self.measures);
        walk::fold(
            &self.mission.formulas,
            &[id],
            &mut self.past,
            |_, kind, ops| {
                let ops: Vec<u64> = ops.iter().map(|e| **e).collect();
                ir::past_extension(kind, &ops)
            },
        );
        let past = self.past.get(id).copied().unwrap_or(0);
        let (over, help) = if m.depth > MAX_FORMULA_DEPTH {
            (
                format!(
                    "formula nested {} deep (the limit is {MAX_FORMULA_DEPTH})",
                    m.depth
                ),
                "a `let` adds its depth to every formula that uses it: combine conditions side by side with `&` or `|` instead of nesting them",
            )
        } else if m.size > MAX_FORMULA_SIZE {
            let size = if m.size == u64::MAX {
                "more than 2^64".to_string()
            } else {
                m.size.to_string()
            };
            (
                format!(
                    "formula of {size} nodes when its `let`s are expanded (the limit is {MAX_FORMULA_SIZE})"
                ),
                "a `let` counts at every use: write the repeated part once, or split the mission into smaller specs",
            )
        } else if past > MAX_PAST_REACH {
            (
                format!(
                    "its past windows (`O`, `H`, `S`, `Y`), nested, reach back {past} steps (the limit is {MAX_PAST_REACH})"
                ),
                "a past window's upper bound is summed along each nesting: shorten the windows, or write an unbounded one (`O φ`, `H φ`) when the whole past is meant",
            )
        } else {
            return true;
        };
        self.error(
            Diagnostic::error(
                codes::E0225_FORMULA_TOO_LARGE,
                format!("{what} `{}` is too large: {over}", name.name),
            )
            .with_label(name.span, "declared here")
            .with_help(help),
        );
        false
    }

    fn node(&mut self, kind: K, span: Span, origin: Origin) -> FormulaId {
        self.mission.formulas.add(kind, span, origin)
    }

    fn atom(&mut self, kind: AtomKind, span: Span) -> FormulaId {
        let a = self.mission.formulas.add_atom(kind, span);
        self.node(K::Atom(a), span, Origin::Direct)
    }

    /// Lowers one formula; reports every error inside it and returns `None` if there was one.
    fn formula(&mut self, f: &Formula) -> Option<FormulaId> {
        let sp = f.span;
        match &f.kind {
            FormulaKind::True => Some(self.node(K::True, sp, Origin::Direct)),
            FormulaKind::False => Some(self.node(K::False, sp, Origin::Direct)),
            FormulaKind::Service => {
                Some(self.node(K::Service(ServiceForm::Strict), sp, Origin::Direct))
            }
            FormulaKind::ServicePaper => {
                Some(self.node(K::Service(ServiceForm::Paper), sp, Origin::Direct))
            }
            FormulaKind::LetRef(id) => {
                if let Some(f) = self.lets.get(&id.name) {
                    return Some(*f);
                }
                if self.failed.contains(&id.name) {
                    return None;
                }
                let d = match self.names.get(&id.name) {
                    Some(e) if e.kind == Kind::Let => Diagnostic::error(
                        codes::E0201_UNKNOWN_NAME,
                        format!("formula `{}` is used before its declaration", id.name),
                    )
                    .with_label(id.span, "used here")
                    .with_label(e.span, "declared here")
                    .with_help("a `let` can only use the `let`s declared before it"),
                    Some(e) if e.kind == Kind::Signal => wrong_kind(id, "a formula", e.kind)
                        .with_help(format!("compare the signal, e.g. `{} > 0`", id.name)),
                    Some(e) => wrong_kind(id, "a formula", e.kind),
                    None => self.unknown(id, "a formula", &[Kind::Let]),
                };
                self.error(d);
                None
            }
            FormulaKind::Not(inner) => {
                let c = self.formula(inner)?;
                Some(self.node(K::Not(c), sp, Origin::Direct))
            }
            FormulaKind::And(_) | FormulaKind::Or(_) => {
                let is_and = matches!(f.kind, FormulaKind::And(_));
                let mut parts = Vec::new();
                flatten(f, is_and, &mut parts);
                let ids: Vec<Option<FormulaId>> = parts.iter().map(|p| self.formula(p)).collect();
                let ids: Vec<FormulaId> = ids.into_iter().collect::<Option<_>>()?;
                Some(self.junction(ids, is_and, sp, Origin::Direct))
            }
            FormulaKind::Implies(a, b) => {
                let na = self.formula(a);
                let mut rest = Vec::new();
                flatten(b, false, &mut rest);
                let ids: Vec<Option<FormulaId>> = rest.iter().map(|p| self.formula(p)).collect();
                let (na, ids) = (na?, ids.into_iter().collect::<Option<Vec<_>>>()?);
                let not = self.node(K::Not(na), a.span, Origin::Indirect);
                let mut all = vec![not];
                all.extend(ids);
                Some(self.junction(all, false, sp, Origin::Indirect))
            }
            FormulaKind::Until { lhs, rhs, interval } => {
                let i = self.interval(interval.as_ref());
                let (l, r) = (self.formula(lhs), self.formula(rhs));
                let (interval, lhs, rhs) = (i?, l?, r?);
                Some(self.node(K::Until { lhs, rhs, interval }, sp, Origin::Direct))
            }
            FormulaKind::Eventually { interval, body } => {
                let i = self.interval(interval.as_ref());
                let b = self.formula(body);
                let (interval, body) = (i?, b?);
                Some(self.node(K::Eventually { interval, body }, sp, Origin::Direct))
            }
            FormulaKind::Always { interval, body } => {
                let i = self.interval(interval.as_ref());
                let b = self.formula(body);
                let (interval, body) = (i?, b?);
                Some(self.node(K::Always { interval, body }, sp, Origin::Direct))
            }
            FormulaKind::Since { lhs, rhs, interval } => {
                let i = self.interval(interval.as_ref());
                let (l, r) = (self.formula(lhs), self.formula(rhs));
                let (interval, lhs, rhs) = (i?, l?, r?);
                Some(self.node(K::Since { lhs, rhs, interval }, sp, Origin::Direct))
            }
            FormulaKind::Once { interval, body } | FormulaKind::Historically { interval, body } => {
                let i = self.interval(interval.as_ref());
                let b = self.formula(body);
                let (interval, body) = (i?, b?);
                let kind = if matches!(f.kind, FormulaKind::Once { .. }) {
                    K::Once { interval, body }
                } else {
                    K::Historically { interval, body }
                };
                Some(self.node(kind, sp, Origin::Direct))
            }
            FormulaKind::Next(body) | FormulaKind::Prev(body) => {
                let body = self.formula(body)?;
                let interval = ir::Interval::bounded(1, 1);
                let kind = if matches!(f.kind, FormulaKind::Next(_)) {
                    K::Eventually { interval, body }
                } else {
                    K::Once { interval, body }
                };
                Some(self.node(kind, sp, Origin::Direct))
            }
            FormulaKind::InRegion {
                point,
                region,
                outside,
            } => {
                let p = self.point(point).map(|(p, m)| (p, m.n_outputs()));
                let r = match self.regions.get(&region.name) {
                    Some(r) => Ok(*r),
                    None => Err(match self.names.get(&region.name) {
                        Some(e) if e.kind == Kind::Region => return None,
                        Some(e) => wrong_kind(region, "a region", e.kind),
                        None => self.unknown(region, "a region", &[Kind::Region]),
                    }),
                };
                let (pos, dim, region_id) = match (p, r) {
                    (Ok((pos, dim)), Ok(r)) => (pos, dim, r),
                    (p, r) => {
                        for d in [p.err(), r.err()].into_iter().flatten() {
                            self.error(d);
                        }
                        return None;
                    }
                };
                let rdim = self.mission.regions[region_id.index()].dim();
                if rdim != dim {
                    self.error(
                        Diagnostic::error(
                            codes::E0212_DIMENSION,
                            format!(
                                "region `{}` has dimension {rdim} but the point has {dim} outputs",
                                region.name
                            ),
                        )
                        .with_label(point.span, format!("{dim} outputs"))
                        .with_label(region.span, format!("dimension {rdim}"))
                        .with_help("a point can only lie in a region of its own output space"),
                    );
                    return None;
                }
                let kind = if *outside {
                    AtomKind::Outside {
                        pos,
                        region: region_id,
                    }
                } else {
                    AtomKind::InRegion {
                        pos,
                        region: region_id,
                    }
                };
                Some(self.atom(kind, sp))
            }
            FormulaKind::Dist {
                axes,
                a,
                b,
                cmp,
                bound,
            } => self.dist(axes.as_deref(), a, b, *cmp, bound, sp),
            FormulaKind::Compare { lhs, cmp, rhs } => {
                let l = self.affine(lhs, true);
                let r = self.affine(rhs, true);
                let (l, r) = match (l, r) {
                    (Ok(l), Ok(r)) => (l, r),
                    (l, r) => {
                        for d in [l.err(), r.err()].into_iter().flatten() {
                            self.error(d);
                        }
                        return None;
                    }
                };
                let diff = l.add_affine(r, -1.0);
                let terms = diff.nonzero_terms();
                if terms.is_empty() {
                    self.error(
                        Diagnostic::error(
                            codes::E0223_CONSTANT_COMPARISON,
                            "comparison reads no signal",
                        )
                        .with_label(sp, "always true or always false")
                        .with_help("write `true` or `false`, or compare a signal"),
                    );
                    return None;
                }
                Some(self.atom(
                    AtomKind::Linear {
                        terms,
                        cmp: *cmp,
                        rhs: -diff.constant,
                    },
                    sp,
                ))
            }
        }
    }

    /// Replaces operands that are themselves `&` (or `|`) nodes of at most [`SPLICE_MAX`]
    /// operands, e.g. from a `let`, by their operands, so conjunctions and disjunctions are flat,
    /// and drops repeated operands (φ ∧ φ = φ).
    fn splice(&self, ids: Vec<FormulaId>, is_and: bool) -> Vec<FormulaId> {
        let mut out = Vec::with_capacity(ids.len());
        let mut seen = BTreeSet::new();
        for id in ids {
            match self.mission.formulas.kind(id) {
                K::And(cs) if is_and && cs.len() <= SPLICE_MAX => {
                    out.extend(cs.iter().copied().filter(|c| seen.insert(*c)));
                }
                K::Or(cs) if !is_and && cs.len() <= SPLICE_MAX => {
                    out.extend(cs.iter().copied().filter(|c| seen.insert(*c)));
                }
                _ => {
                    if seen.insert(id) {
                        out.push(id);
                    }
                }
            }
        }
        out
    }

    /// φ₁ ∧ … ∧ φₙ (or ∨) after [`Ctx::splice`]; a single operand left is the node itself.
    fn junction(
        &mut self,
        ids: Vec<FormulaId>,
        is_and: bool,
        sp: Span,
        origin: Origin,
    ) -> FormulaId {
        let mut ids = self.splice(ids, is_and);
        if ids.len() == 1
            && let Some(only) = ids.pop()
        {
            return only;
        }
        let kind = if is_and { K::And(ids) } else { K::Or(ids) };
        self.node(kind, sp, origin)
    }

    fn dist(
        &mut self,
        axes: Option<&[ast::Ident]>,
        a: &ast::Point,
        b: &ast::Point,
        cmp: ir::Cmp,
        bound: &ast::Expr,
        sp: Span,
    ) -> Option<FormulaId> {
        let pa = self.point(a).map(|(p, m)| (p, m.clone()));
        let pb = self.point(b).map(|(p, m)| (p, m.n_outputs()));
        let bound_v = self.constant(bound);
        let ((pa, ma), (pb, nb)) = match (pa, pb) {
            (Ok(x), Ok(y)) => (x, y),
            (x, y) => {
                for d in [x.err(), y.err()].into_iter().flatten() {
                    self.error(d);
                }
                return None;
            }
        };
        if ma.n_outputs() != nb {
            self.error(
                Diagnostic::error(
                    codes::E0212_DIMENSION,
                    format!(
                        "`dist` compares points with {} and {nb} outputs",
                        ma.n_outputs()
                    ),
                )
                .with_label(a.span, format!("{} outputs", ma.n_outputs()))
                .with_label(b.span, format!("{nb} outputs"))
                .with_help("both points must live in output spaces of the same dimension"),
            );
            return None;
        }
        let axes = match axes {
            None => (0..nb).collect(),
            Some(list) => {
                if !super::names::distinct(self, list, "axis") {
                    return None;
                }
                let mut out = Vec::new();
                for ax in list {
                    match ma.output_index(&ax.name) {
                        Some(k) => out.push(k),
                        None => self.error(unknown_component(ax, &ma, a.span)),
                    }
                }
                if out.len() != list.len() {
                    return None;
                }
                out.sort_unstable();
                out
            }
        };
        let bound_v = bound_v?;
        if bound_v < 0.0 {
            self.error(
                Diagnostic::error(
                    codes::E0219_BAD_VALUE,
                    format!("distance bound must be non-negative, found {bound_v}"),
                )
                .with_label(bound.span, "negative")
                .with_help("a Euclidean distance is never negative"),
            );
            return None;
        }
        Some(self.atom(
            AtomKind::Dist {
                a: pa,
                b: pb,
                axes,
                cmp,
                bound: bound_v,
            },
            sp,
        ))
    }

    /// Converts an interval to steps (unbounded `[0, ∞)` when absent).
    fn interval(&mut self, i: Option<&ast::Interval>) -> Option<ir::Interval> {
        let Some(i) = i else {
            return Some(ir::Interval::unbounded(0));
        };
        if (i.lo.seconds || i.hi.seconds) && self.mission.params.ts.is_none() {
            let at = if i.lo.seconds { i.lo.span } else { i.hi.span };
            self.error(
                Diagnostic::error(
                    codes::E0207_NO_TS,
                    "interval in seconds but the mission has no `Ts`",
                )
                .with_label(at, "in seconds")
                .with_help("declare the sampling period, e.g. `param Ts = 0.5;`, or give the interval in steps"),
            );
            return None;
        }
        let lo = self.time(&i.lo);
        let hi = self.time(&i.hi);
        let (lo, hi) = (lo?, hi?);
        if lo.written > hi.written && i.lo.seconds == i.hi.seconds {
            self.error(
                Diagnostic::error(
                    codes::E0206_EMPTY_INTERVAL,
                    format!(
                        "interval lower end {} exceeds upper end {}",
                        lo.written, hi.written
                    ),
                )
                .with_label(i.span, "empty interval")
                .with_help("write intervals as `[a, b]` with a <= b"),
            );
            return None;
        }
        let lo_steps = (lo.steps - STEP_EPS).ceil();
        let hi_steps = (hi.steps + STEP_EPS).floor();
        if lo_steps > hi_steps {
            let ts = self.mission.params.ts.as_ref().map_or(0.0, |t| t.value);
            self.error(
                Diagnostic::error(
                    codes::E0206_EMPTY_INTERVAL,
                    "interval contains no sampling instant",
                )
                .with_label(i.span, format!("no multiple of Ts = {ts} in here"))
                .with_help("seconds are converted with the lower end rounded up and the upper end rounded down; widen the interval"),
            );
            return None;
        }
        let inexact = [(&i.lo, lo.steps), (&i.hi, hi.steps)]
            .into_iter()
            .any(|(t, s)| t.seconds && (s - s.round()).abs() > STEP_EPS);
        if inexact {
            let ts = self.mission.params.ts.as_ref().map_or(0.0, |t| t.value);
            self.diags.push(
                Diagnostic::warning(
                    codes::W0224_INEXACT_SECONDS,
                    "interval in seconds is not a whole number of steps",
                )
                .with_label(i.span, format!("becomes [{lo_steps}, {hi_steps}] steps with Ts = {ts}"))
                .with_help("the lower end is rounded up and the upper end down, so the step interval lies inside the time interval"),
            );
        }
        let to_u32 = |v: f64| u32::try_from(v as u64).ok();
        match (to_u32(lo_steps), to_u32(hi_steps)) {
            (Some(a), Some(b)) => Some(ir::Interval::bounded(a, b)),
            _ => {
                self.error(
                    Diagnostic::error(codes::E0208_BAD_STEP, "interval is too long")
                        .with_label(i.span, "more steps than fit in 32 bits")
                        .with_help("use a shorter interval"),
                );
                None
            }
        }
    }

    fn time(&mut self, t: &ast::Time) -> Option<Time> {
        if let ast::ExprKind::Name(id) = &t.value.kind {
            let infinite = ["inf", "Inf", "infinity", "oo"].contains(&id.name.as_str());
            if infinite && !self.names.contains_key(&id.name) {
                self.error(
                    Diagnostic::error(
                        codes::E0208_BAD_STEP,
                        format!("`{}` is not an interval end", id.name),
                    )
                    .with_label(t.span, "an unbounded window has no interval")
                    .with_help(
                        "write `F φ` (or `G φ`, `a U b`) without an interval for the window [0, ∞)",
                    ),
                );
                return None;
            }
        }
        let v = self.constant(&t.value)?;
        if v < 0.0 {
            self.error(
                Diagnostic::error(
                    codes::E0208_BAD_STEP,
                    format!("interval end must be non-negative, found {v}"),
                )
                .with_label(t.span, "negative")
                .with_help("intervals are relative to the current instant and look forward"),
            );
            return None;
        }
        if !t.seconds {
            if v.fract() != 0.0 || v > f64::from(u32::MAX) {
                self.error(
                    Diagnostic::error(
                        codes::E0208_BAD_STEP,
                        format!("interval end {v} is not a whole number of steps"),
                    )
                    .with_label(t.span, "not a step count")
                    .with_help("write whole steps, or seconds with the `s` suffix (e.g. `1.5s`)"),
                );
                return None;
            }
            return Some(Time {
                written: v,
                steps: v,
            });
        }
        // `interval` reported a missing `Ts` before converting any end.
        let ts = self.mission.params.ts.as_ref()?.value;
        Some(Time {
            written: v,
            steps: v / ts,
        })
    }
}

/// One interval end: the number written and its value in (fractional) steps.
struct Time {
    written: f64,
    steps: f64,
}

/// Collects the operands of nested `&` (or `|`) into one list.
fn flatten<'a>(f: &'a Formula, is_and: bool, out: &mut Vec<&'a Formula>) {
    match &f.kind {
        FormulaKind::And(parts) if is_and => parts.iter().for_each(|p| flatten(p, is_and, out)),
        FormulaKind::Or(parts) if !is_and => parts.iter().for_each(|p| flatten(p, is_and, out)),
        _ => out.push(f),
    }
}
