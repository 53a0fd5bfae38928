//! A stable text form of the IR for snapshots and `mtlc debug ir` (owned by the front end).
//!
//! Consumes: an [`ir::Mission`](super::Mission). Produces: indented text — parameters, the relay,
//! models, explorers, signals, regions, then one formula tree per spec with intervals in steps.
//! Numbers are printed with four decimals (`-0` as `0`), so the output is byte-identical across
//! runs. Generated nodes are marked `(desugared)`.

use std::fmt::Write as _;

use nalgebra::{DMatrix, DVector};

use super::{
    AtomKind, Bound, Cmp, FormulaId, FormulaKind, Interval, LinearModel, Mission, Origin, PosRef,
    Range, RegionKind, ServiceForm, SignalRef,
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
        line(&mut out, 0, &format!("spec {}", s.name.value));
        tree(&mut out, m, s.root, 1);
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

/// The text of atom `kind`, e.g. `relay in G1`, `2.0000*relay.x - relay.y < 3.0000`.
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
                    let _ = write!(s, "{}*", num(mag));
                }
                s.push_str(&signal(m, *sig));
            }
            format!("{s} {} {}", cmp(*c), num(*rhs))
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
                num(*bound)
            )
        }
    }
}

fn tree(out: &mut String, m: &Mission, id: FormulaId, depth: usize) {
    let node = m.formulas.node(id);
    let mut text = match &node.kind {
        FormulaKind::True => "true".to_string(),
        FormulaKind::False => "false".to_string(),
        FormulaKind::Atom(a) => atom(m, &m.formulas.atom(*a).kind),
        FormulaKind::Not(_) => "not".to_string(),
        FormulaKind::And(_) => "and".to_string(),
        FormulaKind::Or(_) => "or".to_string(),
        FormulaKind::Until { interval: i, .. } => format!("until {}", interval(i)),
        FormulaKind::Eventually { interval: i, .. } => format!("eventually {}", interval(i)),
        FormulaKind::Always { interval: i, .. } => format!("always {}", interval(i)),
        FormulaKind::Service(ServiceForm::Strict) => "service (strict)".to_string(),
        FormulaKind::Service(ServiceForm::Paper) => "service (paper)".to_string(),
    };
    if node.origin == Origin::Indirect {
        text.push_str(" (desugared)");
    }
    line(out, depth, &text);
    for c in m.formulas.children(id) {
        tree(out, m, c, depth + 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_fixed_precision_and_no_negative_zero() {
        assert_eq!(num(-0.0), "0.0000");
        assert_eq!(num(-0.00001), "0.0000");
        assert_eq!(num(9.81), "9.8100");
        assert_eq!(num(-2.5), "-2.5000");
        assert_eq!(num(f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn intervals_print_in_steps() {
        assert_eq!(interval(&Interval::bounded(0, 6)), "[0, 6]");
        assert_eq!(interval(&Interval::unbounded(2)), "[2, inf)");
    }
}
