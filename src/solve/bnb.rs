//! The branch-and-bound search over binaries.
//!
//! Consumes: a [`Relaxation`], the root bounds, the binary variables, an optional first
//! incumbent and the [`Settings`]. Produces: a [`SearchOutcome`] (status, incumbent, bound,
//! node count). Nodes are chosen best-bound first with optional depth-first dives; the branching
//! binary is the most fractional one or the one with the best pseudo-cost product. A node the
//! relaxation prunes (infeasible, or above the cutoff) gives its dual proof to the
//! [`ConflictPool`], whose rows are propagated at every later node before its solve. Every
//! decision depends only on the input (ties go to the lower index, then the older node), so the
//! same input gives the same tree; only the time limit reads the clock (here between nodes, and
//! inside the relaxation solves through [`Relaxation::set_deadline`]: a node solve the deadline
//! stops ends the search with [`Status::TimeLimit`], its node still open).

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::{Duration, Instant};

use crate::solve::conflict::{ConflictPool, Propagated};
use crate::solve::heuristics::{DiveBudget, Incumbent, fix_and_propagate, polish};
use crate::solve::presolve::Propagator;
use crate::solve::relaxation::{RelaxStatus, Relaxation, WarmStart};
use crate::solve::settings::{Branching, NodeSelection, Settings};
use crate::solve::status::Status;
use crate::solve::{Observer, Progress};

/// Dives continue with the up child (binary = 1) unless the relaxed value is below this: in
/// big-M models a 1 commits a position to a region and propagation fixes its neighbours, while
/// a string of 0s only postpones the visit until the dive is infeasible.
const DIVE_UP_FROM: f64 = 0.1;

/// Budget of the fix-and-propagate dive at the root.
const ROOT_DIVE: DiveBudget = DiveBudget {
    solves: 400,
    propagations: 20_000,
    up_from: DIVE_UP_FROM,
};

/// An improvement heuristic: a better incumbent than the given one (or the same) and the
/// relaxations it solved. The second argument is a relaxation solution to guide it, the third
/// whether the incumbent changed since the heuristic last saw it.
pub type Improve<'a> = &'a dyn Fn(Incumbent, Option<&[f64]>, bool) -> (Incumbent, u64);

/// Nodes the tree solves before the improvement heuristic runs: small searches (the paper's
/// models up to N ≈ 10) finish within them and never pay for it.
const IMPROVE_AFTER: u64 = 300;

/// Nodes between later rounds of the improvement heuristic while the gap stays open; each
/// round is guided by the latest node relaxation, so it searches somewhere new.
const IMPROVE_EVERY: u64 = 500;

/// The improvement heuristic runs only while the relative gap is above this: a search this
/// close to its bound gains more from the tree than from re-optimising the incumbent.
const IMPROVE_GAP: f64 = 0.1;

/// A construction heuristic: a first incumbent, if it finds one, and the relaxations it solved.
pub type Construct<'a> = &'a dyn Fn() -> (Option<Incumbent>, u64);

/// What the search works on besides the relaxation.
#[derive(Clone)]
pub struct Problem<'a> {
    /// Lower bounds at the root.
    pub lo: Vec<f64>,
    /// Upper bounds at the root.
    pub hi: Vec<f64>,
    /// Indices of the binary variables.
    pub binaries: Vec<usize>,
    /// Bound propagation applied at every node, if any.
    pub propagator: Option<&'a Propagator>,
    /// The binaries as (variable, time index) in the order the root fix-and-propagate dive
    /// decides them (see [`crate::solve::heuristics::time_order`]); empty disables that dive.
    pub order: Vec<(usize, u32)>,
    /// Improvement heuristic, run on the incumbent when the tree has solved `IMPROVE_AFTER`
    /// (300) nodes and then every `IMPROVE_EVERY` (500) more, while the gap is above
    /// `IMPROVE_GAP` (10 %).
    pub improve: Option<Improve<'a>>,
    /// Construction heuristic, run at the root when the root heuristics found no incumbent.
    pub construct: Option<Construct<'a>>,
    /// Called with each [`Progress`] entry as it is recorded (the incumbent or the bound
    /// improved), for a live display; it cannot change the search.
    pub observe: Option<Observer<'a>>,
}

/// Result of [`search`].
#[derive(Clone, Debug, PartialEq)]
pub struct SearchOutcome {
    /// Why the search stopped.
    pub status: Status,
    /// The best point found.
    pub incumbent: Option<Incumbent>,
    /// Proven lower bound on the optimum.
    pub bound: f64,
    /// Relaxations solved in the tree.
    pub nodes: u64,
    /// Relaxations solved by heuristics.
    pub heuristic_solves: u64,
    /// Iteration-limited child solves of strong branching.
    pub strong_solves: u64,
    /// Time from `started` to the first incumbent.
    pub time_to_first_incumbent: Option<Duration>,
    /// Relaxations solved only to reduced accuracy.
    pub inaccurate_solves: u64,
    /// Relaxations the solver gave up on.
    pub failed_solves: u64,
    /// Relaxation-solver iterations of the tree's node solves.
    pub lp_iterations: u64,
    /// Conflict rows learnt from the dual proofs of pruned nodes.
    pub conflicts: u64,
    /// Nodes pruned by a conflict row before their relaxation was solved.
    pub conflict_prunes: u64,
    /// When the incumbent or the bound improved.
    pub progress: Vec<Progress>,
}

impl SearchOutcome {
    /// A search that ended without incumbent or bound (unbounded relaxation, numerical failure
    /// at the root), with its counts `[nodes, heuristic_solves, inaccurate, failed]`.
    fn unproven(status: Status, [nodes, heuristic_solves, inaccurate, failed]: [u64; 4]) -> Self {
        Self {
            status,
            incumbent: None,
            bound: f64::NEG_INFINITY,
            nodes,
            heuristic_solves,
            strong_solves: 0,
            time_to_first_incumbent: None,
            inaccurate_solves: inaccurate,
            failed_solves: failed,
            lp_iterations: 0,
            conflicts: 0,
            conflict_prunes: 0,
            progress: Vec::new(),
        }
    }
}

/// An open node: the branching decisions from the root and the parent's bound.
#[derive(Clone, Debug)]
struct Node {
    bound: f64,
    id: u64,
    fixings: Vec<(usize, bool)>,
    branched: Option<Branched>,
    /// The parent's final basis, for relaxations that warm-start.
    warm: Option<WarmStart>,
}

/// How a node was created, for pseudo-cost updates.
#[derive(Clone, Copy, Debug)]
struct Branched {
    /// Position in `Problem::binaries`.
    pos: usize,
    up: bool,
    /// Distance the branching moved the binary (f for down, 1 − f for up).
    distance: f64,
    parent_objective: f64,
}

impl PartialEq for Node {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Node {
    /// Reversed so that the max-heap pops the lowest bound, then the oldest node.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .bound
            .total_cmp(&self.bound)
            .then_with(|| other.id.cmp(&self.id))
    }
}

/// Per-binary pseudo-costs: mean objective gain per unit of change, down and up.
#[derive(Clone, Debug)]
struct PseudoCosts {
    sum: Vec<[f64; 2]>,
    count: Vec<[u32; 2]>,
}

impl PseudoCosts {
    fn new(n: usize) -> Self {
        Self {
            sum: vec![[0.0; 2]; n],
            count: vec![[0; 2]; n],
        }
    }

    fn record(&mut self, b: Branched, objective: f64) {
        if b.distance <= 0.0 || !objective.is_finite() || !b.parent_objective.is_finite() {
            return;
        }
        let side = usize::from(b.up);
        self.sum[b.pos][side] += (objective - b.parent_objective).max(0.0) / b.distance;
        self.count[b.pos][side] += 1;
    }

    /// Mean over the initialised entries of one side (1 when none is).
    fn average(&self, side: usize) -> f64 {
        let (s, c) = self
            .sum
            .iter()
            .zip(&self.count)
            .filter(|(_, c)| c[side] > 0)
            .fold((0.0, 0u32), |(s, n), (sum, c)| {
                (s + sum[side] / f64::from(c[side]), n + 1)
            });
        if c == 0 { 1.0 } else { s / f64::from(c) }
    }

    fn estimate(&self, pos: usize, side: usize, average: f64) -> f64 {
        match self.count[pos][side] {
            0 => average,
            c => self.sum[pos][side] / f64::from(c),
        }
    }
}

/// Allowed slack below the incumbent objective before a node is pruned.
fn gap_tolerance(settings: &Settings, incumbent: f64) -> f64 {
    settings
        .abs_gap
        .max(settings.rel_gap * incumbent.abs().max(1e-9))
}

/// Chooses the binary to branch on among the fractional positions `(pos, value)`.
fn choose(
    settings: &Settings,
    fractional: &[(usize, f64)],
    costs: &PseudoCosts,
) -> Option<(usize, f64)> {
    let averages = [costs.average(0), costs.average(1)];
    let mut best: Option<(usize, f64, f64)> = None;
    for &(pos, v) in fractional {
        let f = v - v.floor();
        let score = match settings.branching {
            Branching::MostFractional => f.min(1.0 - f),
            Branching::PseudoCost | Branching::Reliability => {
                let down = f * costs.estimate(pos, 0, averages[0]);
                let up = (1.0 - f) * costs.estimate(pos, 1, averages[1]);
                down.max(1e-6) * up.max(1e-6)
            }
        };
        if best.is_none_or(|(_, _, s)| score > s) {
            best = Some((pos, v, score));
        }
    }
    best.map(|(pos, v, _)| (pos, v))
}

/// Mutable state of one search.
struct Search<'s> {
    settings: &'s Settings,
    started: Instant,
    incumbent: Option<Incumbent>,
    time_to_first_incumbent: Option<Duration>,
    next_id: u64,
    nodes: u64,
    bound: f64,
    /// The smallest bound of a node pruned because its bound reached the cutoff: such a node
    /// is only known to be worse than the incumbent by less than the gap tolerance, so its
    /// bound, not the incumbent's objective, is what the search proves about that subtree.
    pruned: f64,
    progress: Vec<Progress>,
    observe: Option<Observer<'s>>,
}

impl Search<'_> {
    fn record(&mut self) {
        let entry = Progress {
            seconds: self.started.elapsed().as_secs_f64(),
            nodes: self.nodes,
            objective: self
                .incumbent
                .as_ref()
                .map_or(f64::INFINITY, |i| i.objective),
            bound: self.bound,
        };
        if let Some(observe) = self.observe {
            observe(&entry);
        }
        self.progress.push(entry);
    }

    /// Prunes a subtree whose bound reached the cutoff: returns whether `bound` does, and if
    /// so records it in [`Search::pruned`].
    fn prune(&mut self, bound: f64) -> bool {
        let prune = bound >= self.cutoff();
        if prune {
            self.pruned = self.pruned.min(bound);
        }
        prune
    }

    /// Raises the recorded global bound (never lowers it).
    fn raise_bound(&mut self, bound: f64) {
        if bound > self.bound {
            self.bound = bound;
            self.record();
        }
    }

    fn offer(&mut self, candidate: Incumbent) {
        if self
            .incumbent
            .as_ref()
            .is_none_or(|inc| candidate.objective < inc.objective)
        {
            if self.settings.verbosity >= 2 {
                eprintln!(
                    "bnb: incumbent {:.6} at {:.3} s",
                    candidate.objective,
                    self.started.elapsed().as_secs_f64()
                );
            }
            if self.time_to_first_incumbent.is_none() {
                self.time_to_first_incumbent = Some(self.started.elapsed());
            }
            self.incumbent = Some(candidate);
            self.record();
        }
    }

    fn cutoff(&self) -> f64 {
        self.incumbent.as_ref().map_or(f64::INFINITY, |inc| {
            inc.objective - gap_tolerance(self.settings, inc.objective)
        })
    }

    fn child(
        &mut self,
        parent: &Node,
        fix: (usize, bool),
        branched: Option<Branched>,
        bound: f64,
        warm: Option<WarmStart>,
    ) -> Node {
        let mut fixings = parent.fixings.clone();
        fixings.push(fix);
        self.next_id += 1;
        Node {
            bound,
            id: self.next_id,
            fixings,
            branched,
            warm,
        }
    }
}

/// The conflict pool with what learning needs: which variables are binary, the root bounds.
struct Learner<'p> {
    /// `None` when conflict analysis is off.
    pool: Option<ConflictPool>,
    binary: Vec<bool>,
    roots: (&'p [f64], &'p [f64]),
}

impl Learner<'_> {
    /// Learns from the dual proof of the relaxation's last solve, made with the bounds `lo`,
    /// `hi` and the cutoff `cutoff` (+∞ when the solve proved infeasibility).
    fn learn<R: Relaxation>(&mut self, relax: &R, (lo, hi): (&[f64], &[f64]), cutoff: f64) {
        if let Some(pool) = self.pool.as_mut() {
            if let Some(proof) = relax.proof() {
                pool.learn(&proof, (lo, hi), self.roots, &self.binary, cutoff);
            }
        }
    }
}

/// How much strong branching one node does.
#[derive(Clone, Copy, Debug)]
struct StrongLimits {
    /// Observations per side after which a binary's pseudo-cost is trusted.
    reliability: u32,
    /// Binaries strong-branched at most.
    candidates: usize,
    /// Binaries without a better score after which strong branching stops.
    lookahead: usize,
    /// Dual simplex iterations per child.
    iterations: u64,
}

impl StrongLimits {
    /// The limits of [`Settings`] at a node of depth `depth`: above [`Settings::top_depth`]
    /// every binary is unreliable and the `top_*` limits apply.
    fn at(settings: &Settings, depth: usize) -> Self {
        if depth < settings.top_depth {
            Self {
                reliability: u32::MAX,
                candidates: settings.top_max_strong,
                lookahead: settings.top_lookahead,
                iterations: settings.top_strong_iterations,
            }
        } else {
            Self {
                reliability: settings.reliability,
                candidates: settings.max_strong,
                lookahead: settings.strong_lookahead,
                iterations: settings.strong_iterations,
            }
        }
    }
}

/// The branching choice of reliability branching and the work it cost.
struct StrongChoice {
    /// `(position, value, down bound, up bound)` of the chosen binary (bounds from strong
    /// branching, or −∞ when it was not strong-branched); `None` when no binary is fractional.
    pick: Option<(usize, f64, f64, f64)>,
    iterations: u64,
    solves: u64,
}

/// Reliability branching: pseudo-cost scores, with strong branching (both children solved
/// for a few dual iterations from the node's basis) for binaries whose pseudo-costs have too
/// few observations (every binary, with larger limits, near the root: [`StrongLimits::at`]).
/// Strong-branching results are recorded as pseudo-cost observations. A
/// child proven infeasible gets bound +∞, so the caller creates only the other child; a child
/// solve stops early once its bound passes `cutoff` (the caller does not create it either).
/// A child solve the deadline stopped ([`RelaxStatus::TimeLimit`]) records nothing and ends
/// strong branching. `parent` is the node's own bound.
fn strong_choose<R: Relaxation>(
    relax: &mut R,
    (lo, hi): (&[f64], &[f64]),
    problem: &Problem<'_>,
    fractional: &[(usize, f64)],
    costs: &mut PseudoCosts,
    (parent, cutoff): (f64, f64),
    limits: StrongLimits,
) -> StrongChoice {
    let observed = |c: &PseudoCosts, pos: usize| c.count[pos][0].min(c.count[pos][1]);
    let averages = [costs.average(0), costs.average(1)];
    let score = |down: f64, up: f64| down.max(1e-6) * up.max(1e-6);
    let mut ranked: Vec<(f64, usize, f64)> = fractional
        .iter()
        .map(|&(pos, v)| {
            let f = v - v.floor();
            let down = f * costs.estimate(pos, 0, averages[0]);
            let up = (1.0 - f) * costs.estimate(pos, 1, averages[1]);
            (score(down, up), pos, v)
        })
        .collect();
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut out = StrongChoice {
        pick: None,
        iterations: 0,
        solves: 0,
    };
    let mut best_score = f64::NEG_INFINITY;
    let mut since_best = 0;
    let mut strong = 0;
    let mut remembered = false;
    let (mut l, mut h) = (lo.to_vec(), hi.to_vec());
    for &(pc_score, pos, v) in &ranked {
        let f = v - v.floor();
        let reliable = observed(costs, pos) >= limits.reliability;
        let (this, down_bound, up_bound) = if reliable || strong >= limits.candidates {
            (pc_score, f64::NEG_INFINITY, f64::NEG_INFINITY)
        } else {
            strong += 1;
            if !remembered {
                relax.remember();
                remembered = true;
            }
            let j = problem.binaries[pos];
            let mut side = |l: &mut [f64], h: &mut [f64], up: bool| {
                if up {
                    l[j] = 1.0;
                } else {
                    h[j] = 0.0;
                }
                let r = relax.solve_with_cutoff(l, h, limits.iterations, cutoff);
                l[j] = lo[j];
                h[j] = hi[j];
                relax.recall();
                out.iterations += r.iterations;
                out.solves += 1;
                match r.status {
                    RelaxStatus::Optimal | RelaxStatus::IterationLimit | RelaxStatus::Cutoff => {
                        Some(r.objective.max(parent))
                    }
                    RelaxStatus::Infeasible => Some(f64::INFINITY),
                    RelaxStatus::TimeLimit => None,
                    RelaxStatus::Unbounded | RelaxStatus::Failed(_) => Some(parent),
                }
            };
            let (Some(down), Some(up)) = (side(&mut l, &mut h, false), side(&mut l, &mut h, true))
            else {
                // The deadline stopped a child solve: nothing learnt, strong branching ends
                // with the best candidate so far (this one, on its pseudo-cost score, if none).
                out.pick = out
                    .pick
                    .or(Some((pos, v, f64::NEG_INFINITY, f64::NEG_INFINITY)));
                return out;
            };
            for (bound, up_side, distance) in [(down, false, f), (up, true, 1.0 - f)] {
                if bound.is_finite() {
                    costs.record(
                        Branched {
                            pos,
                            up: up_side,
                            distance,
                            parent_objective: parent,
                        },
                        bound,
                    );
                }
            }
            if !down.is_finite() || !up.is_finite() {
                out.pick = Some((pos, v, down, up));
                return out;
            }
            (score(down - parent, up - parent), down, up)
        };
        if this > best_score {
            best_score = this;
            out.pick = Some((pos, v, down_bound, up_bound));
            since_best = 0;
        } else {
            since_best += 1;
            if since_best >= limits.lookahead {
                break;
            }
        }
    }
    out
}

/// Runs branch-and-bound on `relax` from the root bounds of `problem`; `start` is a first
/// incumbent (already checked feasible) and `started` the instant the time limit counts from.
pub fn search<R: Relaxation>(
    relax: &mut R,
    problem: &Problem<'_>,
    settings: &Settings,
    start: Option<Incumbent>,
    started: Instant,
) -> SearchOutcome {
    let mut s = Search {
        settings,
        started,
        incumbent: None,
        time_to_first_incumbent: None,
        next_id: 0,
        nodes: 0,
        bound: f64::NEG_INFINITY,
        pruned: f64::INFINITY,
        progress: Vec::new(),
        observe: problem.observe,
    };
    if let Some(inc) = start {
        s.offer(inc);
    }
    let nb = problem.binaries.len();
    let mut costs = PseudoCosts::new(nb);
    let mut open: BinaryHeap<Node> = BinaryHeap::new();
    let mut dive: Option<Node> = Some(Node {
        bound: f64::NEG_INFINITY,
        id: 0,
        fixings: Vec::new(),
        branched: None,
        warm: None,
    });
    let mut lost_bound = f64::INFINITY;
    let mut nodes = 0u64;
    let mut heuristic_solves = 0u64;
    let mut inaccurate = 0u64;
    let mut failed = 0u64;
    let mut lp_iterations = 0u64;
    let mut strong_solves = 0u64;
    let mut root_done = false;
    let mut next_improve = IMPROVE_AFTER;
    let mut improved_from: Option<f64> = None;
    let mut guide: Option<Vec<f64>> = None;
    let mut limit: Option<Status> = None;
    let mut conflict_prunes = 0u64;
    let mut learner = Learner {
        pool: settings.conflicts.then(ConflictPool::default),
        binary: vec![false; problem.lo.len()],
        roots: (&problem.lo, &problem.hi),
    };
    for &j in &problem.binaries {
        learner.binary[j] = true;
    }

    while let Some(node) = dive.take().or_else(|| open.pop()) {
        if s.prune(node.bound) {
            continue;
        }
        let global = open
            .peek()
            .map_or(node.bound, |n| n.bound.min(node.bound))
            .min(lost_bound)
            .min(s.pruned);
        if global.is_finite() {
            s.raise_bound(global);
        }
        if let Some(inc) = &s.incumbent {
            if inc.objective - global <= gap_tolerance(settings, inc.objective) {
                open.push(node);
                break;
            }
        }
        let has_inc = s.incumbent.is_some();
        if nodes >= settings.node_limit {
            limit = Some(Status::NodeLimit { incumbent: has_inc });
        } else if settings.time_limit.is_some_and(|t| started.elapsed() >= t) {
            limit = Some(Status::TimeLimit { incumbent: has_inc });
        }
        if limit.is_some() {
            open.push(node);
            break;
        }
        let stalled = s.incumbent.as_ref().is_some_and(|inc| {
            inc.objective - global > IMPROVE_GAP * inc.objective.abs().max(1e-9)
        });
        if nodes >= next_improve && stalled {
            if let (Some(improve), Some(inc)) = (problem.improve, s.incumbent.clone()) {
                next_improve = nodes + IMPROVE_EVERY;
                let changed = improved_from != Some(inc.objective);
                let (better, used) = improve(inc, guide.as_deref(), changed);
                improved_from = Some(better.objective);
                heuristic_solves += used;
                s.offer(better);
                if s.prune(node.bound) {
                    continue;
                }
            }
        }

        let mut lo = problem.lo.clone();
        let mut hi = problem.hi.clone();
        for &(pos, up) in &node.fixings {
            let j = problem.binaries[pos];
            let v = if up { 1.0 } else { 0.0 };
            lo[j] = v;
            hi[j] = v;
        }
        if let Some(p) = problem.propagator.filter(|_| settings.node_propagation) {
            let (mut plo, mut phi) = (lo.clone(), hi.clone());
            if !p.propagate(&mut plo, &mut phi, 5) {
                continue;
            }
            for &j in &problem.binaries {
                lo[j] = plo[j];
                hi[j] = phi[j];
            }
        }

        if let Some(pool) = &learner.pool {
            match pool.propagate(&mut lo, &mut hi) {
                Propagated::Pruned { cutoff } => {
                    s.pruned = s.pruned.min(cutoff);
                    conflict_prunes += 1;
                    continue;
                }
                Propagated::Fixed { cutoff, .. } => s.pruned = s.pruned.min(cutoff),
                Propagated::Nothing => {}
            }
        }

        if let Some(w) = &node.warm {
            relax.set_warm(w);
        }
        let cutoff = s.cutoff();
        let out = relax.solve_with_cutoff(&lo, &hi, u64::MAX, cutoff);
        nodes += 1;
        s.nodes = nodes;
        lp_iterations += out.iterations;
        inaccurate += u64::from(out.inaccurate);
        let is_root = !root_done;
        root_done = true;
        match out.status {
            RelaxStatus::Infeasible => {
                // A node the relaxation prunes teaches the pool the decisions that caused it.
                learner.learn(relax, (&lo, &hi), f64::INFINITY);
                continue;
            }
            RelaxStatus::Cutoff => {
                learner.learn(relax, (&lo, &hi), cutoff);
                if let Some(b) = node.branched {
                    costs.record(b, out.objective);
                }
                s.prune(out.objective.max(node.bound));
                continue;
            }
            RelaxStatus::Unbounded => {
                return SearchOutcome {
                    lp_iterations,
                    ..SearchOutcome::unproven(
                        Status::Unbounded,
                        [nodes, heuristic_solves, inaccurate, failed],
                    )
                };
            }
            RelaxStatus::Failed(what) => {
                failed += 1;
                let free = problem.binaries.iter().position(|&j| lo[j] < hi[j]);
                match free {
                    Some(pos) => {
                        let bound = node.bound;
                        let down = s.child(&node, (pos, false), None, bound, None);
                        let up = s.child(&node, (pos, true), None, bound, None);
                        open.push(down);
                        open.push(up);
                    }
                    None if is_root && s.incumbent.is_none() => {
                        return SearchOutcome {
                            lp_iterations,
                            ..SearchOutcome::unproven(
                                Status::NumericalTrouble { what },
                                [nodes, heuristic_solves, inaccurate, failed],
                            )
                        };
                    }
                    None => lost_bound = lost_bound.min(node.bound),
                }
                continue;
            }
            RelaxStatus::TimeLimit => {
                // Stopped by the deadline: nothing proven, the node stays open with its bound.
                open.push(node);
                limit = Some(Status::TimeLimit {
                    incumbent: s.incumbent.is_some(),
                });
                break;
            }
            RelaxStatus::Optimal => {}
            RelaxStatus::IterationLimit => unreachable!("full solves have no caller limit"),
        }
        let objective = out.objective.max(node.bound);
        if let Some(b) = node.branched {
            costs.record(b, out.objective);
        }
        if settings.verbosity >= 3 {
            eprintln!(
                "bnb: node {nodes} depth {} objective {objective:.6} open {}",
                node.fixings.len(),
                open.len()
            );
        }
        if s.prune(objective) {
            learner.learn(relax, (&lo, &hi), cutoff);
            continue;
        }
        let tol = settings.integrality_tol;
        let fractional: Vec<(usize, f64)> = problem
            .binaries
            .iter()
            .enumerate()
            .filter(|&(_, &j)| lo[j] < hi[j])
            .map(|(pos, &j)| (pos, out.x[j]))
            .filter(|(_, v)| (v - v.round()).abs() > tol)
            .collect();
        if !fractional.is_empty() && problem.improve.is_some() {
            guide.get_or_insert_with(Vec::new).clone_from(&out.x);
        }
        let warm = relax.warm();
        let strong = if settings.branching == Branching::Reliability && relax.warm_starts() {
            let st = strong_choose(
                relax,
                (&lo, &hi),
                problem,
                &fractional,
                &mut costs,
                (objective, s.cutoff()),
                StrongLimits::at(settings, node.fixings.len()),
            );
            lp_iterations += st.iterations;
            strong_solves += st.solves;
            Some(st)
        } else {
            None
        };
        let picked = match &strong {
            Some(st) => st.pick.map(|(pos, v, _, _)| (pos, v)),
            None => choose(settings, &fractional, &costs),
        };
        let Some((pos, v)) = picked else {
            let mut x = out.x;
            for &j in &problem.binaries {
                x[j] = x[j].round().clamp(lo[j], hi[j]);
            }
            s.offer(Incumbent {
                x,
                objective: out.objective,
            });
            continue;
        };
        if is_root {
            heuristic_solves += 1;
            if let Some(inc) = polish(
                relax,
                &lo,
                &hi,
                &problem.binaries,
                &out.x,
                problem.propagator,
            ) {
                s.offer(inc);
            }
            let searching = s.incumbent.is_none() && !problem.order.is_empty();
            if let Some(p) = problem.propagator.filter(|_| searching) {
                let (inc, used) =
                    fix_and_propagate(relax, &lo, &hi, &problem.order, &out.x, p, ROOT_DIVE);
                heuristic_solves += used;
                if let Some(inc) = inc {
                    s.offer(inc);
                }
            }
            if let (Some(construct), None) = (problem.construct, &s.incumbent) {
                let (inc, used) = construct();
                heuristic_solves += used;
                if let Some(inc) = inc {
                    s.offer(inc);
                }
            }
        }
        let f = v - v.floor();
        let down = Branched {
            pos,
            up: false,
            distance: f,
            parent_objective: out.objective,
        };
        let up = Branched {
            up: true,
            distance: 1.0 - f,
            ..down
        };
        let (down_bound, up_bound) = strong
            .as_ref()
            .and_then(|st| st.pick)
            .map_or((objective, objective), |(_, _, d, u)| {
                (d.max(objective), u.max(objective))
            });
        let down = (!s.prune(down_bound))
            .then(|| s.child(&node, (pos, false), Some(down), down_bound, warm.clone()));
        let up = (!s.prune(up_bound))
            .then(|| s.child(&node, (pos, true), Some(up), up_bound, warm.clone()));
        let (first, second) = if f >= DIVE_UP_FROM {
            (up, down)
        } else {
            (down, up)
        };
        let (first, second) = match (first, second) {
            (Some(a), b) => (Some(a), b),
            (None, b) => (b, None),
        };
        if let Some(first) = first {
            match settings.node_selection {
                NodeSelection::BestBoundWithDives => dive = Some(first),
                NodeSelection::BestBound => open.push(first),
            }
        }
        if let Some(second) = second {
            open.push(second);
        }
    }

    let open_bound = open.peek().map_or(f64::INFINITY, |n| n.bound);
    let inc_obj = s.incumbent.as_ref().map_or(f64::INFINITY, |i| i.objective);
    let bound = open_bound.min(lost_bound).min(inc_obj).min(s.pruned);
    s.raise_bound(bound);
    let incumbent = s.incumbent;
    // Without a limit the loop ends with the gap closed or the tree exhausted; an exhausted
    // tree without failed nodes proves the incumbent within the tolerance, whose last digit
    // the subtraction of the pruned bounds may not reproduce.
    let status = match limit {
        Some(l) => l,
        None => match &incumbent {
            Some(inc)
                if lost_bound == f64::INFINITY
                    || inc.objective - bound <= gap_tolerance(settings, inc.objective) =>
            {
                Status::Optimal
            }
            Some(_) => Status::FeasibleWithGap,
            None if lost_bound < f64::INFINITY => Status::NumericalTrouble {
                what: "relaxations failed in the tree; infeasibility is not proven".into(),
            },
            None => Status::Infeasible,
        },
    };
    if settings.verbosity >= 1 {
        eprintln!("bnb: {status} after {nodes} nodes, bound {bound:.6}");
    }
    SearchOutcome {
        status,
        incumbent,
        bound,
        nodes,
        heuristic_solves,
        strong_solves,
        time_to_first_incumbent: s.time_to_first_incumbent,
        inaccurate_solves: inaccurate,
        failed_solves: failed,
        lp_iterations,
        conflicts: learner.pool.map_or(0, |p| p.learnt),
        conflict_prunes,
        progress: s.progress,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solve::relaxation::RelaxOutcome;

    /// Exact LP relaxation of a 0-1 knapsack `max Σ vᵢxᵢ s.t. Σ wᵢxᵢ ≤ cap` (as a minimisation
    /// of −Σ vᵢxᵢ): fill by value density, the last item fractionally.
    struct Knapsack {
        values: Vec<f64>,
        weights: Vec<f64>,
        cap: f64,
    }

    impl Relaxation for Knapsack {
        fn n_vars(&self) -> usize {
            self.values.len()
        }

        fn solve(&mut self, lo: &[f64], hi: &[f64]) -> RelaxOutcome {
            let n = self.values.len();
            let mut x = lo.to_vec();
            let mut room = self.cap - (0..n).map(|i| self.weights[i] * lo[i]).sum::<f64>();
            if room < -1e-12 {
                return RelaxOutcome::without_point(RelaxStatus::Infeasible, n);
            }
            let mut order: Vec<usize> = (0..n).filter(|&i| lo[i] < hi[i]).collect();
            order.sort_by(|&a, &b| {
                (self.values[b] / self.weights[b]).total_cmp(&(self.values[a] / self.weights[a]))
            });
            for i in order {
                let take = (room / self.weights[i]).clamp(0.0, hi[i] - lo[i]);
                x[i] += take;
                room -= take * self.weights[i];
            }
            let objective = -(0..n).map(|i| self.values[i] * x[i]).sum::<f64>();
            RelaxOutcome {
                status: RelaxStatus::Optimal,
                x,
                objective,
                inaccurate: false,
                iterations: 0,
            }
        }
    }

    fn brute(k: &Knapsack) -> f64 {
        let n = k.values.len();
        (0..1u32 << n)
            .filter(|bits| {
                (0..n)
                    .map(|i| k.weights[i] * f64::from(bits >> i & 1))
                    .sum::<f64>()
                    <= k.cap
            })
            .map(|bits| {
                -(0..n)
                    .map(|i| k.values[i] * f64::from(bits >> i & 1))
                    .sum::<f64>()
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn knapsacks_match_enumeration_with_both_rules() {
        let mut seed = 12345u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            f64::from(u32::try_from(seed >> 40).unwrap_or(0) % 97 + 1)
        };
        for n in 1..=10 {
            let values: Vec<f64> = (0..n).map(|_| next()).collect();
            let weights: Vec<f64> = (0..n).map(|_| next()).collect();
            let cap = weights.iter().sum::<f64>() / 2.0;
            let mut k = Knapsack {
                values,
                weights,
                cap,
            };
            let best = brute(&k);
            for branching in [Branching::MostFractional, Branching::PseudoCost] {
                let settings = Settings {
                    branching,
                    abs_gap: 1e-9,
                    rel_gap: 0.0,
                    ..Settings::default()
                };
                let problem = Problem {
                    lo: vec![0.0; n],
                    hi: vec![1.0; n],
                    binaries: (0..n).collect(),
                    propagator: None,
                    order: Vec::new(),
                    improve: None,
                    construct: None,
                    observe: None,
                };
                let out = search(&mut k, &problem, &settings, None, Instant::now());
                assert_eq!(out.status, Status::Optimal);
                let inc = out
                    .incumbent
                    .expect("a knapsack always has the empty solution");
                assert!(
                    (inc.objective - best).abs() < 1e-9,
                    "n={n}: {} vs {best}",
                    inc.objective
                );
                assert!(out.bound <= inc.objective);
            }
        }
    }

    #[test]
    fn node_limit_keeps_the_open_bound() {
        let mut k = Knapsack {
            values: vec![10.0, 13.0, 7.0, 8.0, 9.0],
            weights: vec![5.0, 7.0, 4.0, 5.0, 6.0],
            cap: 13.0,
        };
        let settings = Settings {
            node_limit: 2,
            ..Settings::default()
        };
        let problem = Problem {
            lo: vec![0.0; 5],
            hi: vec![1.0; 5],
            binaries: (0..5).collect(),
            propagator: None,
            order: Vec::new(),
            improve: None,
            construct: None,
            observe: None,
        };
        let out = search(&mut k, &problem, &settings, None, Instant::now());
        assert!(matches!(out.status, Status::NodeLimit { .. }));
        assert_eq!(out.nodes, 2);
        assert!(out.bound <= brute(&k) + 1e-9);
    }
}
