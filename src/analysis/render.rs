//! The text form of the [`Report`]: one section per table, numbers at 4 decimals, matrices
//! row by row.

use std::fmt::Write as _;

use super::Report;
use super::horizon::Horizon;
use super::linalg::{fmt_complex, fmt_matrix, fmt_num};

const INDENT: &str = "      ";

/// Renders every table of the report that was computed, then the notes.
pub(crate) fn render(r: &Report) -> String {
    let mut out = String::new();
    horizons(&mut out, r);
    riccati(&mut out, r);
    discretization(&mut out, r);
    dwell(&mut out, r);
    theorem(&mut out, r);
    service(&mut out, r);
    if !r.notes.is_empty() {
        out.push_str("notes\n");
        for n in &r.notes {
            let _ = writeln!(out, "  - {n}");
        }
    }
    out
}

fn horizons(out: &mut String, r: &Report) {
    out.push_str("necessary length L(phi)\n");
    if r.horizons.rows.is_empty() {
        out.push_str("  (no specs)\n");
    }
    for row in &r.horizons.rows {
        let steps = match row.steps {
            Horizon::Finite(n) => format!("{n} steps"),
            Horizon::Unbounded => "unbounded".to_string(),
        };
        let secs = row
            .seconds
            .map(|s| format!(" ({} s)", fmt_num(s)))
            .unwrap_or_default();
        let _ = writeln!(out, "  spec `{}`: {steps}{secs}", row.spec);
    }
}

fn riccati(out: &mut String, r: &Report) {
    let Some(t) = &r.riccati else { return };
    let _ = writeln!(
        out,
        "\nriccati  A'P + PA - 2PBB'P + kI = 0  (k = {})",
        fmt_num(t.k)
    );
    for row in &t.rows {
        let s = &row.solution;
        let eig: Vec<String> = s.p_eigenvalues.iter().map(|v| fmt_num(*v)).collect();
        let cl: Vec<String> = s
            .closed_loop_eigenvalues
            .iter()
            .map(|c| fmt_complex(*c))
            .collect();
        let _ = writeln!(out, "  model `{}`", row.name);
        let _ = writeln!(out, "    P =");
        out.push_str(&fmt_matrix(&s.p, INDENT));
        let _ = writeln!(
            out,
            "    residual ||A'P + PA - 2PBB'P + kI||_F = {:.3e}",
            s.residual
        );
        let _ = writeln!(
            out,
            "    eigenvalues of P: {} (positive definite)",
            eig.join(", ")
        );
        let _ = writeln!(out, "    K = B'P =");
        out.push_str(&fmt_matrix(&s.gain, INDENT));
        let _ = writeln!(out, "    A - BB'P =");
        out.push_str(&fmt_matrix(&s.closed_loop, INDENT));
        let _ = writeln!(out, "    closed-loop eigenvalues: {}", cl.join(", "));
    }
}

fn discretization(out: &mut String, r: &Report) {
    let Some(t) = &r.discretization else { return };
    match t.ts {
        Some(ts) => {
            let _ = writeln!(
                out,
                "\nzero-order-hold discretisation (ts = {} s)",
                fmt_num(ts)
            );
        }
        None => {
            let _ = writeln!(out, "\ndiscrete-time models (no ts)");
        }
    }
    let models = t
        .relay
        .iter()
        .map(|m| ("relay", m))
        .chain(t.models.iter().map(|m| ("model", m)));
    for (what, m) in models {
        if m.time == crate::ir::Time::Discrete {
            let _ = writeln!(out, "  {what} `{}` (discrete time, as declared)", m.name);
            let _ = writeln!(out, "    A_bar = A =");
            out.push_str(&fmt_matrix(&m.a_bar, INDENT));
            let _ = writeln!(out, "    B_bar = B =");
            out.push_str(&fmt_matrix(&m.b_bar, INDENT));
            continue;
        }
        let _ = writeln!(out, "  {what} `{}`", m.name);
        let _ = writeln!(out, "    A_bar = e^(A ts) =");
        out.push_str(&fmt_matrix(&m.a_bar, INDENT));
        let _ = writeln!(out, "    B_bar =");
        out.push_str(&fmt_matrix(&m.b_bar, INDENT));
        if let Some(phi) = &m.phi {
            let _ = writeln!(out, "    Phi = e^((A - BB'P) ts) =");
            out.push_str(&fmt_matrix(phi, INDENT));
        }
    }
}

fn dwell(out: &mut String, r: &Report) {
    let Some(t) = &r.dwell else { return };
    let _ = writeln!(
        out,
        "\nmaximum dwell time (V_T = {}, ts = {} s)",
        fmt_num(t.v_t),
        fmt_num(t.ts)
    );
    let header = [
        "explorer", "S_max(A)", "|x_g|", "d_bar", "kappa", "tau [s]", "n",
    ];
    let mut rows: Vec<Vec<String>> = vec![header.iter().map(|h| h.to_string()).collect()];
    for row in &t.rows {
        rows.push(vec![
            format!("`{}`", row.name),
            fmt_num(row.s_max_a),
            fmt_num(row.x_g_bar),
            fmt_num(row.d_bar),
            fmt_num(row.kappa),
            fmt_num(row.tau),
            row.n.to_string(),
        ]);
    }
    table(out, &rows);
}

fn theorem(out: &mut String, r: &Report) {
    let Some(t) = &r.theorem else { return };
    out.push_str("\ntheorem 4\n");
    for c in &t.conditions {
        let mark = if c.holds { "held    " } else { "NOT held" };
        let who = c
            .explorer
            .and_then(|e| t.explorers.iter().find(|b| b.explorer == e))
            .map(|b| format!("`{}`: ", b.name))
            .unwrap_or_default();
        let _ = writeln!(out, "  [{mark}] {who}{}", c.statement);
    }
    let header = [
        "explorer",
        "rho",
        "rho*",
        "Lambda(rho)",
        "Lambda(rho*)",
        "S_max(P)",
        "S_max(PBB'P)",
        "S_max(PA)",
    ];
    let mut rows: Vec<Vec<String>> = vec![header.iter().map(|h| h.to_string()).collect()];
    for b in &t.explorers {
        rows.push(vec![
            format!("`{}`", b.name),
            fmt_num(b.rho),
            fmt_num(b.rho_star),
            fmt_num(b.lambda_rho),
            fmt_num(b.lambda_rho_star),
            fmt_num(b.s_max_p),
            fmt_num(b.s_max_pbbp),
            fmt_num(b.s_max_pa),
        ]);
    }
    table(out, &rows);
}

fn service(out: &mut String, r: &Report) {
    let Some(t) = &r.service else { return };
    let eta = t.eta.map(fmt_num).unwrap_or_else(|| "unset".to_string());
    let _ = writeln!(out, "\nservice (eta = {eta})");
    for row in &t.rows {
        let axes: Vec<String> = row.axes.iter().map(usize::to_string).collect();
        let _ = writeln!(
            out,
            "  explorer `{}`: axes [{}], n = {}: service = G F[0,{}], service_paper = G F[0,{}]",
            row.name,
            axes.join(", "),
            row.n,
            row.strict_window,
            row.paper_window
        );
    }
    let mut specs: Vec<&str> = t.checks.iter().map(|c| c.spec.as_str()).collect();
    specs.dedup();
    for spec in specs {
        let missed: Vec<String> = t
            .checks
            .iter()
            .filter(|c| c.spec == spec && !c.implied)
            .map(|c| {
                let name = t
                    .rows
                    .iter()
                    .find(|r| r.explorer == c.explorer)
                    .map(|r| r.name.as_str())
                    .unwrap_or("?");
                match c.window {
                    Some(m) => format!("`{name}` (window {m})"),
                    None => format!("`{name}` (no window)"),
                }
            })
            .collect();
        if missed.is_empty() {
            let _ = writeln!(out, "  spec `{spec}`: implies every dwell-time bound");
        } else {
            let _ = writeln!(
                out,
                "  spec `{spec}`: does not imply the bound of {}",
                missed.join(", ")
            );
        }
    }
}

/// Left-aligned first column, right-aligned others, two spaces apart.
fn table(out: &mut String, rows: &[Vec<String>]) {
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..cols)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    for row in rows {
        let cells: Vec<String> = row
            .iter()
            .enumerate()
            .map(|(c, s)| {
                let w = widths[c];
                if c == 0 {
                    format!("{s:<w$}")
                } else {
                    format!("{s:>w$}")
                }
            })
            .collect();
        let _ = writeln!(out, "  {}", cells.join("  ").trim_end());
    }
}
