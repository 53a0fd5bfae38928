//! Time-window heuristics that re-enter the whole solver: relax-and-fix (a first plan when the
//! root dive found none) and large neighbourhood search (the improvement heuristic).
//!
//! Consumes: the presolved model, its binaries in time order
//! ([`crate::solve::heuristics::time_order`]), an incumbent (for the improvement) and the
//! search's [`Settings`]. Produces: an incumbent (the best found; for the improvement the given
//! one when nothing improved) and the number of relaxations solved.
//!
//! Relax-and-fix keeps a window of steps binary, relaxes the later ones and holds the earlier
//! ones, solving sub-models from the first step to the last; on the Scenario II models the dive
//! backtracks step by step without a plan, while the windows see the coming steps.
//!
//! A neighbourhood frees the binaries of a window of consecutive time steps and fixes every
//! other binary to its value in the incumbent. The sub-model goes through the whole solver —
//! presolve substitutes the fixed binaries out and propagation fixes most of the window, so
//! its relaxations are small — with a node limit and the incumbent as start. Windows sweep the
//! horizon from the first step, then each predicate's binaries are freed over the whole
//! horizon (which moves one explorer's visits); sweeps repeat while one of them improved the
//! incumbent.
//!
//! Why: with big-M predicates the root bound of the relay models is near 0, so the tree cannot
//! prune and a first incumbent from the dive is rarely improved by branching. Re-optimising
//! the schedule a few steps at a time, with the rest of the plan held, is what the planning
//! problem is made of: which visit happens when. Node limits, not the clock, bound every
//! sub-solve, so the result is deterministic unless the caller's time limit cuts a sweep short.

use std::time::{Duration, Instant};

use crate::milp::{Model, VarKind, VarOrigin};
use crate::solve::heuristics::{Incumbent, objective_value};
use crate::solve::{Outcome, Settings};

/// Shape and work limits of the neighbourhoods.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Neighbourhoods {
    /// Time steps freed per neighbourhood.
    pub window: u32,
    /// Steps between the starts of consecutive windows.
    pub stride: u32,
    /// Node limit of each sub-solve.
    pub nodes: u64,
    /// Maximum number of sweeps over the horizon.
    pub sweeps: u32,
}

/// The neighbourhoods the search uses (chosen on s1_phi1 of the paper at N = 20 among the
/// variants listed in `docs/solver.md`).
pub const DEFAULT: Neighbourhoods = Neighbourhoods {
    window: 4,
    stride: 2,
    nodes: 40,
    sweeps: 20,
};

/// The last time step of `order` (`None` when no binary has one).
fn last_step(order: &[(usize, u32)]) -> Option<u32> {
    order
        .iter()
        .map(|&(_, t)| t)
        .filter(|&t| t != u32::MAX)
        .max()
}

/// Time left before `deadline`: `Some(None)` without a deadline, `None` once it has passed.
fn time_left(deadline: Option<Instant>) -> Option<Option<Duration>> {
    match deadline {
        None => Some(None),
        Some(d) => d
            .checked_duration_since(Instant::now())
            .filter(|r| !r.is_zero())
            .map(Some),
    }
}

/// Solves a sub-model with the whole solver, `nodes` nodes and no time-window heuristics of
/// its own.
fn sub_solve(
    sub: &Model,
    settings: &Settings,
    nodes: u64,
    time_limit: Option<Duration>,
    start: Option<&[f64]>,
) -> Outcome {
    let sub_settings = Settings {
        node_limit: nodes,
        time_limit,
        lns: false,
        verbosity: 0,
        ..settings.clone()
    };
    super::solve(sub, &sub_settings, start)
}

/// The binaries of `model` grouped by predicate: equal origins up to the time step
/// ([`crate::milp::VarOrigin::group`]); binaries without an origin are a group each. Groups
/// in order of first appearance.
fn predicate_groups(model: &Model, order: &[(usize, u32)]) -> Vec<Vec<usize>> {
    let mut groups: Vec<(Option<VarOrigin>, Vec<usize>)> = Vec::new();
    let mut sorted: Vec<usize> = order.iter().map(|&(j, _)| j).collect();
    sorted.sort_unstable();
    for j in sorted {
        let key = model.vars[j].origin.map(VarOrigin::group);
        match groups.iter_mut().find(|(k, _)| key.is_some() && *k == key) {
            Some((_, g)) => g.push(j),
            None => groups.push((key, vec![j])),
        }
    }
    groups.into_iter().map(|(_, g)| g).collect()
}

/// The free sets of one sweep: windows of `hood.window` steps every `hood.stride` steps, then
/// each predicate's binaries over the whole horizon (when there is more than one predicate).
/// Pairs of predicates were tried on the paper's models: they cost four times as much and
/// found nothing the single ones did not.
pub fn free_sets(model: &Model, order: &[(usize, u32)], hood: Neighbourhoods) -> Vec<Vec<usize>> {
    let mut sets = Vec::new();
    let last = last_step(order);
    if let Some(last) = last {
        let window = hood.window.max(1);
        let mut from = 0u32;
        loop {
            let to = from.saturating_add(window);
            sets.push(
                order
                    .iter()
                    .filter(|&&(_, t)| t >= from && t < to)
                    .map(|&(j, _)| j)
                    .collect(),
            );
            if to > last {
                break;
            }
            from += hood.stride.max(1);
        }
    }
    let groups = predicate_groups(model, order);
    if groups.len() > 1 {
        sets.extend(groups);
    }
    sets.retain(|s: &Vec<usize>| !s.is_empty());
    sets
}

/// The windows of [`relax_and_fix`]: 6 binary steps advancing by 3, 20 nodes per sub-solve
/// (on s2_phi1 at N = 20: a plan after 9.5 s with 20 nodes, 11.9 s with 50, 15.6 s with 100).
pub const RELAX_AND_FIX: Neighbourhoods = Neighbourhoods {
    window: 6,
    stride: 3,
    nodes: 20,
    sweeps: 1,
};

/// Node limit of the guided neighbourhood's sub-solve. Chosen on the six paper models at
/// N = 20 (4000 tree nodes, two tree paths each, `docs/solver.md` "The incumbent decides
/// Scenario II"): 1000 over 300 and 100. A sub-solve that proves its neighbourhood stops
/// before the limit, so the limit costs only where the neighbourhood is hard.
const GUIDED_NODES: u64 = 1000;

/// What one round of [`improve`] is told besides the incumbent.
#[derive(Clone, Copy, Debug)]
pub struct Guided<'a> {
    /// A relaxation solution of the tree: the binaries on which it disagrees with the
    /// incumbent (by more than 0.1) are freed together, the rest held (relaxation-induced
    /// neighbourhood search) — a neighbourhood the time windows do not reach.
    pub guide: Option<&'a [f64]>,
    /// Whether to sweep the time windows too (pointless when the incumbent is the one the last
    /// round left, which no window improved).
    pub sweep: bool,
}

/// Improves `inc` (a feasible point of `model`): first the guided neighbourhood, then (if
/// `guided.sweep`) sweeps over the neighbourhoods of [`free_sets`]; `order` lists the binaries
/// with their time steps. Stops at `deadline`.
pub fn improve(
    model: &Model,
    order: &[(usize, u32)],
    inc: Incumbent,
    settings: &Settings,
    hood: Neighbourhoods,
    guided: Guided<'_>,
    deadline: Option<Instant>,
) -> (Incumbent, u64) {
    let mut best = inc;
    let mut solves = 0u64;
    let hold = |best: &Incumbent, free: &dyn Fn(usize) -> bool| {
        let mut sub = model.clone();
        for &(j, _) in order {
            if !free(j) {
                let v = best.x[j].round();
                sub.vars[j].lo = v;
                sub.vars[j].hi = v;
            }
        }
        sub
    };
    let better = |best: &Incumbent, out: Outcome| {
        let x = out.x?;
        let objective = objective_value(model, &x);
        (objective < best.objective - settings.abs_gap.max(1e-9 * best.objective.abs()))
            .then_some(Incumbent { x, objective })
    };
    if let (Some(guide), Some(remaining)) = (guided.guide, time_left(deadline)) {
        let differ = |j: usize| (guide[j] - best.x[j]).abs() > 0.1;
        if order.iter().any(|&(j, _)| differ(j)) {
            let sub = hold(&best, &differ);
            let out = sub_solve(&sub, settings, GUIDED_NODES, remaining, Some(&best.x));
            solves += out.nodes + out.heuristic_solves;
            if let Some(inc) = better(&best, out) {
                if settings.verbosity >= 2 {
                    eprintln!(
                        "lns: the guided neighbourhood improves to {:.6}",
                        inc.objective
                    );
                }
                best = inc;
            }
        }
    }
    if !guided.sweep {
        return (best, solves);
    }
    let sets = free_sets(model, order, hood);
    let mut free = vec![false; model.vars.len()];
    'sweeps: for _ in 0..hood.sweeps {
        let mut improved = false;
        for (k, set) in sets.iter().enumerate() {
            let Some(remaining) = time_left(deadline) else {
                break 'sweeps;
            };
            for &j in set {
                free[j] = true;
            }
            let sub = hold(&best, &|j| free[j]);
            for &j in set {
                free[j] = false;
            }
            let out = sub_solve(&sub, settings, hood.nodes, remaining, Some(&best.x));
            solves += out.nodes + out.heuristic_solves;
            let nodes = out.nodes;
            if let Some(inc) = better(&best, out) {
                if settings.verbosity >= 2 {
                    eprintln!(
                        "lns: neighbourhood {k} ({} binaries) improves to {:.6} ({nodes} nodes)",
                        set.len(),
                        inc.objective
                    );
                }
                best = inc;
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
    (best, solves)
}

/// Relax-and-fix over time windows, for when the root dive found no plan: the binaries of
/// `window` consecutive steps are kept binary, later ones relaxed to [0, 1], earlier ones held
/// at the previous sub-solve's values; each sub-model is solved by the whole solver with
/// `nodes` nodes, and the window advances by `stride` steps (the overlap is decided again with
/// the next steps in view). `None` when a sub-model has no solution within its limits.
pub fn relax_and_fix(
    model: &Model,
    order: &[(usize, u32)],
    settings: &Settings,
    hood: Neighbourhoods,
    deadline: Option<Instant>,
) -> (Option<Incumbent>, u64) {
    let last = last_step(order);
    let Some(last) = last else {
        return (None, 0);
    };
    let mut solves = 0u64;
    let mut held: Option<Vec<f64>> = None;
    let mut from = 0u32;
    loop {
        let Some(remaining) = time_left(deadline) else {
            return (None, solves);
        };
        let to = from.saturating_add(hood.window.max(1));
        let mut sub = model.clone();
        for &(j, t) in order {
            if t < from {
                if let Some(x) = &held {
                    let v = x[j].round();
                    sub.vars[j].lo = v;
                    sub.vars[j].hi = v;
                }
            } else if t >= to && t != u32::MAX {
                sub.vars[j].kind = VarKind::Continuous;
            }
        }
        let out = sub_solve(&sub, settings, hood.nodes, remaining, None);
        solves += out.nodes + out.heuristic_solves;
        let Some(x) = out.x else {
            return (None, solves);
        };
        if to > last {
            let objective = objective_value(model, &x);
            return (Some(Incumbent { x, objective }), solves);
        }
        held = Some(x);
        from += hood.stride.max(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::AtomId;
    use crate::milp::{AtomLiteral, LinExpr, Role, RowOrigin, Sense, Stands, VarId, VarKind};
    use crate::solve::heuristics::{is_feasible, time_order};

    const STEPS: usize = 6;

    fn origin() -> RowOrigin {
        RowOrigin {
            role: Role::Window,
            node: None,
            time: None,
        }
    }

    /// Two predicates over six steps: `a0` holds at least twice, `a1` at least once, never
    /// both at one step; holding costs `cost[p][t]`.
    fn schedule(cost: [[f64; STEPS]; 2]) -> Model {
        let mut m = Model::new();
        let z: Vec<Vec<VarId>> = (0..2)
            .map(|p| {
                (0..STEPS)
                    .map(|t| {
                        let lit = AtomLiteral {
                            atom: AtomId::from_index(p),
                            negated: false,
                            facet: 0,
                        };
                        let origin = VarOrigin::at(Stands::Atom(lit), Some(t as u32));
                        m.add_var_from(format!("z{p}_{t}"), VarKind::Binary, (0.0, 1.0), origin)
                    })
                    .collect()
            })
            .collect();
        for (p, need) in [(0, 2.0), (1, 1.0)] {
            let e = LinExpr::from_terms(z[p].iter().map(|&v| (v, -1.0)), 0.0);
            m.add_row(format!("need_a{p}"), origin(), e, Sense::Le, -need);
        }
        for (t, (&a, &b)) in z[0].iter().zip(&z[1]).enumerate() {
            let e = LinExpr::from_terms([(a, 1.0), (b, 1.0)], 0.0);
            m.add_row(format!("one_t{t}"), origin(), e, Sense::Le, 1.0);
        }
        m.objective.linear = LinExpr::from_terms(
            (0..2)
                .flat_map(|p| (0..STEPS).map(move |t| (p, t)))
                .map(|(p, t)| (z[p][t], cost[p][t])),
            0.0,
        );
        m
    }

    fn brute(m: &Model) -> f64 {
        let n = m.vars.len();
        (0..1u32 << n)
            .map(|bits| (0..n).map(|j| f64::from(bits >> j & 1)).collect::<Vec<_>>())
            .filter(|x| is_feasible(m, x, 1e-9))
            .map(|x| objective_value(m, &x))
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn relax_and_fix_builds_a_feasible_schedule_window_by_window() {
        let m = schedule([
            [9.0, 8.0, 1.0, 7.0, 2.0, 6.0],
            [5.0, 9.0, 3.0, 9.0, 1.0, 4.0],
        ]);
        let order = time_order(&m);
        let hood = Neighbourhoods {
            window: 2,
            stride: 1,
            nodes: 20,
            sweeps: 1,
        };
        let (inc, solves) = relax_and_fix(&m, &order, &Settings::default(), hood, None);
        let inc = inc.expect("the schedule is feasible and every window leaves room");
        assert!(solves >= 5, "one sub-solve per window: {solves}");
        assert!(is_feasible(&m, &inc.x, 1e-6));
        assert!(inc.objective >= brute(&m) - 1e-9);
    }

    #[test]
    fn free_sets_cover_every_step_and_each_predicate() {
        let m = schedule([[1.0; STEPS]; 2]);
        let order = time_order(&m);
        let sets = free_sets(&m, &order, DEFAULT);
        let windows = &sets[..2];
        assert_eq!(windows[0], vec![0, 6, 1, 7, 2, 8, 3, 9]);
        assert_eq!(windows[1], vec![2, 8, 3, 9, 4, 10, 5, 11]);
        assert_eq!(sets[2], (0..STEPS).collect::<Vec<_>>());
        assert_eq!(sets[3], (STEPS..2 * STEPS).collect::<Vec<_>>());
        assert_eq!(sets.len(), 4);
    }

    #[test]
    fn a_poor_schedule_is_moved_to_the_optimum() {
        let m = schedule([
            [9.0, 8.0, 1.0, 7.0, 2.0, 6.0],
            [5.0, 9.0, 3.0, 9.0, 1.0, 4.0],
        ]);
        let mut x = vec![0.0; 2 * STEPS];
        x[0] = 1.0;
        x[1] = 1.0;
        x[STEPS + 3] = 1.0;
        assert!(is_feasible(&m, &x, 1e-9));
        let start = Incumbent {
            objective: objective_value(&m, &x),
            x,
        };
        let order = time_order(&m);
        let (best, solves) = improve(
            &m,
            &order,
            start.clone(),
            &Settings::default(),
            DEFAULT,
            Guided {
                guide: None,
                sweep: true,
            },
            None,
        );
        assert!(solves > 0);
        assert!(is_feasible(&m, &best.x, 1e-6));
        assert!((best.objective - objective_value(&m, &best.x)).abs() < 1e-6);
        let optimum = brute(&m);
        assert!(start.objective > optimum + 1.0);
        assert!(
            (best.objective - optimum).abs() < 1e-6,
            "{} vs {optimum}",
            best.objective
        );
    }
}
