//! What a newcomer meets (issue 13): one fixture per mistake in `tests/fixtures/newcomer/`. Its
//! first line `// mtlc ARGS` is the command (`FILE` stands for the fixture), its second
//! `// expect: exit N CODE.. !CODE..` the exit status and the codes that must (or, with `!`,
//! must not) be reported. Each fixture runs with human and with JSON diagnostics, and both
//! transcripts are one snapshot.

#[test]
fn fixtures() {
    insta::glob!("../fixtures/newcomer", "*.mtl", |path| {
        let src = std::fs::read_to_string(path).unwrap();
        let mut lines = src.trim_start_matches('\u{feff}').lines();
        let command = lines
            .next()
            .and_then(|l| l.strip_prefix("// mtlc "))
            .expect("first line `// mtlc ARGS`");
        let expect = lines
            .next()
            .and_then(|l| l.strip_prefix("// expect: exit "))
            .expect("second line `// expect: exit N CODES`");
        let file = format!("tests/fixtures/newcomer/{}", crate::file_name(path));
        let args: Vec<&str> = command
            .split_whitespace()
            .map(|a| if a == "FILE" { file.as_str() } else { a })
            .collect();
        let human = untimed(&crate::transcript(&args));
        let json_args: Vec<&str> = ["--error-format", "json"]
            .into_iter()
            .chain(args.iter().copied())
            .collect();
        let json = untimed(&crate::transcript(&json_args));
        let mut words = expect.split_whitespace();
        let exit = words.next().unwrap();
        for t in [&human, &json] {
            assert!(
                t.lines().nth(1) == Some(&format!("exit: {exit}")),
                "{file}: expected exit {exit}\n{t}"
            );
        }
        for code in words {
            match code.strip_prefix('!') {
                Some(absent) => {
                    assert!(
                        !human.contains(absent),
                        "{file}: {absent} reported\n{human}"
                    );
                }
                None => {
                    assert!(
                        human.contains(&format!("mtlc::{code}"))
                            || human.contains(&format!("warning[{code}]")),
                        "{file}: no {code}\n{human}"
                    );
                    assert!(
                        json.contains(&format!("\"mtlc::{code}\"")),
                        "{file}: no {code} in JSON\n{json}"
                    );
                }
            }
        }
        insta::assert_snapshot!(format!("{human}\n{json}"));
    });
}

/// `text` with the closed loop's progress lines (`solve at step 3 (..): status, 0.01 s; ..`) cut
/// after their status: solve times differ from run to run.
fn untimed(text: &str) -> String {
    text.lines()
        .map(|l| match l.split_once("): ") {
            Some((head, rest)) if l.starts_with("solve at step ") => {
                let status = rest.split(',').next().unwrap_or(rest);
                format!("{head}): {status}, (time elided)\n")
            }
            _ => format!("{l}\n"),
        })
        .collect()
}
