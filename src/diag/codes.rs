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
];

// ---- E03xx: analyses (owned by `analysis`) ----

/// The codes of this section.
pub const ANALYSIS: &[Code] = &[];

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
