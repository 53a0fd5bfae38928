//! Resource limits: every number from the user that sizes an allocation or a loop is checked
//! against one of these before it is used, and exceeding one is a diagnostic that names it.
//!
//! Consumes and produces nothing: constants and checked conversions. Where each is enforced:
//!
//! | limit | value | checked by | error |
//! |---|---|---|---|
//! | formula depth through `let`s | [`MAX_FORMULA_DEPTH`] | lowering | E0225 |
//! | formula size, `let`s expanded | [`MAX_FORMULA_SIZE`] | lowering | E0225 |
//! | past reach (Σ of nested past windows' upper bounds) | [`MAX_PAST_REACH`] | lowering | E0225 |
//! | horizon N (`param N`, `-N`) | [`MAX_HORIZON`] | lowering, the CLI, the encoder | E0209, usage, E0408 |
//! | closed-loop steps (`param max_steps`, `--steps`) | [`MAX_STEPS`] | lowering, the CLI | E0209, usage |
//! | facets K of `--distance polyhedral:K` | [`MAX_FACETS`] | the encoder | E0407 |
//! | literal expansions of one encoding | [`MAX_ENCODING_WORK`] | the encoder | E0409 |
//! | big-M of a predicate row a·y ≤ b | [`MAX_BIG_M_RATIO`] · (1 + \|b\|) | the encoder | E0410 |
//! | `--time-limit` seconds | [`MAX_TIME_LIMIT_SECS`], via [`duration`] | the CLI | usage |
//! | `--node-limit` nodes | at least 1 (a count of work: no allocation grows with it) | the CLI | usage |
//!
//! Future intervals need no limit of their own: no stage iterates over a future window's range
//! beyond the trace or horizon it is evaluated on (windows are clipped, anchored or jumped over).
//! A past window does: its value keeps changing for its upper bound more steps past the trace,
//! so the past reach is bounded.

use std::time::Duration;

pub use crate::lower::{MAX_FORMULA_DEPTH, MAX_FORMULA_SIZE, MAX_PAST_REACH};

/// Longest receding horizon N, in steps.
pub const MAX_HORIZON: u32 = 10_000;
/// Most closed-loop steps of one run.
pub const MAX_STEPS: u32 = 1_000_000;
/// Most facets of a polyhedral distance approximation.
pub const MAX_FACETS: u32 = 1_024;
/// Most (node, index) literal expansions one encoding may need (an upper bound computed before
/// any variable is created: Σ over the spec's nodes of (ℓ + N + 1) × the operands read per index).
pub const MAX_ENCODING_WORK: u64 = 50_000_000;
/// Largest big-M of a predicate row a·y ≤ b (or a ball of radius b), relative to the row's
/// scale 1 + |b|. A literal z relaxed to 1 − ε leaves the row slack M·ε: at the solver's
/// integrality tolerance (10⁻⁵) and this ratio, at most 100 (1 + |b|), which the plan's
/// re-check still catches; past it the model is too badly scaled to plan with (the LP writers
/// would print values solvers refuse), and the fix is the user's: tighter bounds, other units.
pub const MAX_BIG_M_RATIO: f64 = 1e7;
/// Longest wall-clock limit of a solve, in seconds (about 116 days).
pub const MAX_TIME_LIMIT_SECS: f64 = 1e7;

/// `secs` as a [`Duration`] when it is a number in [0, [`MAX_TIME_LIMIT_SECS`]], else why not.
pub fn duration(secs: f64) -> Result<Duration, String> {
    if !(0.0..=MAX_TIME_LIMIT_SECS).contains(&secs) {
        return Err(format!(
            "expected seconds in [0, {MAX_TIME_LIMIT_SECS:e}], got `{secs}`"
        ));
    }
    Duration::try_from_secs_f64(secs).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_are_checked_not_panicked_on() {
        assert_eq!(duration(1.5), Ok(Duration::from_millis(1500)));
        assert_eq!(duration(0.0), Ok(Duration::ZERO));
        for bad in [
            1e20,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            MAX_TIME_LIMIT_SECS * 2.0,
        ] {
            assert!(duration(bad).is_err(), "{bad}");
        }
    }
}
