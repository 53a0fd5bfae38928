//! Declarations: constants, parameters, models, the relay, signals, regions, explorers, goal.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};

use super::eval::{entries, list, wrong_kind};
use super::{Ctx, Kind, did_you_mean, names};
use crate::diag::{Diagnostic, Span, codes};
use crate::ir::{self, Range, Spanned};
use crate::syntax::ast::{self, BlockKind, Decl, ExprKind, Ident, Item, Shape, Value};

/// The mission parameters, their domain and their meaning.
const PARAMS: &[(&str, Domain, &str)] = &[
    ("Ts", Domain::Positive, "sampling period T_s in seconds"),
    (
        "N",
        Domain::PositiveIntAtMost(crate::limits::MAX_HORIZON),
        "receding horizon in steps",
    ),
    ("k", Domain::Positive, "Riccati gain"),
    ("R", Domain::Positive, "communication radius"),
    ("Rf", Domain::Positive, "goal radius"),
    ("VT", Domain::Positive, "tolerable estimation error"),
    ("eta", Domain::NonNegative, "service distance"),
    ("seed", Domain::NonNegativeInt, "random seed"),
    (
        "max_steps",
        Domain::PositiveIntAtMost(crate::limits::MAX_STEPS),
        "step limit of the closed loop",
    ),
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Domain {
    Positive,
    NonNegative,
    /// A whole number in [1, max] (a resource limit of [`crate::limits`]).
    PositiveIntAtMost(u32),
    NonNegativeInt,
}

impl Domain {
    fn admits(self, v: f64) -> bool {
        let int = v.fract() == 0.0 && v <= f64::from(u32::MAX);
        match self {
            Domain::Positive => v > 0.0,
            Domain::NonNegative => v >= 0.0,
            Domain::PositiveIntAtMost(max) => v > 0.0 && int && v <= f64::from(max),
            Domain::NonNegativeInt => v >= 0.0 && int,
        }
    }

    fn describe(self) -> String {
        match self {
            Domain::Positive => "a positive number".into(),
            Domain::NonNegative => "a non-negative number".into(),
            Domain::PositiveIntAtMost(max) => format!("a whole number from 1 to {max}"),
            Domain::NonNegativeInt => "a non-negative whole number".into(),
        }
    }
}

/// Constants and parameters, in source order.
pub(super) fn constants(cx: &mut Ctx, ast: &ast::Mission) {
    let mut seen: BTreeMap<String, Span> = BTreeMap::new();
    for d in &ast.decls {
        match d {
            Decl::Const { name, value, .. } => {
                if let Some(v) = cx.constant(value) {
                    if cx
                        .names
                        .get(&name.name)
                        .is_some_and(|e| e.span == name.span)
                    {
                        cx.consts.insert(name.name.clone(), v);
                    }
                }
            }
            Decl::Param { name, value, .. } => {
                let Some((_, domain, _)) = PARAMS.iter().find(|(n, _, _)| *n == name.name) else {
                    let help = match did_you_mean(&name.name, PARAMS.iter().map(|p| p.0)) {
                        Some(s) => format!("did you mean `{s}`?"),
                        None => format!(
                            "the parameters are {}",
                            list(&PARAMS.iter().map(|p| p.0).collect::<Vec<_>>())
                        ),
                    };
                    cx.error(
                        Diagnostic::error(
                            codes::E0210_UNKNOWN_PARAM,
                            format!("unknown parameter `{}`", name.name),
                        )
                        .with_label(name.span, "not a mission parameter")
                        .with_help(help),
                    );
                    continue;
                };
                if let Some(prev) = seen.get(&name.name) {
                    cx.error(
                        Diagnostic::error(
                            codes::E0217_DUPLICATE_ITEM,
                            format!("parameter `{}` is set twice", name.name),
                        )
                        .with_label(name.span, "set again here")
                        .with_label(*prev, "first set here")
                        .with_help("remove one of the two settings"),
                    );
                    continue;
                }
                seen.insert(name.name.clone(), name.span);
                let Some(v) = cx.constant(value) else {
                    continue;
                };
                if !domain.admits(v) {
                    cx.error(
                        Diagnostic::error(
                            codes::E0209_BAD_PARAM,
                            format!("parameter `{}` must be {}", name.name, domain.describe()),
                        )
                        .with_label(value.span, format!("evaluates to {v}"))
                        .with_help(format!(
                            "`{}` is the {}",
                            name.name,
                            param_meaning(&name.name)
                        )),
                    );
                    continue;
                }
                cx.params.insert(name.name.clone(), v);
                set_param(&mut cx.mission.params, &name.name, v, value.span);
            }
            _ => {}
        }
    }
}

fn param_meaning(name: &str) -> &'static str {
    PARAMS
        .iter()
        .find(|p| p.0 == name)
        .map_or("parameter", |p| p.2)
}

fn set_param(p: &mut ir::Params, name: &str, v: f64, span: Span) {
    let f = Some(Spanned::new(v, span));
    // The domain check admitted only whole numbers below u32::MAX for the integer parameters.
    let u = Some(Spanned::new(v as u32, span));
    match name {
        "Ts" => p.ts = f,
        "N" => p.horizon = u,
        "k" => p.k = f,
        "R" => p.comm_radius = f,
        "Rf" => p.goal_radius = f,
        "VT" => p.v_t = f,
        "eta" => p.eta = f,
        "seed" => p.seed = Some(Spanned::new(v as u64, span)),
        _ => p.max_steps = u,
    }
}

/// Models, the relay, signals and regions.
pub(super) fn structure(cx: &mut Ctx, ast: &ast::Mission) {
    let mut relay_span: Option<Span> = None;
    for d in &ast.decls {
        match d {
            Decl::Block {
                kind: BlockKind::Model,
                name,
                items,
                span,
            } => {
                let items = collect_items(cx, items, BlockKind::Model);
                if let Some(m) = linear_model(cx, name, &items, *span) {
                    if cx
                        .names
                        .get(&name.name)
                        .is_some_and(|e| e.span == name.span)
                    {
                        let id = ir::ModelId::from_index(cx.mission.models.len());
                        cx.models.insert(name.name.clone(), id);
                    }
                    cx.mission.models.push(m);
                }
            }
            Decl::Block {
                kind: BlockKind::Relay,
                name,
                items,
                span,
            } => {
                if let Some(prev) = relay_span {
                    cx.error(
                        Diagnostic::error(codes::E0217_DUPLICATE_ITEM, "`relay` is declared twice")
                            .with_label(name.span, "second relay")
                            .with_label(prev, "first relay")
                            .with_help("a mission has one relay agent"),
                    );
                    continue;
                }
                relay_span = Some(name.span);
                cx.relay_declared = true;
                let items = collect_items(cx, items, BlockKind::Relay);
                if let Some(r) = relay(cx, name, &items, *span) {
                    cx.mission.relay = Some(r);
                }
            }
            Decl::Signal { names: list, .. } => {
                for n in list {
                    if cx.names.get(&n.name).is_some_and(|e| e.span == n.span) {
                        let id = ir::SignalId::from_index(cx.mission.signals.len());
                        cx.signals.insert(n.name.clone(), id);
                        cx.mission.signals.push(ir::Signal { name: spanned(n) });
                    }
                }
            }
            _ => {}
        }
    }
    service_axes(cx, ast);
    let relay_dim = cx.mission.relay.as_ref().map(|r| r.model.n_outputs());
    for d in &ast.decls {
        if let Decl::Region { name, shape, span } = d {
            let Some(kind) = region_kind(cx, shape, relay_dim) else {
                continue;
            };
            if let Some(why) = degenerate(&kind) {
                cx.diags.push(
                    Diagnostic::warning(
                        codes::W0226_DEGENERATE_REGION,
                        format!("region `{}` has no interior: {why}", name.name),
                    )
                    .with_label(*span, "declared here")
                    .with_help("a plan meets it only to the solver's tolerance (the planner takes no margin from it and re-checks plans to 1e-6), and an executed trajectory almost never lies in it exactly: give it a positive size if it stands for a tolerance"),
                );
            }
            if cx
                .names
                .get(&name.name)
                .is_some_and(|e| e.span == name.span)
            {
                let id = ir::RegionId::from_index(cx.mission.regions.len());
                cx.regions.insert(name.name.clone(), id);
                cx.mission.regions.push(ir::Region {
                    name: spanned(name),
                    kind,
                    span: *span,
                });
            }
        }
    }
}

/// Explorers and the goal.
pub(super) fn explorers(cx: &mut Ctx, ast: &ast::Mission) {
    let mut goal_span: Option<Span> = None;
    for d in &ast.decls {
        match d {
            Decl::Block {
                kind: BlockKind::Explorer,
                name,
                items,
                span,
            } => {
                let items = collect_items(cx, items, BlockKind::Explorer);
                if let Some(e) = explorer(cx, name, &items, *span) {
                    if cx
                        .names
                        .get(&name.name)
                        .is_some_and(|e| e.span == name.span)
                    {
                        let id = ir::ExplorerId::from_index(cx.mission.explorers.len());
                        cx.explorers.insert(name.name.clone(), id);
                        cx.mission.explorers.push(e);
                    }
                }
            }
            Decl::Goal { value, span } => {
                if let Some(prev) = goal_span {
                    cx.error(
                        Diagnostic::error(codes::E0217_DUPLICATE_ITEM, "`goal` is set twice")
                            .with_label(*span, "set again here")
                            .with_label(prev, "first set here")
                            .with_help("the explorers share one goal state"),
                    );
                    continue;
                }
                goal_span = Some(*span);
                let Some(g) = cx.vector(value) else {
                    continue;
                };
                let mut ok = true;
                for m in &cx.mission.models {
                    if m.n_states() != g.len() {
                        ok = false;
                        cx.diags.push(
                            Diagnostic::error(
                                codes::E0204_SHAPE,
                                format!(
                                    "`goal` has {} but model `{}` has {} states",
                                    entries(g.len()),
                                    m.name.value,
                                    m.n_states()
                                ),
                            )
                            .with_label(value.span, entries(g.len()))
                            .with_label(m.name.span, format!("{} states", m.n_states()))
                            .with_help("the goal x_g is a state of the explorer models"),
                        );
                    }
                }
                if ok {
                    cx.mission.goal = Some(Spanned::new(g, value.span));
                }
            }
            _ => {}
        }
    }
}

fn spanned(id: &Ident) -> Spanned<String> {
    Spanned::new(id.name.clone(), id.span)
}

/// The items of one block by key (`bounds` items are kept in a list of their own).
struct Items<'a> {
    by_key: BTreeMap<&'a str, &'a Item>,
    bounds: Vec<&'a Item>,
    /// Whether an unknown item was reported (then a "missing item" is most likely the same typo).
    had_unknown: bool,
}

fn item_key(item: &Item) -> Option<&Ident> {
    match item {
        Item::Names { key, .. } | Item::Matrix { key, .. } | Item::Value { key, .. } => Some(key),
        Item::Bounds { .. } => None,
    }
}

fn item_span(item: &Item) -> Span {
    match item {
        Item::Names { span, .. }
        | Item::Matrix { span, .. }
        | Item::Value { span, .. }
        | Item::Bounds { span, .. } => *span,
    }
}

fn collect_items<'a>(cx: &mut Ctx, items: &'a [Item], kind: BlockKind) -> Items<'a> {
    let allowed: &[&str] = match kind {
        BlockKind::Relay => &[
            "states", "inputs", "outputs", "A", "B", "C", "D", "time", "x0",
        ],
        BlockKind::Model => &["states", "inputs", "outputs", "A", "B", "C"],
        BlockKind::Explorer => &["model", "x0", "dbar", "plant"],
    };
    let block = match kind {
        BlockKind::Relay => "relay",
        BlockKind::Model => "model",
        BlockKind::Explorer => "explorer",
    };
    let mut out = Items {
        by_key: BTreeMap::new(),
        bounds: Vec::new(),
        had_unknown: false,
    };
    for item in items {
        let Some(key) = item_key(item) else {
            if kind == BlockKind::Relay {
                out.bounds.push(item);
            } else {
                cx.error(
                    Diagnostic::error(
                        codes::E0218_UNKNOWN_ITEM,
                        format!("a {block} block has no `bounds`"),
                    )
                    .with_label(item_span(item), "not allowed here")
                    .with_help("input and state bounds belong to the `relay` block"),
                );
            }
            continue;
        };
        let k = key.name.as_str();
        if kind == BlockKind::Model && matches!(k, "D" | "time") {
            out.had_unknown = true;
            let what = if k == "D" {
                "an output feedthrough `D`"
            } else {
                "a `time` item"
            };
            cx.error(
                Diagnostic::error(
                    codes::E0218_UNKNOWN_ITEM,
                    format!("an explorer model cannot have {what}"),
                )
                .with_label(key.span, "relay only")
                .with_help(
                    "explorer models are continuous-time with y = Cx: the dwell-time analysis \
                     (Riccati, observer) is stated for ẋ = Ax + Bu",
                ),
            );
            continue;
        }
        if matches!(k, "A" | "B" | "C" | "D") && matches!(item, Item::Value { .. }) {
            cx.error(
                Diagnostic::error(
                    codes::E0204_SHAPE,
                    format!("`{k}` must be a matrix literal"),
                )
                .with_label(item_span(item), "not a matrix")
                .with_help("write matrices as `[a, b; c, d]`, rows separated by `;`"),
            );
            continue;
        }
        if !allowed.contains(&k) {
            out.had_unknown = true;
            let help = match did_you_mean(k, allowed.iter().copied()) {
                Some(s) => format!("did you mean `{s}`?"),
                None => format!("a {block} block accepts {}", list(allowed)),
            };
            cx.error(
                Diagnostic::error(
                    codes::E0218_UNKNOWN_ITEM,
                    format!("unknown {block} item `{k}`"),
                )
                .with_label(key.span, "unknown item")
                .with_help(help),
            );
            continue;
        }
        if let Some(prev) = out.by_key.get(k) {
            let prev = item_span(prev);
            cx.error(
                Diagnostic::error(codes::E0217_DUPLICATE_ITEM, format!("`{k}` is given twice"))
                    .with_label(key.span, "given again here")
                    .with_label(prev, "first given here")
                    .with_help("remove one of the two"),
            );
            continue;
        }
        out.by_key.insert(k, item);
    }
    out
}

fn missing(cx: &mut Ctx, items: &Items<'_>, block: &Ident, what: &str, example: &str) {
    if items.had_unknown {
        return;
    }
    cx.error(
        Diagnostic::error(
            codes::E0216_MISSING_ITEM,
            format!("`{}` lacks `{what}`", block.name),
        )
        .with_label(block.span, format!("declared without `{what}`"))
        .with_help(format!("add `{example}` to the block")),
    );
}

fn names_of<'a>(cx: &mut Ctx, items: &Items<'a>, block: &Ident, key: &str) -> Option<&'a [Ident]> {
    match items.by_key.get(key) {
        Some(Item::Names { names: list, .. }) => {
            names::distinct(cx, list, "component").then_some(list.as_slice())
        }
        _ => {
            missing(cx, items, block, key, &format!("{key} a, b;"));
            None
        }
    }
}

fn matrix_of(
    cx: &mut Ctx,
    items: &Items<'_>,
    block: &Ident,
    key: &str,
    shape: (usize, usize),
    meaning: &str,
) -> Option<DMatrix<f64>> {
    let Some(Item::Matrix { value, .. }) = items.by_key.get(key) else {
        missing(cx, items, block, key, &format!("{key} = [..];"));
        return None;
    };
    let m = cx.matrix(value)?;
    if (m.nrows(), m.ncols()) != shape {
        cx.error(
            Diagnostic::error(
                codes::E0204_SHAPE,
                format!(
                    "`{key}` of `{}` is {}×{} but must be {}×{}",
                    block.name,
                    m.nrows(),
                    m.ncols(),
                    shape.0,
                    shape.1
                ),
            )
            .with_label(value.span, format!("{}×{}", m.nrows(), m.ncols()))
            .with_help(format!("`{key}` is {meaning}")),
        );
        return None;
    }
    Some(m)
}

fn linear_model(
    cx: &mut Ctx,
    name: &Ident,
    items: &Items<'_>,
    span: Span,
) -> Option<ir::LinearModel> {
    let states = names_of(cx, items, name, "states");
    let inputs = names_of(cx, items, name, "inputs");
    let outputs = names_of(cx, items, name, "outputs");
    let (states, inputs, outputs) = (states?, inputs?, outputs?);
    let (n, m, p) = (states.len(), inputs.len(), outputs.len());
    let a = matrix_of(cx, items, name, "A", (n, n), "states × states");
    let b = matrix_of(cx, items, name, "B", (n, m), "states × inputs");
    let c = matrix_of(cx, items, name, "C", (p, n), "outputs × states");
    let d = if items.by_key.contains_key("D") {
        matrix_of(cx, items, name, "D", (p, m), "outputs × inputs")
    } else {
        Some(DMatrix::zeros(p, m))
    };
    let time = time_of(cx, items);
    Some(ir::LinearModel {
        name: spanned(name),
        states: states.iter().map(spanned).collect(),
        inputs: inputs.iter().map(spanned).collect(),
        outputs: outputs.iter().map(spanned).collect(),
        a: a?,
        b: b?,
        c: c?,
        d: d?,
        time: time?,
        span,
    })
}

/// `time = continuous;` (the default) or `time = discrete;`.
fn time_of(cx: &mut Ctx, items: &Items<'_>) -> Option<ir::Time> {
    let Some(item) = items.by_key.get("time") else {
        return Some(ir::Time::Continuous);
    };
    if let Item::Value {
        value:
            Value::Expr(ast::Expr {
                kind: ExprKind::Name(t),
                ..
            }),
        ..
    } = item
    {
        match t.name.as_str() {
            "continuous" => return Some(ir::Time::Continuous),
            "discrete" => return Some(ir::Time::Discrete),
            _ => {}
        }
    }
    let span = match item {
        Item::Value { value, .. } => value.span(),
        other => item_span(other),
    };
    cx.error(
        Diagnostic::error(codes::E0219_BAD_VALUE, "unknown time domain")
            .with_label(span, "expected `continuous` or `discrete`")
            .with_help(
                "write `time = discrete;` when `A` and `B` give x⁺ = Ax + Bu, one step per \
                 sample; without it they give ẋ = Ax + Bu",
            ),
    );
    None
}

fn state_vector(cx: &mut Ctx, items: &Items<'_>, block: &Ident, n: usize) -> Option<DVector<f64>> {
    let value = match items.by_key.get("x0") {
        Some(Item::Value {
            value: Value::Vector(v),
            ..
        }) => v,
        Some(other) => {
            cx.error(
                Diagnostic::error(codes::E0204_SHAPE, "`x0` must be a vector literal")
                    .with_label(item_span(other), "not a vector")
                    .with_help(format!(
                        "write the initial state as `[..]` with {n} entries"
                    )),
            );
            return None;
        }
        None => {
            missing(cx, items, block, "x0", "x0 = [..];");
            return None;
        }
    };
    let x0 = cx.vector(value)?;
    if x0.len() != n {
        cx.error(
            Diagnostic::error(
                codes::E0204_SHAPE,
                format!(
                    "`x0` of `{}` has {} but there are {n} states",
                    block.name,
                    entries(x0.len())
                ),
            )
            .with_label(value.span, entries(x0.len()))
            .with_help("give one initial value per state component, in declaration order"),
        );
        return None;
    }
    Some(x0)
}

fn relay(cx: &mut Ctx, name: &Ident, items: &Items<'_>, span: Span) -> Option<ir::Relay> {
    let model = linear_model(cx, name, items, span);
    let model = model?;
    let x0 = state_vector(cx, items, name, model.n_states());
    let mut input_bounds = vec![Range::FREE; model.n_inputs()];
    let mut state_bounds = vec![Range::FREE; model.n_states()];
    let mut ok = true;
    for item in &items.bounds {
        let Item::Bounds {
            names: list, range, ..
        } = item
        else {
            continue;
        };
        let (lo, hi) = (cx.constant(&range.lo), cx.constant(&range.hi));
        let (Some(lo), Some(hi)) = (lo, hi) else {
            ok = false;
            continue;
        };
        if lo > hi {
            ok = false;
            cx.error(
                Diagnostic::error(
                    codes::E0219_BAD_VALUE,
                    format!("bound `[{lo}, {hi}]` is empty"),
                )
                .with_label(range.span, "lower end exceeds upper end")
                .with_help("write the range as `[lo, hi]` with lo <= hi"),
            );
            continue;
        }
        let r = Range { lo, hi };
        for n in list.iter() {
            if n.name == "inputs" {
                input_bounds.iter_mut().for_each(|b| *b = r);
            } else if n.name == "states" {
                state_bounds.iter_mut().for_each(|b| *b = r);
            } else if let Some(k) = model.inputs.iter().position(|i| i.value == n.name) {
                input_bounds[k] = r;
            } else if let Some(k) = model.states.iter().position(|s| s.value == n.name) {
                state_bounds[k] = r;
            } else {
                ok = false;
                let all: Vec<&str> = model
                    .inputs
                    .iter()
                    .chain(&model.states)
                    .map(|s| s.value.as_str())
                    .collect();
                let help = match did_you_mean(&n.name, all.iter().copied()) {
                    Some(s) => format!("did you mean `{s}`?"),
                    None => "bound `inputs`, `states` or a named input or state component".into(),
                };
                cx.error(
                    Diagnostic::error(
                        codes::E0213_UNKNOWN_COMPONENT,
                        format!("`relay` has no input or state `{}`", n.name),
                    )
                    .with_label(n.span, "unknown component")
                    .with_help(help),
                );
            }
        }
    }
    let x0 = x0?;
    ok.then_some(ir::Relay {
        model,
        x0,
        input_bounds,
        state_bounds,
    })
}

fn explorer(cx: &mut Ctx, name: &Ident, items: &Items<'_>, span: Span) -> Option<ir::Explorer> {
    let model = match items.by_key.get("model") {
        Some(Item::Value {
            value: Value::Expr(e),
            ..
        }) => {
            match &e.kind {
                ExprKind::Name(m) => match cx.models.get(&m.name) {
                    Some(id) => Some(*id),
                    None => {
                        let d = match cx.names.get(&m.name) {
                            Some(entry) if entry.kind != Kind::Model => {
                                wrong_kind(m, "a model", entry.kind)
                            }
                            // A declared model that failed to lower was already reported.
                            Some(_) => return None,
                            None => cx.unknown(m, "a model", &[Kind::Model]),
                        };
                        cx.error(d);
                        None
                    }
                },
                _ => {
                    cx.error(
                    Diagnostic::error(codes::E0219_BAD_VALUE, "`model` must name a model")
                        .with_label(e.span, "not a model name")
                        .with_help("write `model = NAME;` with a model declared by `model NAME { .. }`"),
                );
                    None
                }
            }
        }
        Some(other) => {
            cx.error(
                Diagnostic::error(codes::E0219_BAD_VALUE, "`model` must name a model")
                    .with_label(item_span(other), "not a model name")
                    .with_help(
                        "write `model = NAME;` with a model declared by `model NAME { .. }`",
                    ),
            );
            None
        }
        None => {
            missing(cx, items, name, "model", "model = NAME;");
            None
        }
    };
    let x0 = model.and_then(|m| {
        let n = cx.mission.models[m.index()].n_states();
        state_vector(cx, items, name, n)
    });
    let dbar = match items.by_key.get("dbar") {
        Some(Item::Value {
            value: Value::Expr(e),
            ..
        }) => cx.constant(e).and_then(|v| {
            if v > 0.0 {
                Some(Spanned::new(v, e.span))
            } else {
                cx.error(
                    Diagnostic::error(
                        codes::E0219_BAD_VALUE,
                        format!(
                            "disturbance bound `dbar` of `{}` must be positive",
                            name.name
                        ),
                    )
                    .with_label(e.span, format!("evaluates to {v}"))
                    .with_help("`dbar` bounds the norm of the disturbance; give a value > 0"),
                );
                None
            }
        }),
        Some(other) => {
            cx.error(
                Diagnostic::error(codes::E0219_BAD_VALUE, "`dbar` must be a number")
                    .with_label(item_span(other), "not a number")
                    .with_help("write `dbar = 0.04;`"),
            );
            None
        }
        None => {
            missing(cx, items, name, "dbar", "dbar = 0.04;");
            None
        }
    };
    let plant = match items.by_key.get("plant") {
        None => Some(ir::Plant::Linear),
        Some(Item::Value {
            value:
                Value::Expr(ast::Expr {
                    kind: ExprKind::Name(p),
                    ..
                }),
            ..
        }) if p.name == "linear" => Some(ir::Plant::Linear),
        Some(Item::Value {
            value:
                Value::Expr(ast::Expr {
                    kind: ExprKind::Name(p),
                    ..
                }),
            ..
        }) if p.name == "unicycle" => Some(ir::Plant::Unicycle),
        Some(other) => {
            let span = match other {
                Item::Value { value, .. } => value.span(),
                _ => item_span(other),
            };
            cx.error(
                Diagnostic::error(codes::E0219_BAD_VALUE, "unknown plant kind")
                    .with_label(span, "expected `linear` or `unicycle`")
                    .with_help("write `plant = linear;` (the default) or `plant = unicycle;`"),
            );
            None
        }
    };
    Some(ir::Explorer {
        name: spanned(name),
        model: model?,
        x0: x0?,
        dbar: dbar?,
        plant: plant?,
        span,
    })
}

/// Why `kind` has no interior (a zero-width axis, radius 0, opposite facets that touch), or
/// `None`.
fn degenerate(kind: &ir::RegionKind) -> Option<String> {
    match kind {
        ir::RegionKind::Box { lo, hi } => (0..lo.len())
            .find(|&i| lo[i] == hi[i])
            .map(|i| format!("its width on axis {} is 0 (lo = hi = {})", i + 1, lo[i])),
        ir::RegionKind::Ball { radius, .. } => (*radius == 0.0).then(|| "its radius is 0".into()),
        ir::RegionKind::Polytope { h, rhs } => (0..h.nrows()).find_map(|i| {
            let hi = h.row(i);
            let ni2 = hi.norm_squared();
            (i + 1..h.nrows()).find_map(|k| {
                let hk = h.row(k);
                let c = -hk.dot(&hi) / ni2;
                let opposite = ni2 > 0.0 && c > 0.0 && (hk + hi * c).norm() <= 1e-12 * hk.norm();
                (opposite && rhs[i] + rhs[k] / c == 0.0)
                    .then(|| format!("its facets {} and {} are opposite and touch", i + 1, k + 1))
            })
        }),
    }
}

fn region_kind(cx: &mut Ctx, shape: &Shape, relay_dim: Option<usize>) -> Option<ir::RegionKind> {
    let (kind, dim_span) = match shape {
        Shape::BoxCenter { center, size } => {
            let (c, s) = (cx.vector(center), cx.vector(size));
            let (c, s) = (c?, s?);
            if !same_len(
                cx,
                (&c, center.span),
                (&s, size.span),
                "`center` and `size`",
            ) {
                return None;
            }
            if let Some(i) = s.iter().position(|v| *v < 0.0) {
                cx.error(
                    Diagnostic::error(
                        codes::E0211_BAD_REGION,
                        format!("box size must be non-negative, found {}", s[i]),
                    )
                    .with_label(size.items[i].span, "negative size")
                    .with_help("`size` holds the edge lengths of the box"),
                );
                return None;
            }
            let lo = &c - &s / 2.0;
            let hi = &c + &s / 2.0;
            (ir::RegionKind::Box { lo, hi }, center.span)
        }
        Shape::BoxCorners { lo: l, hi: h } => {
            let (lo, hi) = (cx.vector(l), cx.vector(h));
            let (lo, hi) = (lo?, hi?);
            if !same_len(cx, (&lo, l.span), (&hi, h.span), "`lo` and `hi`") {
                return None;
            }
            if let Some(i) = (0..lo.len()).find(|&i| lo[i] > hi[i]) {
                cx.error(
                    Diagnostic::error(
                        codes::E0211_BAD_REGION,
                        format!("box corner `lo` exceeds `hi` on axis {}", i + 1),
                    )
                    .with_label(l.items[i].span, format!("{}", lo[i]))
                    .with_label(h.items[i].span, format!("{}", hi[i]))
                    .with_help("`lo` must be componentwise at most `hi`"),
                );
                return None;
            }
            (ir::RegionKind::Box { lo, hi }, l.span)
        }
        Shape::Ball { center, radius } => {
            let (c, r) = (cx.vector(center), cx.constant(radius));
            let (c, r) = (c?, r?);
            if r < 0.0 {
                cx.error(
                    Diagnostic::error(
                        codes::E0211_BAD_REGION,
                        format!("ball radius must be non-negative, found {r}"),
                    )
                    .with_label(radius.span, "negative radius")
                    .with_help("give a radius >= 0"),
                );
                return None;
            }
            (
                ir::RegionKind::Ball {
                    center: c,
                    radius: r,
                },
                center.span,
            )
        }
        Shape::Poly { h, rhs } => {
            let (hm, hv) = (cx.matrix(h), cx.vector(rhs));
            let (hm, hv) = (hm?, hv?);
            if hm.nrows() != hv.len() {
                cx.error(
                    Diagnostic::error(
                        codes::E0204_SHAPE,
                        format!(
                            "`H` has {} rows but `h` has {} entries",
                            hm.nrows(),
                            hv.len()
                        ),
                    )
                    .with_label(h.span, format!("{} rows", hm.nrows()))
                    .with_label(rhs.span, entries(hv.len()))
                    .with_help("the polytope is {y : Hy <= h}: one entry of `h` per row of `H`"),
                );
                return None;
            }
            (ir::RegionKind::Polytope { h: hm, rhs: hv }, h.span)
        }
    };
    let dim = match &kind {
        ir::RegionKind::Box { lo, .. } => lo.len(),
        ir::RegionKind::Ball { center, .. } => center.len(),
        ir::RegionKind::Polytope { h, .. } => h.ncols(),
    };
    if let Some(p) = relay_dim {
        if dim != p {
            cx.error(
                Diagnostic::error(
                    codes::E0212_DIMENSION,
                    format!("region has dimension {dim} but the relay has {p} outputs"),
                )
                .with_label(dim_span, format!("dimension {dim}"))
                .with_help("regions live in the relay's output space; give one entry per output"),
            );
            return None;
        }
    }
    Some(kind)
}

fn same_len(cx: &mut Ctx, a: (&DVector<f64>, Span), b: (&DVector<f64>, Span), what: &str) -> bool {
    if a.0.len() == b.0.len() {
        return true;
    }
    cx.error(
        Diagnostic::error(
            codes::E0204_SHAPE,
            format!(
                "{what} have different lengths ({} and {})",
                a.0.len(),
                b.0.len()
            ),
        )
        .with_label(a.1, entries(a.0.len()))
        .with_label(b.1, entries(b.0.len()))
        .with_help("give both vectors one entry per output"),
    );
    false
}

/// `service over [..];`: resolved against the relay's outputs.
fn service_axes(cx: &mut Ctx, ast: &ast::Mission) {
    let mut seen: Option<Span> = None;
    for d in &ast.decls {
        let Decl::ServiceAxes { axes, span } = d else {
            continue;
        };
        if let Some(prev) = seen {
            cx.error(
                Diagnostic::error(codes::E0217_DUPLICATE_ITEM, "`service over` is given twice")
                    .with_label(*span, "given again here")
                    .with_label(prev, "first given here")
                    .with_help("the service distance has one set of axes"),
            );
            continue;
        }
        seen = Some(*span);
        let Some(relay) = cx.mission.relay.clone() else {
            cx.error(
                Diagnostic::error(codes::E0221_NO_RELAY, "the mission declares no `relay`")
                    .with_label(*span, "names relay outputs")
                    .with_help(
                        "`service over [..]` chooses outputs of the relay; declare the relay first",
                    ),
            );
            continue;
        };
        if !names::distinct(cx, axes, "axis") {
            continue;
        }
        let mut out = Vec::new();
        for ax in axes {
            match relay.model.output_index(&ax.name) {
                Some(k) => out.push(k),
                None => cx.error(super::eval::unknown_component(ax, &relay.model, *span)),
            }
        }
        if out.len() == axes.len() {
            out.sort_unstable();
            cx.mission.service_axes = Some(Spanned::new(out, *span));
        }
    }
}
