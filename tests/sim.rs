//! Closed-loop simulator tests: determinism, service, Theorem 1's bound, the unicycle plant,
//! and the exact sample map against a fine RK4 integration.

use mtlc::ir::{Plant, Range};
use mtlc::sim::{
    ExplorerSetup, FailurePolicy, FnPlanner, LinearStep, Plan, PlanFailure, PlanRequest,
    PlotRegion, PlotShape, RelaySetup, SimSetup, SolveLimits, SolveStats, SolveStatus, StopReason,
    StoppedBy, Termination, ZeroPlanner, run,
};
use nalgebra::{DMatrix, DVector};

const TS: f64 = 0.5;

fn double_integrator() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let mut a = DMatrix::zeros(4, 4);
    a[(0, 2)] = 1.0;
    a[(1, 3)] = 1.0;
    let mut b = DMatrix::zeros(4, 2);
    b[(2, 0)] = 1.0;
    b[(3, 1)] = 1.0;
    let mut c = DMatrix::zeros(2, 4);
    c[(0, 0)] = 1.0;
    c[(1, 1)] = 1.0;
    (a, b, c)
}

/// Solves A'X + XA = −Q by the Kronecker form.
fn lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let i = DMatrix::<f64>::identity(n, n);
    let big = i.kronecker(&a.transpose()) + a.transpose().kronecker(&i);
    let rhs = DVector::from_iterator(n * n, q.iter().map(|v| -v));
    let x = big.lu().solve(&rhs).expect("lyapunov system is regular");
    DMatrix::from_vec(n, n, x.as_slice().to_vec())
}

/// P of A'P + PA − 2PBB'P + kI = 0 by Newton–Kleinman from a stabilising gain.
fn riccati(a: &DMatrix<f64>, b: &DMatrix<f64>, k: f64, k0: DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut gain = k0;
    let mut p = DMatrix::zeros(n, n);
    for _ in 0..50 {
        let acl = a - b * &gain;
        let q = DMatrix::<f64>::identity(n, n) * k + gain.transpose() * &gain * 0.5;
        p = lyapunov(&acl, &q);
        gain = b.transpose() * &p * 2.0;
    }
    p
}

fn paper_p() -> DMatrix<f64> {
    let (a, b, _) = double_integrator();
    let mut k0 = DMatrix::zeros(2, 4);
    for i in 0..2 {
        k0[(i, i)] = 1.0;
        k0[(i, i + 2)] = 1.0;
    }
    riccati(&a, &b, 0.1, k0)
}

fn explorer(name: &str, x0: [f64; 2], dbar: f64, plant: Plant) -> ExplorerSetup {
    let (a, b, c) = double_integrator();
    ExplorerSetup {
        name: name.to_owned(),
        a,
        b,
        c,
        p: paper_p(),
        x0: DVector::from_vec(vec![x0[0], x0[1], 0.0, 0.0]),
        dbar,
        plant,
        output_names: vec!["x".into(), "y".into()],
    }
}

fn setup(relay_x0: [f64; 2], explorers: Vec<ExplorerSetup>) -> SimSetup {
    SimSetup {
        ts: TS,
        horizon: 5,
        relay: RelaySetup {
            a: DMatrix::identity(2, 2),
            b: DMatrix::identity(2, 2) * TS,
            c: DMatrix::identity(2, 2),
            x0: DVector::from_vec(relay_x0.to_vec()),
            input_bounds: vec![Range::FREE; 2],
            output_names: vec!["x".into(), "y".into()],
            input_names: vec!["vx".into(), "vy".into()],
        },
        explorers,
        goal: DVector::zeros(4),
        eta: 1.0,
        service_axes: vec![0, 1],
        service_tol: 0.0,
        plane_axes: [0, 1],
        comm_radius: 5.0,
        goal_radius: 1.0,
        v_t: Some(1.0),
        seed: 2024,
        max_steps: 60,
        termination: Termination::Paper,
        on_failure: FailurePolicy::Stop,
        rk4_substeps: mtlc::sim::DEFAULT_RK4_SUBSTEPS,
        unicycle_v_min: mtlc::sim::DEFAULT_V_MIN,
        resolve_every: None,
        stop_when_decided: false,
        solve_limits: SolveLimits::default(),
    }
}

/// A single-integrator relay planner that sits on explorer `target`'s predicted estimate.
fn tracker(target: usize) -> impl FnMut(&PlanRequest<'_>) -> Result<Plan, PlanFailure> {
    move |req| {
        let pred = &req.predicted[target];
        let mut pos = req.relay_state.clone();
        let mut inputs = Vec::with_capacity(req.horizon);
        for q in 0..req.horizon {
            let u = (&pred[q + 1] - &pos) / req.ts;
            pos = &pred[q + 1] * 1.0;
            inputs.push(u);
        }
        Ok(Plan {
            inputs,
            stats: SolveStats {
                status: SolveStatus::Optimal,
                stopped_by: StoppedBy::Proven,
                objective: Some(0.0),
                nodes: 1,
                seconds: 0.0,
                presolve_retried: false,
            },
        })
    }
}

fn column(res: &mtlc::sim::SimResult, name: &str) -> Vec<f64> {
    res.trace.column(name).expect("column exists")
}

#[test]
fn same_seed_gives_byte_identical_outputs() {
    let make = |seed| {
        let mut s = setup(
            [50.0, 50.0],
            vec![
                explorer("e1", [-30.0, 20.0], 0.04, Plant::Linear),
                explorer("e2", [25.0, -35.0], 0.03, Plant::Unicycle),
            ],
        );
        s.seed = seed;
        run(&s, &mut FnPlanner(tracker(1))).expect("valid setup")
    };
    let (a, b, c) = (make(7), make(7), make(8));
    assert_eq!(a.trace.to_csv(), b.trace.to_csv());
    assert_eq!(a.summary_json(), b.summary_json());
    assert_eq!(a.summary_text(), b.summary_text());
    assert_eq!(a.svg_plan(&[]), b.svg_plan(&[]));
    assert_ne!(a.trace.to_csv(), c.trace.to_csv());
}

#[test]
fn tracked_explorer_is_serviced_every_step_and_e1_stays_small() {
    let mut s = setup(
        [-30.0, 20.0],
        vec![
            explorer("near", [-30.0, 20.0], 0.04, Plant::Linear),
            explorer("far", [40.0, 40.0], 0.04, Plant::Linear),
        ],
    );
    // Explorers starting at rest cross the goal together; run to the step limit instead.
    s.termination = Termination::Settled { k: 1000 };
    let res = run(&s, &mut FnPlanner(tracker(0))).expect("valid setup");
    assert_eq!(res.stop, StopReason::StepLimit { step: 60 });
    let last = res.stop.step();
    let near = res.explorer("near").expect("stats");
    assert_eq!(near.service_instants, (0..=last).collect::<Vec<_>>());
    assert_eq!(near.largest_gap, 1);
    // One sample of held disturbance moves e₁ by at most about ‖d‖ T_s (+ T_s²/2 ‖d‖).
    assert!(near.max_e1 < 0.04 * (TS + TS * TS / 2.0), "{}", near.max_e1);
    let far = res.explorer("far").expect("stats");
    assert!(far.max_e1 > near.max_e1);
    let serviced = column(&res, "near.serviced");
    assert!(serviced.iter().all(|&v| v == 1.0));
}

#[test]
fn unserviced_e1_stays_below_theorem_1_bound() {
    let dbar = 0.5;
    let mut s = setup(
        [1000.0, 1000.0],
        vec![explorer("lone", [80.0, -60.0], dbar, Plant::Linear)],
    );
    s.goal_radius = 0.5;
    let res = run(&s, &mut ZeroPlanner).expect("valid setup");
    assert_eq!(res.stop, StopReason::StepLimit { step: 60 });
    let lone = res.explorer("lone").expect("stats");
    assert!(lone.service_instants.is_empty());
    let (a, _, _) = double_integrator();
    let smax = a.singular_values().max();
    // κ = S_max(A) x̄_g + d̄ with x_g = 0.
    let xg_bar = 0.0;
    let kappa = smax * xg_bar + dbar;
    let t = column(&res, "time");
    let e1 = column(&res, "lone.e1");
    let x = column(&res, "lone.x");
    let y = column(&res, "lone.y");
    let mut checked = 0;
    for j in 0..t.len() {
        if x[j].hypot(y[j]) <= s.goal_radius {
            break;
        }
        let phi = kappa / smax * ((smax * t[j]).exp() - 1.0);
        assert!(e1[j] <= phi + 1e-12, "step {j}: {} > {phi}", e1[j]);
        checked += 1;
    }
    assert!(checked > 20);
    assert!(e1[checked - 1] > 10.0 * e1[1], "e1 does not grow: {e1:?}");
}

#[test]
fn unicycle_converges_under_frequent_service() {
    let mut s = setup(
        [20.0, 10.0],
        vec![explorer("uni", [20.0, 10.0], 0.02, Plant::Unicycle)],
    );
    s.max_steps = 400;
    s.termination = Termination::Settled { k: 20 };
    let res = run(&s, &mut FnPlanner(tracker(0))).expect("valid setup");
    assert!(
        matches!(res.stop, StopReason::Settled { k: 20, .. }),
        "{:?}",
        res.stop
    );
    let uni = res.explorer("uni").expect("stats");
    assert!(uni.final_error < 0.5, "final ‖e‖ = {}", uni.final_error);
    assert!(uni.service_instants.len() > res.stop.step() / 2);
}

fn rk4_augmented(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
    x: &DVector<f64>,
    e2: &DVector<f64>,
    d: &DVector<f64>,
    n: usize,
) -> (DVector<f64>, DVector<f64>) {
    let acl = a - b * k;
    let f = |x: &DVector<f64>, e: &DVector<f64>| (a * x + b * k * e + d, &acl * e);
    let h = TS / n as f64;
    let (mut x, mut e) = (x.clone(), e2.clone());
    for _ in 0..n {
        let (k1x, k1e) = f(&x, &e);
        let (k2x, k2e) = f(&(&x + &k1x * (h / 2.0)), &(&e + &k1e * (h / 2.0)));
        let (k3x, k3e) = f(&(&x + &k2x * (h / 2.0)), &(&e + &k2e * (h / 2.0)));
        let (k4x, k4e) = f(&(&x + &k3x * h), &(&e + &k3e * h));
        x += (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * (h / 6.0);
        e += (k1e + k2e * 2.0 + k3e * 2.0 + k4e) * (h / 6.0);
    }
    (x, e)
}

#[test]
fn exact_linear_step_matches_fine_rk4() {
    let (a, b, _) = double_integrator();
    let k = b.transpose() * paper_p();
    let step = LinearStep::new(&a, &b, &k, TS);
    let x = DVector::from_vec(vec![3.0, -2.0, 0.5, 1.5]);
    let e2 = DVector::from_vec(vec![-7.0, 4.0, -0.2, 0.9]);
    let d = DVector::from_vec(vec![0.01, -0.02, 0.015, 0.005]);
    let (xe, ee) = step.apply(&x, &e2, &d);
    let (xr, er) = rk4_augmented(&a, &b, &k, &x, &e2, &d, 2000);
    assert!((&xe - &xr).amax() < 1e-8, "{}", (&xe - &xr).amax());
    assert!((&ee - &er).amax() < 1e-8);
    assert!((&xe - &x).amax() > 0.1);
}

#[test]
fn riccati_helper_is_close_to_the_papers_p() {
    let p = paper_p();
    let paper = DMatrix::from_row_slice(
        4,
        4,
        &[
            0.23, 0.0, 0.22, 0.0, 0.0, 0.23, 0.0, 0.22, 0.22, 0.0, 0.52, 0.0, 0.0, 0.22, 0.0, 0.52,
        ],
    );
    assert!((&p - &paper).amax() < 0.01, "{p}");
}

#[test]
fn planner_failure_is_reported_and_handled_by_policy() {
    let failing = |_: &PlanRequest<'_>| -> Result<Plan, PlanFailure> {
        Err(PlanFailure {
            message: "no feasible plan".into(),
            status: SolveStatus::Infeasible,
            stopped_by: StoppedBy::Proven,
        })
    };
    let mut s = setup(
        [50.0, 50.0],
        vec![explorer("e", [-30.0, 20.0], 0.04, Plant::Linear)],
    );
    let res = run(&s, &mut FnPlanner(failing)).expect("valid setup");
    assert_eq!(res.stop, StopReason::PlannerFailure { step: 0 });
    let diags = res.diagnostics();
    assert_eq!(diags.len(), 1);
    assert_eq!(diags[0].code.as_str(), "E0653");
    assert!(diags[0].message.contains("`infeasible`"));
    s.on_failure = FailurePolicy::KeepPreviousPlan;
    s.max_steps = 10;
    let res = run(&s, &mut FnPlanner(failing)).expect("valid setup");
    assert_eq!(res.stop, StopReason::StepLimit { step: 10 });
    assert_eq!(res.solves.len(), 10);
    assert!(column(&res, "relay.u.vx").iter().all(|&u| u == 0.0));
}

#[test]
fn malformed_plan_and_invalid_setup_are_errors_not_panics() {
    let short = |req: &PlanRequest<'_>| -> Result<Plan, PlanFailure> {
        Ok(Plan {
            inputs: vec![DVector::zeros(req.n_inputs); req.horizon - 1],
            stats: SolveStats::default(),
        })
    };
    let mut s = setup(
        [50.0, 50.0],
        vec![explorer("e", [-30.0, 20.0], 0.04, Plant::Linear)],
    );
    let res = run(&s, &mut FnPlanner(short)).expect("valid setup");
    assert_eq!(res.diagnostics()[0].code.as_str(), "E0654");
    s.ts = 0.0;
    s.explorers[0].x0 = DVector::zeros(3);
    s.relay.input_bounds[1] = Range { lo: 1.0, hi: -1.0 };
    let errs = run(&s, &mut ZeroPlanner).expect_err("invalid setup");
    let codes: Vec<&str> = errs.iter().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, vec!["E0650", "E0650", "E0651"]);
    assert!(errs[1].message.contains("`vy`"));
    assert!(errs.iter().all(|d| d.help.is_some()));
}

#[test]
fn effort_and_files_are_written() {
    let s = setup(
        [10.0, 0.0],
        vec![explorer("e", [12.0, 0.0], 0.02, Plant::Linear)],
    );
    let res = run(&s, &mut FnPlanner(tracker(0))).expect("valid setup");
    let u: Vec<(f64, f64)> = column(&res, "relay.u.vx")
        .into_iter()
        .zip(column(&res, "relay.u.vy"))
        .collect();
    let last = res.n_bar.map_or(u.len(), |n| n + 1);
    let l2: f64 = u[..last].iter().map(|(a, b)| a.hypot(*b)).sum();
    assert!((res.effort_l2 - l2).abs() < 1e-9);
    assert!(res.effort_l1 >= res.effort_l2);
    let dir = std::env::temp_dir().join(format!("mtlc-sim-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let regions = [
        PlotRegion {
            name: "G1".into(),
            shape: PlotShape::Rect {
                lo: [-5.0, -5.0],
                hi: [0.0, 0.0],
            },
        },
        PlotRegion {
            name: "E".into(),
            shape: PlotShape::Circle {
                center: [5.0, 5.0],
                radius: 2.0,
            },
        },
    ];
    let files = res.write_all(&dir, &regions).expect("writable");
    assert_eq!(files.len(), 8);
    let plan = std::fs::read_to_string(dir.join("fig_plan.svg")).expect("written");
    assert!(plan.starts_with("<svg") && plan.contains(">G1<") && plan.contains("<circle"));
    let e1 = std::fs::read_to_string(dir.join("fig_e1.svg")).expect("written");
    assert!(e1.contains(">V_T<") && e1.contains("<polyline"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("written"))
            .expect("valid json");
    assert_eq!(json["termination"]["rule"], "goal_reached");
    std::fs::remove_dir_all(&dir).expect("cleanup");
}
#[test]
fn unicycle_flat_state_follows_the_linear_model_while_moving() {
    let run_plant = |plant| {
        let mut e = explorer("e", [20.0, 10.0], 0.04, plant);
        e.x0[2] = 0.5;
        e.x0[3] = 3.0;
        let mut s = setup([1000.0, 1000.0], vec![e]);
        s.max_steps = 20;
        run(&s, &mut ZeroPlanner).expect("valid setup")
    };
    let (lin, uni) = (run_plant(Plant::Linear), run_plant(Plant::Unicycle));
    assert_eq!(lin.trace.len(), uni.trace.len());
    let mut moved = 0.0f64;
    for col in ["e.x", "e.y", "e.est.x", "e.e1"] {
        let (a, b) = (column(&lin, col), column(&uni, col));
        for (j, (x, y)) in a.iter().zip(&b).enumerate() {
            assert!((x - y).abs() < 1e-6, "{col} step {j}: {x} vs {y}");
        }
        moved = moved.max((a[0] - a[a.len() - 1]).abs());
    }
    assert!(moved > 5.0);
}

fn spanned<T>(v: T) -> mtlc::ir::Spanned<T> {
    mtlc::ir::Spanned::new(v, mtlc::diag::Span::new(0, 0))
}

fn model(name: &str, states: &[&str], inputs: &[&str], outputs: &[&str]) -> mtlc::ir::LinearModel {
    let (a, b, c) = double_integrator();
    let list = |v: &[&str]| v.iter().map(|s| spanned((*s).to_owned())).collect();
    mtlc::ir::LinearModel {
        name: spanned(name.to_owned()),
        states: list(states),
        inputs: list(inputs),
        outputs: list(outputs),
        a,
        b,
        d: DMatrix::zeros(outputs.len(), inputs.len()),
        c,
        time: mtlc::ir::Time::Continuous,
        span: mtlc::diag::Span::new(0, 0),
    }
}

#[test]
fn setup_from_a_lowered_mission_runs() {
    use mtlc::ir::{Explorer, Mission, ModelId, Params, Region, RegionKind, Relay};
    let mut relay_model = model("quad", &["x", "y", "vx", "vy"], &["ax", "ay"], &["x", "y"]);
    relay_model.c = DMatrix::from_row_slice(2, 4, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    let mut mission = Mission {
        params: Params {
            ts: Some(spanned(TS)),
            horizon: Some(spanned(5)),
            comm_radius: Some(spanned(5.0)),
            goal_radius: Some(spanned(1.0)),
            eta: Some(spanned(1.0)),
            max_steps: Some(spanned(8)),
            ..Params::default()
        },
        relay: Some(Relay {
            model: relay_model,
            x0: DVector::from_vec(vec![0.0, 0.0, 0.0, 0.0]),
            input_bounds: vec![Range { lo: -1.0, hi: 1.0 }; 2],
            state_bounds: vec![Range::FREE; 4],
        }),
        models: vec![model(
            "ground",
            &["x", "y", "vx", "vy"],
            &["ux", "uy"],
            &["x", "y"],
        )],
        goal: Some(spanned(DVector::zeros(4))),
        explorers: vec![Explorer {
            name: spanned("rover".to_owned()),
            model: ModelId(0),
            x0: DVector::from_vec(vec![30.0, -20.0, 0.0, 0.0]),
            dbar: spanned(0.02),
            plant: Plant::Linear,
            span: mtlc::diag::Span::new(0, 0),
        }],
        regions: vec![Region {
            name: spanned("G1".to_owned()),
            kind: RegionKind::Ball {
                center: DVector::from_vec(vec![3.0, 4.0]),
                radius: 2.0,
            },
            span: mtlc::diag::Span::new(0, 0),
        }],
        ..Mission::default()
    };
    let (a_bar, b_bar) = {
        let step = LinearStep::new(
            &mission.relay.as_ref().expect("relay").model.a,
            &DMatrix::zeros(4, 2),
            &DMatrix::zeros(2, 4),
            TS,
        );
        let mut b = DMatrix::zeros(4, 2);
        b[(0, 0)] = TS * TS / 2.0;
        b[(1, 1)] = TS * TS / 2.0;
        b[(2, 0)] = TS;
        b[(3, 1)] = TS;
        (step.xx, b)
    };
    let s = mtlc::sim::setup_from_mission(&mission, &a_bar, &b_bar, &[paper_p()])
        .expect("complete mission");
    assert_eq!(s.service_axes, vec![0, 1]);
    let big = |_: &PlanRequest<'_>| -> Result<Plan, PlanFailure> {
        Ok(Plan {
            inputs: vec![DVector::from_vec(vec![5.0, -5.0]); 5],
            stats: SolveStats::default(),
        })
    };
    let res = run(&s, &mut FnPlanner(big)).expect("valid setup");
    assert_eq!(res.stop, StopReason::StepLimit { step: 8 });
    assert!(column(&res, "relay.u.ax").iter().all(|&u| u == 1.0));
    assert!(res.solves.iter().all(|r| r.clamped == 10));
    let regions = mtlc::sim::plot_regions(&mission, s.plane_axes);
    assert_eq!(regions.len(), 1);
    mission.params.ts = None;
    mission.params.eta = None;
    let errs = mtlc::sim::setup_from_mission(&mission, &a_bar, &b_bar, &[paper_p()])
        .expect_err("incomplete mission");
    let msgs: Vec<&str> = errs.iter().map(|d| d.message.as_str()).collect();
    assert_eq!(
        msgs,
        vec![
            "the simulation needs the parameter `Ts`",
            "the simulation needs the parameter `eta`"
        ]
    );
}

#[test]
fn predicted_estimates_match_the_observer_between_resets() {
    for plant in [Plant::Linear, Plant::Unicycle] {
        let mut e = explorer("e", [12.0, -7.0], 0.05, plant);
        e.x0[2] = 1.0;
        let goal = DVector::zeros(4);
        let mut sim = mtlc::sim::Explorer::new(&e, &goal, TS, 50, 1e-2, 3, 0).expect("model");
        let predicted = sim.predict_outputs(6);
        assert_eq!(predicted.len(), 7);
        for (q, yhat) in predicted.iter().enumerate() {
            assert!(
                (&sim.estimated_output() - yhat).amax() < 1e-9,
                "{plant:?} q={q}"
            );
            sim.step();
        }
        assert!(sim.e1().norm() > 0.0);
        sim.reset_estimate();
        assert_eq!(sim.e1().norm(), 0.0);
    }
}
