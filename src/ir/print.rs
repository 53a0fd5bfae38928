//! Text forms of the IR: the mission for snapshots and `mtlc debug ir`, and the one printer of
//! formulas in the mission language's own syntax (owned by the front end).
//!
//! Consumes: an [`ir::Mission`](super::Mission). Produces:
//!
//! - [`mission`]: indented text — parameters, the relay, models, explorers, signals, regions, then
//!   each spec in source syntax ([`spec`]). Matrix and vector entries are printed with four
//!   decimals (`-0` as `0`), so the output is byte-identical across runs.
//! - [`formula`]: one formula on one line, in source syntax, shortened with `…` past a length.
//!   Used by the witness of `check --trace`, by `debug progress` and by the planner's messages.
//! - [`spec`]: a spec as `let` lines for its shared subformulas (each printed once, so a DAG
//!   prints in its own size, never in the size of its expansion) and the `spec` line.
//!
//! Formulas print with the fewest parentheses the grammar needs, intervals in steps (`[a, b]`;
//! none for `[0, ∞)`) and numbers as the shortest text that reads back to the same `f64`. The
//! only form the grammar lacks is an unbounded window with a positive start, `[a, inf)`, which
//! lowering never produces.

use std::collections::{BTreeSet, HashMap};
use std::fmt::Write as _;

use nalgebra::{DMatrix, DVector};

use super::{
    AtomKind, Bound, Cmp, FormulaId, FormulaKind, Interval, LinearModel, Mission, PosRef, Range,
    RegionKind, ServiceForm, SignalRef, Spec,
};

/// The whole mission as text.
pub fn mission(m: &Mission) -> String {
    let mut out = String::new();
    params(&mut out, m);
    if let Some(r) = &m.relay {
        out.push_str("relay\n");
        model_body(&mut out, &r.model);
        line(&mut out, 1, &format!("x0 = {}", vector(&r.x0)));
        bounds(&mut out, "input bounds", &r.model.inputs, &r.input_bounds);
        bounds(&mut out, "state bounds", &r.model.states, &r.state_bounds);
    }
    for model in &m.models {
        line(&mut out, 0, &format!("model {}", model.name.value));
        model_body(&mut out, model);
    }
    if let Some(g) = &m.goal {
        line(&mut out, 0, &format!("goal = {}", vector(&g.value)));
    }
    for e in &m.explorers {
        line(&mut out, 0, &format!("explorer {}", e.name.value));
        line(&mut out, 1, &format!("model {}", m.model_of(e).name.value));
        line(&mut out, 1, &format!("x0 = {}", vector(&e.x0)));
        line(&mut out, 1, &format!("dbar = {}", num(e.dbar.value)));
        line(&mut out, 1, &format!("plant {:?}", e.plant).to_lowercase());
    }
    if !m.signals.is_empty() {
        let names: Vec<&str> = m.signals.iter().map(|s| s.name.value.as_str()).collect();
        line(&mut out, 0, &format!("signals {}", names.join(", ")));
    }
    if let (Some(axes), Some(relay)) = (&m.service_axes, &m.relay) {
        let names: Vec<String> = axes
            .value
            .iter()
            .map(|k| output_name(Some(&relay.model), *k))
            .collect();
        line(&mut out, 0, &format!("service over [{}]", names.join(", ")));
    }
    for r in &m.regions {
        let shape = match &r.kind {
            RegionKind::Box { lo, hi } => format!("box lo {} hi {}", vector(lo), vector(hi)),
            RegionKind::Ball { center, radius } => {
                format!("ball center {} radius {}", vector(center), num(*radius))
            }
            RegionKind::Polytope { h, rhs } => {
                format!("poly H {} h {}", matrix_inline(h), vector(rhs))
            }
        };
        line(&mut out, 0, &format!("region {} = {shape}", r.name.value));
    }
    for s in &m.specs {
        out.push_str(&spec(m, s));
    }
    out
}

fn params(out: &mut String, m: &Mission) {
    let p = &m.params;
    let floats = [
        ("Ts", p.ts.as_ref()),
        ("k", p.k.as_ref()),
        ("R", p.comm_radius.as_ref()),
        ("Rf", p.goal_radius.as_ref()),
        ("VT", p.v_t.as_ref()),
        ("eta", p.eta.as_ref()),
    ];
    let mut lines = Vec::new();
    for (name, v) in floats {
        if let Some(v) = v {
            lines.push(format!("{name} = {}", num(v.value)));
        }
    }
    if let Some(n) = &p.horizon {
        lines.push(format!("N = {}", n.value));
    }
    if let Some(s) = &p.seed {
        lines.push(format!("seed = {}", s.value));
    }
    if let Some(s) = &p.max_steps {
        lines.push(format!("max_steps = {}", s.value));
    }
    if lines.is_empty() {
        return;
    }
    out.push_str("params\n");
    for l in lines {
        line(out, 1, &l);
    }
}

fn model_body(out: &mut String, model: &LinearModel) {
    let join = |v: &[super::Spanned<String>]| {
        v.iter()
            .map(|s| s.value.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    line(out, 1, &format!("states {}", join(&model.states)));
    line(out, 1, &format!("inputs {}", join(&model.inputs)));
    line(out, 1, &format!("outputs {}", join(&model.outputs)));
    if model.time == super::Time::Discrete {
        line(out, 1, "time discrete");
    }
    let mut mats = vec![("A", &model.a), ("B", &model.b), ("C", &model.c)];
    if model.has_feedthrough() {
        mats.push(("D", &model.d));
    }
    for (name, mat) in mats {
        line(out, 1, &format!("{name} ({}×{})", mat.nrows(), mat.ncols()));
        for i in 0..mat.nrows() {
            let row: Vec<String> = (0..mat.ncols())
                .map(|j| format!("{:>10}", num(mat[(i, j)])))
                .collect();
            line(out, 2, &row.join(" "));
        }
    }
}

fn bounds(out: &mut String, title: &str, names: &[super::Spanned<String>], b: &[Range]) {
    let set: Vec<String> = names
        .iter()
        .zip(b)
        .filter(|(_, r)| **r != Range::FREE)
        .map(|(n, r)| format!("{} in [{}, {}]", n.value, num(r.lo), num(r.hi)))
        .collect();
    if set.is_empty() {
        return;
    }
    line(out, 1, title);
    for s in set {
        line(out, 2, &s);
    }
}

fn line(out: &mut String, depth: usize, text: &str) {
    for _ in 0..depth {
        out.push_str("  ");
    }
    out.push_str(text);
    out.push('\n');
}

/// A number at fixed precision (four decimals; `-0` printed as `0`; `inf`, `-inf`).
pub fn num(v: f64) -> String {
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let s = format!("{v:.4}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0.0000".into()
    } else {
        s
    }
}

fn vector(v: &DVector<f64>) -> String {
    let items: Vec<String> = v.iter().map(|x| num(*x)).collect();
    format!("[{}]", items.join(", "))
}

fn matrix_inline(m: &DMatrix<f64>) -> String {
    let rows: Vec<String> = (0..m.nrows())
        .map(|i| {
            (0..m.ncols())
                .map(|j| num(m[(i, j)]))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect();
    format!("[{}]", rows.join("; "))
}

/// An interval in steps, `[a, b]` or `[a, inf)`.
pub fn interval(i: &Interval) -> String {
    match i.hi {
        Bound::Finite(b) => format!("[{}, {b}]", i.lo),
        Bound::Unbounded => format!("[{}, inf)", i.lo),
    }
}

/// A number for a message: at most 9 significant digits, trailing zeros dropped (`0.6`, not
/// `0.6000000000000001`; `0.2`, not `0.19999999999999996`), `-0` as `0`, very large or small
/// magnitudes in exponent form (`1.5e-12`).
pub fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return number(v);
    }
    let trim = |s: String| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    let magnitude = v.abs();
    if (1e-4..1e9).contains(&magnitude) {
        let digits = 8 - magnitude.log10().floor() as i32;
        let s = trim(format!("{v:.*}", digits.max(0) as usize));
        if s == "-0" { "0".into() } else { s }
    } else {
        let s = format!("{v:.8e}");
        match s.split_once('e') {
            Some((mantissa, exp)) => format!("{}e{exp}", trim(mantissa.to_string())),
            None => s,
        }
    }
}

/// A number as the shortest text that parses back to the same `f64` (`3`, `0.1`, `1e-7`,
/// `-2.5`; `-0` as `0`; `inf`, `-inf` and `NaN` as themselves).
pub fn number(v: f64) -> String {
    let mut s = String::new();
    push_number(&mut s, v);
    s
}

/// Appends [`number`]`(v)` to `out` without allocating (for writers of long tables). A whole
/// number below 10¹⁵ in magnitude, which `{v:?}` prints as its digits and `.0`, is written by
/// integer formatting directly.
pub fn push_number(out: &mut String, v: f64) {
    use std::fmt::Write as _;
    if v == 0.0 {
        out.push('0');
    } else if v.is_infinite() {
        out.push_str(if v > 0.0 { "inf" } else { "-inf" });
    } else if v.abs() < 1e15 && v.fract() == 0.0 {
        let _ = write!(out, "{}", v as i64);
    } else {
        let start = out.len();
        let _ = write!(out, "{v:?}");
        if out[start..].ends_with(".0") {
            out.truncate(out.len() - 2);
        }
    }
}

fn cmp(c: Cmp) -> &'static str {
    match c {
        Cmp::Lt => "<",
        Cmp::Le => "<=",
        Cmp::Gt => ">",
        Cmp::Ge => ">=",
    }
}

fn pos(m: &Mission, p: PosRef) -> String {
    let ex = |e: super::ExplorerId| {
        m.explorers
            .get(e.index())
            .map_or_else(|| format!("#{}", e.0), |x| x.name.value.clone())
    };
    match p {
        PosRef::Relay => "relay".into(),
        PosRef::Est(e) => format!("est({})", ex(e)),
        PosRef::True(e) => format!("pos({})", ex(e)),
    }
}

fn output_name(model: Option<&LinearModel>, k: usize) -> String {
    model
        .and_then(|md| md.outputs.get(k))
        .map_or_else(|| format!("#{k}"), |o| o.value.clone())
}

fn signal(m: &Mission, s: SignalRef) -> String {
    let explorer_model = |e: super::ExplorerId| m.explorers.get(e.index()).map(|x| m.model_of(x));
    match s {
        SignalRef::Relay(k) => format!(
            "relay.{}",
            output_name(m.relay.as_ref().map(|r| &r.model), k)
        ),
        SignalRef::Est(e, k) => format!(
            "{}.{}",
            pos(m, PosRef::Est(e)),
            output_name(explorer_model(e), k)
        ),
        SignalRef::True(e, k) => format!(
            "{}.{}",
            pos(m, PosRef::True(e)),
            output_name(explorer_model(e), k)
        ),
        SignalRef::Plain(id) => m
            .signals
            .get(id.index())
            .map_or_else(|| format!("#{}", id.0), |x| x.name.value.clone()),
    }
}

/// The text of atom `kind` in source syntax, e.g. `relay in G1`, `2*relay.x - relay.y < 3.5`.
pub fn atom(m: &Mission, kind: &AtomKind) -> String {
    match kind {
        AtomKind::Linear { terms, cmp: c, rhs } => {
            let mut s = String::new();
            for (i, (sig, coef)) in terms.iter().enumerate() {
                let sign = if *coef < 0.0 { "-" } else { "+" };
                if i == 0 {
                    if *coef < 0.0 {
                        s.push('-');
                    }
                } else {
                    let _ = write!(s, " {sign} ");
                }
                let mag = coef.abs();
                if mag != 1.0 {
                    let _ = write!(s, "{}*", number(mag));
                }
                s.push_str(&signal(m, *sig));
            }
            format!("{s} {} {}", cmp(*c), number(*rhs))
        }
        AtomKind::InRegion { pos: p, region } => {
            let name = m
                .regions
                .get(region.index())
                .map_or_else(|| format!("#{}", region.0), |r| r.name.value.clone());
            format!("{} in {name}", pos(m, *p))
        }
        AtomKind::Outside { pos: p, region } => {
            let name = m
                .regions
                .get(region.index())
                .map_or_else(|| format!("#{}", region.0), |r| r.name.value.clone());
            format!("{} outside {name}", pos(m, *p))
        }
        AtomKind::Dist {
            a,
            b,
            axes,
            cmp: c,
            bound,
        } => {
            let model = match a {
                PosRef::Relay => m.relay.as_ref().map(|r| &r.model),
                PosRef::Est(e) | PosRef::True(e) => {
                    m.explorers.get(e.index()).map(|x| m.model_of(x))
                }
            };
            let names: Vec<String> = axes.iter().map(|k| output_name(model, *k)).collect();
            format!(
                "dist[{}]({}, {}) {} {}",
                names.join(", "),
                pos(m, *a),
                pos(m, *b),
                cmp(*c),
                number(*bound)
            )
        }
    }
}

/// Serialises an `f64` into JSON by mtlc's one convention: a finite number as a number, ±∞ as
/// the strings `"inf"` / `"-inf"` (JSON has no infinity; `null` is kept for "absent"), NaN as
/// `"nan"`. Use with `#[serde(serialize_with = "...")]`.
pub fn ser_number<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else {
        s.serialize_str(&non_finite(*v))
    }
}

/// [`ser_number`] for an optional number (`None` is `null`).
pub fn ser_opt_number<S: serde::Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(x) => ser_number(x, s),
        None => s.serialize_none(),
    }
}

/// A number as a JSON value by the convention of [`ser_number`].
pub fn json_number(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v).map_or_else(
        || serde_json::Value::String(non_finite(v)),
        serde_json::Value::Number,
    )
}

fn non_finite(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v > 0.0 {
        "inf".into()
    } else {
        "-inf".into()
    }
}

/// Longest line [`formula`] prints before it shortens the rest to `…`.
pub const FORMULA_LINE_MAX: usize = 400;

/// Binding strength of a formula's top operator (higher binds tighter): what a position in the
/// grammar accepts without parentheses.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    Or,
    And,
    Until,
    Unary,
}

fn prec(kind: &FormulaKind) -> Prec {
    match kind {
        FormulaKind::Or(_) => Prec::Or,
        FormulaKind::And(_) => Prec::And,
        FormulaKind::Until { .. } | FormulaKind::Since { .. } => Prec::Until,
        _ => Prec::Unary,
    }
}

/// One item of the printer's explicit stack.
enum Item {
    /// Print node `id` where the grammar accepts `min` or tighter.
    Node(FormulaId, Prec),
    Text(&'static str),
    Interval(Interval),
}

/// Writes formulas, naming the nodes in `names` instead of expanding them.
struct Printer<'m> {
    m: &'m Mission,
    names: HashMap<FormulaId, String>,
}

impl Printer<'_> {
    /// Appends `id` to `out`; stops after `max` bytes (returns false if it stopped).
    fn write(&self, out: &mut String, id: FormulaId, max: usize) -> bool {
        let f = &self.m.formulas;
        let mut stack = vec![Item::Node(id, Prec::Or)];
        let mut first = true;
        while let Some(item) = stack.pop() {
            if out.len() > max {
                return false;
            }
            let (id, min) = match item {
                Item::Text(t) => {
                    out.push_str(t);
                    continue;
                }
                Item::Interval(i) => {
                    out.push_str(&interval(&i));
                    continue;
                }
                Item::Node(id, min) => (id, min),
            };
            let root = std::mem::take(&mut first);
            if !root && let Some(name) = self.names.get(&id) {
                out.push_str(name);
                continue;
            }
            let Some(node) = f.nodes().get(id.index()) else {
                let _ = write!(out, "#{}", id.0);
                continue;
            };
            let kind = &node.kind;
            let paren = prec(kind) < min;
            if paren {
                out.push('(');
                stack.push(Item::Text(")"));
            }
            match kind {
                FormulaKind::True => out.push_str("true"),
                FormulaKind::False => out.push_str("false"),
                FormulaKind::Service(ServiceForm::Strict) => out.push_str("service"),
                FormulaKind::Service(ServiceForm::Paper) => out.push_str("service_paper"),
                FormulaKind::Atom(a) => match f.atoms().get(a.index()) {
                    Some(atom) => out.push_str(&self::atom(self.m, &atom.kind)),
                    None => {
                        let _ = write!(out, "#atom{}", a.0);
                    }
                },
                FormulaKind::Not(c) => {
                    out.push('!');
                    stack.push(Item::Node(*c, Prec::Unary));
                }
                FormulaKind::Eventually { interval: i, body }
                | FormulaKind::Always { interval: i, body } => {
                    out.push(if matches!(kind, FormulaKind::Eventually { .. }) {
                        'F'
                    } else {
                        'G'
                    });
                    if *i != Interval::unbounded(0) {
                        out.push_str(&interval(i));
                    }
                    out.push(' ');
                    stack.push(Item::Node(*body, Prec::Unary));
                }
                FormulaKind::Once { interval: i, body } if *i == Interval::bounded(1, 1) => {
                    out.push_str("Y ");
                    stack.push(Item::Node(*body, Prec::Unary));
                }
                FormulaKind::Once { interval: i, body }
                | FormulaKind::Historically { interval: i, body } => {
                    out.push(if matches!(kind, FormulaKind::Once { .. }) {
                        'O'
                    } else {
                        'H'
                    });
                    if *i != Interval::unbounded(0) {
                        out.push_str(&interval(i));
                    }
                    out.push(' ');
                    stack.push(Item::Node(*body, Prec::Unary));
                }
                FormulaKind::Until {
                    lhs,
                    rhs,
                    interval: i,
                }
                | FormulaKind::Since {
                    lhs,
                    rhs,
                    interval: i,
                } => {
                    let op = if matches!(kind, FormulaKind::Until { .. }) {
                        ("U", " U ")
                    } else {
                        ("S", " S ")
                    };
                    stack.push(Item::Node(*rhs, Prec::Until));
                    if *i == Interval::unbounded(0) {
                        stack.push(Item::Text(op.1));
                    } else {
                        stack.push(Item::Text(" "));
                        stack.push(Item::Interval(*i));
                        stack.push(Item::Text(if op.0 == "U" { " U" } else { " S" }));
                    }
                    stack.push(Item::Node(*lhs, Prec::Unary));
                }
                FormulaKind::And(cs) | FormulaKind::Or(cs) => {
                    let (op, inner) = if matches!(kind, FormulaKind::And(_)) {
                        (" & ", Prec::Until)
                    } else {
                        (" | ", Prec::And)
                    };
                    for (k, c) in cs.iter().enumerate().rev() {
                        stack.push(Item::Node(*c, inner));
                        if k > 0 {
                            stack.push(Item::Text(op));
                        }
                    }
                }
            }
        }
        true
    }
}

/// Formula `id` on one line in source syntax, shortened to about [`FORMULA_LINE_MAX`] bytes
/// with a trailing `…` (the work is bounded by that length, whatever the formula's size).
pub fn formula(m: &Mission, id: FormulaId) -> String {
    let p = Printer {
        m,
        names: HashMap::new(),
    };
    let mut out = String::new();
    if !p.write(&mut out, id, FORMULA_LINE_MAX) {
        let mut cut = FORMULA_LINE_MAX.min(out.len());
        while !out.is_char_boundary(cut) {
            cut -= 1;
        }
        out.truncate(cut);
        out.push('…');
    }
    out
}

/// Spec `s` in source syntax: one `let _fN = …;` line per subformula used more than once
/// (N is its node id; a name the mission already uses gets a trailing `_`), operands first,
/// then `spec NAME = …;`.
pub fn spec(m: &Mission, s: &Spec) -> String {
    let f = &m.formulas;
    let order = f.post_order(&[s.root]);
    let mut uses: HashMap<FormulaId, usize> = HashMap::new();
    for id in &order {
        for c in f.children(*id) {
            *uses.entry(c).or_default() += 1;
        }
    }
    let taken: BTreeSet<&str> = m
        .signals
        .iter()
        .map(|x| x.name.value.as_str())
        .chain(m.regions.iter().map(|x| x.name.value.as_str()))
        .chain(m.explorers.iter().map(|x| x.name.value.as_str()))
        .chain(m.models.iter().map(|x| x.name.value.as_str()))
        .chain(m.specs.iter().map(|x| x.name.value.as_str()))
        .collect();
    let shared: Vec<FormulaId> = order
        .iter()
        .copied()
        .filter(|id| *id != s.root && uses.get(id).copied().unwrap_or(0) > 1)
        .filter(|id| f.children(*id).len() > 0)
        .collect();
    let mut names = HashMap::new();
    for id in &shared {
        let mut name = format!("_f{}", id.0);
        while taken.contains(name.as_str()) {
            name.push('_');
        }
        names.insert(*id, name);
    }
    let p = Printer { m, names };
    let mut out = String::new();
    for id in &shared {
        let _ = write!(out, "let {} = ", p.names.get(id).map_or("", String::as_str));
        p.write(&mut out, *id, usize::MAX);
        out.push_str(";\n");
    }
    let _ = write!(out, "spec {} = ", s.name.value);
    p.write(&mut out, s.root, usize::MAX);
    out.push_str(";\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_numbers_are_rounded_for_display() {
        assert_eq!(short(0.6000000000000001), "0.6");
        assert_eq!(short(0.19999999999999996), "0.2");
        assert_eq!(short(-0.0), "0");
        assert_eq!(short(-1e-20), "-1e-20");
        assert_eq!(short(12.5), "12.5");
        assert_eq!(short(1234567.0), "1234567");
        assert_eq!(short(1.5e-12), "1.5e-12");
        assert_eq!(short(f64::INFINITY), "inf");
    }

    #[test]
    fn numbers_have_fixed_precision_and_no_negative_zero() {
        assert_eq!(num(-0.0), "0.0000");
        assert_eq!(num(-0.00001), "0.0000");
        assert_eq!(num(9.81), "9.8100");
        assert_eq!(num(-2.5), "-2.5000");
        assert_eq!(num(f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn whole_numbers_print_as_the_float_formatter_does() {
        let mut values = vec![
            1.0,
            -1.0,
            7.0,
            1e14,
            -1e14,
            999_999_999_999_999.0,
            1e15,
            1e16,
        ];
        values.extend((0..2000).map(|k| f64::from(k) * 37.0 - 30_000.0));
        for v in values {
            let slow = format!("{v:?}");
            let slow = slow.strip_suffix(".0").unwrap_or(&slow);
            let slow = if v == 0.0 { "0" } else { slow };
            assert_eq!(number(v), slow, "{v}");
        }
    }

    #[test]
    fn numbers_print_shortest_and_json_spells_infinity() {
        assert_eq!(number(3.0), "3");
        assert_eq!(number(-0.0), "0");
        assert_eq!(number(0.1), "0.1");
        assert_eq!(number(1e-7), "1e-7");
        assert_eq!(number(1.0 / 3.0).parse::<f64>(), Ok(1.0 / 3.0));
        assert_eq!(json_number(2.5), serde_json::json!(2.5));
        assert_eq!(json_number(f64::INFINITY), serde_json::json!("inf"));
        assert_eq!(json_number(f64::NEG_INFINITY), serde_json::json!("-inf"));
    }

    #[test]
    fn intervals_print_in_steps() {
        assert_eq!(interval(&Interval::bounded(0, 6)), "[0, 6]");
        assert_eq!(interval(&Interval::unbounded(2)), "[2, inf)");
    }
}
