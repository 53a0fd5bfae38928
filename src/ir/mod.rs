//! The typed intermediate representation of a mission.
//!
//! Consumes: nothing (it is data). Produced by [`crate::lower`] from the AST; consumed by
//! [`crate::analysis`], [`crate::semantics`], [`crate::milp`] and the simulator.
//!
//! Everything is resolved: names became typed ids ([`ids`]), matrices are `nalgebra` matrices of
//! checked shapes, and formulas live in one arena ([`formula::Formulas`]) addressed by `Copy` ids.
//! Every node keeps the [`Span`](crate::diag::Span) of the text it came from.

pub mod formula;
pub mod ids;
pub mod mission;
pub mod objective;
pub mod print;
pub mod walk;

pub use formula::*;
pub use ids::*;
pub use mission::*;
pub use objective::{Floor, Norm, Objective, Term, View, Weighted};
