//! `mtlc synth --simulate --seeds A..B --out DIR`: one closed loop per disturbance seed, run in
//! parallel, each written into `DIR/seed-S/`, then one summary table of all of them.
//!
//! Consumes: the loaded mission, the closed loop's setup and options, the seed range and the
//! interrupt flag. Produces: per seed the files of a single run, one progress line per finished
//! seed on standard error (with `-v` also one per solve), and the summary of
//! [`super::summarize`] on standard output and in `DIR/runs.md` and `DIR/runs.json`. `DIR` is
//! written as one [`OutDir`]: the seeds' folders and the summary appear together when the
//! run ends. An interrupt stops every running seed at its next step
//! (each writes its partial folder) and starts no new one.

use std::io::{self, Write};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;

use super::check::ReportFormat;
use super::emit::{Loaded, report};
use super::interrupt::Interrupt;
use super::progress::{Mode, Progress};
use super::summarize;
use super::synth::{OutDir, SeedRange, SynthArgs, run_exit, run_output, write_files};
use super::{Exit, Renderer};
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::sim::{self, SimSetup};
use crate::synth::{MissionPlanner, SynthOptions};

/// A writer that sends every completed line to the main thread.
struct LineSender {
    tx: mpsc::Sender<String>,
    buf: Vec<u8>,
}

impl Write for LineSender {
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        self.buf.extend_from_slice(bytes);
        while let Some(i) = self.buf.iter().position(|&b| b == b'\n') {
            let line: Vec<u8> = self.buf.drain(..=i).collect();
            let _ = self.tx.send(String::from_utf8_lossy(&line).into_owned());
        }
        Ok(bytes.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// What one seed produced: its exit status, or the diagnostics that stopped it.
type SeedResult = (u64, Result<Exit, Diagnostics>);

#[allow(
    clippy::too_many_arguments,
    reason = "the single-run path's arguments plus the seed range"
)]
pub(super) fn run(
    a: &SynthArgs,
    command: &str,
    l: &Loaded,
    opts: &SynthOptions,
    setup: &SimSetup,
    range: SeedRange,
    interrupt: &Interrupt,
    r: &Renderer,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> io::Result<Exit> {
    let Some(dir) = &a.out else {
        writeln!(
            err,
            "error: `--seeds` needs `--out DIR` for the per-seed folders"
        )?;
        return Ok(Exit::Usage);
    };
    // Every seed's folder and the summary go into one staging directory, swapped into place
    // at the end: the folder never mixes seeds of this run with those of an earlier one.
    let staged = match OutDir::begin(dir) {
        Ok(s) => s,
        Err(d) => return report(&d.into(), &l.src, r, err),
    };
    let target = dir;
    let dir = &staged.path().to_path_buf();
    let seeds: Vec<u64> = (range.first..=range.last).collect();
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let jobs = a.jobs.map_or(cores, |j| j as usize).min(seeds.len()).max(1);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<SeedResult>> = Mutex::new(Vec::new());
    let (tx, rx) = mpsc::channel::<String>();
    let per_solve = a.verbose && !a.quiet;
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, results, seeds) = (&next, &results, &seeds);
            scope.spawn(move || {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&seed) = seeds.get(i) else { break };
                    if interrupt.requested() {
                        break;
                    }
                    let job = Job {
                        command,
                        l,
                        opts,
                        setup,
                        dir,
                        interrupt,
                        per_solve,
                    };
                    let outcome = job.run(seed, &tx);
                    if let Ok(m) = results.lock().as_mut() {
                        m.push((seed, outcome));
                    }
                }
            });
        }
        drop(tx);
        for line in rx {
            if !a.quiet {
                let _ = err.write_all(line.as_bytes());
            }
        }
    });
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|(s, _)| *s);
    let mut exit = Exit::Valid;
    for (_, outcome) in &results {
        let e = match outcome {
            Ok(e) => *e,
            Err(d) => report(d, &l.src, r, err)?,
        };
        if exit == Exit::Valid || e == Exit::Interrupted {
            exit = e;
        }
    }
    if results.len() < seeds.len() && exit == Exit::Valid {
        exit = Exit::Interrupted;
    }
    let (mut runs, _) = summarize::collect(std::slice::from_ref(dir));
    for run in &mut runs {
        // Name each folder where it will be once the staging directory is in place.
        if let Ok(rel) = std::path::Path::new(&run.dir).strip_prefix(dir) {
            run.dir = target.join(rel).display().to_string();
        }
    }
    let table = summarize::render(&runs, ReportFormat::Text);
    out.write_all(table.as_bytes())?;
    let files = [
        ("runs.md", table),
        ("runs.json", summarize::render(&runs, ReportFormat::Json)),
    ];
    if let Err(d) = write_files(dir, &files).and_then(|()| staged.commit()) {
        return report(&d.into(), &l.src, r, err);
    }
    Ok(exit)
}

/// What every worker thread shares.
struct Job<'a> {
    command: &'a str,
    l: &'a Loaded,
    opts: &'a SynthOptions,
    setup: &'a SimSetup,
    dir: &'a std::path::Path,
    interrupt: &'a Interrupt,
    per_solve: bool,
}

impl Job<'_> {
    fn run(&self, seed: u64, tx: &mpsc::Sender<String>) -> Result<Exit, Diagnostics> {
        let Self {
            command,
            l,
            opts,
            setup,
            dir,
            interrupt,
            per_solve,
        } = *self;
        let sub = dir.join(format!("seed-{seed}"));
        std::fs::create_dir(&sub).map_err(|e| {
            Diagnostic::error(
                codes::E0675_WRITE_FAILED,
                format!("cannot create `{}`: {e}", sub.display()),
            )
            .with_help("check that the disk is not full and the directory writable")
        })?;
        let mut setup = setup.clone();
        setup.seed = seed;
        let mut sink = LineSender {
            tx: tx.clone(),
            buf: Vec::new(),
        };
        let mode = if per_solve { Mode::Lines } else { Mode::Quiet };
        let started = std::time::Instant::now();
        let result = {
            let mut progress =
                Progress::new(mode, &mut sink, Some(interrupt), format!("seed {seed}"));
            let mut planner = MissionPlanner::new(&l.analysed, l.spec, opts.clone());
            sim::run_observed(&setup, &mut planner, &mut progress)
                .map_err(|d| d.into_iter().collect::<Diagnostics>())?
        };
        let command = format!("{command}  [this folder: seed {seed}, as with `--seed {seed}`]");
        let output = run_output(l, &command, &setup, result)?;
        write_files(&sub, &output.files)?;
        let v = &output.verdicts;
        let line = format!(
            "seed {seed}: {} at step {}, φ weakly satisfied: {}, {} solves ({} failed), {:.1} s\n",
            v.termination,
            v.last_step,
            if v.weakly_satisfied { "yes" } else { "no" },
            v.solves,
            v.failed_solves,
            started.elapsed().as_secs_f64()
        );
        let _ = tx.send(line);
        Ok(run_exit(&output.result, &output.verdicts))
    }
}
