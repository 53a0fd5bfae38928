//! `report.html`: one self-contained page of a closed-loop run.
//!
//! Consumes: a [`SimResult`], its [`SimulationReport`], the run's SVG figures and the command
//! line that produced it. Produces: an HTML document with the figures inline, the verdict
//! table, the theory numbers the verdicts are compared with, the run's parameters and the
//! command; no script, no style sheet or font from elsewhere, so it opens without a network.
//! Deterministic (no solve times).

use std::fmt::Write as _;

use super::fmt_num;
use super::report::SimulationReport;
use crate::sim::SimResult;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn ok(b: Option<bool>) -> &'static str {
    match b {
        Some(true) => "ok",
        Some(false) => "<b>exceeded</b>",
        None => "–",
    }
}

/// The page; `figures` are (file name, SVG text) pairs, drawn in order.
pub fn report_html(
    result: &SimResult,
    v: &SimulationReport,
    figures: &[(&str, String)],
    command: &str,
) -> String {
    let m = &result.meta;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>mtlc closed loop: {}</title>",
        escape(&v.spec)
    );
    s.push_str(
        "<style>body{font-family:sans-serif;max-width:1320px;margin:1em auto;padding:0 1em}\
         table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:2px 8px;text-align:right}\
         th{background:#eee}td:first-child,th:first-child{text-align:left}\
         code{background:#f4f4f4;padding:2px 4px}.figs{display:flex;flex-wrap:wrap;gap:8px}</style>\n</head>\n<body>\n",
    );
    let _ = writeln!(
        s,
        "<h1>Closed loop of <code>{}</code></h1>",
        escape(&v.spec)
    );
    let _ = writeln!(s, "<p>Command: <code>{}</code></p>", escape(command));
    let _ = writeln!(
        s,
        "<p>Stopped: <b>{}</b> at step {} ({} samples). φ on the realised trace: <b>{}</b> \
         (weakly satisfied within 1e-6 relative: {}; strongly: {}), robustness [{}, {}].</p>",
        escape(&v.termination),
        v.last_step,
        v.samples,
        v.verdict.as_str(),
        if v.weakly_satisfied {
            "yes"
        } else {
            "<b>no</b>"
        },
        if v.strongly_satisfied { "yes" } else { "no" },
        fmt_num(v.robustness.strong),
        fmt_num(v.robustness.weak)
    );
    let _ = writeln!(
        s,
        "<p>N̄ (first step with every explorer within R<sub>f</sub>): {}. Effort Σ<sub>j≤N̄</sub>‖u₀ʲ‖₂ = {:.2} \
         (1-norm {:.2}). Solves: {} ({} failed).</p>",
        v.n_bar
            .map_or_else(|| "not reached".to_owned(), |n| n.to_string()),
        v.effort_l2,
        v.effort_l1,
        v.solves,
        v.failed_solves
    );
    for f in result.solves.iter().filter_map(|r| {
        r.failure
            .as_ref()
            .map(|msg| format!("step {} ({}): {msg}", r.step, r.status))
    }) {
        let _ = writeln!(s, "<p>Failed solve at {}</p>", escape(&f));
    }
    s.push_str("<h2>Verdicts against the theory</h2>\n<table>\n<tr><th>explorer</th><th>services</th><th>largest gap</th><th>n<sub>i</sub></th><th></th><th>max ‖e₁‖</th><th>V<sub>T</sub></th><th></th><th>final ‖e‖</th><th>Λ(ρ*)</th><th></th></tr>\n");
    for e in &v.explorers {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.4}</td><td>{}</td><td>{}</td><td>{:.4}</td><td>{}</td><td>{}</td></tr>",
            escape(&e.name),
            e.services,
            e.largest_gap.max(e.open_gap),
            e.dwell_bound
                .map_or_else(|| "–".to_owned(), |n| n.to_string()),
            ok(e.gap_ok),
            e.max_e1,
            v.v_t.map_or_else(|| "–".to_owned(), fmt_num),
            ok(e.e1_ok),
            e.final_error,
            e.lambda_rho_star.map_or_else(|| "–".to_owned(), fmt_num),
            ok(e.final_ok)
        );
    }
    s.push_str("</table>\n<h2>Parameters</h2>\n<table>\n");
    let params = [
        ("sampling period T<sub>s</sub> (s)", fmt_num(m.ts)),
        ("horizon N", m.horizon.to_string()),
        ("service distance η", fmt_num(m.eta)),
        ("communication radius R", fmt_num(m.comm_radius)),
        ("goal radius R<sub>f</sub>", fmt_num(m.goal_radius)),
        ("disturbance seed", m.seed.to_string()),
    ];
    for (k, val) in params {
        let _ = writeln!(s, "<tr><td>{k}</td><td>{val}</td></tr>");
    }
    s.push_str("</table>\n<h2>Figures</h2>\n<div class=\"figs\">\n");
    for (name, svg) in figures {
        let _ = writeln!(
            s,
            "<figure>{svg}<figcaption>{}</figcaption></figure>",
            escape(name)
        );
    }
    s.push_str("</div>\n</body>\n</html>\n");
    s
}
