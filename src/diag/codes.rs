//! The registry of diagnostic codes. Every code is declared here once, with a one-line meaning,
//! so `docs/errors.md` and the stage table in `ARCHITECTURE.md` can be checked against it.
//!
//! Ranges: E01xx syntax, E02xx names/types/dimensions, E03xx analysis (theory), E04xx encoding,
//! E05xx traces (CSV), E06xx solving and simulation.
//! Warnings use the same number with a `W` prefix (W0301) and live in their stage's section.

use std::fmt;

/// A stable diagnostic code such as `E0201`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Code {
    id: &'static str,
    summary: &'static str,
}

impl Code {
    /// Declares a code (use only in this module).
    const fn new(id: &'static str, summary: &'static str) -> Self {
        Self { id, summary }
    }

    /// The code text, e.g. `E0201`.
    pub fn as_str(self) -> &'static str {
        self.id
    }

    /// One-line meaning of the code.
    pub fn summary(self) -> &'static str {
        self.summary
    }
}

impl fmt::Display for Code {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.id)
    }
}

impl serde::Serialize for Code {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.id)
    }
}

/// Internal invariant failure: a bug in mtlc.
pub const E0000_BUG: Code = Code::new("E0000", "internal error (a bug in mtlc)");

// ---- E01xx: syntax (owned by `syntax`) ----

/// The input does not follow the grammar at this token.
pub const E0101_UNEXPECTED: Code = Code::new("E0101", "unexpected token");
/// A `/*` comment is never closed.
pub const E0102_UNTERMINATED_COMMENT: Code = Code::new("E0102", "unterminated block comment");
/// A declaration or item lacks its final `;`.
pub const E0103_MISSING_SEMI: Code = Code::new("E0103", "missing `;`");
/// A bracket, parenthesis or brace is unclosed or closed by the wrong delimiter.
pub const E0104_UNBALANCED: Code = Code::new("E0104", "unbalanced delimiter");
/// A number literal is out of range.
pub const E0105_BAD_NUMBER: Code = Code::new("E0105", "invalid number literal");
/// A reserved word is used where a name is expected.
pub const E0106_KEYWORD_AS_NAME: Code = Code::new("E0106", "keyword used as a name");
/// A character that no token contains.
pub const E0107_INVALID_CHAR: Code = Code::new("E0107", "invalid character");

/// Brackets nested, or operators chained, beyond the parser's limits.
pub const E0108_TOO_DEEP: Code = Code::new("E0108", "nesting too deep");

/// A mission file that is not UTF-8 text.
pub const E0109_NOT_UTF8: Code = Code::new("E0109", "not UTF-8");

/// An operator of another STL/MTL tool (`&&`, `==`, `X`, `eventually`, ...) that mtlc spells
/// differently or does not support.
pub const E0110_FOREIGN_OPERATOR: Code = Code::new("E0110", "operator of another tool");

/// A misspelled keyword (`relya`, `spce`, `regoin`).
pub const E0111_UNKNOWN_KEYWORD: Code = Code::new("E0111", "unknown keyword");

/// The codes of this section.
pub const SYNTAX: &[Code] = &[
    E0101_UNEXPECTED,
    E0102_UNTERMINATED_COMMENT,
    E0103_MISSING_SEMI,
    E0104_UNBALANCED,
    E0105_BAD_NUMBER,
    E0106_KEYWORD_AS_NAME,
    E0107_INVALID_CHAR,
    E0108_TOO_DEEP,
    E0109_NOT_UTF8,
    E0110_FOREIGN_OPERATOR,
    E0111_UNKNOWN_KEYWORD,
];

// ---- E02xx: names, types and dimensions (owned by `lower`) ----

/// A name that is not declared (or is used before its declaration).
pub const E0201_UNKNOWN_NAME: Code = Code::new("E0201", "unknown name");
/// A name declared twice, or listed twice in one list.
pub const E0202_DUPLICATE_NAME: Code = Code::new("E0202", "duplicate name");
/// A name of the wrong kind, e.g. an explorer where a region is expected.
pub const E0203_WRONG_KIND: Code = Code::new("E0203", "wrong kind of name");
/// A matrix or vector whose shape does not match the declared components.
pub const E0204_SHAPE: Code = Code::new("E0204", "shape mismatch");
/// A matrix literal whose rows have different lengths.
pub const E0205_RAGGED: Code = Code::new("E0205", "ragged matrix");
/// A time interval with a > b, or one that contains no sampling instant.
pub const E0206_EMPTY_INTERVAL: Code = Code::new("E0206", "empty interval");
/// An interval in seconds in a mission without the `Ts` parameter.
pub const E0207_NO_TS: Code = Code::new("E0207", "seconds without `Ts`");
/// An interval end that is not a non-negative whole number of steps.
pub const E0208_BAD_STEP: Code = Code::new("E0208", "bad step count");
/// A parameter value outside its domain (e.g. `Ts <= 0`).
pub const E0209_BAD_PARAM: Code = Code::new("E0209", "invalid parameter value");
/// A `param` whose name is not a mission parameter.
pub const E0210_UNKNOWN_PARAM: Code = Code::new("E0210", "unknown parameter");
/// A region with negative radius or size, or lo > hi.
pub const E0211_BAD_REGION: Code = Code::new("E0211", "invalid region");
/// A region or point of another dimension than the space it is used in.
pub const E0212_DIMENSION: Code = Code::new("E0212", "dimension mismatch");
/// An output component or axis that the model does not have.
pub const E0213_UNKNOWN_COMPONENT: Code = Code::new("E0213", "unknown component");
/// A product or quotient of two signals in a predicate.
pub const E0214_NONLINEAR: Code = Code::new("E0214", "nonlinear expression");
/// A signal where a constant number is required.
pub const E0215_NOT_CONSTANT: Code = Code::new("E0215", "not a constant");
/// A block lacks a required item (e.g. `A` or `x0`).
pub const E0216_MISSING_ITEM: Code = Code::new("E0216", "missing item");
/// An item, `goal` or `relay` given twice.
pub const E0217_DUPLICATE_ITEM: Code = Code::new("E0217", "duplicate item");
/// A block item that the block does not accept.
pub const E0218_UNKNOWN_ITEM: Code = Code::new("E0218", "unknown item");
/// A value outside its domain (dbar <= 0, lo > hi bounds, unknown plant).
pub const E0219_BAD_VALUE: Code = Code::new("E0219", "invalid value");
/// Division by zero or a non-finite result in a constant expression.
pub const E0220_ARITHMETIC: Code = Code::new("E0220", "arithmetic error");
/// A formula reads the relay but the mission declares none.
pub const E0221_NO_RELAY: Code = Code::new("E0221", "no relay");
/// `--spec NAME` names no spec of the mission.
pub const E0222_UNKNOWN_SPEC: Code = Code::new("E0222", "unknown spec");
/// A comparison that reads no signal.
pub const E0223_CONSTANT_COMPARISON: Code = Code::new("E0223", "constant comparison");
/// An interval in seconds that is not a whole number of steps (it is shrunk).
pub const W0224_INEXACT_SECONDS: Code = Code::new("W0224", "inexact seconds interval");
/// A `let` or `spec` formula deeper or larger (with its `let`s expanded) than lowering accepts.
pub const E0225_FORMULA_TOO_LARGE: Code = Code::new("E0225", "formula too large");
/// A region without interior: a box of zero width on an axis, a ball of radius 0, a polytope
/// between two opposite facets that touch.
pub const W0226_DEGENERATE_REGION: Code = Code::new("W0226", "degenerate region");

/// The codes of this section.
pub const NAMES: &[Code] = &[
    E0201_UNKNOWN_NAME,
    E0202_DUPLICATE_NAME,
    E0203_WRONG_KIND,
    E0204_SHAPE,
    E0205_RAGGED,
    E0206_EMPTY_INTERVAL,
    E0207_NO_TS,
    E0208_BAD_STEP,
    E0209_BAD_PARAM,
    E0210_UNKNOWN_PARAM,
    E0211_BAD_REGION,
    E0212_DIMENSION,
    E0213_UNKNOWN_COMPONENT,
    E0214_NONLINEAR,
    E0215_NOT_CONSTANT,
    E0216_MISSING_ITEM,
    E0217_DUPLICATE_ITEM,
    E0218_UNKNOWN_ITEM,
    E0219_BAD_VALUE,
    E0220_ARITHMETIC,
    E0221_NO_RELAY,
    E0222_UNKNOWN_SPEC,
    E0223_CONSTANT_COMPARISON,
    W0224_INEXACT_SECONDS,
    E0225_FORMULA_TOO_LARGE,
    W0226_DEGENERATE_REGION,
    E0240_NOT_CONVEX,
    E0241_TWO_VIEWS,
];

/// An objective that is not convex: a maximised effort or quadratic cost, a minimised
/// robustness, a negative weight, or Q/R not symmetric positive semidefinite.
pub const E0240_NOT_CONVEX: Code = Code::new("E0240", "objective not convex");
/// An objective and its floor that speak of both the weak and the strong robustness.
pub const E0241_TWO_VIEWS: Code = Code::new("E0241", "two robustness views in one objective");

// ---- E03xx: analyses (owned by `analysis`) ----

/// The IR handed to the analysis is inconsistent (shapes, non-finite numbers).
pub const E0300_BAD_MODEL: Code = Code::new("E0300", "model matrices unusable by the analysis");
/// The Riccati gain `k` is missing, not positive or not finite.
pub const E0301_BAD_GAIN: Code = Code::new("E0301", "riccati gain `k` missing or not positive");
/// (A, B) of an explorer model is not stabilisable (PBH test).
pub const E0302_NOT_STABILISABLE: Code = Code::new("E0302", "explorer model is not stabilisable");
/// The Riccati iteration did not produce a stabilising positive definite solution.
pub const E0303_RICCATI_FAILED: Code = Code::new("E0303", "riccati equation could not be solved");
/// A parameter an analysis needs is missing or out of range (`ts`, `v_t`, a disturbance bound, the goal).
pub const E0304_BAD_PARAM: Code = Code::new("E0304", "analysis parameter missing or out of range");
/// The maximum dwell time is shorter than one sampling period (nᵢ = 0).
pub const E0305_DWELL_TOO_SHORT: Code = Code::new(
    "E0305",
    "maximum dwell time shorter than one sampling period",
);
/// `service` is used in a mission without explorers.
pub const E0306_SERVICE_NO_EXPLORERS: Code = Code::new("E0306", "`service` used without explorers");
/// `service` is used in a mission without the service distance η.
pub const E0307_SERVICE_NO_ETA: Code = Code::new("E0307", "`service` used without `eta`");
/// `service` is used in a mission without a relay.
pub const E0308_SERVICE_NO_RELAY: Code = Code::new("E0308", "`service` used without a relay");
/// The service distance cannot be formed (explorer outputs outside the relay's output space).
pub const E0309_SERVICE_AXES: Code = Code::new(
    "E0309",
    "service distance axes do not fit the relay's outputs",
);
/// Theorem 4: V_T ∉ (0, (R − η)/S_max(C)].
pub const W0310_VT_RANGE: Code =
    Code::new("W0310", "theorem 4: `v_t` outside (0, (R - eta)/S_max(C)]");
/// Theorem 4: η ∉ [0, R).
pub const W0311_ETA_RANGE: Code = Code::new("W0311", "theorem 4: `eta` outside [0, R)");
/// Theorem 4: Λ(ρ)·S_max(C) ≥ R_f for an explorer.
pub const W0312_CONSENSUS: Code = Code::new(
    "W0312",
    "theorem 4: ultimate bound does not fit in the goal region",
);
/// A spec's service windows do not imply the dwell-time bound of some explorer.
pub const W0313_WINDOW_TOO_LONG: Code =
    Code::new("W0313", "spec does not imply the dwell-time bound");

/// The codes of this section.
pub const ANALYSIS: &[Code] = &[
    E0300_BAD_MODEL,
    E0301_BAD_GAIN,
    E0302_NOT_STABILISABLE,
    E0303_RICCATI_FAILED,
    E0304_BAD_PARAM,
    E0305_DWELL_TOO_SHORT,
    E0306_SERVICE_NO_EXPLORERS,
    E0307_SERVICE_NO_ETA,
    E0308_SERVICE_NO_RELAY,
    E0309_SERVICE_AXES,
    W0310_VT_RANGE,
    W0311_ETA_RANGE,
    W0312_CONSENSUS,
    W0313_WINDOW_TOO_LONG,
];

// ---- E04xx: encoding (owned by `milp::encode`) ----

/// The mission declares no relay agent.
pub const E0401_NO_RELAY: Code = Code::new("E0401", "no relay agent to plan for");
/// Neither the options nor the mission give a horizon N.
pub const E0402_NO_HORIZON: Code = Code::new("E0402", "no planning horizon");
/// An atom reads a signal the plan cannot predict (plain signals, true explorer positions).
pub const E0403_UNPLANNABLE: Code = Code::new("E0403", "atom cannot be planned");
/// A big-M needs a bound that is infinite (no input or state bounds).
pub const E0404_UNBOUNDED: Code = Code::new("E0404", "big-M needs a finite output bound");
/// The history already violates the spec.
pub const E0405_VIOLATED: Code = Code::new("E0405", "spec already violated by the history");
/// An input of the encoder has the wrong shape.
pub const E0406_SHAPE: Code = Code::new("E0406", "encoder input of the wrong shape");
/// A polyhedral distance approximation with fewer than 3 or more than
/// [`crate::limits::MAX_FACETS`] facets.
pub const E0407_FACETS: Code =
    Code::new("E0407", "facet count of a polyhedral distance out of range");
/// The horizon N is longer than [`crate::limits::MAX_HORIZON`].
pub const E0408_HORIZON_TOO_LONG: Code = Code::new("E0408", "horizon too long");
/// The encoding would need more than [`crate::limits::MAX_ENCODING_WORK`] literal expansions.
pub const E0409_MODEL_TOO_LARGE: Code = Code::new("E0409", "model too large");
/// A big-M value above `limits::MAX_BIG_M_RATIO` times its row's scale 1 + |b|.
pub const E0410_BIG_M_TOO_LARGE: Code = Code::new("E0410", "big-M too large for the model's scale");

/// The codes of this section.
pub const ENCODING: &[Code] = &[
    E0401_NO_RELAY,
    E0402_NO_HORIZON,
    E0403_UNPLANNABLE,
    E0404_UNBOUNDED,
    E0405_VIOLATED,
    E0406_SHAPE,
    E0407_FACETS,
    E0408_HORIZON_TOO_LONG,
    E0409_MODEL_TOO_LARGE,
    E0410_BIG_M_TOO_LARGE,
    E0450_INVALID_NAME,
    E0451_DUPLICATE_NAME,
    E0452_INVALID_BOUNDS,
    E0453_BINARY_BOUNDS,
    E0454_NON_FINITE,
    E0455_UNKNOWN_VAR,
    E0456_BAD_QUADRATIC,
    E0457_CONES_UNSUPPORTED,
    E0458_EMPTY_ROW,
    E0460_HIGHS_NOT_LINEAR,
    E0461_HIGHS_FAILED,
    E0462_HIGHS_READ,
];

// E0450–E0469: model validation, writers and the HiGHS backend (owned by `milp` model/writers
// and `highs`).

/// A variable, row or cone name is not valid in LP/MPS files.
pub const E0450_INVALID_NAME: Code = Code::new("E0450", "invalid variable, row or cone name");
/// Two variables, or two rows/cones, share a name.
pub const E0451_DUPLICATE_NAME: Code = Code::new("E0451", "duplicate name in the model");
/// A variable's bounds are NaN, empty (lo > hi) or infinite on the wrong side.
pub const E0452_INVALID_BOUNDS: Code = Code::new("E0452", "invalid variable bounds");
/// A binary variable's bounds are not 0 or 1.
pub const E0453_BINARY_BOUNDS: Code =
    Code::new("E0453", "binary variable with bounds other than 0 or 1");
/// A coefficient, constant or right-hand side is NaN or infinite.
pub const E0454_NON_FINITE: Code = Code::new("E0454", "non-finite coefficient in the model");
/// An expression refers to a variable that does not exist.
pub const E0455_UNKNOWN_VAR: Code = Code::new("E0455", "variable id out of range");
/// Quadratic objective terms are not sorted pairs (i, j) with i <= j, each once.
pub const E0456_BAD_QUADRATIC: Code = Code::new("E0456", "malformed quadratic objective");
/// The LP/MPS writers cannot carry second-order cones.
pub const E0457_CONES_UNSUPPORTED: Code = Code::new(
    "E0457",
    "second-order cones cannot be written in this format",
);
/// A row without variables cannot be written in LP format when the model has no variable.
pub const E0458_EMPTY_ROW: Code = Code::new("E0458", "constant row in a model without variables");
/// The HiGHS backend takes linear models only.
pub const E0460_HIGHS_NOT_LINEAR: Code = Code::new(
    "E0460",
    "model with cones or quadratic terms given to HiGHS",
);
/// HiGHS rejected the model, an option or failed while solving.
pub const E0461_HIGHS_FAILED: Code = Code::new("E0461", "HiGHS reported an error");
/// HiGHS could not read an LP or MPS file.
pub const E0462_HIGHS_READ: Code = Code::new("E0462", "HiGHS could not read a model file");

// ---- E05xx: traces (owned by `semantics::trace`) ----

/// The trace CSV has no header line.
pub const E0501_EMPTY_TRACE: Code = Code::new("E0501", "the trace file is empty");
/// A column the mission reads (or `time`) is absent from the trace header.
pub const E0502_MISSING_COLUMN: Code = Code::new("E0502", "a column is missing from the trace");
/// A data row has a different number of cells than the header.
pub const E0503_RAGGED_ROW: Code = Code::new("E0503", "a trace row has the wrong number of cells");
/// A cell of a column that is read is not a number.
pub const E0504_NOT_A_NUMBER: Code = Code::new("E0504", "a trace cell is not a number");
/// A cell of a column that is read is NaN or infinite.
pub const E0505_NON_FINITE: Code = Code::new("E0505", "a trace cell is not finite");
/// The `time` column is not strictly increasing.
pub const E0506_TIME_NOT_INCREASING: Code =
    Code::new("E0506", "trace time is not strictly increasing");
/// Two header cells have the same name.
pub const E0507_DUPLICATE_COLUMN: Code = Code::new("E0507", "a trace column appears twice");
/// `check --trace --spec NAME` names no spec of the mission.
pub const E0508_UNKNOWN_SPEC: Code = Code::new("E0508", "no spec has the requested name");
/// A sample's time is not `t₀ + k·Ts` (the mission's sampling period) within 10⁻³·Ts.
pub const E0509_TIME_NOT_ON_PERIOD: Code =
    Code::new("E0509", "trace time does not follow the sampling period");
/// `check --signal-of NAME`: NAME is neither a `let` nor a checked spec (owned by
/// `semantics::signal`).
pub const E0510_UNKNOWN_SIGNAL: Code =
    Code::new("E0510", "`--signal-of` names no `let` or checked spec");
/// `check --signal-of NAME.K` (or `K`): no K-th top-level conjunct, or `K` with several specs.
pub const E0511_BAD_CONJUNCT: Code = Code::new(
    "E0511",
    "`--signal-of` names a conjunct that does not exist",
);
/// `check --signal FILE`: the signal file cannot be written.
pub const E0512_SIGNAL_WRITE: Code = Code::new("E0512", "the signal file cannot be written");

/// `mtlc monitor` was given a spec with a past-time operator (`O`, `H`, `S`, `Y`).
pub const E0513_PAST_NOT_MONITORED: Code =
    Code::new("E0513", "past-time operators are not monitored online");

/// The codes of this section.
pub const TRACE: &[Code] = &[
    E0501_EMPTY_TRACE,
    E0502_MISSING_COLUMN,
    E0503_RAGGED_ROW,
    E0504_NOT_A_NUMBER,
    E0505_NON_FINITE,
    E0506_TIME_NOT_INCREASING,
    E0507_DUPLICATE_COLUMN,
    E0508_UNKNOWN_SPEC,
    E0509_TIME_NOT_ON_PERIOD,
    E0510_UNKNOWN_SIGNAL,
    E0511_BAD_CONJUNCT,
    E0512_SIGNAL_WRITE,
    E0513_PAST_NOT_MONITORED,
];

// ---- E06xx: solving and simulation (owned by `solve`, `sim`) ----

/// The interior-point solver rejected the assembled relaxation (bad dimensions or settings).
pub const E0601_SOLVER_SETUP: Code = Code::new("E0601", "the solver rejected the relaxation");
/// The model handed to the solver is malformed (non-finite data, empty bounds, bad indices).
pub const E0602_INVALID_MODEL: Code = Code::new("E0602", "the model is malformed");
/// The mission has no plan over the horizon: the model is infeasible.
pub const E0603_INFEASIBLE: Code = Code::new("E0603", "the model is infeasible");
/// The relaxation is unbounded below: some variable lacks a bound.
pub const E0604_UNBOUNDED: Code = Code::new("E0604", "the model is unbounded");
/// The interior-point solver failed numerically and nothing could be proven.
pub const E0605_NUMERICAL: Code = Code::new("E0605", "numerical trouble in the solver");
/// A node or time limit was reached before any feasible plan was found.
pub const E0606_LIMIT: Code = Code::new("E0606", "limit reached without a feasible plan");
/// Some relaxations were solved only to Clarabel's reduced accuracy (`Almost*` statuses).
pub const W0605_INACCURATE: Code = Code::new("W0605", "the solver reached only reduced accuracy");

/// A simulation parameter is out of range (E0650–E0699 belong to `sim`).
pub const E0650_SIM_INVALID_PARAMETER: Code =
    Code::new("E0650", "a simulation parameter is out of range");
/// The simulation's matrices, states or axes do not agree in size.
pub const E0651_SIM_SHAPE_MISMATCH: Code = Code::new(
    "E0651",
    "simulation matrices, states or axes disagree in size",
);
/// A unicycle explorer's model is not a planar double integrator.
pub const E0652_SIM_UNICYCLE_SHAPE: Code = Code::new(
    "E0652",
    "a unicycle explorer needs a planar double-integrator model",
);
/// The planner failed at a step of the closed loop.
pub const E0653_SIM_PLANNER_FAILED: Code =
    Code::new("E0653", "the relay planner failed during the closed loop");
/// The planner returned a plan of the wrong length, width or with non-finite inputs.
pub const E0654_SIM_PLAN_MALFORMED: Code =
    Code::new("E0654", "the relay planner returned a malformed plan");
/// A simulated state became non-finite.
pub const E0655_SIM_DIVERGED: Code = Code::new("E0655", "a simulated state became non-finite");
/// Writing a simulation result file failed.
pub const E0656_SIM_WRITE_FAILED: Code =
    Code::new("E0656", "writing a simulation result file failed");

/// The analysis computed no discrete relay model (no relay or no sampling period).
pub const E0670_NO_RELAY_MODEL: Code = Code::new("E0670", "no discrete relay model to plan with");
/// The analysis computed no discrete model or Riccati solution of an explorer.
pub const E0671_NO_EXPLORER_MODEL: Code =
    Code::new("E0671", "no discrete explorer model to predict with");
/// A planned or simulated trace lacks a column an atom reads.
pub const E0672_TRACE_COLUMN: Code =
    Code::new("E0672", "the planned or simulated trace lacks a column");
/// The external solver stopped without a plan.
pub const E0673_SOLVER_FAILED: Code = Code::new("E0673", "the solver stopped without a plan");
/// `--solver highs` on a build without the `highs` feature.
pub const E0674_NO_HIGHS: Code = Code::new("E0674", "built without the HiGHS backend");
/// Writing a plan or result file failed.
pub const E0675_WRITE_FAILED: Code = Code::new("E0675", "writing an output file failed");
/// The history given to `mtlc emit --at` is too short or inconsistent.
pub const E0676_BAD_HISTORY: Code = Code::new("E0676", "the history does not reach the step");

/// The closed loop was asked to simulate a relay with output feedthrough.
pub const E0677_FEEDTHROUGH_LOOP: Code = Code::new(
    "E0677",
    "the closed loop does not simulate output feedthrough",
);
/// `mtlc summarize` found no closed-loop run in a folder.
pub const E0678_NO_RUNS: Code = Code::new("E0678", "no closed-loop run in the folder");
/// A closed-loop run folder's files cannot be read.
pub const E0679_BAD_RUN_FOLDER: Code =
    Code::new("E0679", "a closed-loop run folder cannot be read");
/// A plan satisfies a liveness obligation only because its window reaches past the horizon.
pub const W0680_DEFERRED: Code = Code::new("W0680", "an obligation is met only past the horizon");
/// The solver's plan fails its re-check by the semantics checker: numerical trouble (a badly
/// scaled model), not a verdict.
pub const E0681_PLAN_FAILS_RECHECK: Code = Code::new(
    "E0681",
    "the solved plan fails its re-check (numerical trouble)",
);

/// The codes of this section.
pub const SOLVE: &[Code] = &[
    E0601_SOLVER_SETUP,
    E0602_INVALID_MODEL,
    E0603_INFEASIBLE,
    E0604_UNBOUNDED,
    E0605_NUMERICAL,
    E0606_LIMIT,
    E0650_SIM_INVALID_PARAMETER,
    E0651_SIM_SHAPE_MISMATCH,
    E0652_SIM_UNICYCLE_SHAPE,
    E0653_SIM_PLANNER_FAILED,
    E0654_SIM_PLAN_MALFORMED,
    E0655_SIM_DIVERGED,
    E0656_SIM_WRITE_FAILED,
    W0605_INACCURATE,
    E0670_NO_RELAY_MODEL,
    E0671_NO_EXPLORER_MODEL,
    E0672_TRACE_COLUMN,
    E0673_SOLVER_FAILED,
    E0674_NO_HIGHS,
    E0675_WRITE_FAILED,
    E0676_BAD_HISTORY,
    E0677_FEEDTHROUGH_LOOP,
    E0678_NO_RUNS,
    E0679_BAD_RUN_FOLDER,
    W0680_DEFERRED,
    E0681_PLAN_FAILS_RECHECK,
];

/// Every declared code, section by section.
pub fn all() -> Vec<Code> {
    let mut v = vec![E0000_BUG];
    for section in [SYNTAX, NAMES, ANALYSIS, ENCODING, TRACE, SOLVE] {
        v.extend_from_slice(section);
    }
    v
}
