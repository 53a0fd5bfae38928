//! Lowering: AST to the typed, resolved IR.
//!
//! Consumes: an [`ast::Mission`] from [`crate::syntax::parse`]. Produces: an [`ir::Mission`] with
//! every name resolved to a typed id, every matrix shape-checked against the declared components,
//! constants folded, intervals converted to steps, `->` desugared, `X φ` to `F[1,1] φ` and `Y φ`
//! to `O[1,1] φ`, `&`/`|` flattened and every `let`/`spec` formula within
//! [`MAX_FORMULA_DEPTH`], [`MAX_FORMULA_SIZE`] and [`MAX_PAST_REACH`] (E0225) — or the
//! E02xx diagnostics of every defect found (errors accumulate: one bad declaration does not hide
//! the next) and are returned in source order. Warnings (W0224) travel with the result.
//!
//! The passes run in a fixed order so that forward references work where they make sense:
//! names of every declaration are registered first; then constants and parameters (in source
//! order, each may use the earlier ones); then models, the relay, signals and regions; then
//! explorers and the goal; last the `let` and `spec` formulas (in source order).

mod decls;
mod eval;
mod formula;
mod names;
mod objective;
mod suggest;

use std::collections::{BTreeMap, BTreeSet};

use crate::diag::{Diagnostic, Diagnostics, Span};
use crate::ir;
use crate::syntax::ast;

pub use formula::{MAX_FORMULA_DEPTH, MAX_FORMULA_SIZE, MAX_PAST_REACH};
pub use objective::{objective_source, override_objective, require_source};
pub use suggest::did_you_mean;

/// A lowered mission and the warnings found on the way.
#[derive(Clone, Debug)]
pub struct Lowered {
    /// The resolved mission.
    pub mission: ir::Mission,
    /// Warnings (never errors).
    pub warnings: Diagnostics,
}

/// What a declared name stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Const,
    Model,
    Explorer,
    Signal,
    Region,
    Let,
    Spec,
}

impl Kind {
    fn describe(self) -> &'static str {
        match self {
            Kind::Const => "constant",
            Kind::Model => "model",
            Kind::Explorer => "explorer",
            Kind::Signal => "signal",
            Kind::Region => "region",
            Kind::Let => "formula",
            Kind::Spec => "spec",
        }
    }

    fn with_article(self) -> String {
        let d = self.describe();
        if d.starts_with(['a', 'e', 'i', 'o', 'u']) {
            format!("an {d}")
        } else {
            format!("a {d}")
        }
    }
}

/// A registered name: its kind and the span of its declaration.
#[derive(Clone, Copy, Debug)]
struct Entry {
    kind: Kind,
    span: Span,
}

/// The state shared by the lowering passes.
struct Ctx {
    names: BTreeMap<String, Entry>,
    consts: BTreeMap<String, f64>,
    params: BTreeMap<String, f64>,
    models: BTreeMap<String, ir::ModelId>,
    explorers: BTreeMap<String, ir::ExplorerId>,
    signals: BTreeMap<String, ir::SignalId>,
    regions: BTreeMap<String, ir::RegionId>,
    lets: BTreeMap<String, ir::FormulaId>,
    /// Names whose declaration failed to lower (their errors are already reported).
    failed: BTreeSet<String>,
    /// Whether a `relay` block was written (even if it failed to lower).
    relay_declared: bool,
    /// Depth and expanded size of every formula node measured so far (the E0225 budget).
    measures: ir::walk::Table<ir::walk::Measure>,
    /// [`ir::past_extension`] of every formula node folded so far (the E0225 past-reach budget).
    past: ir::walk::Table<u64>,
    mission: ir::Mission,
    diags: Diagnostics,
}

impl Ctx {
    /// An empty context.
    fn new() -> Self {
        Ctx {
            names: BTreeMap::new(),
            consts: BTreeMap::new(),
            params: BTreeMap::new(),
            models: BTreeMap::new(),
            explorers: BTreeMap::new(),
            signals: BTreeMap::new(),
            regions: BTreeMap::new(),
            lets: BTreeMap::new(),
            failed: BTreeSet::new(),
            relay_declared: false,
            measures: ir::walk::Table::new(),
            past: ir::walk::Table::new(),
            mission: ir::Mission::default(),
            diags: Diagnostics::new(),
        }
    }

    /// Records an error, unless it is [`already_reported`].
    fn error(&mut self, d: Diagnostic) {
        if !d.message.is_empty() {
            self.diags.push(d);
        }
    }
}

/// The error of a use whose declaration failed to lower: its cause was reported at the
/// declaration, so [`Ctx::error`] drops it (one defect, one diagnostic).
fn already_reported() -> Diagnostic {
    Diagnostic::error(crate::diag::codes::E0000_BUG, "")
}

/// Lowers a parsed mission to the IR; on failure returns every diagnostic found (errors and
/// warnings, in the order they were found).
pub fn lower(ast: &ast::Mission) -> Result<Lowered, Diagnostics> {
    let mut cx = Ctx::new();
    names::register(&mut cx, ast);
    decls::constants(&mut cx, ast);
    decls::structure(&mut cx, ast);
    decls::explorers(&mut cx, ast);
    formula::specs(&mut cx, ast);
    objective::objectives(&mut cx, ast);
    let mut all = cx.diags.into_vec();
    all.sort_by_key(|d| d.labels.first().map_or(usize::MAX, |l| l.span.start));
    let mut diags = Diagnostics::new();
    all.into_iter().for_each(|d| diags.push(d));
    if diags.has_errors() {
        Err(diags)
    } else {
        Ok(Lowered {
            mission: cx.mission,
            warnings: diags,
        })
    }
}
