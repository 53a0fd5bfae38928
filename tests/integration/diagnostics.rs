//! Bad inputs: one snapshot of the rendered diagnostics per `tests/fixtures/err/*.mtl`, whose
//! header comment `// expect: CODE` names the code of the first error; plus single cases through
//! [`expect_err`].

use mtlc::diag::Diagnostics;

/// The errors of the front end, or else those of the theory passes (e.g. an unstabilisable
/// explorer model).
fn diagnose(src: &str) -> Diagnostics {
    match mtlc::cli::front(src) {
        Ok(l) => match mtlc::analysis::analyse(l.mission) {
            Ok(a) => panic!(
                "expected an error, got a mission with {} specs",
                a.mission.specs.len()
            ),
            Err(d) => d,
        },
        Err(d) => d,
    }
}

#[test]
fn fixtures() {
    insta::glob!("../fixtures/err", "*.mtl", |path| {
        let src = std::fs::read_to_string(path).unwrap();
        let expected = src
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("// expect: "))
            .and_then(|l| l.split_whitespace().next())
            .expect("header comment `// expect: CODE`");
        let diags = diagnose(&src);
        let first = diags.iter().find(|d| d.is_error()).unwrap();
        assert_eq!(first.code.as_str(), expected, "{}", path.display());
        for d in &diags {
            assert!(d.help.is_some(), "{} has no help", d.code);
            assert!(!d.labels.is_empty(), "{} has no label", d.code);
            assert!(!d.message.ends_with('.'), "{}", d.message);
        }
        insta::assert_snapshot!(crate::render(&diags, &crate::file_name(path), &src));
    });
}

/// Asserts that `src` fails with `code` as its first error and that the primary label
/// underlines exactly `underlined`.
fn expect_err(src: &str, code: &str, underlined: &str) {
    let diags = diagnose(src);
    let d = diags.iter().find(|d| d.is_error()).unwrap();
    assert_eq!(d.code.as_str(), code, "{}", d.message);
    let label = d.labels.first().expect("a label");
    assert_eq!(
        &src[label.span.start..label.span.end],
        underlined,
        "{}",
        d.message
    );
    assert!(d.help.is_some());
}

const RELAY: &str = "relay { states p, v; inputs u; outputs p; A = [0, 1; 0, 0]; B = [0; 1]; C = [1, 0]; x0 = [0, 0]; }\n";

#[test]
fn unknown_names_are_underlined() {
    expect_err(
        &format!("{RELAY}spec s = F (relay in Goal);"),
        "E0201",
        "Goal",
    );
    expect_err("signal x;\nspec s = G (x > 0) & later;", "E0201", "later");
    expect_err(
        "signal x;\nlet a = b;\nlet b = x > 0;\nspec s = a;",
        "E0201",
        "b",
    );
}

#[test]
fn wrong_kinds_say_what_was_found() {
    let src = format!("{RELAY}signal x;\nregion Home = box(lo [0], hi [1]);\nspec s = Home;");
    let d = diagnose(&src);
    let first = d.iter().next().unwrap();
    assert_eq!(first.message, "expected a formula, found region `Home`");
    expect_err(
        &format!("{RELAY}signal x;\nspec s = F (relay in x);"),
        "E0203",
        "x",
    );
}

#[test]
fn shapes_and_values() {
    expect_err(
        &RELAY.replace("C = [1, 0]", "C = [1, 0, 0]"),
        "E0204",
        "[1, 0, 0]",
    );
    expect_err(
        &format!("{RELAY}region Home = ball(center [0], radius -2);"),
        "E0211",
        "-2",
    );
    expect_err(
        &format!("{RELAY}region Home = box(lo [0, 0], hi [1, 1]);"),
        "E0212",
        "[0, 0]",
    );
    expect_err("param N = 2.5;", "E0209", "2.5");
    expect_err("param eta = -1;", "E0209", "-1");
    expect_err("param N = 20;\nparam N = 10;", "E0217", "N");
}

#[test]
fn intervals() {
    expect_err(
        "param Ts = 0.5;\nsignal x;\nspec s = F[4, 1] (x > 0);",
        "E0206",
        "[4, 1]",
    );
    expect_err("signal x;\nspec s = F[0, 1s] (x > 0);", "E0207", "1s");
    expect_err("signal x;\nspec s = F[-1, 1] (x > 0);", "E0208", "-1");
}

#[test]
fn seconds_convert_with_documented_rounding() {
    let src = "param Ts = 0.4;\nsignal x;\nspec s = F[0.5s, 1.3s] (x > 0);";
    let lowered = mtlc::cli::front(src).unwrap();
    assert_eq!(lowered.warnings.len(), 1);
    assert_eq!(
        lowered.warnings.iter().next().unwrap().code.as_str(),
        "W0224"
    );
    let m = &lowered.mission;
    let root = m.specs[0].root;
    match m.formulas.kind(root) {
        mtlc::ir::FormulaKind::Eventually { interval, .. } => {
            assert_eq!(*interval, mtlc::ir::Interval::bounded(2, 3));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn errors_accumulate() {
    let src = format!(
        "{RELAY}spec s1 = F (relay in Nowhere);\nregion B = ball(center [0], radius -1);\nspec s2 = G (relay.q >= 1);"
    );
    let codes: Vec<&str> = diagnose(&src).iter().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, ["E0201", "E0211", "E0213"]);
}

#[test]
fn syntax_errors_have_specific_codes() {
    expect_err("param Ts = 0.5\nparam N = 1;", "E0103", "");
    expect_err("signal x;\nspec s = G (x > 0;", "E0104", "(");
    expect_err("signal x;\nspec s = G (x > 0) @;", "E0107", "@");
    expect_err("signal x;\nspec s = G (x > 0) & ~(x > 1);", "E0110", "~");
    expect_err("signal G;", "E0106", "G");
    expect_err("param Ts 0.5;", "E0101", "0");
    let d = diagnose("param Ts 0.5;");
    assert_eq!(
        d.iter().next().unwrap().help.as_deref(),
        Some("expected `=`")
    );
    expect_err("signal x;\nspec s = F[0, 3 (x > 0);", "E0104", "[");
    expect_err("signal x;\nspec s = G (x > 0));", "E0104", ")");
}

#[test]
fn codes_are_unique_and_registered() {
    let all = mtlc::diag::codes::all();
    let mut ids: Vec<&str> = all.iter().map(|c| c.as_str()).collect();
    ids.sort_unstable();
    let n = ids.len();
    ids.dedup();
    assert_eq!(ids.len(), n);
    let docs =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/errors.md")).unwrap();
    for c in mtlc::diag::codes::SYNTAX
        .iter()
        .chain(mtlc::diag::codes::NAMES)
    {
        assert!(
            docs.contains(c.as_str()),
            "{} is not documented in docs/errors.md",
            c.as_str()
        );
    }
}

#[test]
fn uses_of_failed_declarations_are_not_reported_again() {
    let bad_relay = RELAY.replace("C = [1, 0]", "C = [1]");
    let src = format!("{bad_relay}spec s = G (relay.p >= 0);");
    let codes: Vec<&str> = diagnose(&src).iter().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, ["E0204"]);
    let src = "signal x;\nlet a = G (x > y);\nspec s = a & F (x > 1);";
    let codes: Vec<&str> = diagnose(src).iter().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, ["E0201"]);
}

#[test]
fn explorer_points_and_distances() {
    let model =
        "model m { states p, v; inputs u; outputs p; A = [0, 1; 0, 0]; B = [0; 1]; C = [1, 0]; }\n";
    let ex = "explorer e { model = m; x0 = [1, 0]; dbar = 0.1; }\n";
    let base = format!("{RELAY}{model}{ex}");
    expect_err(&format!("{base}spec s = G (est(f).p > 0);"), "E0201", "f");
    expect_err(&format!("{base}spec s = G (est(m).p > 0);"), "E0203", "m");
    expect_err(
        &format!("{base}spec s = G (dist[q](relay, pos(e)) <= 1);"),
        "E0213",
        "q",
    );
    expect_err(
        &format!("{base}spec s = G (dist(relay, pos(e)) <= -1);"),
        "E0219",
        "-1",
    );
    expect_err(
        &format!("{base}spec s = G (dist[p, p](relay, pos(e)) <= 1);"),
        "E0202",
        "p",
    );
    let ok = mtlc::cli::front(&format!(
        "{base}spec s = G (est(e).p - 2 * pos(e).p + relay.p * 3 > 1);"
    ))
    .unwrap();
    let m = ok.mission;
    let atom = &m.formulas.atoms()[0].kind;
    assert_eq!(
        mtlc::ir::print::atom(&m, atom),
        "3*relay.p + est(e).p - 2*pos(e).p > 1"
    );
}

#[test]
fn every_code_is_documented() {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/errors.md")).unwrap();
    for code in mtlc::diag::codes::all() {
        assert!(
            doc.contains(&format!("| {} |", code.as_str())),
            "{} ({}) is missing from docs/errors.md",
            code.as_str(),
            code.summary()
        );
    }
}
