//! The language features a user coming from stlpy, RTAMT or Breach expects (issue 14):
//! discrete-time models and output feedthrough, end to end through `mtlc emit` and `mtlc synth`.

use mtlc::cli::{self, Exit};

/// Runs `mtlc` in-process on a mission written to a temporary file, with plain diagnostics.
fn mtlc_on(name: &str, mission: &str, args: &[&str]) -> (Exit, String, String) {
    let dir = std::env::temp_dir().join(format!("mtlc-language-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let path = dir.join(format!("{name}.mtl"));
    std::fs::write(&path, mission).expect("the mission is written");
    let path = path.to_str().expect("a UTF-8 path").to_owned();
    let mut full = vec![
        "mtlc",
        "--color",
        "never",
        "--error-format",
        "plain",
        args[0],
        &path,
    ];
    full.extend_from_slice(&args[1..]);
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let exit = cli::run(full, &mut out, &mut err);
    (
        exit,
        String::from_utf8_lossy(&out).into_owned(),
        String::from_utf8_lossy(&err).into_owned(),
    )
}

/// stlpy's planar double integrator p⁺ = p + v, v⁺ = v + u, in the given time domain.
fn double_integrator(time: &str, a: &str, b: &str, extra: &str) -> String {
    format!(
        "param Ts = 1;
relay {{
    states px, py, vx, vy;
    inputs ux, uy;
    outputs px, py;
    {time}
    A = [{a}];
    B = [{b}];
    C = [1, 0, 0, 0; 0, 1, 0, 0];
    {extra}
    x0 = [1, 2, 0, 0];
    bounds inputs in [-0.5, 0.5];
    bounds vx, vy in [-1, 1];
}}
region goal = box(lo [7, 8], hi [8, 9]);
region obstacle = box(lo [3, 4], hi [5, 6]);
spec reach = F[0, 4] (relay in goal) & G !(relay in obstacle);
"
    )
}

const A_CONT: &str = "0, 0, 1, 0; 0, 0, 0, 1; 0, 0, 0, 0; 0, 0, 0, 0";
const B_CONT: &str = "0, 0; 0, 0; 1, 0; 0, 1";
const A_DISC: &str = "1, 0, 1, 0; 0, 1, 0, 1; 0, 0, 1, 0; 0, 0, 0, 1";
const B_DISC: &str = "0.5, 0; 0, 0.5; 1, 0; 0, 1";

#[test]
fn discrete_and_continuous_declarations_give_the_same_model() {
    // ẋ = [0 I; 0 0]x + [0; I]u held over Ts = 1 is p⁺ = p + v + u/2, v⁺ = v + u exactly.
    let cont = double_integrator("", A_CONT, B_CONT, "");
    let disc = double_integrator("time = discrete;", A_DISC, B_DISC, "");
    let (e1, m1, err1) = mtlc_on("di_cont", &cont, &["emit", "-N", "3", "--format", "lp"]);
    let (e2, m2, err2) = mtlc_on("di_disc", &disc, &["emit", "-N", "3", "--format", "lp"]);
    assert_eq!((e1, e2), (Exit::Valid, Exit::Valid), "{err1}\n{err2}");
    assert_eq!(m1, m2, "the two declarations give different models");
    insta::assert_snapshot!(m2);
}

#[test]
fn a_discrete_relay_needs_no_sampling_period_and_may_be_singular() {
    // A pure delay x⁺ = [0 1; 0 0]x + [0; 1]u has no matrix logarithm: it cannot be written in
    // continuous time at all.
    let mission = "relay {
    states d1, d2;
    inputs u;
    outputs y;
    time = discrete;
    A = [0, 1; 0, 0];
    B = [0; 1];
    C = [1, 0];
    x0 = [0, 0];
    bounds inputs in [-1, 1];
}
spec late = F[0, 2] (relay.y >= 0.5);
spec early = F[0, 1] (relay.y >= 0.5);
";
    let (exit, out, err) = mtlc_on("delay", mission, &["check"]);
    assert_eq!(exit, Exit::Valid, "{err}");
    assert!(out.contains("discrete time, as declared"), "{out}");
    // The input reaches the output two steps later, so y ≥ 0.5 first holds at index 2.
    let (exit, out, err) = mtlc_on("delay", mission, &["synth", "-N", "3", "--spec", "late"]);
    assert_eq!(exit, Exit::Valid, "{err}");
    assert!(out.contains("plan check: satisfied"), "{out}");
    let (exit, _, err) = mtlc_on("delay", mission, &["synth", "-N", "3", "--spec", "early"]);
    assert_eq!(exit, Exit::Infeasible, "the delay is two steps: {err}");
}

#[test]
fn feedthrough_lets_predicates_read_the_inputs() {
    // y = (px, py, ux, uy): stlpy's output with D; the spec bounds the input itself.
    let mission = double_integrator(
        "time = discrete;",
        A_DISC,
        B_DISC,
        "",
    )
    .replace("outputs px, py;", "outputs px, py, ux, uy;")
    .replace(
        "C = [1, 0, 0, 0; 0, 1, 0, 0];",
        "C = [1, 0, 0, 0; 0, 1, 0, 0; 0, 0, 0, 0; 0, 0, 0, 0];\n    D = [0, 0; 0, 0; 1, 0; 0, 1];",
    )
    .replace("lo [7, 8], hi [8, 9]", "lo [7, 8, -1, -1], hi [8, 9, 1, 1]")
    .replace("lo [3, 4], hi [5, 6]", "lo [3, 4, -1, -1], hi [5, 6, 1, 1]")
    .replace(
        "spec reach = F[0, 4] (relay in goal) & G !(relay in obstacle);",
        "spec gentle = F[0, 3] (relay.px >= 1.5) & G (relay.ux <= 0.3);",
    );
    let (exit, model, err) = mtlc_on("feed", &mission, &["emit", "-N", "3", "--format", "lp"]);
    assert_eq!(exit, Exit::Valid, "{err}");
    // y^0 = C x^0 + D u^0 is planned, and there are N + 1 inputs.
    assert!(
        model.contains("out_y0(2): -1 u0(0) + 1 y0(2) = 0"),
        "{model}"
    );
    assert!(model.contains("u3(0)"), "{model}");
    let (exit, out, err) = mtlc_on("feed", &mission, &["synth", "-N", "3"]);
    assert_eq!(exit, Exit::Valid, "{err}");
    assert!(out.contains("weakly satisfied within"), "{out}");
    let inputs: Vec<f64> = out
        .lines()
        .skip_while(|l| !l.starts_with("inputs ["))
        .skip(1)
        .filter_map(|l| l.split('[').nth(1))
        .filter_map(|l| l.split(',').next())
        .filter_map(|v| v.trim().parse().ok())
        .collect();
    assert_eq!(inputs.len(), 4, "{out}");
    assert!(inputs.iter().all(|u| *u <= 0.3 + 1e-6), "{inputs:?}");
    // px^3 = 1 + (3u0 + 2u1 + u2)/2 + ... reaching 1.5 needs input, all at most 0.3.
    assert!(inputs.iter().any(|u| *u > 0.0), "{inputs:?}");
    let (exit, _, err) = mtlc_on("feed", &mission, &["synth", "-N", "3", "--simulate"]);
    assert_eq!(exit, Exit::Invalid, "{err}");
    assert!(err.contains("E0677"), "{err}");
}

#[test]
fn explorer_models_stay_continuous() {
    let mission = "param Ts = 1;
model m { states a; inputs u; outputs y; time = discrete; A = [1]; B = [1]; C = [1]; }
";
    let (exit, _, err) = mtlc_on("model_time", mission, &["check"]);
    assert_eq!(exit, Exit::Invalid);
    assert!(err.contains("E0218") && err.contains("relay only"), "{err}");
}

#[test]
fn outside_is_the_closed_complement_and_not_the_open_one() {
    let mission = double_integrator("time = discrete;", A_DISC, B_DISC, "").replace(
        "spec reach = F[0, 4] (relay in goal) & G !(relay in obstacle);",
        "spec closed = G (relay outside obstacle);\nspec open = G !(relay in obstacle);",
    );
    let dir = std::env::temp_dir().join(format!("mtlc-language-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let trace = dir.join("boundary.csv");
    // (3, 5) lies on the obstacle's left face.
    std::fs::write(&trace, "time,relay.px,relay.py\n0,1,2\n1,3,5\n2,2,5\n")
        .expect("the trace is written");
    let trace = trace.to_str().expect("a UTF-8 path");
    let (exit, out, err) = mtlc_on("boundary", &mission, &["check", "--trace", trace]);
    assert_eq!(exit, Exit::Valid, "{err}");
    assert!(
        out.contains("spec `closed`: undetermined (weakly satisfied only), robustness strong -inf weak 0, fixed at index 0"),
        "{out}"
    );
    assert!(
        out.contains(
            "spec `open`: strongly violated, robustness strong -inf weak 0, fixed at index 1"
        ),
        "{out}"
    );
    // Encoded closed: a plan may touch the face, and `outside` emits the same rows as `!in`.
    let (e1, closed, _) = mtlc_on(
        "boundary",
        &mission,
        &["emit", "-N", "3", "--spec", "closed", "--format", "lp"],
    );
    let (e2, open, _) = mtlc_on(
        "boundary",
        &mission,
        &["emit", "-N", "3", "--spec", "open", "--format", "lp"],
    );
    assert_eq!((e1, e2), (Exit::Valid, Exit::Valid));
    assert_eq!(
        closed,
        open.replace("a1n_", "a0_"),
        "only the atom's name differs"
    );
}
