//! Finite-trace semantics (strong/weak), robustness, progression and trace checking.
//!
//! Consumes: an [`ir::Mission`](crate::ir::Mission) whose formulas no longer contain `service`
//! (the analysis expanded it) and a trace: either a CSV text ([`trace`]) or a [`Samples`] table
//! built by the simulator. Produces: verdicts and robustness per spec ([`eval`]), the progressed
//! formula [φ]^ℓ_0 ([`progress`]), a [`check::TraceReport`] for `mtlc check --trace`, the
//! obligations a trace meets only past its end ([`deferred`], for the planner's W0680), and the
//! online verdicts of a growing trace ([`monitor`], for `mtlc monitor`), and the verdicts and
//! robustness of specs and named sub-formulas at every index ([`signal`], for `check --signal`).
//!
//! Conventions (paper, Section II-D): atoms at an index j > H are strongly false and weakly
//! true; ¬ swaps the strong and the weak view; `U_[a,b]` needs φ₁ on `[j, j')`. See
//! `docs/semantics.md` for the exact definitions and `docs/trace-format.md` for the CSV columns.

pub mod atoms;
pub mod check;
pub mod deferred;
pub mod eval;
pub mod monitor;
pub mod progress;
pub mod signal;
pub mod trace;

pub use atoms::Samples;
pub use check::{SpecReport, TraceReport, check_trace, debug_progress};
pub use deferred::{Deferred, deferred};
pub use eval::{Evaluator, Robustness, Signal, Verdict};
pub use monitor::{Decided, Monitor, monitor_csv};
pub use progress::{RId, RNode, Residual, progress};
pub use signal::{SignalTable, Target};
pub use trace::{Located, Rows, Trace};
