//! Formula progression [φ]^ℓ_j (the paper's equation `update_phi`).
//!
//! Consumes: a formula arena, the regions and the history y⁰…y^ℓ as [`Samples`]. Produces a
//! [`Residual`]: atoms at indices ≤ ℓ replaced by ⊤/⊥, simplified (constant folding, flattening
//! of ∧/∨, duplicate removal, double negation), over time-stamped future literals π_j (j > ℓ).
//!
//! `F`/`G` windows that reach past ℓ are expanded over the future indices as in the paper; a
//! subformula whose evaluation index is beyond ℓ is kept whole as `φ@j` (its expansion mentions
//! no known index, so nothing folds), and the part of an unbounded `F`/`G`/`U` window after ℓ
//! stays a temporal node anchored at an absolute index (`F@m φ` means ∃ j' ≥ m. φ at j').
//! Until windows are expanded over their known indices in the linear nested form
//! V(k) = [φ₂]_k ∨ ([φ₁]_k ∧ V(k+1)); their part after ℓ is the anchored node `φ₁ U@m..b φ₂`
//! (∃ j' ∈ [m, b]), which keeps the residual's depth independent of the window width.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use super::atoms::{self, Samples, bug};
use super::eval::{Evaluator, Signal, Verdict};
use crate::diag::Diagnostic;
use crate::ir::{
    AtomId, AtomKind, Bound, Cmp, FormulaId, FormulaKind, Formulas, Interval, Mission, PosRef,
    Region, SignalRef,
};

/// A progressed formula over absolute time indices.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Residual {
    /// ⊤.
    True,
    /// ⊥.
    False,
    /// The literal π_j: atom `atom` evaluated at the future index `at`.
    Atom {
        /// The atom.
        atom: AtomId,
        /// Absolute time index (> ℓ).
        at: usize,
    },
    /// The arena formula `formula` evaluated at the future index `at` (`φ@j`).
    Node {
        /// The formula.
        formula: FormulaId,
        /// Absolute time index (> ℓ).
        at: usize,
    },
    /// ¬r.
    Not(Box<Residual>),
    /// r₁ ∧ … ∧ rₙ (n ≥ 2, flattened, no duplicates, no constants).
    And(Vec<Residual>),
    /// r₁ ∨ … ∨ rₙ (n ≥ 2, flattened, no duplicates, no constants).
    Or(Vec<Residual>),
    /// ∃ j' ≥ `from`: `body` at j'.
    Eventually {
        /// Operand.
        body: FormulaId,
        /// First absolute index of the window (> ℓ).
        from: usize,
    },
    /// ∀ j' ≥ `from`: `body` at j'.
    Always {
        /// Operand.
        body: FormulaId,
        /// First absolute index of the window (> ℓ).
        from: usize,
    },
    /// ∃ j' ∈ [`from`, `to`] (`to = None`: j' ≥ `from`): `rhs` at j' and `lhs` on `[from, j')`.
    Until {
        /// Left operand.
        lhs: FormulaId,
        /// Right operand.
        rhs: FormulaId,
        /// First absolute index of the window (> ℓ).
        from: usize,
        /// Last absolute index of the window (> `from`), or unbounded.
        to: Option<usize>,
    },
}

impl std::ops::Not for Residual {
    type Output = Residual;

    /// ¬r, simplified (constants swapped, double negation removed).
    fn not(self) -> Residual {
        match self {
            Residual::True => Residual::False,
            Residual::False => Residual::True,
            Residual::Not(inner) => *inner,
            other => Residual::Not(Box::new(other)),
        }
    }
}

impl Residual {
    /// r₁ ∧ … ∧ rₙ, simplified.
    pub fn and(parts: Vec<Residual>) -> Residual {
        Self::junction(parts, true)
    }

    /// r₁ ∨ … ∨ rₙ, simplified.
    pub fn or(parts: Vec<Residual>) -> Residual {
        Self::junction(parts, false)
    }

    fn junction(parts: Vec<Residual>, and: bool) -> Residual {
        let (unit, zero) = if and {
            (Residual::True, Residual::False)
        } else {
            (Residual::False, Residual::True)
        };
        let mut flat = Vec::new();
        let mut seen = BTreeSet::new();
        let mut push = |r: Residual, flat: &mut Vec<Residual>| {
            if seen.insert(r.clone()) {
                flat.push(r);
            }
        };
        for p in parts {
            match p {
                r if r == zero => return zero,
                r if r == unit => {}
                Residual::And(inner) if and => inner.into_iter().for_each(|r| push(r, &mut flat)),
                Residual::Or(inner) if !and => inner.into_iter().for_each(|r| push(r, &mut flat)),
                r => push(r, &mut flat),
            }
        }
        match flat.len() {
            0 => unit,
            1 => flat.pop().unwrap_or(unit),
            _ if and => Residual::And(flat),
            _ => Residual::Or(flat),
        }
    }

    /// The literals π_j left in the residual, as (atom, absolute index), ascending.
    pub fn literals(&self) -> BTreeSet<(AtomId, usize)> {
        let mut out = BTreeSet::new();
        self.walk(&mut |r| {
            if let Residual::Atom { atom, at } = r {
                out.insert((*atom, *at));
            }
        });
        out
    }

    /// The whole subformulas left in the residual (`φ@j` nodes), as (formula, absolute index).
    pub fn future_nodes(&self) -> BTreeSet<(FormulaId, usize)> {
        let mut out = BTreeSet::new();
        self.walk(&mut |r| {
            if let Residual::Node { formula, at } = r {
                out.insert((*formula, *at));
            }
        });
        out
    }

    /// The anchored temporal nodes left in the residual (unbounded `F`/`G`/`U` and the future
    /// part of bounded `U`), in order of appearance.
    pub fn anchored(&self) -> Vec<&Residual> {
        let mut out = Vec::new();
        self.walk_ref(&mut |r| {
            if matches!(
                r,
                Residual::Eventually { .. } | Residual::Always { .. } | Residual::Until { .. }
            ) {
                out.push(r);
            }
        });
        out
    }

    fn walk(&self, f: &mut dyn FnMut(&Residual)) {
        f(self);
        match self {
            Residual::Not(r) => r.walk(f),
            Residual::And(rs) | Residual::Or(rs) => rs.iter().for_each(|r| r.walk(f)),
            _ => {}
        }
    }

    fn walk_ref<'s>(&'s self, f: &mut dyn FnMut(&'s Residual)) {
        f(self);
        match self {
            Residual::Not(r) => r.walk_ref(f),
            Residual::And(rs) | Residual::Or(rs) => rs.iter().for_each(|r| r.walk_ref(f)),
            _ => {}
        }
    }

    /// The verdict of the residual over a trace y⁰…y^H that extends the history (its first ℓ+1
    /// samples are the history and are not read again except through `φ@j` nodes, which only
    /// look at indices ≥ j > ℓ). Literals at j > H are strongly false and weakly true.
    pub fn verdict(
        &self,
        formulas: &Formulas,
        regions: &[Region],
        trace: &Samples,
    ) -> Result<Verdict, Diagnostic> {
        let mut cache = Cache {
            eval: Evaluator::new(formulas, regions, trace),
            formulas,
            regions,
            trace,
            nodes: BTreeMap::new(),
            atoms: BTreeMap::new(),
        };
        self.verdict_in(&mut cache)
    }

    fn verdict_in(&self, c: &mut Cache<'_>) -> Result<Verdict, Diagnostic> {
        Ok(match self {
            Residual::True => Verdict::Satisfied,
            Residual::False => Verdict::Violated,
            Residual::Atom { atom, at } => c.atom(*atom, *at)?,
            Residual::Node { formula, at } => c.node(*formula)?.at(*at),
            Residual::Not(r) => !r.verdict_in(c)?,
            Residual::And(rs) => {
                let mut v = Verdict::Satisfied;
                for r in rs {
                    v = v.min(r.verdict_in(c)?);
                }
                v
            }
            Residual::Or(rs) => {
                let mut v = Verdict::Violated;
                for r in rs {
                    v = v.max(r.verdict_in(c)?);
                }
                v
            }
            Residual::Eventually { body, from } => {
                let s = c.node(*body)?;
                tail(s, *from)
                    .iter()
                    .copied()
                    .max()
                    .unwrap_or(s.beyond())
                    .max(s.beyond())
            }
            Residual::Always { body, from } => {
                let s = c.node(*body)?;
                tail(s, *from)
                    .iter()
                    .copied()
                    .min()
                    .unwrap_or(s.beyond())
                    .min(s.beyond())
            }
            Residual::Until { lhs, rhs, from, to } => {
                c.node(*lhs)?;
                c.node(*rhs)?;
                let (Some(s1), Some(s2)) = (c.nodes.get(lhs), c.nodes.get(rhs)) else {
                    return Err(bug("until operands not cached".to_string()));
                };
                let end = s1.values().len();
                let top = to.map_or(end, |t| t.min(end));
                let mut u = s2.at(top);
                for k in (*from..top).rev() {
                    u = s2.at(k).max(s1.at(k).min(u));
                }
                u
            }
        })
    }

    /// The stable text form used by `mtlc debug progress`, naming signals after `mission`.
    pub fn to_text(&self, mission: &Mission) -> String {
        let mut out = String::new();
        self.write(mission, &mut out);
        out
    }

    fn write(&self, m: &Mission, out: &mut String) {
        let f = &m.formulas;
        match self {
            Residual::True => out.push_str("true"),
            Residual::False => out.push_str("false"),
            Residual::Atom { atom, at } => {
                let _ = write!(out, "{{{}}}@{at}", atom_text(m, *atom));
            }
            Residual::Node { formula, at } => {
                let _ = write!(out, "{{{}}}@{at}", formula_text(m, f, *formula));
            }
            Residual::Not(r) => {
                out.push('!');
                r.write_operand(m, out);
            }
            Residual::And(rs) | Residual::Or(rs) => {
                let op = if matches!(self, Residual::And(_)) {
                    " & "
                } else {
                    " | "
                };
                for (i, r) in rs.iter().enumerate() {
                    if i > 0 {
                        out.push_str(op);
                    }
                    r.write_operand(m, out);
                }
            }
            Residual::Eventually { body, from } => {
                let _ = write!(out, "F@{from} {{{}}}", formula_text(m, f, *body));
            }
            Residual::Always { body, from } => {
                let _ = write!(out, "G@{from} {{{}}}", formula_text(m, f, *body));
            }
            Residual::Until { lhs, rhs, from, to } => {
                let to = to.map_or_else(String::new, |t| format!("..{t}"));
                let _ = write!(
                    out,
                    "{{{}}} U@{from}{to} {{{}}}",
                    formula_text(m, f, *lhs),
                    formula_text(m, f, *rhs)
                );
            }
        }
    }

    fn write_operand(&self, m: &Mission, out: &mut String) {
        let wrap = matches!(
            self,
            Residual::And(_) | Residual::Or(_) | Residual::Until { .. }
        );
        if wrap {
            out.push('(');
        }
        self.write(m, out);
        if wrap {
            out.push(')');
        }
    }
}

fn tail(s: &Signal<Verdict>, from: usize) -> &[Verdict] {
    let v = s.values();
    &v[from.min(v.len())..]
}

struct Cache<'a> {
    eval: Evaluator<'a>,
    formulas: &'a Formulas,
    regions: &'a [Region],
    trace: &'a Samples,
    nodes: BTreeMap<FormulaId, Signal<Verdict>>,
    atoms: BTreeMap<AtomId, Vec<bool>>,
}

impl Cache<'_> {
    fn node(&mut self, id: FormulaId) -> Result<&Signal<Verdict>, Diagnostic> {
        if !self.nodes.contains_key(&id) {
            let s = self.eval.verdicts(id)?;
            self.nodes.insert(id, s);
        }
        self.nodes
            .get(&id)
            .ok_or_else(|| bug(format!("signal of {id:?} not cached")))
    }

    fn atom(&mut self, atom: AtomId, at: usize) -> Result<Verdict, Diagnostic> {
        if at >= self.trace.len() {
            return Ok(Verdict::Undetermined);
        }
        if !self.atoms.contains_key(&atom) {
            let kind = &self
                .formulas
                .atoms()
                .get(atom.index())
                .ok_or_else(|| bug(format!("atom {atom:?} out of range")))?
                .kind;
            let t = atoms::truth(kind, self.regions, self.trace)?;
            self.atoms.insert(atom, t);
        }
        let t = self.atoms.get(&atom).is_some_and(|t| t[at]);
        Ok(if t {
            Verdict::Satisfied
        } else {
            Verdict::Violated
        })
    }
}

/// [φ]^ℓ_0 for the history y⁰…y^ℓ (`history.len() = ℓ + 1`; an empty history leaves `φ@0`).
pub fn progress(
    formulas: &Formulas,
    regions: &[Region],
    history: &Samples,
    root: FormulaId,
) -> Result<Residual, Diagnostic> {
    let mut p = Progressor {
        formulas,
        regions,
        history,
        atoms: BTreeMap::new(),
    };
    p.at(root, 0)
}

struct Progressor<'a> {
    formulas: &'a Formulas,
    regions: &'a [Region],
    history: &'a Samples,
    atoms: BTreeMap<AtomId, Vec<bool>>,
}

impl Progressor<'_> {
    fn known(&self, j: usize) -> bool {
        j < self.history.len()
    }

    /// [φ]^ℓ_j.
    fn at(&mut self, id: FormulaId, j: usize) -> Result<Residual, Diagnostic> {
        let kind = self
            .formulas
            .nodes()
            .get(id.index())
            .ok_or_else(|| bug(format!("formula {id:?} out of range")))?
            .kind
            .clone();
        if !self.known(j) {
            return Ok(match kind {
                FormulaKind::True => Residual::True,
                FormulaKind::False => Residual::False,
                FormulaKind::Atom(atom) => Residual::Atom { atom, at: j },
                FormulaKind::Service(_) => return Err(service()),
                _ => Residual::Node { formula: id, at: j },
            });
        }
        Ok(match kind {
            FormulaKind::True => Residual::True,
            FormulaKind::False => Residual::False,
            FormulaKind::Atom(a) => {
                if self.atom(a, j)? {
                    Residual::True
                } else {
                    Residual::False
                }
            }
            FormulaKind::Not(c) => !self.at(c, j)?,
            FormulaKind::And(cs) => self.junction(&cs, j, true)?,
            FormulaKind::Or(cs) => self.junction(&cs, j, false)?,
            FormulaKind::Eventually { interval, body } => self.window(body, j, interval, false)?,
            FormulaKind::Always { interval, body } => self.window(body, j, interval, true)?,
            FormulaKind::Until { lhs, rhs, interval } => self.until(lhs, rhs, j, interval)?,
            FormulaKind::Service(_) => return Err(service()),
        })
    }

    fn junction(&mut self, cs: &[FormulaId], j: usize, and: bool) -> Result<Residual, Diagnostic> {
        let zero = if and { Residual::False } else { Residual::True };
        let mut parts = Vec::with_capacity(cs.len());
        for c in cs {
            let r = self.at(*c, j)?;
            if r == zero {
                return Ok(zero);
            }
            parts.push(r);
        }
        Ok(if and {
            Residual::and(parts)
        } else {
            Residual::or(parts)
        })
    }

    /// `G_I body` (`all`) or `F_I body` at j.
    fn window(
        &mut self,
        body: FormulaId,
        j: usize,
        iv: Interval,
        all: bool,
    ) -> Result<Residual, Diagnostic> {
        let zero = if all { Residual::False } else { Residual::True };
        let lo = j.saturating_add(iv.lo as usize);
        let future = self.history.len();
        let mut parts = Vec::new();
        let known_end = match iv.hi {
            Bound::Finite(h) => j.saturating_add(h as usize).min(future.saturating_sub(1)),
            Bound::Unbounded => future.saturating_sub(1),
        };
        if lo < future {
            for k in lo..=known_end {
                let r = self.at(body, k)?;
                if r == zero {
                    return Ok(zero);
                }
                parts.push(r);
            }
        }
        let first_future = lo.max(future);
        match iv.hi {
            Bound::Finite(h) => {
                for k in first_future..=j.saturating_add(h as usize) {
                    parts.push(self.at(body, k)?);
                }
            }
            Bound::Unbounded => parts.push(if all {
                Residual::Always {
                    body,
                    from: first_future,
                }
            } else {
                Residual::Eventually {
                    body,
                    from: first_future,
                }
            }),
        }
        Ok(if all {
            Residual::and(parts)
        } else {
            Residual::or(parts)
        })
    }

    fn until(
        &mut self,
        lhs: FormulaId,
        rhs: FormulaId,
        j: usize,
        iv: Interval,
    ) -> Result<Residual, Diagnostic> {
        let lo = j.saturating_add(iv.lo as usize);
        let future = self.history.len();
        let m = lo.max(future);
        let (mut v, start) = match iv.hi {
            Bound::Finite(h) => {
                let hi = j.saturating_add(h as usize);
                if hi < future || hi == m {
                    (self.at(rhs, hi)?, hi)
                } else {
                    let to = Some(hi);
                    (
                        Residual::Until {
                            lhs,
                            rhs,
                            from: m,
                            to,
                        },
                        m,
                    )
                }
            }
            Bound::Unbounded => (
                Residual::Until {
                    lhs,
                    rhs,
                    from: m,
                    to: None,
                },
                m,
            ),
        };
        for k in (lo..start).rev() {
            let r2 = self.at(rhs, k)?;
            if r2 == Residual::True {
                v = Residual::True;
                continue;
            }
            let r1 = self.at(lhs, k)?;
            v = Residual::or(vec![r2, Residual::and(vec![r1, v])]);
        }
        let mut parts = Vec::new();
        for k in j..lo {
            let r1 = self.at(lhs, k)?;
            if r1 == Residual::False {
                return Ok(Residual::False);
            }
            parts.push(r1);
        }
        parts.push(v);
        Ok(Residual::and(parts))
    }

    fn atom(&mut self, a: AtomId, j: usize) -> Result<bool, Diagnostic> {
        if !self.atoms.contains_key(&a) {
            let kind = &self
                .formulas
                .atoms()
                .get(a.index())
                .ok_or_else(|| bug(format!("atom {a:?} out of range")))?
                .kind;
            let t = atoms::truth(kind, self.regions, self.history)?;
            self.atoms.insert(a, t);
        }
        Ok(self.atoms.get(&a).is_some_and(|t| t[j]))
    }
}

fn service() -> Diagnostic {
    bug("`service` reached the semantics unexpanded".to_string())
}

fn signal_name(m: &Mission, s: SignalRef) -> String {
    let output = |names: Option<&Vec<crate::ir::Spanned<String>>>, k: usize| {
        names
            .and_then(|n| n.get(k))
            .map_or_else(|| format!("#{k}"), |o| o.value.clone())
    };
    let explorer = |e: crate::ir::ExplorerId| {
        m.explorers.get(e.index()).map(|x| {
            (
                x.name.value.clone(),
                m.models.get(x.model.index()).map(|md| &md.outputs),
            )
        })
    };
    match s {
        SignalRef::Relay(k) => format!(
            "relay.{}",
            output(m.relay.as_ref().map(|r| &r.model.outputs), k)
        ),
        SignalRef::Est(e, k) | SignalRef::True(e, k) => {
            let (name, outs) = explorer(e).unwrap_or_else(|| (format!("#{}", e.0), None));
            let est = if matches!(s, SignalRef::Est(..)) {
                ".est"
            } else {
                ""
            };
            format!("{name}{est}.{}", output(outs, k))
        }
        SignalRef::Plain(id) => m
            .signals
            .get(id.index())
            .map_or_else(|| format!("#{}", id.0), |x| x.name.value.clone()),
    }
}

fn pos_name(m: &Mission, p: PosRef) -> String {
    let explorer = |e: crate::ir::ExplorerId| {
        m.explorers
            .get(e.index())
            .map_or_else(|| format!("#{}", e.0), |x| x.name.value.clone())
    };
    match p {
        PosRef::Relay => "relay".to_string(),
        PosRef::Est(e) => format!("{}.est", explorer(e)),
        PosRef::True(e) => explorer(e),
    }
}

fn cmp_text(c: Cmp) -> &'static str {
    match c {
        Cmp::Lt => "<",
        Cmp::Le => "<=",
        Cmp::Gt => ">",
        Cmp::Ge => ">=",
    }
}

/// A one-line text form of atom `id` (`2*relay.x - e1.est.y > 0`, `relay in base`,
/// `dist(relay, e1.est) <= 2`).
pub fn atom_text(m: &Mission, id: AtomId) -> String {
    let Some(atom) = m.formulas.atoms().get(id.index()) else {
        return format!("#atom{}", id.0);
    };
    match &atom.kind {
        AtomKind::Linear { terms, cmp, rhs } => {
            let mut s = String::new();
            for (i, (sig, c)) in terms.iter().enumerate() {
                let name = signal_name(m, *sig);
                let (sign, mag) = if *c < 0.0 { ("-", -c) } else { ("+", *c) };
                if i == 0 {
                    if sign == "-" {
                        s.push('-');
                    }
                } else {
                    let _ = write!(s, " {sign} ");
                }
                if mag == 1.0 {
                    s.push_str(&name);
                } else {
                    let _ = write!(s, "{mag}*{name}");
                }
            }
            if terms.is_empty() {
                s.push('0');
            }
            let _ = write!(s, " {} {rhs}", cmp_text(*cmp));
            s
        }
        AtomKind::InRegion { pos, region } => {
            let r = m
                .regions
                .get(region.index())
                .map_or_else(|| format!("#{}", region.0), |r| r.name.value.clone());
            format!("{} in {r}", pos_name(m, *pos))
        }
        AtomKind::Outside { pos, region } => {
            let r = m
                .regions
                .get(region.index())
                .map_or_else(|| format!("#{}", region.0), |r| r.name.value.clone());
            format!("{} outside {r}", pos_name(m, *pos))
        }
        AtomKind::Dist {
            a,
            b,
            axes,
            cmp,
            bound,
        } => {
            let axes: Vec<String> = axes.iter().map(ToString::to_string).collect();
            format!(
                "dist({}, {})[{}] {} {bound}",
                pos_name(m, *a),
                pos_name(m, *b),
                axes.join(","),
                cmp_text(*cmp)
            )
        }
    }
}

fn interval_text(iv: Interval) -> String {
    match iv.hi {
        Bound::Finite(h) => format!("[{},{h}]", iv.lo),
        Bound::Unbounded => format!("[{},inf)", iv.lo),
    }
}

/// A one-line, fully parenthesised text form of formula `id`.
pub fn formula_text(m: &Mission, f: &Formulas, id: FormulaId) -> String {
    let Some(node) = f.nodes().get(id.index()) else {
        return format!("#formula{}", id.0);
    };
    let sub = |c: FormulaId| {
        let t = formula_text(m, f, c);
        if matches!(
            f.nodes().get(c.index()).map(|n| &n.kind),
            Some(
                FormulaKind::And(_)
                    | FormulaKind::Or(_)
                    | FormulaKind::Until { .. }
                    | FormulaKind::Atom(_)
            )
        ) {
            format!("({t})")
        } else {
            t
        }
    };
    match &node.kind {
        FormulaKind::True => "true".to_string(),
        FormulaKind::False => "false".to_string(),
        FormulaKind::Atom(a) => atom_text(m, *a),
        FormulaKind::Not(c) => format!("!{}", sub(*c)),
        FormulaKind::And(cs) | FormulaKind::Or(cs) => {
            let op = if matches!(node.kind, FormulaKind::And(_)) {
                " & "
            } else {
                " | "
            };
            cs.iter().map(|c| sub(*c)).collect::<Vec<_>>().join(op)
        }
        FormulaKind::Until { lhs, rhs, interval } => {
            format!("{} U{} {}", sub(*lhs), interval_text(*interval), sub(*rhs))
        }
        FormulaKind::Eventually { interval, body } => {
            format!("F{} {}", interval_text(*interval), sub(*body))
        }
        FormulaKind::Always { interval, body } => {
            format!("G{} {}", interval_text(*interval), sub(*body))
        }
        FormulaKind::Service(form) => format!("service({form:?})"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::Span;
    use crate::ir::{Origin, Signal, SignalId, Spanned};

    fn setup() -> (Mission, FormulaId, FormulaId, FormulaId) {
        let mut m = Mission::default();
        m.signals.push(Signal {
            name: Spanned::new("x".to_string(), Span::default()),
        });
        let sp = Span::default();
        let f = &mut m.formulas;
        let a = f.add_atom(
            AtomKind::Linear {
                terms: vec![(SignalRef::Plain(SignalId(0)), 2.0)],
                cmp: Cmp::Gt,
                rhs: 0.0,
            },
            sp,
        );
        let p = f.add(FormulaKind::Atom(a), sp, Origin::Direct);
        let f2 = f.add(
            FormulaKind::Eventually {
                interval: Interval::bounded(0, 2),
                body: p,
            },
            sp,
            Origin::Direct,
        );
        let g = f.add(
            FormulaKind::Always {
                interval: Interval::unbounded(0),
                body: f2,
            },
            sp,
            Origin::Direct,
        );
        let u = f.add(
            FormulaKind::Until {
                lhs: p,
                rhs: f2,
                interval: Interval::unbounded(1),
            },
            sp,
            Origin::Direct,
        );
        (m, p, g, u)
    }

    fn history(xs: &[f64]) -> Samples {
        let mut s = Samples::new(xs.len());
        s.insert(SignalRef::Plain(SignalId(0)), xs.to_vec())
            .unwrap();
        s
    }

    #[test]
    fn unbounded_always_keeps_an_anchored_residual() {
        let (m, _, g, _) = setup();
        let r = progress(&m.formulas, &[], &history(&[-1.0, 1.0, -1.0]), g).unwrap();
        assert_eq!(
            r.to_text(&m),
            "({2*x > 0}@3 | {2*x > 0}@4) & G@3 {F[0,2] (2*x > 0)}"
        );
        assert_eq!(r.literals().len(), 2);
        assert_eq!(r.anchored().len(), 1);
        let r = progress(&m.formulas, &[], &history(&[-1.0, -1.0, -1.0]), g).unwrap();
        assert_eq!(r, Residual::False);
    }

    #[test]
    fn unbounded_until_and_empty_history() {
        let (m, p, _, u) = setup();
        let r = progress(&m.formulas, &[], &history(&[]), u).unwrap();
        assert_eq!(r, Residual::Node { formula: u, at: 0 });
        let r = progress(&m.formulas, &[], &history(&[1.0]), u).unwrap();
        assert_eq!(r.to_text(&m), "{2*x > 0} U@1 {F[0,2] (2*x > 0)}");
        assert_eq!(r.anchored().len(), 1);
        let r = progress(&m.formulas, &[], &history(&[1.0, -1.0]), u).unwrap();
        assert_eq!(r.to_text(&m), "{2*x > 0}@2 | {2*x > 0}@3");
        let r = progress(&m.formulas, &[], &history(&[1.0, 1.0]), u).unwrap();
        assert_eq!(r, Residual::True, "F[0,2] holds at 1 with lhs at 0");
        let r = progress(&m.formulas, &[], &history(&[-1.0]), p).unwrap();
        assert_eq!(r, Residual::False);
    }

    #[test]
    fn bounded_until_keeps_its_future_part_anchored() {
        let mut m = Mission::default();
        let sp = Span::default();
        let f = &mut m.formulas;
        let a = f.add_atom(
            AtomKind::Linear {
                terms: vec![(SignalRef::Plain(SignalId(0)), 1.0)],
                cmp: Cmp::Ge,
                rhs: 0.0,
            },
            sp,
        );
        let p = f.add(FormulaKind::Atom(a), sp, Origin::Direct);
        let q = f.add(FormulaKind::Not(p), sp, Origin::Direct);
        let u = f.add(
            FormulaKind::Until {
                lhs: p,
                rhs: q,
                interval: Interval::bounded(0, 100_000),
            },
            sp,
            Origin::Direct,
        );
        let r = progress(&m.formulas, &[], &history(&[1.0, 2.0]), u).unwrap();
        assert_eq!(
            r,
            Residual::Until {
                lhs: p,
                rhs: q,
                from: 2,
                to: Some(100_000)
            }
        );
        assert_eq!(r.anchored().len(), 1);
        let mut xs = vec![1.0; 50];
        xs.push(-1.0);
        let whole = history(&xs);
        assert_eq!(
            r.verdict(&m.formulas, &[], &whole).unwrap(),
            Verdict::Satisfied
        );
        let short = history(&xs[..10]);
        assert_eq!(
            r.verdict(&m.formulas, &[], &short).unwrap(),
            Verdict::Undetermined
        );
    }

    #[test]
    fn simplification_folds_and_dedups() {
        let a = Residual::Atom {
            atom: AtomId(0),
            at: 3,
        };
        let and = Residual::and(vec![
            Residual::True,
            a.clone(),
            Residual::and(vec![a.clone(), !!a.clone()]),
        ]);
        assert_eq!(and, a);
        assert_eq!(
            Residual::or(vec![a.clone(), Residual::True]),
            Residual::True
        );
        assert_eq!(Residual::and(vec![]), Residual::True);
        assert_eq!(Residual::or(vec![]), Residual::False);
    }
}
