//! The first pass: every declared name enters one namespace, duplicates are reported.

use super::{Ctx, Entry, Kind};
use crate::diag::{Diagnostic, codes};
use crate::syntax::ast::{self, BlockKind, Decl, Ident};

/// Registers the names of every declaration (constants, models, explorers, signals, regions,
/// lets and specs share one namespace).
pub(super) fn register(cx: &mut Ctx, ast: &ast::Mission) {
    for d in &ast.decls {
        match d {
            Decl::Const { name, .. } => add(cx, name, Kind::Const),
            Decl::Block { kind, name, .. } => match kind {
                BlockKind::Relay => {}
                BlockKind::Model => add(cx, name, Kind::Model),
                BlockKind::Explorer => add(cx, name, Kind::Explorer),
            },
            Decl::Signal { names, .. } => {
                for n in names {
                    add(cx, n, Kind::Signal);
                }
            }
            Decl::Region { name, .. } => add(cx, name, Kind::Region),
            Decl::Let { name, .. } => add(cx, name, Kind::Let),
            Decl::Spec { name, .. } => add(cx, name, Kind::Spec),
            Decl::Param { .. }
            | Decl::Goal { .. }
            | Decl::ServiceAxes { .. }
            | Decl::Objective(_)
            | Decl::Require(_) => {}
        }
    }
}

fn add(cx: &mut Ctx, name: &Ident, kind: Kind) {
    if let Some(prev) = cx.names.get(&name.name) {
        let prev = *prev;
        cx.error(
            Diagnostic::error(
                codes::E0202_DUPLICATE_NAME,
                format!("`{}` is declared twice", name.name),
            )
            .with_label(name.span, format!("second declaration of `{}`", name.name))
            .with_label(prev.span, format!("first declared here as {}", prev.kind.with_article()))
            .with_help("constants, models, explorers, signals, regions, lets and specs share one namespace; rename one of them"),
        );
        return;
    }
    cx.names.insert(
        name.name.clone(),
        Entry {
            kind,
            span: name.span,
        },
    );
}

/// Reports duplicates within one list of names (components, axes); returns whether all were
/// distinct.
pub(super) fn distinct(cx: &mut Ctx, list: &[Ident], what: &str) -> bool {
    let mut ok = true;
    for (i, n) in list.iter().enumerate() {
        if let Some(first) = list[..i].iter().find(|m| m.name == n.name) {
            ok = false;
            cx.error(
                Diagnostic::error(
                    codes::E0202_DUPLICATE_NAME,
                    format!("{what} `{}` is listed twice", n.name),
                )
                .with_label(n.span, "listed again here")
                .with_label(first.span, "first listed here")
                .with_help("remove the repetition"),
            );
        }
    }
    ok
}
