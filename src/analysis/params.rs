//! Checked access to the mission parameters the passes need.

use crate::diag::{Diagnostic, codes};
use crate::ir::Spanned;

/// The value of a parameter that must be finite and `> 0` (or `>= 0` when `allow_zero`).
pub(crate) fn positive(
    param: Option<&Spanned<f64>>,
    name: &str,
    needed_by: &str,
    allow_zero: bool,
) -> Result<f64, Diagnostic> {
    let Some(p) = param else {
        return Err(Diagnostic::error(
            codes::E0304_BAD_PARAM,
            format!("parameter `{name}` is missing but {needed_by} needs it"),
        )
        .with_help(format!("set the mission parameter `{name}`")));
    };
    let ok = p.value.is_finite() && (p.value > 0.0 || (allow_zero && p.value == 0.0));
    if ok {
        return Ok(p.value);
    }
    let want = if allow_zero { ">= 0" } else { "> 0" };
    Err(Diagnostic::error(
        codes::E0304_BAD_PARAM,
        format!("parameter `{name}` must be a finite number {want}"),
    )
    .with_label(p.span, format!("`{name}` = {}", p.value))
    .with_help(format!("{needed_by} needs `{name}` {want}")))
}

/// The value of a parameter that must be finite (any sign).
pub(crate) fn finite(
    param: Option<&Spanned<f64>>,
    name: &str,
    needed_by: &str,
) -> Result<f64, Diagnostic> {
    match param {
        Some(p) if p.value.is_finite() => Ok(p.value),
        Some(p) => Err(Diagnostic::error(
            codes::E0304_BAD_PARAM,
            format!("parameter `{name}` must be a finite number"),
        )
        .with_label(p.span, format!("`{name}` = {}", p.value))
        .with_help(format!("{needed_by} needs a finite `{name}`"))),
        None => positive(None, name, needed_by, false),
    }
}
