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

/// The codes of this section.
pub const SYNTAX: &[Code] = &[];

// ---- E02xx: names, types and dimensions (owned by `lower`) ----

/// The codes of this section.
pub const NAMES: &[Code] = &[];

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

/// The codes of this section.
pub const ENCODING: &[Code] = &[];

// ---- E05xx: traces (owned by `semantics::trace`) ----

/// The codes of this section.
pub const TRACE: &[Code] = &[];

// ---- E06xx: solving and simulation (owned by `solve`, `sim`) ----

/// The codes of this section.
pub const SOLVE: &[Code] = &[];

/// Every declared code, section by section.
pub fn all() -> Vec<Code> {
    let mut v = vec![E0000_BUG];
    for section in [SYNTAX, NAMES, ANALYSIS, ENCODING, TRACE, SOLVE] {
        v.extend_from_slice(section);
    }
    v
}
