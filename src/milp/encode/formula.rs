//! Boolean and temporal expansion of the NNF spec over the trace, with constant folding.
//!
//! Consumes: the NNF arena, the dynamics variables and the output boxes. Produces: the literal
//! z(φ, j) of every (node, index) the root at index 0 needs, memoised, with the rows that tie it
//! to its operands. A *required* literal (reached from the root through conjunctions and `G`
//! windows only) is enforced directly — its rows carry no big-M and no variable stands for it —
//! and folds to `Const(true)`.
//!
//! With robustness in the objective or a floor, the same skeleton encodes "φ holds at j with
//! margin r" for one variable r ∈ [ρ_min, r̄]: every predicate row gets `+ scale·r`, known atoms
//! (history, estimates) become rows `r ≤ ρ`, literals beyond the trace are those of the view
//! (ρ_W: +∞, true; ρ_S: −∞, false), and a half-space is dropped only when its least margin on
//! the output box is at least r̄. In negation normal form robustness is a max/min of atom
//! margins, so a plan has robustness ≥ r iff this skeleton is satisfiable with r: maximising r
//! gives the robustness exactly (up to r̄, the largest margin any atom can have).

use std::collections::BTreeSet;

use super::bigm::{self, linear_range};
use super::nnf::{NKind, Nnf};
use super::predicate::{self, Half, Pred};
use super::{
    EncodeInput, EncodeOptions, EncodeStats, Encoded, Encoding, Lit, MarginScope, Memo, Objective,
    Setup, View, bug, lit_var, node_var, time,
};
use crate::diag::{Diagnostic, codes};
use crate::ir::{AtomId, AtomKind, Bound, FormulaId, Interval, PosRef, Range, RegionKind, walk};
use crate::limits;
use crate::milp::{
    AtomLiteral, LinExpr, Model, Role, RowOrigin, Sense, Stands, VarId, VarKind, VarOrigin,
};
use crate::semantics::atoms;

/// The encoder's state.
pub(crate) struct Enc<'a> {
    pub(crate) input: EncodeInput<'a>,
    pub(crate) opts: EncodeOptions,
    /// The objective, resolved against the mission.
    pub(crate) objective: Objective,
    pub(crate) setup: Setup<'a>,
    nnf: Nnf,
    root: usize,
    /// The last index of the trace, ℓ + N.
    h: usize,
    pub(crate) model: Model,
    pub(crate) u: Vec<Vec<VarId>>,
    pub(crate) x: Vec<Vec<VarId>>,
    pub(crate) y: Vec<Vec<VarId>>,
    /// Output boxes of the planned indices (entry j − first), reachability only.
    reach: Vec<Vec<Range>>,
    /// The same intersected with the required regions.
    boxes: Vec<Vec<Range>>,
    /// Atoms whose regions tightened `boxes`: their own rows are decided on `reach`.
    tight_atoms: BTreeSet<usize>,
    memo: Memo,
    stats: EncodeStats,
    /// The robustness variable and its range, in robustness mode.
    pub(crate) rob: Option<Rob>,
}

/// The robustness variable r ∈ [floor, hi].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rob {
    pub(crate) var: VarId,
    floor: f64,
    hi: f64,
}

fn origin(role: Role, node: FormulaId, j: usize) -> RowOrigin {
    RowOrigin {
        role,
        node: Some(node),
        time: time(j),
    }
}

impl<'a> Enc<'a> {
    pub(crate) fn new(
        input: &EncodeInput<'a>,
        opts: &EncodeOptions,
        objective: Objective,
        setup: Setup<'a>,
    ) -> Result<Self, Diagnostic> {
        let view = objective.robustness_view();
        let floor = objective.floor.map_or(0.0, |f| f.min);
        let mut nnf = Nnf::new(view != Some(View::Strong));
        let root = nnf.build(&input.mission.formulas, setup.spec.root, false)?;
        let work = nnf.work(setup.ell + setup.n);
        let max = crate::limits::MAX_ENCODING_WORK;
        if work > max {
            return Err(Diagnostic::error(
                codes::E0409_MODEL_TOO_LARGE,
                format!(
                    "spec `{}` at step {} over N = {} needs up to {work} literal expansions (the limit is {max})",
                    setup.spec.name.value, setup.ell, setup.n
                ),
            )
            .with_label(setup.spec.span, "this spec")
            .with_help("shorten the horizon or the spec's windows, or split the spec"));
        }
        let relay = setup.relay;
        let boxes = bigm::reach(
            &bigm::Reach {
                a: input.a_d,
                b: input.b_d,
                c: &relay.model.c,
                d: setup.feedthrough().then_some(&relay.model.d),
                inputs: &relay.input_bounds,
                states: &relay.state_bounds,
            },
            input.x0,
            setup.n,
        );
        let mut enc = Enc {
            input: *input,
            opts: opts.clone(),
            objective,
            h: setup.ell + setup.n,
            setup,
            nnf,
            root,
            model: Model::new(),
            u: Vec::new(),
            x: Vec::new(),
            y: Vec::new(),
            reach: boxes.clone(),
            boxes,
            tight_atoms: BTreeSet::new(),
            memo: Memo::default(),
            stats: EncodeStats::default(),
            rob: None,
        };
        enc.intersect_required_regions();
        enc.add_dynamics();
        if view.is_some() {
            let hi = enc.robustness_bound()?.max(floor);
            let var = enc.model.add_var_from(
                "r",
                VarKind::Continuous,
                (floor, hi),
                VarOrigin::at(Stands::Robustness, None),
            );
            enc.rob = Some(Rob { var, floor, hi });
        }
        Ok(enc)
    }
    /// r̄: the largest robustness any atom (either polarity) can have at any index of the trace
    /// — the history's values, known atoms, and the largest margin over the reachable output
    /// boxes. The spec's robustness is one atom's at one index (or ±∞), so r ≤ r̄ loses no
    /// finite robustness. E0404 when an output box is unbounded.
    fn robustness_bound(&self) -> Result<f64, Diagnostic> {
        let m = self.input.mission;
        let mut best = f64::NEG_INFINITY;
        for (a, atom) in m.formulas.atoms().iter().enumerate() {
            for j in 0..=self.h {
                for neg in [false, true] {
                    let sign = if neg { -1.0 } else { 1.0 };
                    let v = if j < self.setup.first {
                        self.input
                            .history_rho
                            .get(a)
                            .and_then(|h| h.get(j))
                            .map(|v| sign * v)
                            .ok_or_else(|| bug(format!("no history robustness for atom {a}")))?
                    } else {
                        let q = j - self.setup.ell;
                        let pred = predicate::classify(
                            m,
                            atom,
                            neg,
                            self.input.estimates,
                            q,
                            self.opts.distance,
                        )?;
                        let boxy = &self.reach[j - self.setup.first];
                        let most = |h: &Half| {
                            let r = linear_range(&h.terms, boxy);
                            if h.scale > 0.0 {
                                (h.rhs - r.lo) / h.scale
                            } else {
                                f64::NEG_INFINITY
                            }
                        };
                        match pred {
                            Pred::Known { rho, .. } => rho,
                            Pred::Conj(hs) | Pred::InnerBall { halves: hs, .. } => {
                                hs.iter().map(most).fold(f64::INFINITY, f64::min)
                            }
                            Pred::Disj(hs) => hs.iter().map(most).fold(f64::NEG_INFINITY, f64::max),
                            Pred::Ball { center, radius } => {
                                radius - bigm::distance_range(&center, boxy).lo
                            }
                        }
                    };
                    if v.is_finite() {
                        best = best.max(v);
                    } else if v == f64::INFINITY && j >= self.setup.first {
                        return Err(Diagnostic::error(
                            codes::E0404_UNBOUNDED,
                            format!(
                                "the relay's reachable output at step {j} is unbounded, so the \
                                 robustness has no bound"
                            ),
                        )
                        .with_label(atom.span, "its margin is unbounded")
                        .with_help(
                            "give input bounds (and state bounds) for the relay so its outputs \
                             stay bounded",
                        ));
                    }
                }
            }
        }
        Ok(if best.is_finite() { best } else { 0.0 })
    }

    /// Encodes the root, the objective and the statistics.
    pub(crate) fn run(&mut self) -> Result<Encoded, Diagnostic> {
        let root = self.lit(self.root, 0, true)?;
        if root == Lit::Const(false) {
            return Err(self.violated());
        }
        self.add_objective()?;
        let m = &self.model;
        self.stats.vars = m.vars.len();
        self.stats.binaries = m.n_binaries();
        self.stats.rows = m.rows.len();
        self.stats.cones = m.cones.len();
        self.stats.nonzeros = m.n_nonzeros();
        Ok(Encoded {
            model: std::mem::take(&mut self.model),
            u: std::mem::take(&mut self.u),
            x: std::mem::take(&mut self.x),
            y: std::mem::take(&mut self.y),
            root,
            robustness: self.rob.map(|r| r.var),
            stats: self.stats.clone(),
        })
    }

    /// The conjuncts of the root that every plan must satisfy (nested conjunctions flattened).
    fn top_conjuncts(&self) -> Vec<usize> {
        let mut out = Vec::new();
        let mut stack = vec![self.root];
        let mut seen = BTreeSet::new();
        while let Some(n) = stack.pop() {
            if !seen.insert(n) {
                continue;
            }
            match &self.nnf.nodes[n].kind {
                NKind::And(cs) => stack.extend(cs.iter().rev()),
                _ => out.push(n),
            }
        }
        out
    }

    /// E0405 naming the first top-level conjunct that folded to false.
    fn violated(&self) -> Diagnostic {
        let conj = self.top_conjuncts();
        let bad = conj
            .iter()
            .copied()
            .find(|c| self.memo.nodes.get(&(*c, 0)) == Some(&Lit::Const(false)))
            .unwrap_or(self.root);
        let node = self.input.mission.formulas.node(self.nnf.nodes[bad].src);
        Diagnostic::error(
            codes::E0405_VIOLATED,
            format!(
                "spec `{}` can no longer be satisfied at step {}",
                self.setup.spec.name.value, self.setup.ell
            ),
        )
        .with_label(
            node.span,
            if self.setup.ell == 0 {
                "no output the relay can reach within the horizon satisfies this conjunct"
            } else {
                "this conjunct is already violated by the history or unreachable"
            },
        )
        .with_help(if self.setup.ell == 0 {
            "the relay's reachable outputs (from `x0`, the dynamics and the bounds) falsify it: widen the input bounds or relax the spec (e.g. a longer window)"
        } else {
            "the recorded trace or the horizon's reachable outputs falsify it; relax the spec"
        })
    }

    /// Intersects the output boxes with the box of every top-level `G_I (relay in D)`: those
    /// literals are required, so every feasible point has y^j ∈ D and big-Ms need only cover
    /// the intersection.
    fn intersect_required_regions(&mut self) {
        let first = self.setup.first;
        for c in self.top_conjuncts() {
            let NKind::Al { iv, body } = &self.nnf.nodes[c].kind else {
                continue;
            };
            let NKind::Lit { atom, neg: false } = &self.nnf.nodes[*body].kind else {
                continue;
            };
            let AtomKind::InRegion {
                pos: PosRef::Relay,
                region,
            } = &self.input.mission.formulas.atom(*atom).kind
            else {
                continue;
            };
            let Some(RegionKind::Box { lo, hi }) = self
                .input
                .mission
                .regions
                .get(region.index())
                .map(|r| &r.kind)
            else {
                continue;
            };
            self.tight_atoms.insert(atom.index());
            for j in first..=self.h {
                if !in_window(iv, 0, j) {
                    continue;
                }
                let bx = &mut self.boxes[j - first];
                let cut: Vec<Range> = bx
                    .iter()
                    .enumerate()
                    .map(|(k, r)| Range {
                        lo: r.lo.max(lo.get(k).copied().unwrap_or(f64::NEG_INFINITY)),
                        hi: r.hi.min(hi.get(k).copied().unwrap_or(f64::INFINITY)),
                    })
                    .collect();
                if cut.iter().all(|r| r.lo <= r.hi) {
                    *bx = cut;
                }
            }
        }
    }

    /// The indices of the window `j + iv` of an operand extending `ext` indices past the trace,
    /// clipped: all indices from ℓ+N+1+ext on share one value, so only the first of them (or
    /// the window's start) stands for them.
    fn window(&self, j: usize, iv: &Interval, ext: usize) -> std::ops::RangeInclusive<usize> {
        let lo = j + iv.lo as usize;
        let hi = match iv.hi {
            Bound::Finite(b) => j + b as usize,
            Bound::Unbounded => usize::MAX,
        };
        lo..=hi.min((self.h + 1 + ext).max(lo))
    }

    /// The indices `[max(j − hi, 0), j − lo]` of a past window at j, `None` when empty (j < lo).
    fn past_window(j: usize, iv: &Interval) -> Option<(usize, usize)> {
        let top = j.checked_sub(iv.lo as usize)?;
        let bottom = match iv.hi {
            Bound::Finite(b) => j.saturating_sub(b as usize),
            Bound::Unbounded => 0,
        };
        Some((bottom, top))
    }

    /// The key under which operand `n` at index k is encoded: past ℓ+N + ext(n) + 1 its literal
    /// no longer changes, so later indices share that one (unless its tail is a constant and no
    /// past operator extends it, which [`walk::Demand::ready`] answers directly).
    fn key(&self, (n, k, req): (usize, usize, bool)) -> (usize, usize, bool) {
        match self.nnf.nodes.get(n) {
            Some(node) if k > self.h && !(node.ext == 0 && node.tail.is_some()) => {
                (n, k.min(self.h + 1 + node.ext), req)
            }
            _ => (n, k, req),
        }
    }

    fn ext(&self, n: usize) -> usize {
        self.nnf.nodes.get(n).map_or(0, |x| x.ext)
    }

    fn require(&mut self, l: Lit) -> Lit {
        match l {
            Lit::Var(v) => {
                self.model.vars[v.index()].lo = 1.0;
                Lit::Const(true)
            }
            c => c,
        }
    }

    /// z(n, j), enforced when `req`: evaluated on demand with an explicit stack
    /// ([`walk::demand`]), memoised per (node, index).
    fn lit(&mut self, n: usize, j: usize, req: bool) -> Result<Lit, Diagnostic> {
        walk::demand(self, (n, j, req))
    }

    /// Advances an until (release) frame: at each index k of j..=end, the term of k (once k
    /// is in the window) then the prefix through k. Past the trace every lhs literal is the
    /// same constant, so the prefix is final after one of them and k jumps to the window's
    /// start: the work never depends on the interval's lower end.
    fn until_step(
        &mut self,
        src: FormulaId,
        base: &str,
        j: usize,
        req: bool,
        u: &mut UntilState,
        input: Option<Lit>,
    ) -> Result<walk::Step<(usize, usize, bool), Lit>, Diagnostic> {
        let o = |k| origin(Role::Window, src, k);
        let dual = u.dual;
        match (u.waiting.take(), input) {
            (None, _) => {
                if (u.k >= u.start) != u.back || u.k == u.start {
                    u.waiting = Some(Side::Rhs);
                    return Ok(walk::Step::Need(self.key((u.rhs, u.k, false))));
                }
            }
            (Some(Side::Rhs), Some(r)) => {
                let name = format!("{base}_w{}", u.k);
                let term = if dual {
                    self.or(vec![r, u.prefix], &name, o(u.k), req)
                } else {
                    self.and(vec![r, u.prefix], &name, o(u.k), false)
                };
                u.terms.push(term);
            }
            (Some(Side::Lhs), Some(l)) => {
                let name = if u.back {
                    format!("pre_{base}_b{}", u.k)
                } else {
                    format!("pre_{base}_{}", u.k + 1)
                };
                u.prefix = if dual {
                    self.or(vec![u.prefix, l], &name, o(u.k + 1), false)
                } else {
                    self.and(vec![u.prefix, l], &name, o(u.k + 1), false)
                };
                u.k = if u.back {
                    u.k - 1
                } else if u.k > self.h + self.ext(u.lhs) && u.k + 1 < u.start {
                    u.start
                } else {
                    u.k + 1
                };
                return self.until_step(src, base, j, req, u, None);
            }
            (Some(_), None) => return Err(bug("until frame resumed without a value".to_string())),
        }
        if u.k == u.end || u.prefix == Lit::Const(dual) {
            let terms = std::mem::take(&mut u.terms);
            return Ok(walk::Step::Done(if dual {
                self.and(terms, base, o(j), req)
            } else {
                self.or(terms, base, o(j), req)
            }));
        }
        u.waiting = Some(Side::Lhs);
        Ok(walk::Step::Need(self.key((u.lhs, u.k, false))))
    }

    /// Conjunction with folding: z ≤ zₖ, z continuous.
    fn and(&mut self, ls: Vec<Lit>, base: &str, o: RowOrigin, req: bool) -> Lit {
        if ls.contains(&Lit::Const(false)) {
            return Lit::Const(false);
        }
        let vars = distinct_vars(&ls);
        if req {
            for v in vars {
                self.require(Lit::Var(v));
            }
            return Lit::Const(true);
        }
        match vars.as_slice() {
            [] => Lit::Const(true),
            [v] => Lit::Var(*v),
            _ => {
                let z = lit_var(
                    &mut self.model,
                    format!("z_{base}"),
                    VarKind::Continuous,
                    node_var(&o, 0),
                );
                for (k, v) in vars.iter().enumerate() {
                    self.model.add_row(
                        format!("and_{base}_{k}"),
                        o.clone(),
                        LinExpr::from_terms([(z, 1.0), (*v, -1.0)], 0.0),
                        Sense::Le,
                        0.0,
                    );
                }
                Lit::Var(z)
            }
        }
    }

    /// Disjunction with folding: z ≤ Σ zₖ (standard) or a selection of one operand with
    /// ⌈log₂ k⌉ binaries (compact).
    fn or(&mut self, ls: Vec<Lit>, base: &str, o: RowOrigin, req: bool) -> Lit {
        if ls.contains(&Lit::Const(true)) {
            return Lit::Const(true);
        }
        let vars = distinct_vars(&ls);
        match vars.as_slice() {
            [] => return Lit::Const(false),
            [v] => {
                return if req {
                    self.require(Lit::Var(*v))
                } else {
                    Lit::Var(*v)
                };
            }
            _ => {}
        }
        let z = (!req).then(|| {
            let origin = node_var(&o, 0);
            lit_var(
                &mut self.model,
                format!("z_{base}"),
                VarKind::Continuous,
                origin,
            )
        });
        let mut e = LinExpr::new();
        if self.opts.encoding == Encoding::Compact {
            let bits = usize::BITS - (vars.len() - 1).leading_zeros();
            let w: Vec<VarId> = (0..bits)
                .map(|i| {
                    let origin = VarOrigin {
                        stands: o.node.map_or(Stands::Auxiliary, Stands::Selector),
                        ..node_var(&o, i as usize)
                    };
                    lit_var(
                        &mut self.model,
                        format!("w_{base}_{i}"),
                        VarKind::Binary,
                        origin,
                    )
                })
                .collect();
            for (k, v) in vars.iter().enumerate() {
                let lam = lit_var(
                    &mut self.model,
                    format!("sel_{base}_{k}"),
                    VarKind::Continuous,
                    node_var(&o, k + 1),
                );
                e.add_term(lam, -1.0);
                self.model.add_row(
                    format!("or_{base}_{k}"),
                    o.clone(),
                    LinExpr::from_terms([(lam, 1.0), (*v, -1.0)], 0.0),
                    Sense::Le,
                    0.0,
                );
                for (i, wi) in w.iter().enumerate() {
                    let (c, rhs) = if (k >> i) & 1 == 1 {
                        (-1.0, 0.0)
                    } else {
                        (1.0, 1.0)
                    };
                    self.model.add_row(
                        format!("or_{base}_{k}_b{i}"),
                        o.clone(),
                        LinExpr::from_terms([(lam, 1.0), (*wi, c)], 0.0),
                        Sense::Le,
                        rhs,
                    );
                }
            }
        } else {
            for v in &vars {
                e.add_term(*v, -1.0);
            }
        }
        let sense = if self.opts.encoding == Encoding::Compact {
            Sense::Eq
        } else {
            Sense::Le
        };
        match z {
            Some(z) => {
                e.add_term(z, 1.0);
                self.model.add_row(format!("or_{base}"), o, e, sense, 0.0);
                Lit::Var(z)
            }
            None => {
                self.model.add_row(format!("or_{base}"), o, e, sense, -1.0);
                Lit::Const(true)
            }
        }
    }

    /// The literal of an atom at index j.
    fn atom_lit(
        &mut self,
        src: FormulaId,
        atom: AtomId,
        neg: bool,
        j: usize,
        req: bool,
    ) -> Result<Lit, Diagnostic> {
        let ell = self.setup.ell;
        if j < self.setup.first {
            if self.rob.is_some() {
                let rho = self
                    .input
                    .history_rho
                    .get(atom.index())
                    .and_then(|h| h.get(j))
                    .ok_or_else(|| {
                        bug(format!("no history robustness for atom {} at {j}", atom.0))
                    })?;
                let rho = if neg { -rho } else { *rho };
                let base = format!("a{}{}_t{j}", atom.0, if neg { "n" } else { "" });
                let whole = AtomLiteral {
                    atom,
                    negated: neg,
                    facet: 0,
                };
                return self.known(src, whole, j, &base, rho, req);
            }
            self.stats.const_literals += 1;
            let v = self
                .input
                .history
                .get(atom.index())
                .and_then(|h| h.get(j))
                .ok_or_else(|| bug(format!("no history for atom {} at {j}", atom.0)))?;
            // Plans encoded exactly are executed within round-off of their boundaries: their
            // history's literals hold within the re-checks' relative tolerance, by polarity.
            let at = |h: &[Vec<f64>]| h.get(atom.index()).and_then(|h| h.get(j)).copied();
            let within = self.opts.margin_scope == MarginScope::Complements
                && at(self.input.history_rho)
                    .zip(at(self.input.history_scale))
                    .is_some_and(|(rho, scale)| {
                        let rho = if neg { -rho } else { rho };
                        atoms::holds_within(rho, scale, atoms::CHECK_TOL)
                    });
            return Ok(Lit::Const(*v != neg || within));
        }
        let key = (atom.index(), neg, j, 0);
        if let Some(&l) = self.memo.atoms.get(&key) {
            self.stats.memo_hits += 1;
            return Ok(if req { self.require(l) } else { l });
        }
        let m = self.input.mission;
        let a = m.formulas.atom(atom);
        let pred =
            predicate::classify(m, a, neg, self.input.estimates, j - ell, self.opts.distance)?;
        let base = format!("a{}{}_t{j}", atom.0, if neg { "n" } else { "" });
        let o = origin(Role::Predicate, src, j);
        let whole = AtomLiteral {
            atom,
            negated: neg,
            facet: 0,
        };
        let l = match pred {
            Pred::Known { rho, .. } if self.rob.is_some() => {
                self.known(src, whole, j, &base, rho, req)?
            }
            Pred::Known { holds, .. } => {
                self.stats.const_literals += 1;
                Lit::Const(holds)
            }
            Pred::Conj(halves) => self.halves(whole, j, &base, &halves, o, req)?,
            Pred::InnerBall {
                halves,
                center,
                radius,
            } => {
                // As in `ball`: false when no point of the box is within radius − ρ_min.
                let floor = self.rob.map_or(0.0, |r| r.floor);
                if bigm::distance_range(&center, self.boxy(atom, j)?).lo > radius - floor {
                    self.stats.const_literals += 1;
                    Lit::Const(false)
                } else {
                    self.halves(whole, j, &base, &halves, o, req)?
                }
            }
            Pred::Disj(halves) => {
                let mut ls = Vec::with_capacity(halves.len());
                for (f, h) in halves.iter().enumerate() {
                    let name = format!("{base}_d{f}");
                    let fkey = (atom.index(), neg, j, f + 1);
                    let l = match self.memo.atoms.get(&fkey) {
                        Some(&l) => l,
                        None => {
                            let facet = AtomLiteral {
                                facet: u32::try_from(f + 1).unwrap_or(u32::MAX),
                                ..whole
                            };
                            let one = std::slice::from_ref(h);
                            self.halves(facet, j, &name, one, o.clone(), false)?
                        }
                    };
                    self.memo.atoms.insert(fkey, l);
                    ls.push(l);
                }
                self.or(ls, &base, o, req)
            }
            Pred::Ball { center, radius } => self.ball(whole, j, &base, &center, radius, o, req)?,
        };
        self.memo.atoms.insert(key, l);
        Ok(l)
    }

    /// The planning margin of a literal's rows (`EncodeOptions::margin_scope`).
    fn margin(&self, lit: AtomLiteral) -> f64 {
        match self.opts.margin_scope {
            MarginScope::All => self.opts.margin,
            MarginScope::Complements if lit.negated => self.opts.margin,
            MarginScope::Complements => 0.0,
        }
    }

    /// What a tightened row's big-M adds to cover its tightening `t`, so that the relaxed row
    /// (literal off) is the output box itself. Under [`MarginScope::Complements`] the required
    /// atoms sit on the box's boundary (the relay on D's floor at z = η in
    /// `specs/paper3d.mtl`), which a relaxed row tightened by `t` would cut away; under
    /// [`MarginScope::All`] the box's own rows are tightened too, so the boundary is never
    /// reached and the big-M is left as it was (0).
    fn relaxed_slack(&self, t: f64) -> f64 {
        match self.opts.margin_scope {
            MarginScope::All => 0.0,
            MarginScope::Complements => t,
        }
    }

    /// The output box at j valid for the atom's rows: the tightened one, except for the atoms
    /// that tightened it (their rows are what makes the tightening valid).
    fn boxy(&self, atom: AtomId, j: usize) -> Result<&[Range], Diagnostic> {
        let boxes = if self.tight_atoms.contains(&atom.index()) {
            &self.reach
        } else {
            &self.boxes
        };
        boxes
            .get(j - self.setup.first)
            .map(Vec::as_slice)
            .ok_or_else(|| bug(format!("no output box at {j}")))
    }

    fn unbounded(&self, atom: AtomId, j: usize) -> Diagnostic {
        Diagnostic::error(
            codes::E0404_UNBOUNDED,
            format!(
                "the relay's reachable output at step {j} is unbounded, so this atom has no big-M"
            ),
        )
        .with_label(
            self.input.mission.formulas.atom(atom).span,
            "needs a bounded output",
        )
        .with_help("give input bounds (and state bounds) for the relay so its outputs stay bounded")
    }

    /// E0410 when `big_m`, the big-M of a row with right-hand side (or radius) `b`, exceeds
    /// [`limits::MAX_BIG_M_RATIO`] · (1 + |b|).
    fn check_big_m(&self, atom: AtomId, j: usize, big_m: f64, b: f64) -> Result<(), Diagnostic> {
        let limit = limits::MAX_BIG_M_RATIO * (1.0 + b.abs());
        if big_m <= limit {
            return Ok(());
        }
        let reach = self
            .boxy(atom, j)?
            .iter()
            .map(|r| r.lo.abs().max(r.hi.abs()))
            .fold(0.0, f64::max);
        Err(Diagnostic::error(
            codes::E0410_BIG_M_TOO_LARGE,
            format!(
                "this atom needs a big-M of {big_m:.3e} at step {j}, more than {:.0e} × (1 + |b|) = {limit:.3e}: the model is too badly scaled to plan with",
                limits::MAX_BIG_M_RATIO
            ),
        )
        .with_label(
            self.input.mission.formulas.atom(atom).span,
            format!(
                "the relay's outputs reach ±{reach:.3e} at step {j}, its bound is |b| = {}",
                b.abs()
            ),
        )
        .with_help("big-M values come from the relay's reachable outputs, which its input and state bounds decide: tighten `bounds` on the relay's inputs and states, or change units so that outputs, regions and the entries of B and C have similar magnitudes"))
    }

    fn literal_kind(&self) -> VarKind {
        match self.opts.encoding {
            Encoding::Standard => VarKind::Binary,
            Encoding::Compact => VarKind::Continuous,
        }
    }

    fn y_expr(&self, j: usize, terms: &[(usize, f64)]) -> LinExpr {
        let y = &self.y[j - self.setup.first];
        LinExpr::from_terms(
            terms
                .iter()
                .filter_map(|(k, a)| y.get(*k).map(|v| (*v, *a))),
            0.0,
        )
    }

    /// A known atom value ρ (history, estimates) in robustness mode: the literal "ρ ≥ r", a row
    /// over r alone unless the range of r decides it.
    fn known(
        &mut self,
        src: FormulaId,
        lit: AtomLiteral,
        j: usize,
        base: &str,
        rho: f64,
        req: bool,
    ) -> Result<Lit, Diagnostic> {
        let half = Half {
            terms: Vec::new(),
            rhs: rho,
            scale: 1.0,
            room: f64::INFINITY,
        };
        let o = origin(Role::Predicate, src, j);
        self.halves(lit, j, base, std::slice::from_ref(&half), o, req)
    }

    /// A conjunction of half-spaces sharing one literal: a·y − b ≤ M(1 − z) with
    /// M = max over the output box of a·y − b; half-spaces true on the whole box are dropped.
    /// In robustness mode each row is a·y + scale·r ≤ b: M covers r ≤ r̄, a half-space is
    /// dropped when its least margin is at least scale·r̄ and false when its largest margin is
    /// below scale·ρ_min.
    fn halves(
        &mut self,
        lit: AtomLiteral,
        j: usize,
        base: &str,
        halves: &[Half],
        o: RowOrigin,
        req: bool,
    ) -> Result<Lit, Diagnostic> {
        let atom = lit.atom;
        let rob = self.rob;
        let (floor, rhi) = rob.map_or((0.0, 0.0), |r| (r.floor, r.hi));
        let reads_y = halves.iter().any(|h| !h.terms.is_empty());
        let boxy: Vec<Range> = if reads_y {
            self.boxy(atom, j)?.to_vec()
        } else {
            Vec::new()
        };
        let mut live = Vec::new();
        for (f, h) in halves.iter().enumerate() {
            let r = linear_range(&h.terms, &boxy);
            if r.lo - h.rhs + h.scale * floor > 0.0 {
                self.stats.const_literals += 1;
                return Ok(Lit::Const(false));
            }
            let big_m = r.hi - h.rhs + h.scale * rhi;
            if big_m > 0.0 {
                live.push((f, h, big_m));
            }
        }
        if live.is_empty() {
            self.stats.const_literals += 1;
            return Ok(Lit::Const(true));
        }
        let z = if req {
            None
        } else {
            if live.iter().any(|(_, _, m)| !m.is_finite()) {
                return Err(self.unbounded(atom, j));
            }
            for (_, h, big_m) in &live {
                self.check_big_m(atom, j, *big_m, h.rhs)?;
            }
            let kind = self.literal_kind();
            let origin = VarOrigin::at(Stands::Atom(lit), time(j));
            Some(lit_var(&mut self.model, format!("z_{base}"), kind, origin))
        };
        for (f, h, big_m) in live {
            let mut e = if h.terms.is_empty() {
                LinExpr::new()
            } else {
                self.y_expr(j, &h.terms)
            };
            let t = predicate::tightening(self.margin(lit), h.rhs, h.room);
            let mut rhs = h.rhs - t;
            if let Some(r) = rob {
                e.add_term(r.var, h.scale);
            }
            if let Some(z) = z {
                let big_m = big_m + self.relaxed_slack(t);
                e.add_term(z, big_m);
                rhs += big_m;
            }
            self.model
                .add_row(format!("pred_{base}_f{f}"), o.clone(), e, Sense::Le, rhs);
        }
        Ok(z.map_or(Lit::Const(true), Lit::Var))
    }

    /// ‖(y − c)‖₂ ≤ radius + M(1 − z), M = max over the box of ‖y − c‖ − radius; in robustness
    /// mode ‖(y − c)‖₂ ≤ radius − r + M(1 − z) with M covering r ≤ r̄.
    #[allow(
        clippy::too_many_arguments,
        reason = "one call site, all parts of the cone"
    )]
    fn ball(
        &mut self,
        lit: AtomLiteral,
        j: usize,
        base: &str,
        center: &[(usize, f64)],
        radius: f64,
        o: RowOrigin,
        req: bool,
    ) -> Result<Lit, Diagnostic> {
        let atom = lit.atom;
        let rob = self.rob;
        let (floor, rhi) = rob.map_or((0.0, 0.0), |r| (r.floor, r.hi));
        let d = bigm::distance_range(center, self.boxy(atom, j)?);
        if d.lo > radius - floor {
            self.stats.const_literals += 1;
            return Ok(Lit::Const(false));
        }
        if d.hi <= radius - rhi {
            self.stats.const_literals += 1;
            return Ok(Lit::Const(true));
        }
        let tight = predicate::tightening(self.margin(lit), radius, radius);
        let big_m = d.hi - radius + rhi + self.relaxed_slack(tight);
        let mut t = LinExpr::constant(radius - tight);
        let z = if req {
            None
        } else {
            if !big_m.is_finite() {
                return Err(self.unbounded(atom, j));
            }
            self.check_big_m(atom, j, big_m, radius)?;
            let kind = self.literal_kind();
            let origin = VarOrigin::at(Stands::Atom(lit), time(j));
            let z = lit_var(&mut self.model, format!("z_{base}"), kind, origin);
            t.add_constant(big_m);
            t.add_term(z, -big_m);
            Some(z)
        };
        if let Some(r) = rob {
            t.add_term(r.var, -1.0);
        }
        let xs = center
            .iter()
            .map(|(k, c)| {
                let mut e = self.y_expr(j, &[(*k, 1.0)]);
                e.add_constant(-c);
                e
            })
            .collect();
        self.model.add_cone(format!("cone_{base}"), o, t, xs);
        Ok(z.map_or(Lit::Const(true), Lit::Var))
    }
}

/// A literal z(n, j) being encoded: the node's operands are requested one at a time (in the
/// order the recursive definition reads them, so variables and rows are created in that order).
pub(crate) struct LitFrame {
    src: FormulaId,
    j: usize,
    req: bool,
    base: String,
    work: Work,
}

enum Work {
    /// Constants and atoms: no operand.
    Leaf(NKind),
    /// ∧/∨ of operands at j, or of a window of one operand.
    Gather {
        items: Items,
        ls: Vec<Lit>,
        and: bool,
        role: Role,
        /// Whether the operands are required too.
        child_req: bool,
        /// Stop at the first operand folded to true (`F` windows).
        stop_on_true: bool,
    },
    /// Until (or its dual release when `dual`), see [`Enc::until_step`].
    Until(Box<UntilState>),
}

enum Items {
    /// The operands, at the frame's index; `next` is the next one to request.
    At { operands: Vec<usize>, next: usize },
    /// One operand over a window of indices.
    Window {
        body: usize,
        ks: std::ops::RangeInclusive<usize>,
    },
}

/// `[lhs U_I rhs]` at j: the paper's expansion with shared prefix conjunctions, or the dual
/// release ⋀_{j'} (rhs_{j'} ∨ ⋁_{j ≤ j'' < j'} lhs_{j''}). With `back`, the same expansion
/// walked from j down to the past window [end, start]: `lhs S_I rhs` (prefix over (j′, j]) or
/// its dual.
struct UntilState {
    lhs: usize,
    rhs: usize,
    dual: bool,
    back: bool,
    start: usize,
    end: usize,
    /// The index being expanded.
    k: usize,
    prefix: Lit,
    terms: Vec<Lit>,
    /// The operand value the frame waits for.
    waiting: Option<Side>,
}

#[derive(Clone, Copy)]
enum Side {
    Lhs,
    Rhs,
}

impl walk::Demand for Enc<'_> {
    type Key = (usize, usize, bool);
    type Value = Lit;
    type Frame = LitFrame;
    type Error = Diagnostic;

    fn ready(&mut self, (n, j, req): (usize, usize, bool)) -> Result<Option<Lit>, Diagnostic> {
        let node = self
            .nnf
            .nodes
            .get(n)
            .ok_or_else(|| bug(format!("no NNF node {n}")))?;
        if j > self.h
            && node.ext == 0
            && let Some(tail) = node.tail
        {
            if matches!(node.kind, NKind::Lit { .. }) {
                self.stats.const_literals += 1;
            }
            return Ok(Some(Lit::Const(tail)));
        }
        if let Some(&l) = self.memo.nodes.get(&(n, j)) {
            self.stats.memo_hits += 1;
            return Ok(Some(if req { self.require(l) } else { l }));
        }
        Ok(None)
    }

    fn start(&mut self, (n, j, req): (usize, usize, bool)) -> Result<LitFrame, Diagnostic> {
        let node = self
            .nnf
            .nodes
            .get(n)
            .ok_or_else(|| bug(format!("no NNF node {n}")))?;
        let (src, base) = (node.src, format!("{}_t{j}", node.tag()));
        let gather = |items, and, role, child_req, stop_on_true| Work::Gather {
            items,
            ls: Vec::new(),
            and,
            role,
            child_req,
            stop_on_true,
        };
        let at = |cs: &[usize]| Items::At {
            operands: cs.to_vec(),
            next: 0,
        };
        let work = match &node.kind {
            k @ (NKind::Const(_) | NKind::Lit { .. }) => Work::Leaf(k.clone()),
            NKind::And(cs) => gather(at(cs), true, Role::And, req, false),
            NKind::Or(cs) => gather(at(cs), false, Role::Or, false, false),
            NKind::Ev { iv, body } => {
                let items = Items::Window {
                    body: *body,
                    ks: self.window(j, iv, self.ext(*body)),
                };
                gather(items, false, Role::Window, false, true)
            }
            NKind::Al { iv, body } => {
                let items = Items::Window {
                    body: *body,
                    ks: self.window(j, iv, self.ext(*body)),
                };
                gather(items, true, Role::Window, req, false)
            }
            NKind::Past { iv, body, all } => {
                let items = match Self::past_window(j, iv) {
                    Some((bottom, top)) => Items::Window {
                        body: *body,
                        ks: bottom..=top,
                    },
                    None => at(&[]),
                };
                if *all {
                    gather(items, true, Role::Window, req, false)
                } else {
                    gather(items, false, Role::Window, false, true)
                }
            }
            NKind::Since { lhs, rhs, iv, dual } => match Self::past_window(j, iv) {
                None => Work::Leaf(NKind::Const(*dual)),
                Some((bottom, top)) => Work::Until(Box::new(UntilState {
                    lhs: *lhs,
                    rhs: *rhs,
                    dual: *dual,
                    back: true,
                    start: top,
                    end: bottom,
                    k: j,
                    prefix: Lit::Const(!*dual),
                    terms: Vec::new(),
                    waiting: None,
                })),
            },
            NKind::Until { lhs, rhs, iv } | NKind::Release { lhs, rhs, iv } => {
                let dual = matches!(node.kind, NKind::Release { .. });
                let win = self.window(j, iv, self.ext(*lhs).max(self.ext(*rhs)));
                Work::Until(Box::new(UntilState {
                    lhs: *lhs,
                    rhs: *rhs,
                    dual,
                    back: false,
                    start: *win.start(),
                    end: *win.end(),
                    k: j,
                    prefix: Lit::Const(!dual),
                    terms: Vec::new(),
                    waiting: None,
                }))
            }
        };
        Ok(LitFrame {
            src,
            j,
            req,
            base,
            work,
        })
    }

    fn resume(
        &mut self,
        f: &mut LitFrame,
        input: Option<Lit>,
    ) -> Result<walk::Step<(usize, usize, bool), Lit>, Diagnostic> {
        let (src, j, req) = (f.src, f.j, f.req);
        match &mut f.work {
            Work::Leaf(NKind::Lit { atom, neg }) => {
                let (atom, neg) = (*atom, *neg);
                Ok(walk::Step::Done(self.atom_lit(src, atom, neg, j, req)?))
            }
            Work::Leaf(NKind::Const(b)) => Ok(walk::Step::Done(Lit::Const(*b))),
            Work::Leaf(_) => Err(bug("a non-leaf NNF node framed as a leaf".to_string())),
            Work::Gather {
                items,
                ls,
                and,
                role,
                child_req,
                stop_on_true,
            } => {
                let stop = match input {
                    Some(l) => {
                        ls.push(l);
                        *stop_on_true && l == Lit::Const(true)
                    }
                    None => false,
                };
                let next = if stop {
                    None
                } else {
                    match items {
                        Items::At { operands, next } => {
                            let c = operands.get(*next).copied();
                            *next += 1;
                            c.map(|c| (c, j))
                        }
                        Items::Window { body, ks } => ks.next().map(|k| (*body, k)),
                    }
                };
                if let Some((c, k)) = next {
                    return Ok(walk::Step::Need(self.key((c, k, *child_req))));
                }
                let o = origin(*role, src, j);
                let ls = std::mem::take(ls);
                Ok(walk::Step::Done(if *and {
                    self.and(ls, &f.base, o, req)
                } else {
                    self.or(ls, &f.base, o, req)
                }))
            }
            Work::Until(u) => self.until_step(src, &f.base, j, req, u, input),
        }
    }

    fn finish(&mut self, (n, j, _): (usize, usize, bool), l: &Lit) {
        self.memo.nodes.insert((n, j), *l);
    }
}

/// Whether index `k` lies in the window `j + iv`.
fn in_window(iv: &Interval, j: usize, k: usize) -> bool {
    let lo = j + iv.lo as usize;
    k >= lo
        && match iv.hi {
            Bound::Finite(b) => k <= j + b as usize,
            Bound::Unbounded => true,
        }
}

/// The variables among the literals, first occurrence order, without repeats.
fn distinct_vars(ls: &[Lit]) -> Vec<VarId> {
    let mut out: Vec<VarId> = Vec::with_capacity(ls.len());
    for l in ls {
        if let Lit::Var(v) = l
            && !out.contains(v)
        {
            out.push(*v);
        }
    }
    out
}
