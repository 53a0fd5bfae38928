//! The CPLEX LP form of a [`Model`], as read by HiGHS, CPLEX, Gurobi, SCIP and CBC.
//!
//! Consumes: a linear or quadratic-objective [`Model`] without cones. Produces: the sections
//! `Minimize`, `Subject To`, `Bounds`, `Generals`, `Binaries`, `End`, in that order.
//!
//! - The objective row is `obj` (or `obj_1`, `obj_2`, … if a row already has that name); its
//!   quadratic part is written `[ … ] / 2` with doubled coefficients, and its constant as a
//!   bare number.
//! - Each row's constant is folded into its right-hand side. Long expressions continue on
//!   indented lines.
//! - Every continuous variable gets a bound line: `x free`, or `lo <= x <= hi` with `-inf`/`+inf`
//!   for an infinite side. Binaries with bounds `[0, 1]` are listed under `Binaries`; fixed
//!   binaries (`[0, 0]`, `[1, 1]`) get a bound line and are listed under `Generals`.
//! - A variable that appears in no row and not in the objective is added to the objective with
//!   coefficient 0, so that readers know it.
//! - Numbers are written exactly (shortest round-trip form), see [`number`].
//!
//! Second-order cones have no place in this dialect: the writer refuses models with cones
//! (`E0457`).

use std::fmt::Write;

use super::model::{LinExpr, Model, Role, Sense, VarKind};
use crate::diag::{Diagnostic, codes};

/// Terms per line before an expression continues on the next line.
const TERMS_PER_LINE: usize = 8;

/// The CPLEX LP form of `model` (see the module docs). Fails on an invalid model
/// ([`Model::validate`]), on a model with cones, and on a constant row in a model without
/// variables.
pub fn to_lp(model: &Model) -> Result<String, Diagnostic> {
    model.validate()?;
    refuse_cones(model, "LP")?;
    let mut out = String::new();
    let s = model.summary();
    let _ = writeln!(out, "\\ mtlc model: {s}");
    let _ = writeln!(out, "Minimize");
    let _ = writeln!(out, " {}: {}", objective_name(model), objective(model));
    let _ = writeln!(out, "Subject To");
    for row in &model.rows {
        let sense = match row.sense {
            Sense::Le => "<=",
            Sense::Eq => "=",
        };
        let lhs = if row.expr.terms().is_empty() {
            let first = model.vars.first().ok_or_else(|| {
                Diagnostic::error(
                    codes::E0458_EMPTY_ROW,
                    format!("row `{}` has no variables and the model has none", row.name),
                )
                .with_help("use `--format mps` or `--format json`, which can carry constant rows")
            })?;
            format!("0 {}", first.name)
        } else {
            expression(model, &row.expr)
        };
        let rhs = number(row.rhs - row.expr.constant_part());
        let _ = writeln!(out, " {}: {lhs} {sense} {rhs}", row.name);
    }
    let _ = writeln!(out, "Bounds");
    for var in &model.vars {
        let standard_binary = var.kind == VarKind::Binary && var.lo == 0.0 && var.hi == 1.0;
        if standard_binary {
            continue;
        }
        if var.lo == f64::NEG_INFINITY && var.hi == f64::INFINITY {
            let _ = writeln!(out, " {} free", var.name);
        } else {
            let _ = writeln!(
                out,
                " {} <= {} <= {}",
                number(var.lo),
                var.name,
                number(var.hi)
            );
        }
    }
    let fixed_binaries: Vec<&str> = model
        .vars
        .iter()
        .filter(|v| v.kind == VarKind::Binary && v.lo == v.hi)
        .map(|v| v.name.as_str())
        .collect();
    if !fixed_binaries.is_empty() {
        let _ = writeln!(out, "Generals");
        for name in fixed_binaries {
            let _ = writeln!(out, " {name}");
        }
    }
    let binaries: Vec<&str> = model
        .vars
        .iter()
        .filter(|v| v.kind == VarKind::Binary && v.lo < v.hi)
        .map(|v| v.name.as_str())
        .collect();
    if !binaries.is_empty() {
        let _ = writeln!(out, "Binaries");
        for name in binaries {
            let _ = writeln!(out, " {name}");
        }
    }
    let _ = writeln!(out, "End");
    Ok(out)
}

/// Refuses a model with cones for `format` (`LP` or `MPS`) with `E0457`.
pub(crate) fn refuse_cones(model: &Model, format: &str) -> Result<(), Diagnostic> {
    match model.cones.first() {
        None => Ok(()),
        Some(cone) => Err(Diagnostic::error(
            codes::E0457_CONES_UNSUPPORTED,
            format!(
                "the model has {} second-order cones (first `{}`), which {format} files cannot carry",
                model.cones.len(),
                cone.name
            ),
        )
        .with_help(cone_help(model))),
    }
}

/// What removes the cones: the distance cones come from `--distance cone`, the objective's from a
/// 2-norm effort (`--norm 2`), so the help names whichever the model has.
fn cone_help(model: &Model) -> String {
    let from_objective = model.cones.iter().any(|c| c.origin.role == Role::Objective);
    let from_distance = model.cones.iter().any(|c| c.origin.role != Role::Objective);
    let fix = match (from_distance, from_objective) {
        (true, true) => "use `--distance polyhedral` and a 1-norm or ∞-norm effort (`--norm 1`)",
        (false, true) => {
            "the cones are the 2-norm effort's: use `--norm 1` or `--norm inf` (or an objective without `effort(2)`)"
        }
        _ => "use the polyhedral distance encoding (`--distance polyhedral`)",
    };
    format!("{fix}, or `--format json`")
}

/// The name of the objective row: `obj`, or the first of `obj_1`, `obj_2`, … that no row uses.
pub(crate) fn objective_name(model: &Model) -> String {
    let taken = |n: &str| model.rows.iter().any(|r| r.name == n);
    if !taken("obj") {
        return "obj".to_owned();
    }
    (1..)
        .map(|k| format!("obj_{k}"))
        .find(|n| !taken(n))
        .unwrap_or_default()
}

/// Whether variable `i` appears in some row or in the objective.
fn used_vars(model: &Model) -> Vec<bool> {
    let mut used = vec![false; model.vars.len()];
    let rows = model.rows.iter().map(|r| &r.expr);
    for e in rows.chain(std::iter::once(&model.objective.linear)) {
        for (v, _) in e.terms() {
            used[v.index()] = true;
        }
    }
    for &(i, j, _) in &model.objective.quadratic {
        used[i.index()] = true;
        used[j.index()] = true;
    }
    used
}

fn objective(model: &Model) -> String {
    let used = used_vars(model);
    let linear = &model.objective.linear;
    let mut parts = Vec::new();
    for (i, var) in model.vars.iter().enumerate() {
        if !used[i] {
            parts.push(format!("0 {}", var.name));
        }
    }
    if !linear.terms().is_empty() {
        parts.insert(0, expression(model, linear));
    }
    if !model.objective.quadratic.is_empty() {
        let mut q = Vec::new();
        for (k, &(i, j, c)) in model.objective.quadratic.iter().enumerate() {
            let product = if i == j {
                format!("{} ^ 2", model.var(i).name)
            } else {
                format!("{} * {}", model.var(i).name, model.var(j).name)
            };
            let coefficient = 2.0 * c;
            q.push(signed(k == 0, coefficient, &product));
        }
        parts.push(format!("[ {} ] / 2", q.join(" ")));
    }
    let constant = linear.constant_part();
    if constant != 0.0 || parts.is_empty() {
        parts.push(number(constant));
    }
    join_signed(parts)
}

/// Joins objective parts with `+`, turning `+ -3` into `- 3`.
fn join_signed(parts: Vec<String>) -> String {
    let mut out = String::new();
    for (k, p) in parts.into_iter().enumerate() {
        if k == 0 {
            out.push_str(&p);
        } else if let Some(rest) = p.strip_prefix('-') {
            let _ = write!(out, " - {rest}");
        } else {
            let _ = write!(out, " + {p}");
        }
    }
    out
}

/// The linear terms of `e`, broken into lines of [`TERMS_PER_LINE`] terms.
fn expression(model: &Model, e: &LinExpr) -> String {
    let mut out = String::new();
    for (k, &(v, c)) in e.terms().iter().enumerate() {
        if k > 0 && k % TERMS_PER_LINE == 0 {
            out.push_str("\n   ");
        }
        if k > 0 {
            out.push(' ');
        }
        out.push_str(&signed(k == 0, c, &model.var(v).name));
    }
    out
}

/// `c what` with its sign: `2 x`, `- 2 x`, `+ 2 x`, `-2 x` (first term).
fn signed(first: bool, c: f64, what: &str) -> String {
    let magnitude = number(c.abs());
    match (first, c < 0.0) {
        (true, false) => format!("{magnitude} {what}"),
        (true, true) => format!("-{magnitude} {what}"),
        (false, false) => format!("+ {magnitude} {what}"),
        (false, true) => format!("- {magnitude} {what}"),
    }
}

/// A number written exactly (the shortest form that reads back to the same `f64`), in plain
/// notation within `[1e-5, 1e15)` and in exponent form outside; `-0` as `0`; infinities as
/// `+inf` and `-inf`.
pub(crate) fn number(x: f64) -> String {
    if x == f64::INFINITY {
        return "+inf".to_owned();
    }
    if x == f64::NEG_INFINITY {
        return "-inf".to_owned();
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    if (1e-5..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
