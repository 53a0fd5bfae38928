//! Hand-built missions for the unit tests of the passes (the parser is not used here).

use nalgebra::{DMatrix, DVector};

use crate::diag::Span;
use crate::ir::{
    AtomKind, Explorer, FormulaId, FormulaKind, Interval, LinearModel, Mission, ModelId, Origin,
    Params, Plant, PosRef, Range, Region, RegionKind, Relay, ServiceForm, Spanned, Spec,
};

fn sp<T>(v: T, start: usize) -> Spanned<T> {
    Spanned::new(v, Span::new(start, start + 1))
}

fn names(prefix: &str, n: usize, start: usize) -> Vec<Spanned<String>> {
    (0..n)
        .map(|i| sp(format!("{prefix}{i}"), start + i))
        .collect()
}

/// The paper's explorer model: planar double integrator, y = (x₁, x₂, 0).
pub(crate) fn explorer_model() -> LinearModel {
    let a = DMatrix::from_row_slice(
        4,
        4,
        &[
            0.0, 0.0, 1.0, 0.0, //
            0.0, 0.0, 0.0, 1.0, //
            0.0, 0.0, 0.0, 0.0, //
            0.0, 0.0, 0.0, 0.0,
        ],
    );
    let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
    let c = DMatrix::from_row_slice(
        3,
        4,
        &[
            1.0, 0.0, 0.0, 0.0, //
            0.0, 1.0, 0.0, 0.0, //
            0.0, 0.0, 0.0, 0.0,
        ],
    );
    LinearModel {
        name: sp("ground".to_string(), 100),
        states: names("s", 4, 110),
        inputs: names("u", 2, 120),
        outputs: names("y", 3, 130),
        a,
        b,
        d: DMatrix::zeros(3, 2),
        c,
        time: crate::ir::Time::Continuous,
        span: Span::new(100, 199),
    }
}

/// A 3-D single-integrator relay (the paper's quadrotor model is not given numerically).
pub(crate) fn relay() -> Relay {
    let model = LinearModel {
        name: sp("quad".to_string(), 200),
        states: names("p", 3, 210),
        inputs: names("v", 3, 220),
        outputs: names("y", 3, 230),
        a: DMatrix::zeros(3, 3),
        b: DMatrix::identity(3, 3),
        c: DMatrix::identity(3, 3),
        d: DMatrix::zeros(3, 3),
        time: crate::ir::Time::Continuous,
        span: Span::new(200, 299),
    };
    Relay {
        model,
        x0: DVector::from_row_slice(&[-25.0, -150.0, 5.0]),
        input_bounds: vec![
            Range {
                lo: -10.0,
                hi: 10.0
            };
            3
        ],
        state_bounds: vec![Range::FREE; 3],
    }
}

/// Adds `G F[0, m] dist(relay, est(e)) <= eta` over `axes` to the arena.
pub(crate) fn gf_service(
    m: &mut Mission,
    e: usize,
    hi: u32,
    eta: f64,
    axes: Vec<usize>,
) -> FormulaId {
    let f = &mut m.formulas;
    let atom = f.add_atom(
        AtomKind::Dist {
            a: PosRef::Relay,
            b: PosRef::Est(crate::ir::ExplorerId::from_index(e)),
            axes,
            cmp: crate::ir::Cmp::Le,
            bound: eta,
        },
        Span::new(500, 510),
    );
    let a = f.add(FormulaKind::Atom(atom), Span::new(500, 510), Origin::Direct);
    let fe = f.add(
        FormulaKind::Eventually {
            interval: Interval::bounded(0, hi),
            body: a,
        },
        Span::new(495, 510),
        Origin::Direct,
    );
    f.add(
        FormulaKind::Always {
            interval: Interval::unbounded(0),
            body: fe,
        },
        Span::new(490, 510),
        Origin::Direct,
    )
}

/// The paper's Scenario I mission: three explorers, R = R_f = 5, V_T = 1, η = 4, T_s = 0.5,
/// N = 20, k = 0.1, specs `main = service & G (relay in D)` and `paper = service_paper`.
pub(crate) fn paper_mission() -> Mission {
    let params = Params {
        ts: Some(sp(0.5, 1)),
        horizon: Some(sp(20, 2)),
        k: Some(sp(0.1, 3)),
        comm_radius: Some(sp(5.0, 4)),
        goal_radius: Some(sp(5.0, 5)),
        v_t: Some(sp(1.0, 6)),
        eta: Some(sp(4.0, 7)),
        seed: None,
        max_steps: None,
    };
    let explorers = [
        ("e1", 0.04, [-100.0, -100.0]),
        ("e2", 0.03, [100.0, 150.0]),
        ("e3", 0.02, [150.0, -150.0]),
    ]
    .iter()
    .enumerate()
    .map(|(i, (name, dbar, p))| Explorer {
        name: sp(name.to_string(), 300 + 10 * i),
        model: ModelId(0),
        x0: DVector::from_row_slice(&[p[0], p[1], 0.0, 0.0]),
        dbar: sp(*dbar, 305 + 10 * i),
        plant: Plant::Linear,
        span: Span::new(300 + 10 * i, 309 + 10 * i),
    })
    .collect();
    let mut m = Mission {
        params,
        relay: Some(relay()),
        models: vec![explorer_model()],
        goal: Some(sp(DVector::zeros(4), 8)),
        explorers,
        regions: vec![Region {
            name: sp("D".to_string(), 400),
            kind: RegionKind::Box {
                lo: DVector::from_row_slice(&[-150.0, -150.0, 4.0]),
                hi: DVector::from_row_slice(&[150.0, 150.0, 10.0]),
            },
            span: Span::new(400, 420),
        }],
        ..Mission::default()
    };
    let f = &mut m.formulas;
    let svc = f.add(
        FormulaKind::Service(ServiceForm::Strict),
        Span::new(600, 607),
        Origin::Direct,
    );
    let in_d = f.add_atom(
        AtomKind::InRegion {
            pos: PosRef::Relay,
            region: crate::ir::RegionId(0),
        },
        Span::new(611, 622),
    );
    let in_d = f.add(FormulaKind::Atom(in_d), Span::new(611, 622), Origin::Direct);
    let g_d = f.add(
        FormulaKind::Always {
            interval: Interval::unbounded(0),
            body: in_d,
        },
        Span::new(609, 622),
        Origin::Direct,
    );
    let main = f.add(
        FormulaKind::And(vec![svc, g_d]),
        Span::new(600, 622),
        Origin::Direct,
    );
    let paper = f.add(
        FormulaKind::Service(ServiceForm::Paper),
        Span::new(640, 653),
        Origin::Direct,
    );
    m.specs = vec![
        Spec {
            name: sp("main".to_string(), 590),
            root: main,
            span: Span::new(585, 622),
        },
        Spec {
            name: sp("paper".to_string(), 630),
            root: paper,
            span: Span::new(625, 653),
        },
    ];
    m
}

/// A monitoring-only mission: one plain signal and `F[0,3] (x <= 1)`.
pub(crate) fn monitoring_mission() -> Mission {
    let mut m = Mission {
        signals: vec![crate::ir::Signal {
            name: sp("x".to_string(), 10),
        }],
        ..Mission::default()
    };
    let f = &mut m.formulas;
    let atom = f.add_atom(
        AtomKind::Linear {
            terms: vec![(crate::ir::SignalRef::Plain(crate::ir::SignalId(0)), 1.0)],
            cmp: crate::ir::Cmp::Le,
            rhs: 1.0,
        },
        Span::new(20, 26),
    );
    let a = f.add(FormulaKind::Atom(atom), Span::new(20, 26), Origin::Direct);
    let root = f.add(
        FormulaKind::Eventually {
            interval: Interval::bounded(0, 3),
            body: a,
        },
        Span::new(14, 27),
        Origin::Direct,
    );
    m.specs = vec![Spec {
        name: sp("low".to_string(), 5),
        root,
        span: Span::new(0, 27),
    }];
    m
}
