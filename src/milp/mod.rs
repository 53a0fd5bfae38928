//! A solver-neutral mixed-integer model (linear rows, second-order cones, linear or convex
//! quadratic objective) and its writers.
//!
//! Consumes: variables and rows built by the encoder ([`encode`]) or by hand. Produces: a
//! [`Model`] that the built-in branch-and-bound ([`crate::solve`]) or an external solver takes,
//! and its text, CPLEX LP, free MPS and JSON forms.

pub mod encode;
pub mod model;

pub use model::*;
