//! Expansion of the built-in `service` obligation φ_m and the off-by-one check of the windows.
//!
//! Consumes: an [`ir::Mission`] whose arena may hold [`FormulaKind::Service`] nodes, and the
//! dwell-time bounds nᵢ of [`super::dwell`]. Produces: the same mission with every service node
//! replaced in place by ⋀ᵢ G F[0, mᵢ] dist(relay, est(eᵢ)) ≤ η — mᵢ = nᵢ − 1 for `service`
//! ([`ServiceForm::Strict`]), mᵢ = nᵢ for `service_paper` ([`ServiceForm::Paper`]) — whose new
//! nodes are [`Origin::Indirect`] with the service node's span, and a [`ServiceTable`].
//!
//! The distance is taken over the output components on which the explorer's C has a non-zero
//! row (for the paper's ground explorers y = (x₁, x₂, 0): the planar components 0 and 1); the
//! relay must have those components.
//!
//! The window check: G F[0, m] p lets consecutive p-samples lie m + 1 samples apart, and
//! Theorem 4 needs consecutive services of explorer i at most nᵢ samples apart. A spec implies
//! that bound when one of its top-level conjuncts (through nested ∧) is
//! G[0,∞) F[0, m] dist(relay, est(eᵢ)) ≤ η' (either argument order, `<` or `<=`) with
//! m ≤ nᵢ − 1, η' ≤ η and axes including the service axes of eᵢ.

use super::dwell::DwellTable;
use super::linalg;
use crate::diag::{Diagnostic, Diagnostics, Span, codes};
use crate::ir::{
    self, AtomKind, Bound, Cmp, ExplorerId, FormulaId, FormulaKind, Interval, Origin, PosRef,
    ServiceForm,
};

/// How `service` expands for one explorer.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ServiceRow {
    /// The explorer.
    pub explorer: ExplorerId,
    /// Its declared name.
    pub name: String,
    /// Output components of the distance.
    pub axes: Vec<usize>,
    /// nᵢ.
    pub n: u32,
    /// Window upper end of `service`: nᵢ − 1.
    pub strict_window: u32,
    /// Window upper end of `service_paper`: nᵢ.
    pub paper_window: u32,
}

/// Whether one spec implies the dwell-time bound of one explorer.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct WindowCheck {
    /// Spec name.
    pub spec: String,
    /// The explorer.
    pub explorer: ExplorerId,
    /// The smallest window upper end m of a matching top-level G F[0, m] conjunct, if any.
    pub window: Option<u32>,
    /// Whether m ≤ nᵢ − 1.
    pub implied: bool,
}

/// The expansion of `service` and the window checks.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct ServiceTable {
    /// The service distance η, when given.
    pub eta: Option<f64>,
    /// Per explorer (empty when the mission has no explorers).
    pub rows: Vec<ServiceRow>,
    /// The service nodes that were expanded, in arena order.
    pub expanded: Vec<FormulaId>,
    /// One check per spec and explorer (empty without η or explorers).
    pub checks: Vec<WindowCheck>,
}

/// The service nodes of the arena, in arena order.
pub fn service_nodes(formulas: &ir::Formulas) -> Vec<(FormulaId, ServiceForm, Span)> {
    formulas
        .nodes()
        .iter()
        .enumerate()
        .filter_map(|(i, n)| match n.kind {
            FormulaKind::Service(form) => Some((FormulaId::from_index(i), form, n.span)),
            _ => None,
        })
        .collect()
}

/// Whether a `service` node is reachable from the root of some spec.
pub fn specs_use_service(mission: &ir::Mission) -> bool {
    let f = &mission.formulas;
    let mut seen = vec![false; f.nodes().len()];
    let mut stack: Vec<FormulaId> = mission.specs.iter().map(|s| s.root).collect();
    while let Some(id) = stack.pop() {
        if id.index() >= seen.len() || seen[id.index()] {
            continue;
        }
        seen[id.index()] = true;
        if matches!(f.kind(id), FormulaKind::Service(_)) {
            return true;
        }
        stack.extend(f.children(id));
    }
    false
}

/// The output components of explorer `e`'s distance to the relay: the axes of the mission's
/// `service over [..];` declaration when there is one, else the rows of the explorer's C that are
/// not identically zero.
pub fn service_axes(mission: &ir::Mission, e: ExplorerId) -> Vec<usize> {
    if let Some(axes) = &mission.service_axes {
        return axes.value.clone();
    }
    let Some(model) = mission
        .explorers
        .get(e.index())
        .and_then(|x| mission.models.get(x.model.index()))
    else {
        return Vec::new();
    };
    (0..model.c.nrows())
        .filter(|r| model.c.row(*r).iter().any(|v| *v != 0.0))
        .collect()
}

/// Expands every service node in place and checks every spec's windows (see the module docs).
/// Returns the table and the window warnings.
pub fn expand_service(
    mission: &mut ir::Mission,
    dwell: Option<&DwellTable>,
) -> Result<(ServiceTable, Diagnostics), Diagnostics> {
    let nodes = service_nodes(&mission.formulas);
    let eta = mission.params.eta.as_ref().map(|e| e.value);
    let rows = match dwell {
        Some(d) => service_rows(mission, d)?,
        None => Vec::new(),
    };
    if !nodes.is_empty() {
        let mut missing = check_requirements(mission);
        if missing.is_empty() && dwell.is_none() {
            missing.push(labelled(
                &nodes,
                Diagnostic::error(
                    codes::E0304_BAD_PARAM,
                    "`service` needs the dwell-time bounds, which are not available",
                )
                .with_help("set `Ts`, `VT`, the goal and every explorer's disturbance bound"),
            ));
        }
        if !missing.is_empty() {
            return Err(missing);
        }
        let eta = eta.unwrap_or(0.0);
        for (id, form, span) in &nodes {
            expand_one(mission, *id, *form, *span, &rows, eta);
        }
    }
    let (checks, warnings) = match (dwell, eta) {
        (Some(d), Some(eta)) if !mission.explorers.is_empty() => check_windows(mission, d, eta),
        _ => (Vec::new(), Diagnostics::new()),
    };
    let table = ServiceTable {
        eta,
        rows,
        expanded: nodes.iter().map(|(id, _, _)| *id).collect(),
        checks,
    };
    Ok((table, warnings))
}

/// `d` with one label on every use of `service`.
fn labelled(nodes: &[(FormulaId, ServiceForm, Span)], d: Diagnostic) -> Diagnostic {
    nodes.iter().fold(d, |d, (_, _, span)| {
        d.with_label(*span, "`service` used here")
    })
}

/// The errors of a mission that uses `service` without explorers, `eta` or a relay (empty when
/// it does not use `service`).
pub fn check_requirements(mission: &ir::Mission) -> Diagnostics {
    let nodes = service_nodes(&mission.formulas);
    let mut out = Diagnostics::new();
    if nodes.is_empty() {
        return out;
    }
    if mission.explorers.is_empty() {
        out.push(labelled(
            &nodes,
            Diagnostic::error(
                codes::E0306_SERVICE_NO_EXPLORERS,
                "`service` is used but the mission declares no explorers",
            )
            .with_help("`service` stands for one dwell-time obligation per explorer: declare the explorers or remove `service`"),
        ));
    }
    if mission.params.eta.is_none() {
        out.push(labelled(
            &nodes,
            Diagnostic::error(
                codes::E0307_SERVICE_NO_ETA,
                "`service` is used but the service distance `eta` is not set",
            )
            .with_help("set the mission parameter `eta` (0 <= eta < R)"),
        ));
    }
    if mission.relay.is_none() {
        out.push(labelled(
            &nodes,
            Diagnostic::error(
                codes::E0308_SERVICE_NO_RELAY,
                "`service` is used but the mission declares no relay",
            )
            .with_help(
                "`service` constrains the relay's distance to each explorer: declare the relay",
            ),
        ));
    }
    out
}

/// The per-explorer expansion data, checking the axes against the relay's outputs.
fn service_rows(mission: &ir::Mission, dwell: &DwellTable) -> Result<Vec<ServiceRow>, Diagnostics> {
    let relay_outputs = mission.relay.as_ref().map(|r| r.model.n_outputs());
    let mut errors = Diagnostics::new();
    let mut rows = Vec::new();
    for d in &dwell.rows {
        let axes = service_axes(mission, d.explorer);
        let span = mission
            .explorers
            .get(d.explorer.index())
            .map(|e| e.span)
            .unwrap_or_default();
        let fits = relay_outputs.is_none_or(|n| axes.iter().all(|a| *a < n));
        if axes.is_empty() || !fits {
            let why = if axes.is_empty() {
                "its output matrix `C` is zero".to_string()
            } else {
                format!(
                    "it has outputs {axes:?} but the relay only {}",
                    relay_outputs.unwrap_or(0)
                )
            };
            errors.push(
                Diagnostic::error(
                    codes::E0309_SERVICE_AXES,
                    format!("the service distance to explorer `{}` cannot be formed", d.name),
                )
                .with_label(span, why)
                .with_help("the relay's outputs must include every non-zero output row of the explorer's `C`"),
            );
            continue;
        }
        rows.push(ServiceRow {
            explorer: d.explorer,
            name: d.name.clone(),
            axes,
            n: d.n,
            strict_window: d.n.saturating_sub(1),
            paper_window: d.n,
        });
    }
    if errors.is_empty() {
        Ok(rows)
    } else {
        Err(errors)
    }
}

/// Replaces service node `id` by ⋀ᵢ G F[0, mᵢ] dist(relay, est(eᵢ)) ≤ η.
fn expand_one(
    mission: &mut ir::Mission,
    id: FormulaId,
    form: ServiceForm,
    span: Span,
    rows: &[ServiceRow],
    eta: f64,
) {
    let f = &mut mission.formulas;
    let mut conjuncts = Vec::new();
    for row in rows {
        let m = match form {
            ServiceForm::Strict => row.strict_window,
            ServiceForm::Paper => row.paper_window,
        };
        let atom = f.add_atom(
            AtomKind::Dist {
                a: PosRef::Relay,
                b: PosRef::Est(row.explorer),
                axes: row.axes.clone(),
                cmp: Cmp::Le,
                bound: eta,
            },
            span,
        );
        let a = f.add(FormulaKind::Atom(atom), span, Origin::Indirect);
        let ev = f.add(
            FormulaKind::Eventually {
                interval: Interval::bounded(0, m),
                body: a,
            },
            span,
            Origin::Indirect,
        );
        conjuncts.push(FormulaKind::Always {
            interval: Interval::unbounded(0),
            body: ev,
        });
    }
    let kind = if conjuncts.len() == 1 {
        conjuncts.pop().unwrap_or(FormulaKind::True)
    } else {
        let ids = conjuncts
            .into_iter()
            .map(|k| f.add(k, span, Origin::Indirect))
            .collect();
        FormulaKind::And(ids)
    };
    f.replace(id, kind);
}

/// The top-level conjuncts of `root` (nested ∧ flattened), in order.
fn conjuncts(formulas: &ir::Formulas, root: FormulaId) -> Vec<FormulaId> {
    let mut out = Vec::new();
    let mut stack = vec![root];
    let mut seen = vec![false; formulas.nodes().len()];
    while let Some(id) = stack.pop() {
        if id.index() >= seen.len() || seen[id.index()] {
            continue;
        }
        seen[id.index()] = true;
        match formulas.kind(id) {
            FormulaKind::And(cs) => stack.extend(cs.iter().rev()),
            _ => out.push(id),
        }
    }
    out
}

/// m if `id` is G[0,∞) F[0, m] dist(relay, est(e)) ≤ η' with η' ≤ η over axes ⊇ `axes`.
fn service_window(
    formulas: &ir::Formulas,
    id: FormulaId,
    e: ExplorerId,
    eta: f64,
    axes: &[usize],
) -> Option<u32> {
    let FormulaKind::Always { interval, body } = formulas.kind(id) else {
        return None;
    };
    if interval.lo != 0 || interval.hi != Bound::Unbounded {
        return None;
    }
    let FormulaKind::Eventually { interval, body } = formulas.kind(*body) else {
        return None;
    };
    let (0, Bound::Finite(m)) = (interval.lo, interval.hi) else {
        return None;
    };
    let FormulaKind::Atom(atom) = formulas.kind(*body) else {
        return None;
    };
    let AtomKind::Dist {
        a,
        b,
        axes: atom_axes,
        cmp,
        bound,
    } = &formulas.atom(*atom).kind
    else {
        return None;
    };
    let pair = matches!((a, b), (PosRef::Relay, PosRef::Est(x)) | (PosRef::Est(x), PosRef::Relay) if *x == e);
    let close = matches!(cmp, Cmp::Le | Cmp::Lt) && *bound <= eta;
    let covers = axes.iter().all(|k| atom_axes.contains(k));
    (pair && close && covers).then_some(m)
}

/// One check per spec and explorer, and one warning per spec that misses some explorer.
fn check_windows(
    mission: &ir::Mission,
    dwell: &DwellTable,
    eta: f64,
) -> (Vec<WindowCheck>, Diagnostics) {
    let mut checks = Vec::new();
    let mut warnings = Diagnostics::new();
    for spec in &mission.specs {
        let cs = conjuncts(&mission.formulas, spec.root);
        let mut missed = Vec::new();
        for d in &dwell.rows {
            let axes = service_axes(mission, d.explorer);
            let window = cs
                .iter()
                .filter_map(|c| service_window(&mission.formulas, *c, d.explorer, eta, &axes))
                .min();
            let implied = window.is_some_and(|m| m < d.n);
            if !implied {
                missed.push((d, window));
            }
            checks.push(WindowCheck {
                spec: spec.name.value.clone(),
                explorer: d.explorer,
                window,
                implied,
            });
        }
        if missed.is_empty() {
            continue;
        }
        let names: Vec<String> = missed
            .iter()
            .map(|(d, _)| format!("`{}`", d.name))
            .collect();
        let details: Vec<String> = missed
            .iter()
            .map(|(d, w)| match w {
                Some(m) => format!(
                    "`{}`: G F[0,{m}] allows services {} samples apart, n = {} (τ = {} s)",
                    d.name,
                    u64::from(*m) + 1,
                    d.n,
                    linalg::fmt_num(d.tau)
                ),
                None => format!("`{}`: no G F[0,m] service conjunct, n = {}", d.name, d.n),
            })
            .collect();
        let plural = if missed.len() == 1 { "" } else { "s" };
        warnings.push(
            Diagnostic::warning(
                codes::W0313_WINDOW_TOO_LONG,
                format!(
                    "spec `{}` does not imply the dwell-time bound of explorer{plural} {}",
                    spec.name.value,
                    names.join(", ")
                ),
            )
            .with_label(spec.span, "this spec")
            .with_help(format!(
                "G F[0,m] allows consecutive services m+1 samples apart and Theorem 4 needs at \
                 most nᵢ, so m must be at most nᵢ - 1 ({}); use `service`",
                details.join("; ")
            )),
        );
    }
    (checks, warnings)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::dwell::dwell;
    use crate::analysis::testing::{gf_service, paper_mission};

    fn expanded() -> (ir::Mission, ServiceTable, Diagnostics) {
        let mut m = paper_mission();
        let d = dwell(&m).unwrap();
        let (t, w) = expand_service(&mut m, Some(&d)).unwrap();
        (m, t, w)
    }

    #[test]
    fn paper_axes_are_planar() {
        let m = paper_mission();
        assert_eq!(service_axes(&m, ExplorerId(0)), vec![0, 1]);
    }

    #[test]
    fn strict_service_expands_to_one_conjunct_per_explorer_with_n_minus_one() {
        let (m, t, _) = expanded();
        assert!(service_nodes(&m.formulas).is_empty());
        let root = m.spec("main").unwrap().root;
        let cs = conjuncts(&m.formulas, root);
        // three service conjuncts and G (relay in D)
        assert_eq!(cs.len(), 4);
        let windows: Vec<Option<u32>> = (0..3)
            .map(|e| {
                cs.iter()
                    .find_map(|c| service_window(&m.formulas, *c, ExplorerId(e), 4.0, &[0, 1]))
            })
            .collect();
        assert_eq!(windows, vec![Some(5), Some(6), Some(6)]);
        assert_eq!(t.expanded.len(), 2);
        for c in &cs[..3] {
            let node = m.formulas.node(*c);
            assert_eq!(node.origin, Origin::Indirect);
            assert_eq!(node.span, Span::new(600, 607));
        }
    }

    #[test]
    fn service_paper_warns_and_service_does_not() {
        let (_, t, w) = expanded();
        assert_eq!(w.len(), 1);
        let d = w.iter().next().unwrap();
        assert_eq!(d.code, codes::W0313_WINDOW_TOO_LONG);
        assert!(d.message.contains("`paper`"), "{}", d.message);
        assert!(d.message.contains("`e1`, `e2`, `e3`"), "{}", d.message);
        assert!(
            d.help
                .as_deref()
                .unwrap_or("")
                .contains("G F[0,6] allows services 7 samples apart")
        );
        let main_ok = t
            .checks
            .iter()
            .filter(|c| c.spec == "main")
            .all(|c| c.implied);
        assert!(main_ok);
        let paper_windows: Vec<Option<u32>> = t
            .checks
            .iter()
            .filter(|c| c.spec == "paper")
            .map(|c| c.window)
            .collect();
        assert_eq!(paper_windows, vec![Some(6), Some(7), Some(7)]);
    }

    #[test]
    fn a_hand_written_window_counts_only_when_short_enough() {
        let mut m = paper_mission();
        let ok = gf_service(&mut m, 0, 5, 3.0, vec![0, 1, 2]);
        let too_long = gf_service(&mut m, 1, 7, 4.0, vec![0, 1]);
        let too_far = gf_service(&mut m, 2, 2, 4.5, vec![0, 1]);
        let root = m.formulas.add(
            FormulaKind::And(vec![ok, too_long, too_far]),
            Span::new(700, 720),
            Origin::Direct,
        );
        m.specs.push(ir::Spec {
            name: ir::Spanned::new("hand".to_string(), Span::new(690, 694)),
            root,
            span: Span::new(690, 720),
        });
        let d = dwell(&m).unwrap();
        let (t, w) = expand_service(&mut m, Some(&d)).unwrap();
        let hand: Vec<(Option<u32>, bool)> = t
            .checks
            .iter()
            .filter(|c| c.spec == "hand")
            .map(|c| (c.window, c.implied))
            .collect();
        assert_eq!(hand, vec![(Some(5), true), (Some(7), false), (None, false)]);
        let msg = &w
            .iter()
            .find(|d| d.message.contains("`hand`"))
            .unwrap()
            .message;
        assert!(msg.contains("`e2`, `e3`") && !msg.contains("`e1`"), "{msg}");
    }

    #[test]
    fn single_explorer_service_becomes_the_always_node_itself() {
        let mut m = paper_mission();
        m.explorers.truncate(1);
        let d = dwell(&m).unwrap();
        expand_service(&mut m, Some(&d)).unwrap();
        let FormulaKind::And(cs) = m.formulas.kind(m.spec("main").unwrap().root).clone() else {
            panic!("main is a conjunction");
        };
        let svc = cs[0];
        assert_eq!(
            service_window(&m.formulas, svc, ExplorerId(0), 4.0, &[0, 1]),
            Some(5)
        );
        assert_eq!(m.formulas.node(svc).origin, Origin::Direct);
        let paper = m.spec("paper").unwrap().root;
        assert_eq!(
            service_window(&m.formulas, paper, ExplorerId(0), 4.0, &[0, 1]),
            Some(6)
        );
    }

    #[test]
    fn service_without_explorers_eta_or_relay_is_an_error() {
        let mut m = paper_mission();
        m.explorers.clear();
        m.params.eta = None;
        m.relay = None;
        let err = expand_service(&mut m, None).unwrap_err();
        let got: Vec<_> = err.iter().map(|d| d.code).collect();
        assert_eq!(
            got,
            vec![
                codes::E0306_SERVICE_NO_EXPLORERS,
                codes::E0307_SERVICE_NO_ETA,
                codes::E0308_SERVICE_NO_RELAY
            ]
        );
        // labelled at both uses of `service`
        assert!(
            err.iter()
                .all(|d| d.labels.len() == 2 && d.labels[0].span == Span::new(600, 607))
        );
    }

    #[test]
    fn explorer_outputs_outside_the_relay_are_an_error() {
        let mut m = paper_mission();
        if let Some(r) = m.relay.as_mut() {
            r.model.c = nalgebra::DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]);
            r.model.outputs.truncate(1);
        }
        let d = dwell(&m).unwrap();
        let err = expand_service(&mut m, Some(&d)).unwrap_err();
        assert!(err.iter().all(|d| d.code == codes::E0309_SERVICE_AXES));
        assert_eq!(err.len(), 3);
    }
}
