//! Arithmetic: constant folding and linear (affine) forms over signals.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};

use super::{Ctx, Kind, already_reported, did_you_mean};
use crate::diag::{Diagnostic, Span, codes};
use crate::ir::{self, SignalRef};
use crate::syntax::ast::{self, BinOp, Expr, ExprKind, PointKind};

/// Σ cₖ sₖ + constant, terms keyed (so sorted) by signal.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Affine {
    pub terms: BTreeMap<SignalRef, f64>,
    pub constant: f64,
}

impl Affine {
    fn scale(mut self, k: f64) -> Affine {
        for v in self.terms.values_mut() {
            *v *= k;
        }
        self.constant *= k;
        self
    }

    /// `self + sign · other`.
    pub fn add_affine(mut self, other: Affine, sign: f64) -> Affine {
        for (s, c) in other.terms {
            *self.terms.entry(s).or_insert(0.0) += sign * c;
        }
        self.constant += sign * other.constant;
        self
    }

    /// The terms with a non-zero coefficient, in signal order.
    pub fn nonzero_terms(&self) -> Vec<(SignalRef, f64)> {
        self.terms
            .iter()
            .filter(|(_, c)| **c != 0.0)
            .map(|(s, c)| (*s, *c))
            .collect()
    }

    fn is_constant(&self) -> bool {
        self.terms.values().all(|c| *c == 0.0)
    }
}

impl Ctx {
    /// Evaluates `e` as a constant number.
    pub(super) fn constant(&mut self, e: &Expr) -> Option<f64> {
        match self.affine(e, false) {
            Ok(a) => Some(a.constant),
            Err(d) => {
                self.error(d);
                None
            }
        }
    }

    /// Evaluates every entry of a vector literal as a constant.
    pub(super) fn vector(&mut self, v: &ast::Vector) -> Option<DVector<f64>> {
        let items: Vec<Option<f64>> = v.items.iter().map(|e| self.constant(e)).collect();
        let items: Option<Vec<f64>> = items.into_iter().collect();
        items.map(DVector::from_vec)
    }

    /// Evaluates a matrix literal; rows must have equal lengths.
    pub(super) fn matrix(&mut self, m: &ast::Matrix) -> Option<DMatrix<f64>> {
        let rows: Vec<Option<DVector<f64>>> = m.rows.iter().map(|r| self.vector(r)).collect();
        let rows: Vec<DVector<f64>> = rows.into_iter().collect::<Option<_>>()?;
        let ncols = rows.first().map_or(0, DVector::len);
        if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != ncols) {
            self.error(
                Diagnostic::error(
                    codes::E0205_RAGGED,
                    format!("matrix row {} has {} but row 1 has {ncols}", i + 1, entries(r.len())),
                )
                .with_label(m.rows[i].span, entries(r.len()))
                .with_label(m.rows[0].span, entries(ncols))
                .with_help("every row of a matrix literal needs the same number of entries; rows are separated by `;`"),
            );
            return None;
        }
        Some(DMatrix::from_fn(rows.len(), ncols, |i, j| rows[i][j]))
    }

    /// Evaluates `e` to an affine form; signals are allowed only if `signals` is set.
    pub(super) fn affine(&self, e: &Expr, signals: bool) -> Result<Affine, Diagnostic> {
        let out = match &e.kind {
            ExprKind::Number(v) => Affine {
                terms: BTreeMap::new(),
                constant: *v,
            },
            ExprKind::Name(id) => self.name_value(id, signals)?,
            ExprKind::Component { point, component } => {
                if !signals {
                    return Err(not_constant(e.span));
                }
                let (pos, model) = self.point(point)?;
                let k = model
                    .output_index(&component.name)
                    .ok_or_else(|| unknown_component(component, model, point.span))?;
                let sig = match pos {
                    ir::PosRef::Relay => SignalRef::Relay(k),
                    ir::PosRef::Est(x) => SignalRef::Est(x, k),
                    ir::PosRef::True(x) => SignalRef::True(x, k),
                };
                Affine {
                    terms: BTreeMap::from([(sig, 1.0)]),
                    constant: 0.0,
                }
            }
            ExprKind::Neg(inner) => self.affine(inner, signals)?.scale(-1.0),
            ExprKind::Binary { op, lhs, rhs } => {
                let a = self.affine(lhs, signals)?;
                let b = self.affine(rhs, signals)?;
                match op {
                    BinOp::Add => a.add_affine(b, 1.0),
                    BinOp::Sub => a.add_affine(b, -1.0),
                    BinOp::Mul if a.is_constant() => b.scale(a.constant),
                    BinOp::Mul if b.is_constant() => a.scale(b.constant),
                    BinOp::Mul => return Err(nonlinear(e.span, "product of two signals")),
                    BinOp::Div if !b.is_constant() => {
                        return Err(nonlinear(e.span, "division by a signal"));
                    }
                    BinOp::Div if b.constant == 0.0 => {
                        return Err(
                            Diagnostic::error(codes::E0220_ARITHMETIC, "division by zero")
                                .with_label(rhs.span, "this is zero")
                                .with_help("divide by a non-zero constant"),
                        );
                    }
                    BinOp::Div => a.scale(1.0 / b.constant),
                }
            }
        };
        if !out.constant.is_finite() || out.terms.values().any(|c| !c.is_finite()) {
            return Err(Diagnostic::error(
                codes::E0220_ARITHMETIC,
                "expression is not a finite number",
            )
            .with_label(e.span, "overflows")
            .with_help("use smaller magnitudes"));
        }
        Ok(out)
    }

    fn name_value(&self, id: &ast::Ident, signals: bool) -> Result<Affine, Diagnostic> {
        let constant = |v: f64| Affine {
            terms: BTreeMap::new(),
            constant: v,
        };
        if let Some(v) = self.consts.get(&id.name) {
            return Ok(constant(*v));
        }
        if let Some(v) = self.params.get(&id.name) {
            return Ok(constant(*v));
        }
        if let Some(s) = self.signals.get(&id.name) {
            if !signals {
                return Err(not_constant(id.span));
            }
            return Ok(Affine {
                terms: BTreeMap::from([(SignalRef::Plain(*s), 1.0)]),
                constant: 0.0,
            });
        }
        match self.names.get(&id.name) {
            Some(e) if e.kind == Kind::Const => Err(Diagnostic::error(
                codes::E0201_UNKNOWN_NAME,
                format!("constant `{}` is used before its value is known", id.name),
            )
            .with_label(id.span, "used here")
            .with_label(e.span, "declared here")
            .with_help("declare a constant before the constants and parameters that use it")),
            Some(e) if e.kind == Kind::Signal && !signals => Err(not_constant(id.span)),
            Some(e) => Err(wrong_kind(id, "a number or signal", e.kind)),
            None => Err(self.unknown(
                id,
                "a constant, parameter or signal",
                &[Kind::Const, Kind::Signal],
            )),
        }
    }

    /// Resolves a point to its position reference and output model.
    pub(super) fn point(
        &self,
        p: &ast::Point,
    ) -> Result<(ir::PosRef, &ir::LinearModel), Diagnostic> {
        match &p.kind {
            PointKind::Relay => match &self.mission.relay {
                Some(r) => Ok((ir::PosRef::Relay, &r.model)),
                None if self.relay_declared => Err(already_reported()),
                None => Err(Diagnostic::error(codes::E0221_NO_RELAY, "the mission declares no `relay`")
                    .with_label(p.span, "reads the relay")
                    .with_help("declare the agent with `relay { states ..; inputs ..; outputs ..; A = ..; B = ..; C = ..; x0 = ..; }`, or use plain signals")),
            },
            PointKind::Est(e) | PointKind::Pos(e) => {
                let Some(x) = self.explorers.get(&e.name) else {
                    return Err(match self.names.get(&e.name) {
                        Some(entry) if entry.kind == Kind::Explorer => already_reported(),
                        Some(entry) => wrong_kind(e, "an explorer", entry.kind),
                        None => self.unknown(e, "an explorer", &[Kind::Explorer]),
                    });
                };
                let ex = &self.mission.explorers[x.index()];
                let model = self.mission.model_of(ex);
                let pos = if matches!(p.kind, PointKind::Est(_)) {
                    ir::PosRef::Est(*x)
                } else {
                    ir::PosRef::True(*x)
                };
                Ok((pos, model))
            }
        }
    }

    /// An "unknown name" error with a hint among the names of the given kinds.
    pub(super) fn unknown(&self, id: &ast::Ident, expected: &str, kinds: &[Kind]) -> Diagnostic {
        let candidates = self
            .names
            .iter()
            .filter(|(_, e)| kinds.contains(&e.kind))
            .map(|(n, _)| n.as_str());
        let help = match did_you_mean(&id.name, candidates) {
            Some(s) => format!("did you mean `{s}`?"),
            None => format!("declare `{}` before using it", id.name),
        };
        Diagnostic::error(
            codes::E0201_UNKNOWN_NAME,
            format!("unknown name `{}`", id.name),
        )
        .with_label(id.span, format!("expected {expected}"))
        .with_help(help)
    }
}

/// A "wrong kind of name" error.
pub(super) fn wrong_kind(id: &ast::Ident, expected: &str, found: Kind) -> Diagnostic {
    Diagnostic::error(
        codes::E0203_WRONG_KIND,
        format!(
            "expected {expected}, found {} `{}`",
            found.describe(),
            id.name
        ),
    )
    .with_label(id.span, format!("this is {}", found.with_article()))
    .with_help(format!(
        "`{}` cannot be used here; see docs/language.md",
        id.name
    ))
}

fn not_constant(span: Span) -> Diagnostic {
    Diagnostic::error(
        codes::E0215_NOT_CONSTANT,
        "expected a constant, found a signal",
    )
    .with_label(span, "reads a signal")
    .with_help("only numbers, constants and parameters can be used here")
}

fn nonlinear(span: Span, what: &str) -> Diagnostic {
    Diagnostic::error(
        codes::E0214_NONLINEAR,
        format!("nonlinear expression: {what}"),
    )
    .with_label(span, "not linear in the signals")
    .with_help("predicates must be linear: multiply and divide signals by constants only")
}

pub(super) fn unknown_component(c: &ast::Ident, model: &ir::LinearModel, at: Span) -> Diagnostic {
    let names: Vec<&str> = model.outputs.iter().map(|o| o.value.as_str()).collect();
    let help = match did_you_mean(&c.name, names.iter().copied()) {
        Some(s) => format!("did you mean `{s}`? the outputs are {}", list(&names)),
        None => format!("the outputs are {}", list(&names)),
    };
    Diagnostic::error(
        codes::E0213_UNKNOWN_COMPONENT,
        format!(
            "`{}` has no output component `{}`",
            model.name.value, c.name
        ),
    )
    .with_label(c.span, "unknown output component")
    .with_label(at, format!("model `{}`", model.name.value))
    .with_help(help)
}

/// `a`, `b`, `c` as a backticked, comma-separated list.
pub(super) fn list(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `1 entry`, `3 entries`.
pub(super) fn entries(n: usize) -> String {
    if n == 1 {
        "1 entry".to_string()
    } else {
        format!("{n} entries")
    }
}
