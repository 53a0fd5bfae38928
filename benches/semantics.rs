//! Throughput of the finite-trace evaluator on a 10⁶-sample trace (`cargo bench --bench
//! semantics`). Prints a markdown table: median time of several runs and million samples per
//! second, for the Boolean verdict signal and for the robustness pair (ρ_S and ρ_W).

use std::hint::black_box;
use std::time::Instant;

use mtlc::diag::Span;
use mtlc::ir::{
    AtomKind, Cmp, FormulaId, FormulaKind, Formulas, Interval, Origin, SignalId, SignalRef,
};
use mtlc::semantics::{Evaluator, Samples};

const N: usize = 1_000_000;
const RUNS: usize = 7;
/// Evaluations per timed run: the kernel's CPU-time counter advances in scheduler ticks (about
/// 4 ms), so one run times several evaluations and reports the mean.
const REPS: usize = 5;

fn trace() -> Samples {
    let mut state: u64 = 0x2545_F491_4F6C_DD1D;
    let mut noise = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let mut x = Vec::with_capacity(N);
    let mut y = Vec::with_capacity(N);
    for k in 0..N {
        let t = k as f64 * 0.01;
        x.push((0.7 * t).sin() + 0.3 * noise());
        y.push((0.23 * t).cos() + 0.3 * noise());
    }
    let mut s = Samples::new(N);
    s.insert(SignalRef::Plain(SignalId(0)), x)
        .unwrap_or_default();
    s.insert(SignalRef::Plain(SignalId(1)), y)
        .unwrap_or_default();
    s
}

struct B {
    f: Formulas,
}

impl B {
    fn atom(&mut self, sig: u32, cmp: Cmp, rhs: f64) -> FormulaId {
        let a = self.f.add_atom(
            AtomKind::Linear {
                terms: vec![(SignalRef::Plain(SignalId(sig)), 1.0)],
                cmp,
                rhs,
            },
            Span::default(),
        );
        self.node(FormulaKind::Atom(a))
    }

    fn node(&mut self, kind: FormulaKind) -> FormulaId {
        self.f.add(kind, Span::default(), Origin::Direct)
    }

    fn f(&mut self, lo: u32, hi: u32, body: FormulaId) -> FormulaId {
        self.node(FormulaKind::Eventually {
            interval: Interval::bounded(lo, hi),
            body,
        })
    }
}

/// On-CPU time of this thread in nanoseconds (Linux `schedstat`), so the numbers do not count
/// the time the thread waited for a core on a shared machine; wall time where unavailable.
fn cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

/// Median over `RUNS` runs of (on-CPU ms, wall ms) per evaluation, each run timing `REPS`
/// evaluations.
fn median_ms(mut run: impl FnMut()) -> (f64, f64) {
    let mut cpu = Vec::with_capacity(RUNS);
    let mut wall = Vec::with_capacity(RUNS);
    for _ in 0..RUNS {
        let c0 = cpu_ns();
        let t = Instant::now();
        for _ in 0..REPS {
            run();
        }
        let w = t.elapsed().as_secs_f64() * 1e3 / REPS as f64;
        let c = match (c0, cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64 / 1e6 / REPS as f64,
            _ => w,
        };
        cpu.push(c);
        wall.push(w);
    }
    cpu.sort_by(f64::total_cmp);
    wall.sort_by(f64::total_cmp);
    (cpu[RUNS / 2], wall[RUNS / 2])
}

fn main() {
    let s = trace();
    let mut b = B { f: Formulas::new() };
    let mut cases: Vec<(&str, FormulaId)> = Vec::new();
    let x0 = b.atom(0, Cmp::Gt, 0.0);
    let g10 = b.node(FormulaKind::Always {
        interval: Interval::bounded(0, 10),
        body: x0,
    });
    cases.push(("G[0,10](x>0)", g10));
    let x05 = b.atom(0, Cmp::Gt, 0.5);
    let f100 = b.f(0, 100, x05);
    cases.push(("F[0,100](x>0.5)", f100));
    let f20 = b.f(0, 20, x0);
    let y0 = b.atom(1, Cmp::Lt, 0.0);
    let f6 = b.f(0, 6, y0);
    let and = b.node(FormulaKind::And(vec![f20, f6]));
    let g = b.node(FormulaKind::Always {
        interval: Interval::unbounded(0),
        body: and,
    });
    cases.push(("G(F[0,20](x>0) & F[0,6](y<0))", g));
    let yp = b.atom(1, Cmp::Gt, 0.0);
    let u = b.node(FormulaKind::Until {
        lhs: x0,
        rhs: yp,
        interval: Interval::bounded(0, 50),
    });
    cases.push(("(x>0) U[0,50] (y>0)", u));
    let f10 = b.f(0, 10, x0);
    cases.push(("F[0,10](x>0)", f10));
    let f1000 = b.f(0, 1000, x0);
    cases.push(("F[0,1000](x>0)", f1000));

    let ev = Evaluator::new(&b.f, &[], &s);
    println!("trace: {N} samples, median of {RUNS} runs of {REPS} evaluations, one thread;");
    println!("ms = on-CPU time per evaluation (wall in parentheses)");
    println!();
    println!(
        "| formula | Boolean ms | Boolean Msamples/s | robustness pair ms | robustness Msamples/s |"
    );
    println!("|---|---:|---:|---:|---:|");
    for (name, id) in cases {
        let (tb, wb) = median_ms(|| {
            black_box(ev.verdicts(id).map(|s| s.at(0)).ok());
        });
        let (tr, wr) = median_ms(|| {
            black_box(ev.robustness(id).ok());
        });
        let rate = |ms: f64| N as f64 / (ms * 1e3);
        println!(
            "| `{name}` | {tb:.1} ({wb:.1}) | {:.0} | {tr:.1} ({wr:.1}) | {:.0} |",
            rate(tb),
            rate(tr)
        );
    }
}
