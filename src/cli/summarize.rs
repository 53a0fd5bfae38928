//! `mtlc summarize DIR... [--format text|json]`: one table of closed-loop runs from their
//! `--out` folders (the per-seed folders of `--seeds`, Slurm array tasks, the paper's tables).
//!
//! Consumes: folders holding a run's `summary.json`, `verdicts.json` and `trace.csv` (a folder
//! without `summary.json` stands for its sub-folders that have one, in name order). Produces:
//! per run a row with both stop rules' figures — at N̄ (where the paper's rule stops: the run
//! up to N̄ is the paper-rule run, since the loop is causal) and at the run's own end — and
//! the aggregate over all runs (verdicts, largest service gap against nᵢ, largest ‖e₁‖ against
//! V_T, effort mean / min / max); as a markdown table or JSON. Unreadable folders are reported
//! (E0678, E0679) and skipped.

use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::Value;

use super::check::ReportFormat;
use super::{Exit, Renderer};
use crate::diag::{Diagnostic, Diagnostics, codes};

/// Arguments of `mtlc summarize`.
#[derive(Debug, Args)]
pub struct SummarizeArgs {
    /// Run folders (`--out` of `synth --simulate`), or folders of them.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    pub format: ReportFormat,
}

/// Solves by outcome.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Solves {
    /// Proven within the gap (`optimal`).
    pub proven: usize,
    /// A plan without the proof (a time or node limit).
    pub limited: usize,
    /// No plan.
    pub failed: usize,
}

impl Solves {
    fn text(self) -> String {
        format!("{}/{}/{}", self.proven, self.limited, self.failed)
    }
}

/// One explorer of one run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ExplorerRow {
    /// Name.
    pub name: String,
    /// nᵢ, when the analysis gave it.
    pub n_i: Option<u64>,
    /// Largest service gap (including the open one) up to N̄.
    pub gap_at_n_bar: Option<u64>,
    /// Largest ‖e₁‖ up to N̄.
    pub max_e1_at_n_bar: Option<f64>,
    /// Largest service gap (including the open one) over the run.
    pub gap: u64,
    /// Largest ‖e₁‖ over the run.
    pub max_e1: f64,
}

/// One run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Run {
    /// The folder.
    pub dir: String,
    /// The planned spec.
    pub spec: String,
    /// Disturbance seed.
    pub seed: u64,
    /// Horizon N.
    pub horizon: u64,
    /// The rule that ended the run.
    pub stop: String,
    /// The last recorded step.
    pub last_step: u64,
    /// Whether the run was interrupted.
    pub interrupted: bool,
    /// φ weakly satisfied on the realised trace.
    pub weakly_satisfied: bool,
    /// N̄.
    pub n_bar: Option<u64>,
    /// Σ_{j ≤ N̄} ‖u₀ʲ‖₂ (the paper's effort; the whole run when N̄ is not reached).
    pub effort_at_n_bar: f64,
    /// Solves before N̄ (those of the paper-rule run).
    pub solves_at_n_bar: Option<Solves>,
    /// Σ over every recorded step of ‖u₀ʲ‖₂.
    pub effort: f64,
    /// Every solve.
    pub solves: Solves,
    /// V_T.
    pub v_t: Option<f64>,
    /// Per explorer.
    pub explorers: Vec<ExplorerRow>,
    /// The first failed solve: step, status and message (with the conjunct when violated).
    pub failure: Option<String>,
}

fn read_json(path: &Path) -> Result<Value, Diagnostic> {
    let text = std::fs::read_to_string(path).map_err(|e| bad_run(path, &e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| bad_run(path, &e.to_string()))
}

fn bad_run(path: &Path, why: &str) -> Diagnostic {
    Diagnostic::error(
        codes::E0679_BAD_RUN_FOLDER,
        format!("cannot read `{}`: {why}", path.display()),
    )
    .with_help("point `summarize` at folders written by `mtlc synth --simulate --out`")
}

/// The columns of `trace.csv` as numbers, by name.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    fn read(path: &Path) -> Result<Self, Diagnostic> {
        let text = std::fs::read_to_string(path).map_err(|e| bad_run(path, &e.to_string()))?;
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .unwrap_or_default()
            .split(',')
            .map(str::to_owned)
            .collect();
        let mut rows = Vec::new();
        for (k, line) in lines.enumerate() {
            let row: Result<Vec<f64>, _> = line.split(',').map(str::parse::<f64>).collect();
            match row {
                Ok(r) if r.len() == header.len() => rows.push(r),
                _ => {
                    return Err(bad_run(
                        path,
                        &format!("line {} is not a row of numbers", k + 2),
                    ));
                }
            }
        }
        Ok(Self { header, rows })
    }

    fn cols(&self, pred: impl Fn(&str) -> bool) -> Vec<usize> {
        (0..self.header.len())
            .filter(|&j| pred(&self.header[j]))
            .collect()
    }
}

fn count(log: &[Value], keep: impl Fn(u64) -> bool) -> Solves {
    let mut s = Solves::default();
    for r in log {
        if !keep(r["step"].as_u64().unwrap_or(0)) {
            continue;
        }
        if !r["failure"].is_null() {
            s.failed += 1;
        } else if r["status"] == "optimal" {
            s.proven += 1;
        } else {
            s.limited += 1;
        }
    }
    s
}

/// Largest gap between consecutive services counting from step 0, and the open gap to `end`.
fn gap_until(instants: &[u64], end: u64) -> u64 {
    let mut prev = 0;
    let mut gap = 0;
    for &s in instants.iter().filter(|&&s| s <= end) {
        gap = gap.max(s - prev);
        prev = s;
    }
    gap.max(end.saturating_sub(prev))
}

fn read_run(dir: &Path) -> Result<Run, Diagnostic> {
    let summary = read_json(&dir.join("summary.json"))?;
    let verdicts = read_json(&dir.join("verdicts.json"))?;
    let trace = Csv::read(&dir.join("trace.csv"))?;
    let n_bar = summary["n_bar"].as_u64();
    let u_cols = trace.cols(|c| c.starts_with("relay.u."));
    let norm = |row: &Vec<f64>| u_cols.iter().map(|&j| row[j] * row[j]).sum::<f64>().sqrt();
    let effort = trace.rows.iter().map(norm).sum();
    let log = summary["solve_log"].as_array().cloned().unwrap_or_default();
    let solves = count(&log, |_| true);
    let solves_at_n_bar = n_bar.map(|n| count(&log, |s| s < n));
    let failure = log.iter().find(|r| !r["failure"].is_null()).map(|r| {
        format!(
            "step {} ({}): {}",
            r["step"],
            r["status"].as_str().unwrap_or("?"),
            r["failure"].as_str().unwrap_or("?")
        )
    });
    let last_step = summary["last_step"].as_u64().unwrap_or(0);
    let vexp = verdicts["explorers"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    let sexp = summary["explorers"].as_array().cloned().unwrap_or_default();
    let mut explorers = Vec::with_capacity(vexp.len());
    for (v, s) in vexp.iter().zip(&sexp) {
        let name = v["name"].as_str().unwrap_or("?").to_owned();
        let instants: Vec<u64> = s["service_instants"]
            .as_array()
            .map(|a| a.iter().filter_map(Value::as_u64).collect())
            .unwrap_or_default();
        let e1 = trace.cols(|c| c == format!("{name}.e1"));
        let max_e1_at = |end: usize| {
            e1.first().map(|&j| {
                trace.rows[..end.min(trace.rows.len())]
                    .iter()
                    .map(|r| r[j])
                    .fold(0.0, f64::max)
            })
        };
        explorers.push(ExplorerRow {
            n_i: v["dwell_bound"].as_u64(),
            gap_at_n_bar: n_bar.map(|n| gap_until(&instants, n)),
            max_e1_at_n_bar: n_bar.and_then(|n| max_e1_at(n as usize + 1)),
            gap: gap_until(&instants, last_step),
            max_e1: v["max_e1"].as_f64().unwrap_or(f64::NAN),
            name,
        });
    }
    Ok(Run {
        dir: dir.display().to_string(),
        spec: verdicts["spec"].as_str().unwrap_or("?").to_owned(),
        seed: summary["meta"]["seed"].as_u64().unwrap_or(0),
        horizon: summary["meta"]["horizon"].as_u64().unwrap_or(0),
        stop: summary["termination"]["rule"]
            .as_str()
            .unwrap_or("?")
            .to_owned(),
        last_step,
        interrupted: summary["interrupted"].as_bool().unwrap_or(false),
        weakly_satisfied: verdicts["weakly_satisfied"].as_bool().unwrap_or(false),
        n_bar,
        effort_at_n_bar: summary["effort_l2"].as_f64().unwrap_or(f64::NAN),
        solves_at_n_bar,
        effort,
        solves,
        v_t: verdicts["v_t"].as_f64(),
        explorers,
        failure,
    })
}

/// The runs in `dirs` (see the module docs), and a diagnostic per folder that could not be
/// read or holds no run.
pub fn collect(dirs: &[PathBuf]) -> (Vec<Run>, Diagnostics) {
    let mut runs = Vec::new();
    let mut problems = Diagnostics::new();
    for dir in dirs {
        if dir.join("summary.json").is_file() {
            match read_run(dir) {
                Ok(r) => runs.push(r),
                Err(d) => problems.push(d),
            }
            continue;
        }
        let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
            .map(|rd| {
                rd.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.join("summary.json").is_file())
                    .collect()
            })
            .unwrap_or_default();
        subs.sort();
        if subs.is_empty() {
            problems.push(
                Diagnostic::error(
                    codes::E0678_NO_RUNS,
                    format!(
                        "`{}` holds no closed-loop run (no `summary.json` in it or in its sub-folders)",
                        dir.display()
                    ),
                )
                .with_help("pass the `--out` folder of `mtlc synth --simulate`, or a folder of them"),
            );
        }
        for sub in subs {
            match read_run(&sub) {
                Ok(r) => runs.push(r),
                Err(d) => problems.push(d),
            }
        }
    }
    (runs, problems)
}

/// Mean, minimum and maximum.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
}

fn spread(v: impl Iterator<Item = f64>) -> Option<Spread> {
    let v: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    Some(Spread {
        mean: v.iter().sum::<f64>() / v.len() as f64,
        min: v.iter().copied().fold(f64::INFINITY, f64::min),
        max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    })
}

/// The aggregate of a set of runs.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Aggregate {
    /// Runs.
    pub runs: usize,
    /// Runs with φ weakly satisfied on the realised trace.
    pub weakly_satisfied: usize,
    /// Runs that were interrupted.
    pub interrupted: usize,
    /// Runs with a failed solve.
    pub with_failure: usize,
    /// Runs with a service gap above nᵢ (over the whole run).
    pub gap_exceeded: usize,
    /// Runs with ‖e₁‖ above V_T.
    pub e1_exceeded: usize,
    /// Largest ‖e₁‖ over all runs and explorers.
    pub max_e1: Option<f64>,
    /// Effort up to N̄.
    pub effort_at_n_bar: Option<Spread>,
    /// Effort of the whole run.
    pub effort: Option<Spread>,
}

/// The aggregate of `runs`.
pub fn aggregate(runs: &[Run]) -> Aggregate {
    let gap_over = |r: &Run| r.explorers.iter().any(|e| e.n_i.is_some_and(|n| e.gap > n));
    let e1_over = |r: &Run| {
        r.v_t
            .is_some_and(|v| r.explorers.iter().any(|e| e.max_e1 > v))
    };
    Aggregate {
        runs: runs.len(),
        weakly_satisfied: runs.iter().filter(|r| r.weakly_satisfied).count(),
        interrupted: runs.iter().filter(|r| r.interrupted).count(),
        with_failure: runs.iter().filter(|r| r.failure.is_some()).count(),
        gap_exceeded: runs.iter().filter(|r| gap_over(r)).count(),
        e1_exceeded: runs.iter().filter(|r| e1_over(r)).count(),
        max_e1: runs
            .iter()
            .flat_map(|r| r.explorers.iter().map(|e| e.max_e1))
            .reduce(f64::max),
        effort_at_n_bar: spread(runs.iter().map(|r| r.effort_at_n_bar)),
        effort: spread(runs.iter().map(|r| r.effort)),
    }
}

fn gaps(r: &Run, at_n_bar: bool) -> String {
    let cells: Vec<String> = r
        .explorers
        .iter()
        .map(|e| {
            let g = if at_n_bar {
                e.gap_at_n_bar
            } else {
                Some(e.gap)
            };
            let n = e.n_i.map_or_else(|| "-".to_owned(), |n| n.to_string());
            g.map_or_else(|| "-".to_owned(), |g| format!("{g}/{n}"))
        })
        .collect();
    cells.join(", ")
}

fn max_e1(r: &Run, at_n_bar: bool) -> String {
    let v = r
        .explorers
        .iter()
        .filter_map(|e| {
            if at_n_bar {
                e.max_e1_at_n_bar
            } else {
                Some(e.max_e1)
            }
        })
        .reduce(f64::max);
    v.map_or_else(|| "-".to_owned(), |v| format!("{v:.4}"))
}

fn spread_text(s: Option<Spread>) -> String {
    s.map_or_else(
        || "-".to_owned(),
        |s| format!("{:.2} / {:.2} / {:.2}", s.mean, s.min, s.max),
    )
}

/// The runs and their aggregate as a markdown table (text) or JSON.
pub fn render(runs: &[Run], format: ReportFormat) -> String {
    let agg = aggregate(runs);
    if format == ReportFormat::Json {
        let doc = serde_json::json!({ "runs": runs, "aggregate": agg });
        let mut t = serde_json::to_string_pretty(&doc).unwrap_or_default();
        t.push('\n');
        return t;
    }
    let mut s = String::new();
    let v_t = runs
        .iter()
        .find_map(|r| r.v_t)
        .map_or_else(|| "-".to_owned(), |v| format!("{v}"));
    let _ = writeln!(
        s,
        "| run | spec | N | seed | stop | φ weakly | N̄ | effort to N̄ | solves to N̄ (proven/limited/failed) | gap/nᵢ to N̄ | max ‖e₁‖ to N̄ | effort whole run | solves | gap/nᵢ | max ‖e₁‖ (V_T = {v_t}) |"
    );
    let _ = writeln!(
        s,
        "|---|---|---:|---:|---|---|---:|---:|---|---|---:|---:|---|---|---:|"
    );
    for r in runs {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} at {}{} | {} | {} | {:.2} | {} | {} | {} | {:.2} | {} | {} | {} |",
            r.dir,
            r.spec,
            r.horizon,
            r.seed,
            r.stop,
            r.last_step,
            if r.interrupted { " (interrupted)" } else { "" },
            if r.weakly_satisfied { "yes" } else { "NO" },
            r.n_bar.map_or_else(|| "-".to_owned(), |n| n.to_string()),
            r.effort_at_n_bar,
            r.solves_at_n_bar
                .map_or_else(|| "-".to_owned(), Solves::text),
            gaps(r, true),
            max_e1(r, true),
            r.effort,
            r.solves.text(),
            gaps(r, false),
            max_e1(r, false),
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "{} runs: φ weakly satisfied in {}, interrupted {}, with a failed solve {}, service gap above nᵢ {}, ‖e₁‖ above V_T {}; largest ‖e₁‖ {}",
        agg.runs,
        agg.weakly_satisfied,
        agg.interrupted,
        agg.with_failure,
        agg.gap_exceeded,
        agg.e1_exceeded,
        agg.max_e1
            .map_or_else(|| "-".to_owned(), |v| format!("{v:.4}"))
    );
    let _ = writeln!(
        s,
        "effort mean / min / max: to N̄ {}; whole run {}",
        spread_text(agg.effort_at_n_bar),
        spread_text(agg.effort)
    );
    for r in runs {
        if let Some(f) = &r.failure {
            let _ = writeln!(s, "{}: failed solve at {f}", r.dir);
        }
        if !r.weakly_satisfied {
            let _ = writeln!(
                s,
                "{}: φ is not weakly satisfied on the realised trace",
                r.dir
            );
        }
    }
    s
}

pub(super) fn run(
    a: &SummarizeArgs,
    r: &Renderer,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> io::Result<Exit> {
    let (runs, problems) = collect(&a.dirs);
    if !problems.is_empty() {
        err.write_all(r.render(&problems, "", "").as_bytes())?;
    }
    if runs.is_empty() {
        return Ok(Exit::Usage);
    }
    out.write_all(render(&runs, a.format).as_bytes())?;
    Ok(Exit::Valid)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_count_from_zero_and_to_the_end() {
        assert_eq!(gap_until(&[3, 10, 12], 20), 8);
        assert_eq!(gap_until(&[3, 10, 12], 11), 7);
        assert_eq!(gap_until(&[], 5), 5);
    }
}
