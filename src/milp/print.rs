//! The readable text form of a [`Model`], for reviews and insta snapshots.
//!
//! Consumes: a [`Model`] (any, valid or not: the printer never fails). Produces: a text with a
//! header (sizes, rows per role), the objective, then one section per role in the fixed order
//! dynamics, predicates, boolean (and/or), temporal (window), bounds, objective rows, then cones,
//! variable bounds and the list of binaries. Empty sections are left out.
//!
//! One line per row, `[name @t3] 2 x - y <= 4`: the expression's constant is folded into the
//! right-hand side and the time index is shown when the row has one. Numbers are rounded to 6
//! significant digits with trailing zeros trimmed; `-0` prints as `0`; infinities print as `-inf`
//! and `+inf`.

use std::fmt::Write;

use super::model::{Cone, LinExpr, Model, Role, Row, RowOrigin, Sense, Var, VarKind};

/// Sections of rows in print order, with the roles each one gathers.
const SECTIONS: &[(&str, &[Role])] = &[
    ("dynamics", &[Role::Dynamics]),
    ("predicates", &[Role::Predicate]),
    ("boolean", &[Role::And, Role::Or]),
    ("temporal", &[Role::Window]),
    ("bounds", &[Role::Bound]),
    ("objective rows", &[Role::Objective]),
];

/// All roles, in header order.
const ROLES: &[(Role, &str)] = &[
    (Role::Dynamics, "dynamics"),
    (Role::Predicate, "predicate"),
    (Role::And, "and"),
    (Role::Or, "or"),
    (Role::Window, "window"),
    (Role::Bound, "bound"),
    (Role::Objective, "objective"),
];

/// The text form of `model` (see the module docs for the layout).
pub fn to_text(model: &Model) -> String {
    let mut out = String::new();
    header(model, &mut out);
    let _ = writeln!(out, "minimise {}", objective(model));
    for (title, roles) in SECTIONS {
        let rows: Vec<&Row> = model
            .rows
            .iter()
            .filter(|r| roles.contains(&r.origin.role))
            .collect();
        if rows.is_empty() {
            continue;
        }
        let _ = writeln!(out, "\n{title}:");
        for row in rows {
            let _ = writeln!(out, "  {}", row_line(model, row));
        }
    }
    if !model.cones.is_empty() {
        let _ = writeln!(out, "\ncones:");
        for cone in &model.cones {
            let _ = writeln!(out, "  {}", cone_line(model, cone));
        }
    }
    let continuous: Vec<&Var> = model
        .vars
        .iter()
        .filter(|v| v.kind == VarKind::Continuous)
        .collect();
    if !continuous.is_empty() {
        let _ = writeln!(out, "\nvariable bounds:");
        for var in continuous {
            let _ = writeln!(out, "  {}", bound_line(var));
        }
    }
    let binaries: Vec<&Var> = model
        .vars
        .iter()
        .filter(|v| v.kind == VarKind::Binary)
        .collect();
    if !binaries.is_empty() {
        let _ = writeln!(out, "\nbinaries:");
        for var in binaries {
            if var.lo == var.hi {
                let _ = writeln!(out, "  {} = {}", var.name, num(var.lo));
            } else {
                let _ = writeln!(out, "  {}", var.name);
            }
        }
    }
    out
}

fn header(model: &Model, out: &mut String) {
    let s = model.summary();
    let _ = writeln!(
        out,
        "model: {} variables ({} binary), {} rows, {} cones, {} non-zeros",
        s.variables, s.binaries, s.rows, s.cones, s.nonzeros
    );
    let per_role: Vec<String> = ROLES
        .iter()
        .filter_map(|(role, label)| {
            let n = model.rows.iter().filter(|r| r.origin.role == *role).count();
            (n > 0).then(|| format!("{label} {n}"))
        })
        .collect();
    if !per_role.is_empty() {
        let _ = writeln!(out, "rows: {}", per_role.join(", "));
    }
}

fn objective(model: &Model) -> String {
    let linear = &model.objective.linear;
    let mut parts = Vec::new();
    if !linear.terms().is_empty() {
        parts.push(terms(model, linear));
    }
    if !model.objective.quadratic.is_empty() {
        let mut q = String::new();
        for (k, &(i, j, c)) in model.objective.quadratic.iter().enumerate() {
            let product = if i == j {
                format!("{}^2", name(model, i.index()))
            } else {
                format!("{} * {}", name(model, i.index()), name(model, j.index()))
            };
            push_term(&mut q, k == 0, c, &product);
        }
        parts.push(format!("[ {q} ]"));
    }
    let constant = linear.constant_part();
    if constant != 0.0 || parts.is_empty() {
        parts.push(num(constant));
    }
    parts.join(" + ")
}

fn row_line(model: &Model, row: &Row) -> String {
    let sense = match row.sense {
        Sense::Le => "<=",
        Sense::Eq => "=",
    };
    format!(
        "[{}] {} {sense} {}",
        label(&row.name, &row.origin),
        terms(model, &row.expr),
        num(row.rhs - row.expr.constant_part())
    )
}

fn cone_line(model: &Model, cone: &Cone) -> String {
    let xs: Vec<String> = cone.xs.iter().map(|x| affine(model, x)).collect();
    format!(
        "{}: ||({})|| <= {}",
        label(&cone.name, &cone.origin),
        xs.join(", "),
        affine(model, &cone.t)
    )
}

fn label(name: &str, origin: &RowOrigin) -> String {
    match origin.time {
        Some(t) => format!("{name} @t{t}"),
        None => name.to_owned(),
    }
}

fn bound_line(var: &Var) -> String {
    match (var.lo.is_finite(), var.hi.is_finite()) {
        (false, false) => format!("{} free", var.name),
        _ if var.lo == var.hi => format!("{} = {}", var.name, num(var.lo)),
        _ => format!("{} <= {} <= {}", num(var.lo), var.name, num(var.hi)),
    }
}

/// A variable's name, or `#i` for an id out of range (the printer accepts invalid models).
fn name(model: &Model, i: usize) -> String {
    model
        .vars
        .get(i)
        .map_or_else(|| format!("#{i}"), |v| v.name.clone())
}

/// The linear terms of `e` (without its constant), `0` when there are none.
fn terms(model: &Model, e: &LinExpr) -> String {
    let mut out = String::new();
    for (k, &(v, c)) in e.terms().iter().enumerate() {
        push_term(&mut out, k == 0, c, &name(model, v.index()));
    }
    if out.is_empty() {
        out.push('0');
    }
    out
}

/// The terms of `e` followed by its constant, if non-zero.
fn affine(model: &Model, e: &LinExpr) -> String {
    let c = e.constant_part();
    if e.terms().is_empty() {
        return num(c);
    }
    let mut out = terms(model, e);
    if c != 0.0 && num(c) != "0" {
        let sign = if c < 0.0 { '-' } else { '+' };
        let _ = write!(out, " {sign} {}", num(c.abs()));
    }
    out
}

/// Appends `c·what` with its sign: `x`, `- x`, `2.5 x`, `-3 x` (first term).
fn push_term(out: &mut String, first: bool, c: f64, what: &str) {
    let magnitude = num(c.abs());
    let factor = if magnitude == "1" {
        String::new()
    } else {
        format!("{magnitude} ")
    };
    match (first, c < 0.0) {
        (true, false) => {
            let _ = write!(out, "{factor}{what}");
        }
        (true, true) => {
            let _ = write!(out, "-{factor}{what}");
        }
        (false, false) => {
            let _ = write!(out, " + {factor}{what}");
        }
        (false, true) => {
            let _ = write!(out, " - {factor}{what}");
        }
    }
}

/// A number rounded to 6 significant digits, trailing zeros trimmed, `-0` as `0`, exponent form
/// outside `[1e-4, 1e15)`.
pub fn num(x: f64) -> String {
    if x.is_nan() {
        return "nan".to_owned();
    }
    if x.is_infinite() {
        return if x > 0.0 { "+inf" } else { "-inf" }.to_owned();
    }
    let rounded: f64 = format!("{x:.5e}").parse().unwrap_or(x);
    if rounded == 0.0 {
        return "0".to_owned();
    }
    let a = rounded.abs();
    if (1e-4..1e15).contains(&a) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_round_to_six_significant_digits() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(2.5), "2.5");
        assert_eq!(num(1.0 / 3.0), "0.333333");
        assert_eq!(num(123456789.0), "123457000");
        assert_eq!(num(1e-7), "1e-7");
        assert_eq!(num(-2.5e20), "-2.5e20");
        assert_eq!(num(f64::NEG_INFINITY), "-inf");
        assert_eq!(num(1e-300 * 1e-300), "0");
    }
}
