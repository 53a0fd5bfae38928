//! Lowering: AST to the typed, resolved IR.
