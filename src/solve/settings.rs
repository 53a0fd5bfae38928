//! Settings of the branch-and-bound search.
//!
//! Consumes: nothing. Produces: [`Settings`], a plain struct whose [`Default`] is the setting
//! used by the CLI except for the limits: `mtlc synth` sets `node_limit` to
//! `synth::DEFAULT_NODE_LIMIT` (a count of work, so its plans do not depend on the machine)
//! and a `time_limit` only with `--time-limit`. Every field's doc states its default.

use std::time::Duration;

/// The relative gap at which a solve stops unless told otherwise: 1 %. One constant for the
/// library ([`Settings::default`]), `mtlc synth --gap` (`synth::DEFAULT_REL_GAP` is this
/// constant) and the Python bindings. Chosen as what the planner needs, not what a benchmark
/// against other solvers needs: a receding-horizon step is re-solved within a few samples, and
/// the planning problem's own objective (effort) is a proxy, so a plan proven within 1 % is
/// what each closed-loop step asks for (issue 11); proving 1e-4 costs several times the nodes
/// on the paper's models (`docs/solver.md`). Comparisons with other solvers and exactness tests
/// set their gap explicitly (`benches/paper.rs` 1e-4, the brute-force tests 1e-8).
pub const DEFAULT_REL_GAP: f64 = 1e-2;

/// How the search picks the binary to branch on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Branching {
    /// The binary whose relaxed value is closest to ½ (ties: lowest index, i.e. earliest time).
    MostFractional,
    /// The binary with the largest product of estimated down and up objective gains, learnt
    /// from earlier branchings (most-fractional until a binary has been branched on; ties:
    /// lowest index).
    PseudoCost,
    /// Pseudo-cost branching whose estimates are initialised by strong branching: a binary
    /// whose down or up side has fewer than [`Settings::reliability`] observations is scored
    /// by solving both children for at most [`Settings::strong_iterations`] dual simplex
    /// iterations (at most [`Settings::max_strong`] binaries per node, stopping after
    /// [`Settings::strong_lookahead`] binaries without a better score). Falls back to
    /// [`Branching::PseudoCost`] on relaxations without warm starts (cones).
    Reliability,
}

/// How the search picks the next open node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeSelection {
    /// Always the open node with the lowest bound (ties: the older node).
    BestBound,
    /// Best bound, but after branching continue with one child (the up child unless the
    /// relaxed value is below 0.1) until the dive is pruned, infeasible or integral.
    BestBoundWithDives,
}

/// Settings of [`crate::solve::solve`].
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Stop when incumbent − bound ≤ `abs_gap`. Default `1e-6`.
    pub abs_gap: f64,
    /// Stop when (incumbent − bound) / max(|incumbent|, 1e-9) ≤ `rel_gap`. Default
    /// [`DEFAULT_REL_GAP`] (1e-2).
    pub rel_gap: f64,
    /// Maximum number of nodes (relaxations solved in the tree). Default `100_000`; `mtlc
    /// synth` uses `synth::DEFAULT_NODE_LIMIT`. The deterministic stopping rule: every node's
    /// work is itself bounded by iteration caps (`max_ipm_iterations`, the dual simplex's cap).
    pub node_limit: u64,
    /// Wall-clock limit of the whole solve: a deadline checked between nodes and inside each
    /// relaxation solve ([`crate::solve::relaxation::Relaxation::set_deadline`]). Default
    /// `None` (no limit, no clock read); with a limit, a solve it stops depends on the
    /// machine's speed and load.
    pub time_limit: Option<Duration>,
    /// Branching rule. Default [`Branching::Reliability`] (see `docs/solver.md` for the
    /// models it was chosen on).
    pub branching: Branching,
    /// Observations per side after which a binary's pseudo-cost is trusted. Default `8`
    /// (chosen over 4 on the benchmark models, `docs/solver.md`).
    pub reliability: u32,
    /// Dual simplex iterations per strong-branching child. Default `25`.
    pub strong_iterations: u64,
    /// Binaries strong-branched per node at most. Default `8`.
    pub max_strong: usize,
    /// Strong branching stops after this many binaries without a better score. Default `4`.
    pub strong_lookahead: usize,
    /// Nodes at a depth below this (the root is depth 0) strong-branch every fractional
    /// binary, whatever its pseudo-costs' reliability, with the `top_*` limits instead of
    /// the three above: the first decisions set the size of the whole tree, and there the
    /// pseudo-costs have the fewest observations. Default `4` (`docs/solver.md`: chosen on
    /// the six paper models, two tree paths each; 0 turns it off).
    pub top_depth: usize,
    /// Binaries strong-branched per node above [`Settings::top_depth`]. Default `40`.
    pub top_max_strong: usize,
    /// Lookahead of strong branching above [`Settings::top_depth`]. Default `10`.
    pub top_lookahead: usize,
    /// Dual simplex iterations per strong-branching child above [`Settings::top_depth`].
    /// Default `60`.
    pub top_strong_iterations: u64,
    /// Node selection rule. Default [`NodeSelection::BestBoundWithDives`].
    pub node_selection: NodeSelection,
    /// A binary counts as integral within this distance of 0 or 1. Default `1e-5`.
    pub integrality_tol: f64,
    /// Feasibility and gap tolerance of the interior-point solves inside the tree. Default
    /// `1e-7`.
    pub tree_tol: f64,
    /// Feasibility and gap tolerance of the final polish solve (incumbent binaries fixed).
    /// Default `1e-9`.
    pub final_tol: f64,
    /// Iteration limit of each interior-point solve. Default `100`.
    pub max_ipm_iterations: u32,
    /// Bound propagation and big-M coefficient tightening before the search. Default `true`.
    pub presolve: bool,
    /// Lifting of `≤` rows by probing in presolve (`presolve::lift_rows`: a row that has
    /// slack δ whenever a binary w is 1 gains the term δ·w). Default `false`: on the paper's
    /// models it raises the root LP bound by about 40 % and proves some trees in fewer nodes,
    /// but the node LPs take about twice the iterations (`docs/solver.md`).
    pub lift_rows: bool,
    /// Bound propagation on the binaries at every node (fixes binaries the branching
    /// decisions imply). Default `true`.
    pub node_propagation: bool,
    /// Conflict analysis ([`crate::solve::conflict`]): rows over binaries learnt from the
    /// dual proofs of infeasible and cut-off nodes, propagated at every node. Default `true`.
    pub conflicts: bool,
    /// The time-window heuristics of [`crate::solve::lns`]: relax-and-fix when the root
    /// heuristics found no incumbent, and the neighbourhood search once the tree has solved
    /// 300 nodes with the gap above 10 %. Default `true`.
    pub lns: bool,
    /// Progress lines on stderr: 0 silent, 1 a summary, 2 one line per improved incumbent,
    /// 3 one line per node. Default `0`.
    pub verbosity: u8,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            abs_gap: 1e-6,
            rel_gap: DEFAULT_REL_GAP,
            node_limit: 100_000,
            time_limit: None,
            branching: Branching::Reliability,
            reliability: 8,
            strong_iterations: 25,
            max_strong: 8,
            strong_lookahead: 4,
            top_depth: 4,
            top_max_strong: 40,
            top_lookahead: 10,
            top_strong_iterations: 60,
            node_selection: NodeSelection::BestBoundWithDives,
            integrality_tol: 1e-5,
            tree_tol: 1e-7,
            final_tol: 1e-9,
            max_ipm_iterations: 100,
            presolve: true,
            lift_rows: false,
            node_propagation: true,
            conflicts: true,
            lns: true,
            verbosity: 0,
        }
    }
}

impl Settings {
    /// Sets one search setting from its `KEY=VALUE` text form, as the diagnostics example and
    /// the tree-path bench take them: `lns`, `conflicts`, `lift` (0 or 1), `gap`,
    /// `reliability`, `strong_iterations`, `max_strong`, `lookahead`, `top_depth`,
    /// `top_max_strong`, `top_lookahead`, `top_iterations`, `selection` (`best-bound` or
    /// `dives`), `verbosity`, `time` (seconds). An unknown key or a value that does not parse
    /// is an error naming it.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), String> {
        let number = || {
            value
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| format!("{key}={value}: not a non-negative number"))
        };
        let count = || {
            value
                .parse::<u64>()
                .map_err(|_| format!("{key}={value}: not a count"))
        };
        let flag = || match value {
            "0" => Ok(false),
            "1" => Ok(true),
            _ => Err(format!("{key}={value}: not 0 or 1")),
        };
        let small = |c: u64| usize::try_from(c).map_err(|_| format!("{key}={value}: too large"));
        match key {
            "lns" => self.lns = flag()?,
            "conflicts" => self.conflicts = flag()?,
            "lift" => self.lift_rows = flag()?,
            "gap" => self.rel_gap = number()?,
            "reliability" => {
                self.reliability =
                    u32::try_from(count()?).map_err(|_| format!("{key}={value}: too large"))?;
            }
            "strong_iterations" => self.strong_iterations = count()?,
            "max_strong" => self.max_strong = small(count()?)?,
            "lookahead" => self.strong_lookahead = small(count()?)?,
            "top_depth" => self.top_depth = small(count()?)?,
            "top_max_strong" => self.top_max_strong = small(count()?)?,
            "top_lookahead" => self.top_lookahead = small(count()?)?,
            "top_iterations" => self.top_strong_iterations = count()?,
            "selection" => {
                self.node_selection = match value {
                    "best-bound" => NodeSelection::BestBound,
                    "dives" => NodeSelection::BestBoundWithDives,
                    _ => return Err(format!("{key}={value}: not `best-bound` or `dives`")),
                };
            }
            "verbosity" => {
                self.verbosity =
                    u8::try_from(count()?).map_err(|_| format!("{key}={value}: too large"))?;
            }
            "time" => self.time_limit = Some(Duration::from_secs_f64(number()?)),
            _ => return Err(format!("unknown setting `{key}`")),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_parse_from_text_and_reject_what_does_not() {
        let mut s = Settings::default();
        s.set("strong_iterations", "26").unwrap();
        s.set("selection", "best-bound").unwrap();
        s.set("lns", "0").unwrap();
        s.set("gap", "0.0001").unwrap();
        assert_eq!(s.strong_iterations, 26);
        assert_eq!(s.node_selection, NodeSelection::BestBound);
        assert!(!s.lns);
        assert_eq!(s.rel_gap, 1e-4);
        assert!(s.set("lns", "yes").unwrap_err().contains("lns=yes"));
        assert!(s.set("gap", "-1").is_err());
        assert!(s.set("reliability", "1e9").is_err());
        assert!(s.set("depth", "3").unwrap_err().contains("unknown setting"));
        assert_eq!(s.strong_iterations, 26);
    }
}
