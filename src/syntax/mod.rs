//! Parsing: mission text to AST (pest grammar in `grammar/mission.pest`).
//!
//! Consumes: the source text of one mission file. Produces: an [`ast::Mission`] (declarations in
//! source order, every node with its [`Span`](crate::diag::Span)), or every E01xx syntax diagnostic
//! (parsing resumes at the next declaration after each error, see [`MAX_SYNTAX_ERRORS`]).
//! Nothing is resolved here; names, shapes and units are checked by [`crate::lower`].

pub mod ast;
mod errors;
mod parser;

pub use errors::{KEYWORDS, MAX_CHAIN, MAX_DEPTH};
pub use parser::{MAX_SYNTAX_ERRORS, parse};
