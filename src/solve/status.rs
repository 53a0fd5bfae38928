//! How a solve ended.
//!
//! Consumes: nothing. Produces: [`Status`], the termination reason reported in
//! [`crate::solve::Outcome`]. A status is not a diagnostic; [`crate::solve::Outcome::diagnostic`]
//! turns the failing ones into E06xx diagnostics for the user.

use std::fmt;

/// Why the search stopped.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Status {
    /// The incumbent is optimal within the absolute or relative gap.
    Optimal,
    /// The tree is exhausted, but some nodes were lost to numerical failures, so the bound
    /// does not prove the gap.
    FeasibleWithGap,
    /// No assignment satisfies the rows, cones and bounds.
    Infeasible,
    /// The node limit was reached; `incumbent` says whether a feasible point was found.
    NodeLimit {
        /// Whether a feasible point was found.
        incumbent: bool,
    },
    /// The time limit was reached; `incumbent` says whether a feasible point was found.
    TimeLimit {
        /// Whether a feasible point was found.
        incumbent: bool,
    },
    /// The relaxation is unbounded below (the model lacks bounds).
    Unbounded,
    /// The interior-point solver failed where no recovery was possible.
    NumericalTrouble {
        /// What failed.
        what: String,
    },
    /// The model is malformed (out-of-range variable, non-finite data, empty bounds).
    Invalid {
        /// What is wrong.
        what: String,
    },
}

impl Status {
    /// Whether a feasible point comes with this status.
    pub fn has_incumbent(&self) -> bool {
        match self {
            Status::Optimal | Status::FeasibleWithGap => true,
            Status::NodeLimit { incumbent } | Status::TimeLimit { incumbent } => *incumbent,
            Status::Infeasible
            | Status::Unbounded
            | Status::NumericalTrouble { .. }
            | Status::Invalid { .. } => false,
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let with = |b: bool| if b { "with incumbent" } else { "no incumbent" };
        match self {
            Status::Optimal => f.write_str("optimal"),
            Status::FeasibleWithGap => f.write_str("feasible with gap"),
            Status::Infeasible => f.write_str("infeasible"),
            Status::NodeLimit { incumbent } => write!(f, "node limit ({})", with(*incumbent)),
            Status::TimeLimit { incumbent } => write!(f, "time limit ({})", with(*incumbent)),
            Status::Unbounded => f.write_str("unbounded"),
            Status::NumericalTrouble { what } => write!(f, "numerical trouble: {what}"),
            Status::Invalid { what } => write!(f, "invalid model: {what}"),
        }
    }
}
