//! The free MPS form of a [`Model`].
//!
//! Consumes: a linear or quadratic-objective [`Model`] without cones. Produces: the sections
//! `NAME`, `ROWS`, `COLUMNS`, `RHS`, `BOUNDS`, `QUADOBJ` (only with a quadratic objective) and
//! `ENDATA`, in that order. `RANGES` is never needed: rows are `≤` or `=`.
//!
//! - The objective row is `N obj` (or `obj_1`, … if a row already has that name, as in the LP
//!   form); its constant c is written as the right-hand side −c of that row, the MPS convention.
//! - Columns follow variable order; each run of binaries is enclosed in `'MARKER'` lines
//!   `'INTORG'` … `'INTEND'`. A column without any entry gets an explicit `obj 0` entry.
//! - Bounds: `BV` for binaries in `[0, 1]`, `LI`+`UI` for fixed binaries; for continuous
//!   variables `FR` (free), `MI`+`UP` (only an upper bound), `LO` (a non-zero lower bound only),
//!   `FX` (fixed), `LO`+`UP` (both finite). The MPS default `[0, +∞)` is left implicit.
//! - `QUADOBJ` lists the lower triangle of Q in ½·xᵀQx: `2q` for a square term `q·x²`, `q` for a
//!   product `q·x·y`.
//! - Numbers are written exactly, as in the LP form.
//!
//! Second-order cones have no place in this dialect: the writer refuses models with cones
//! (`E0457`).

use std::fmt::Write;

use super::lp::{number, objective_name, refuse_cones};
use super::model::{Model, Sense, VarKind};
use crate::diag::Diagnostic;

/// The free MPS form of `model` under the problem name `name` (see the module docs). Fails on
/// an invalid model ([`Model::validate`]) and on a model with cones.
pub fn to_mps(model: &Model, name: &str) -> Result<String, Diagnostic> {
    model.validate()?;
    refuse_cones(model, "MPS")?;
    let obj = objective_name(model);
    let mut out = String::new();
    let _ = writeln!(out, "* mtlc model: {}", model.summary());
    let _ = writeln!(out, "NAME {name}");
    let _ = writeln!(out, "ROWS");
    let _ = writeln!(out, " N {obj}");
    for row in &model.rows {
        let kind = match row.sense {
            Sense::Le => 'L',
            Sense::Eq => 'E',
        };
        let _ = writeln!(out, " {kind} {}", row.name);
    }
    columns(model, &obj, &mut out);
    let _ = writeln!(out, "RHS");
    let constant = model.objective.linear.constant_part();
    if constant != 0.0 {
        let _ = writeln!(out, " RHS {obj} {}", number(-constant));
    }
    for row in &model.rows {
        let rhs = row.rhs - row.expr.constant_part();
        if rhs != 0.0 {
            let _ = writeln!(out, " RHS {} {}", row.name, number(rhs));
        }
    }
    bounds(model, &mut out);
    if !model.objective.quadratic.is_empty() {
        let _ = writeln!(out, "QUADOBJ");
        for &(i, j, q) in &model.objective.quadratic {
            let entry = if i == j { 2.0 * q } else { q };
            let _ = writeln!(
                out,
                " {} {} {}",
                model.var(i).name,
                model.var(j).name,
                number(entry)
            );
        }
    }
    let _ = writeln!(out, "ENDATA");
    Ok(out)
}

/// The `COLUMNS` section: per variable its objective coefficient, then its row coefficients in
/// row order.
fn columns(model: &Model, obj: &str, out: &mut String) {
    let mut entries: Vec<Vec<(&str, f64)>> = vec![Vec::new(); model.vars.len()];
    for &(v, c) in model.objective.linear.terms() {
        entries[v.index()].push((obj, c));
    }
    for row in &model.rows {
        for &(v, c) in row.expr.terms() {
            entries[v.index()].push((row.name.as_str(), c));
        }
    }
    let _ = writeln!(out, "COLUMNS");
    let mut in_marker = false;
    for (i, var) in model.vars.iter().enumerate() {
        let binary = var.kind == VarKind::Binary;
        if binary && !in_marker {
            let _ = writeln!(out, " MARKER 'MARKER' 'INTORG'");
        } else if !binary && in_marker {
            let _ = writeln!(out, " MARKER 'MARKER' 'INTEND'");
        }
        in_marker = binary;
        if entries[i].is_empty() {
            let _ = writeln!(out, " {} {obj} 0", var.name);
        }
        for &(row, c) in &entries[i] {
            let _ = writeln!(out, " {} {row} {}", var.name, number(c));
        }
    }
    if in_marker {
        let _ = writeln!(out, " MARKER 'MARKER' 'INTEND'");
    }
}

/// The `BOUNDS` section (see the module docs for the bound types used).
fn bounds(model: &Model, out: &mut String) {
    let _ = writeln!(out, "BOUNDS");
    for var in &model.vars {
        let n = &var.name;
        let (lo, hi) = (var.lo, var.hi);
        if var.kind == VarKind::Binary {
            if lo == 0.0 && hi == 1.0 {
                let _ = writeln!(out, " BV BND {n}");
            } else {
                let _ = writeln!(out, " LI BND {n} {}", number(lo));
                let _ = writeln!(out, " UI BND {n} {}", number(hi));
            }
            continue;
        }
        match (lo.is_finite(), hi.is_finite()) {
            (false, false) => {
                let _ = writeln!(out, " FR BND {n}");
            }
            (false, true) => {
                let _ = writeln!(out, " MI BND {n}");
                let _ = writeln!(out, " UP BND {n} {}", number(hi));
            }
            (true, false) => {
                if lo != 0.0 {
                    let _ = writeln!(out, " LO BND {n} {}", number(lo));
                }
            }
            (true, true) if lo == hi => {
                let _ = writeln!(out, " FX BND {n} {}", number(lo));
            }
            (true, true) => {
                let _ = writeln!(out, " LO BND {n} {}", number(lo));
                let _ = writeln!(out, " UP BND {n} {}", number(hi));
            }
        }
    }
}
