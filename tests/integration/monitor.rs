//! `mtlc monitor` as a process: verdicts on standard output while the input is still open,
//! the offline verdicts at every index, and bad rows reported with their line.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use mtlc::semantics::{Evaluator, Trace};

fn monitor(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_mtlc"))
        .args(["--color", "never", "monitor"])
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn row(k: usize) -> String {
    let x = ((k * 7) % 11) as f64 - 3.0;
    let y = ((k * 5) % 7) as f64 - 2.0;
    format!("{:.1},{x},{y}\n", k as f64 * 0.1)
}

#[test]
fn verdicts_arrive_while_the_stream_is_open() {
    let mut child = monitor(&["specs/monitor.mtl", "--spec", "positive"]);
    let mut stdin = child.stdin.take().unwrap();
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            if tx.send(line.unwrap()).is_err() {
                break;
            }
        }
    });
    // `positive` = G[0, 10] (x > 0): index 0 is decided by sample 10 (satisfied), index 11
    // at sample 11 (x = -1 violates it).
    stdin.write_all(b"time,x,y\n").unwrap();
    for k in 0..11 {
        writeln!(stdin, "{:.1},1,0", k as f64 * 0.1).unwrap();
    }
    stdin.flush().unwrap();
    let wait = Duration::from_secs(30);
    assert_eq!(rx.recv_timeout(wait).unwrap(), "index,time,positive");
    assert_eq!(rx.recv_timeout(wait).unwrap(), "0,0.0,satisfied");
    writeln!(stdin, "1.1,-1,0").unwrap();
    stdin.flush().unwrap();
    for j in 1..=11 {
        let line = rx.recv_timeout(wait).unwrap();
        assert!(line.ends_with(",violated"), "index {j}: {line}");
        assert!(line.starts_with(&format!("{j},")), "index {j}: {line}");
    }
    drop(stdin);
    assert!(child.wait().unwrap().success());
    assert!(
        rx.recv_timeout(wait).is_err(),
        "nothing after the last index"
    );
}

#[test]
fn streamed_rows_are_the_offline_verdicts() {
    let mut csv = String::from("time,x,y\n");
    for k in 0..3000 {
        csv.push_str(&row(k));
    }
    let mut child = monitor(&["specs/monitor.mtl"]);
    let mut stdin = child.stdin.take().unwrap();
    let input = csv.clone();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let analysed = mtlc::compile(include_str!("../../specs/monitor.mtl")).unwrap();
    let m = &analysed.mission;
    let trace = Trace::parse(&csv).unwrap();
    let samples = trace.samples(m).unwrap();
    let ev = Evaluator::new(&m.formulas, &m.regions, &samples);
    let signals: Vec<_> = m
        .specs
        .iter()
        .map(|s| ev.verdicts(s.root).unwrap())
        .collect();
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("index,time,positive,until_y,response,bounded_sum")
    );
    let mut count = 0;
    for (j, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[0], j.to_string());
        assert_eq!(cells[1].parse::<f64>().unwrap(), trace.time()[j]);
        for (s, sig) in signals.iter().enumerate() {
            assert_eq!(cells[2 + s], sig.at(j).as_str(), "index {j} spec {s}");
        }
        count += 1;
    }
    assert_eq!(count, 3000);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("3000 samples"), "{err}");
}

#[test]
fn a_bad_row_stops_the_stream_with_its_line() {
    let mut child = monitor(&["specs/monitor.mtl", "--spec", "positive"]);
    let mut stdin = child.stdin.take().unwrap();
    stdin
        .write_all(b"time,x\n0,1\n0.1,1\n0.2,abc\n0.3,1\n")
        .unwrap();
    drop(stdin);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("E0504"), "{err}");
    assert!(err.contains("<stdin> line 4"), "{err}");
    assert!(err.contains("0.2,abc"), "the line is shown: {err}");
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text, "index,time,positive\n");
}
