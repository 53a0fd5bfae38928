//! The fast bottom-up evaluator: strong/weak verdicts and robustness of a formula over a finite
//! trace y⁰…y^H.
//!
//! Consumes: an IR formula arena ([`Formulas`]), the mission's regions and a [`Samples`] table.
//! Produces, for a root node, its whole signal over `0..=H` plus the value it takes at every index
//! `j > H` (a constant per node: atoms there are strongly false and weakly true, and every
//! operator maps its children's constants to its own). Signals are stored with that constant as
//! one extra trailing element, so windows reaching past H are clamped onto it.
//!
//! Verdicts use the three-valued chain `Violated < Undetermined < Satisfied` (strong ⇒ weak
//! always holds, so the pair (strong, weak) is one of three values): ∧ is min, ∨ is max, ¬ swaps
//! the ends. Robustness is the pair (ρ_S, ρ_W): atoms beyond H at (−∞, +∞), ¬ maps (ρ_S, ρ_W) to
//! (−ρ_W, −ρ_S), ∧/∨/F/G/U act componentwise.
//!
//! Cost: one pass per node; `F`/`G` use a van Herk/Gil-Werman sliding-window extremum (block
//! prefix/suffix extrema, branch-free, cache-blocked in chunks), so time is O(H) whatever the
//! interval width. The robustness pair is fused: ρ_S and ρ_W are separate `f64` signals and ρ_W
//! is kept only from the index on where it can differ from ρ_S (the private `Rob` type), so
//! bounded operators compute ρ_W over a short tail only.
//! Bounded until uses the identity φ₁ U_[a,b] φ₂ = (min over [j, j+a) of φ₁) ∧ (F_[0,b−a] φ₂ ∧
//! φ₁ U φ₂)(j + a), exact in both the Boolean and the robustness semantics, with the unbounded
//! until computed by the backward recursion U(j) = φ₂(j) ∨ (φ₁(j) ∧ U(j+1)). A child's signal
//! is freed as soon as its last parent has been computed.

use std::cell::RefCell;

use super::atoms::{self, Samples, bug};
use crate::diag::Diagnostic;
use crate::ir::{Bound, FormulaId, FormulaKind, Formulas, Interval, Region};

/// The finite-trace verdict of a formula at one index, ordered `Violated < Undetermined <
/// Satisfied`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Not weakly satisfied: no continuation of the trace satisfies the formula.
    Violated,
    /// Weakly but not strongly satisfied: the trace is too short to decide.
    Undetermined,
    /// Strongly satisfied: every continuation satisfies the formula.
    Satisfied,
}

impl std::ops::Not for Verdict {
    type Output = Verdict;

    /// The verdict of ¬φ.
    fn not(self) -> Verdict {
        match self {
            Verdict::Violated => Verdict::Satisfied,
            Verdict::Undetermined => Verdict::Undetermined,
            Verdict::Satisfied => Verdict::Violated,
        }
    }
}

impl Verdict {
    /// From the strong and weak values (`strong` implies `weak`; an inconsistent pair counts as
    /// violated).
    pub fn from_pair(strong: bool, weak: bool) -> Self {
        match (strong, weak) {
            (true, true) => Verdict::Satisfied,
            (false, true) => Verdict::Undetermined,
            _ => Verdict::Violated,
        }
    }

    /// (y, j) ⊨_S φ.
    pub fn strong(self) -> bool {
        self == Verdict::Satisfied
    }

    /// (y, j) ⊨_W φ.
    pub fn weak(self) -> bool {
        self != Verdict::Violated
    }

    /// Lower-case name (`satisfied`, `undetermined`, `violated`).
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Violated => "violated",
            Verdict::Undetermined => "undetermined",
            Verdict::Satisfied => "satisfied",
        }
    }
}

/// A signal over `0..=H`, then its values at the E indices past H where a past operator still
/// sees samples of the trace (E = 0 without past operators), then the constant value it takes
/// at every later index.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal<T> {
    ext: Vec<T>,
    samples: usize,
}

impl<T: Copy> Signal<T> {
    /// The value at index `j` (the trailing constant past H + E).
    pub fn at(&self, j: usize) -> T {
        self.ext[j.min(self.ext.len() - 1)]
    }

    /// The value at every index past H + E (for a formula without past operators: past H).
    pub fn beyond(&self) -> T {
        self.ext[self.ext.len() - 1]
    }

    /// The first index from which the value is [`Signal::beyond`]'s: H + 1 + E.
    pub fn constant_from(&self) -> usize {
        self.ext.len() - 1
    }

    /// The values at `0..=H`.
    pub fn values(&self) -> &[T] {
        &self.ext[..self.samples.min(self.ext.len())]
    }
}

/// The robustness pair of a formula at one index.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Robustness {
    /// ρ_S, atoms beyond H at −∞: `ρ_S > 0` ⇒ strongly satisfied, `ρ_S < 0` ⇒ not strongly
    /// satisfied.
    #[serde(serialize_with = "crate::ir::print::ser_number")]
    pub strong: f64,
    /// ρ_W, atoms beyond H at +∞: `ρ_W < 0` ⇒ strongly violated, `ρ_W > 0` ⇒ weakly satisfied.
    #[serde(serialize_with = "crate::ir::print::ser_number")]
    pub weak: f64,
}

/// A value domain with an involutive negation: verdicts (a chain) and robustness pairs
/// (componentwise).
trait Value: Copy {
    fn neg(self) -> Self;
    fn meet(self, o: Self) -> Self;
    fn join(self, o: Self) -> Self;
    const TOP: Self;
    const BOT: Self;
    /// The evaluator's buffer pool for this value type.
    fn pool<'e>(ev: &'e Evaluator<'_>) -> &'e RefCell<Pool<Self>>;
}

impl Value for Verdict {
    fn neg(self) -> Self {
        !self
    }
    fn meet(self, o: Self) -> Self {
        self.min(o)
    }
    fn join(self, o: Self) -> Self {
        self.max(o)
    }
    const TOP: Self = Verdict::Satisfied;
    const BOT: Self = Verdict::Violated;
    fn pool<'e>(ev: &'e Evaluator<'_>) -> &'e RefCell<Pool<Self>> {
        &ev.verdict_pool
    }
}

/// Minimum by a plain comparison (a single `minsd`): robustness values are never NaN (trace
/// cells are finite and every atom measure is a difference, a norm or ±∞ by construction).
fn fmin(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

/// Maximum by a plain comparison; see [`fmin`].
fn fmax(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// One robustness component (ρ_S or ρ_W): ∧ is min, ∨ is max, ¬ negates. The pair is kept as
/// two separate `f64` signals (see [`Rob`]), so every kernel streams 8 bytes per sample.
impl Value for f64 {
    fn neg(self) -> Self {
        -self
    }
    fn meet(self, o: Self) -> Self {
        fmin(self, o)
    }
    fn join(self, o: Self) -> Self {
        fmax(self, o)
    }
    const TOP: Self = f64::INFINITY;
    const BOT: Self = f64::NEG_INFINITY;
    fn pool<'e>(ev: &'e Evaluator<'_>) -> &'e RefCell<Pool<Self>> {
        &ev.robustness_pool
    }
}

/// Reusable signal buffers of one evaluation: large allocations are the dominant cost (fresh
/// pages), so freed child signals are recycled for temporaries and outputs.
#[derive(Debug)]
struct Pool<T> {
    free: Vec<Vec<T>>,
}

impl<T> Default for Pool<T> {
    fn default() -> Self {
        Self { free: Vec::new() }
    }
}

impl<T: Copy> Pool<T> {
    const KEEP: usize = 6;

    fn fresh(&mut self) -> Vec<T> {
        let mut v = self.free.pop().unwrap_or_default();
        v.clear();
        v
    }

    fn copy_of(&mut self, src: &[T]) -> Vec<T> {
        let mut v = self.fresh();
        v.extend_from_slice(src);
        v
    }

    fn give(&mut self, v: Vec<T>) {
        if self.free.len() < Self::KEEP {
            self.free.push(v);
        }
    }
}

/// Output indices per cache block of [`window`]: the block's prefix/suffix scratch stays in the
/// L1/L2 cache, so the kernel reads the input and writes the output once.
const CHUNK: usize = 4096;

/// For every `j` in `0..sig.len()`, the extremum (max if `max`) of `sig` over `[j+lo, j+hi]`
/// clamped onto the last index (the trailing constant), in O(n) whatever the width.
fn window<T: Value>(
    sig: &[T],
    lo: usize,
    hi: Option<usize>,
    max: bool,
    pool: &mut Pool<T>,
) -> Vec<T> {
    if max {
        window_by(sig, lo, hi, T::join, pool)
    } else {
        window_by(sig, lo, hi, T::meet, pool)
    }
}

/// [`window`] for one operator `op` (monomorphised, so the inner loops carry no branch on it).
///
/// Unbounded windows are a backward suffix scan. Bounded windows use the van Herk/Gil-Werman
/// scheme: clamping `hi` and `lo` onto the last index is exact (every index past it holds the
/// same constant), so the width is w = hi − lo + 1 ≤ n; the output is produced in chunks, and
/// for a chunk of outputs [c₀, c₁) the inputs [c₀+lo, c₁+hi) are cut into blocks of length w
/// with a prefix extremum g and a suffix extremum h inside each block, so the window starting
/// at relative position t is `h[t] ⊕ g[t + w − 1]` (three operations per sample, no branch).
fn window_by<T: Value>(
    sig: &[T],
    lo: usize,
    hi: Option<usize>,
    op: impl Fn(T, T) -> T + Copy,
    pool: &mut Pool<T>,
) -> Vec<T> {
    let n = sig.len();
    let Some(last) = n.checked_sub(1) else {
        return pool.fresh();
    };
    let Some(hi) = hi else {
        let mut out = pool.copy_of(sig);
        suffix_in_place(&mut out, lo, op);
        return out;
    };
    let hi = hi.min(last);
    let lo = lo.min(hi);
    let w = hi - lo + 1;
    let chunk = CHUNK.max(w);
    let mut out = pool.fresh();
    out.reserve(n);
    let mut ext: Vec<T> = Vec::new();
    let mut g: Vec<T> = Vec::with_capacity(chunk + w);
    let mut h: Vec<T> = Vec::with_capacity(chunk + w);
    let mut c0 = 0;
    while c0 < n {
        let c1 = (c0 + chunk).min(n);
        let base = c0 + lo;
        let m = c1 - c0 + w - 1;
        let src: &[T] = if base + m <= n {
            &sig[base..base + m]
        } else {
            ext.clear();
            ext.extend((base..base + m).map(|i| sig[i.min(last)]));
            &ext
        };
        g.clear();
        g.extend_from_slice(src);
        for block in g.chunks_mut(w) {
            for i in 1..block.len() {
                block[i] = op(block[i - 1], block[i]);
            }
        }
        h.clear();
        h.extend_from_slice(src);
        for block in h.chunks_mut(w) {
            for i in (1..block.len()).rev() {
                block[i - 1] = op(block[i - 1], block[i]);
            }
        }
        out.extend(
            h[..c1 - c0]
                .iter()
                .zip(&g[w - 1..])
                .map(|(a, b)| op(*a, *b)),
        );
        c0 = c1;
    }
    out
}

/// The unbounded window [j+lo, ∞) in place: a backward suffix scan, then a shift by `lo`.
fn suffix_in_place<T: Copy>(v: &mut [T], lo: usize, op: impl Fn(T, T) -> T) {
    let Some(last) = v.len().checked_sub(1) else {
        return;
    };
    for i in (0..last).rev() {
        v[i] = op(v[i], v[i + 1]);
    }
    let lo = lo.min(last);
    if lo > 0 {
        for j in 0..v.len() {
            v[j] = v[(j + lo).min(last)];
        }
    }
}

/// φ₁ U_I φ₂ over two signals of equal length (each with its trailing constant).
fn until<T: Value>(s1: &[T], s2: &[T], iv: Interval, pool: &mut Pool<T>) -> Vec<T> {
    let n = s1.len();
    let Some(last) = n.checked_sub(1) else {
        return pool.fresh();
    };
    let mut unb = pool.copy_of(s2);
    for j in (0..last).rev() {
        unb[j] = s2[j].join(s1[j].meet(unb[j + 1]));
    }
    let lo = iv.lo as usize;
    let inner = match iv.hi {
        Bound::Unbounded => unb,
        Bound::Finite(hi) => {
            let mut f = window(s2, 0, Some((hi as usize).saturating_sub(lo)), true, pool);
            for (a, b) in f.iter_mut().zip(&unb) {
                *a = a.meet(*b);
            }
            pool.give(unb);
            f
        }
    };
    if lo == 0 {
        return inner;
    }
    let mut prefix = window(s1, 0, Some(lo - 1), false, pool);
    for (j, p) in prefix.iter_mut().enumerate() {
        *p = p.meet(inner[j.saturating_add(lo).min(last)]);
    }
    pool.give(inner);
    prefix
}

fn window_of<T: Value>(sig: &[T], iv: Interval, max: bool, pool: &mut Pool<T>) -> Vec<T> {
    let hi = match iv.hi {
        Bound::Finite(h) => Some(h as usize),
        Bound::Unbounded => None,
    };
    window(sig, iv.lo as usize, hi, max, pool)
}

/// `sig` reversed, followed by one `pad`: the value before index 0, where there is no sample.
fn reversed<T: Value>(sig: &[T], pad: T, pool: &mut Pool<T>) -> Vec<T> {
    let mut r = pool.fresh();
    r.extend(sig.iter().rev().copied());
    r.push(pad);
    r
}

/// Undoes [`reversed`] on a kernel's output (drops the value computed for the padding).
fn unreversed<T: Value>(r: Vec<T>, pool: &mut Pool<T>) -> Vec<T> {
    let n = r.len().saturating_sub(1);
    let mut out = pool.fresh();
    out.extend(r[..n].iter().rev().copied());
    pool.give(r);
    out
}

/// `O_I` (`max`) or `H_I` over a signal with its trailing constant: the extremum over the
/// indices of `j − I` that are ≥ 0, the unit (⊥ for `O`, ⊤ for `H`) on an empty window. A past
/// window is a future window of the reversed signal; the reversed signal ends with the unit,
/// onto which the forward kernel clamps every index before 0.
fn past_window_of<T: Value>(sig: &[T], iv: Interval, max: bool, pool: &mut Pool<T>) -> Vec<T> {
    let r = reversed(sig, if max { T::BOT } else { T::TOP }, pool);
    let w = window_of(&r, iv, max, pool);
    pool.give(r);
    unreversed(w, pool)
}

/// φ₁ S_I φ₂: the until of the reversed signals (the until's prefix [j, j′) becomes (j′, j]),
/// with φ₂ false before index 0, so no witness lies there.
fn since<T: Value>(s1: &[T], s2: &[T], iv: Interval, pool: &mut Pool<T>) -> Vec<T> {
    let (r1, r2) = (reversed(s1, T::BOT, pool), reversed(s2, T::BOT, pool));
    let u = until(&r1, &r2, iv, pool);
    pool.give(r1);
    pool.give(r2);
    unreversed(u, pool)
}

/// The number E of indices past H at which the formula rooted at `root` can still differ from
/// its value at every later index ([`crate::ir::past_extension`]), or E0226 past the limit.
fn extension(formulas: &Formulas, order: &[FormulaId]) -> Result<usize, Diagnostic> {
    let mut ext = vec![0u64; formulas.nodes().len()];
    let mut top = 0;
    for id in order {
        let ops: Vec<u64> = formulas.children(*id).map(|c| ext[c.index()]).collect();
        let e = crate::ir::past_extension(formulas.kind(*id), &ops);
        ext[id.index()] = e;
        top = top.max(e);
    }
    usize::try_from(top)
        .ok()
        .filter(|e| *e as u64 <= crate::limits::MAX_PAST_REACH)
        .ok_or_else(|| {
            bug(format!(
                "past reach {top} over the limit reached the semantics"
            ))
        })
}

/// A robustness pair signal over `0..=H` plus its trailing constants, fused where the two views
/// coincide: ρ_S is `strong` (length n = H + 2); ρ_W equals ρ_S at every index below `split`
/// and is `weak[i − split]` from there. Atoms agree on the whole trace (`split` = H + 1), and a
/// bounded window of width ≤ hi moves the split only by hi, so most operators compute ρ_W on a
/// short tail instead of a second full pass.
#[derive(Clone, Debug)]
struct Rob {
    strong: Vec<f64>,
    split: usize,
    weak: Vec<f64>,
}

impl Rob {
    /// ρ_W over `[from, n)`.
    fn weak_from(&self, from: usize, pool: &mut Pool<f64>) -> Vec<f64> {
        let mut v = pool.fresh();
        if from >= self.split {
            v.extend_from_slice(&self.weak[from - self.split..]);
        } else {
            v.extend_from_slice(&self.strong[from..self.split]);
            v.extend_from_slice(&self.weak);
        }
        v
    }

    /// ρ_W at index `j`, clamped onto the trailing constant.
    fn weak_at(&self, j: usize) -> f64 {
        let j = j.min(self.strong.len().saturating_sub(1));
        if j < self.split {
            self.strong[j]
        } else {
            self.weak
                .get(j - self.split)
                .copied()
                .unwrap_or(f64::INFINITY)
        }
    }

    /// The pair at index `j`, clamped onto the trailing constants.
    fn at(&self, j: usize) -> Robustness {
        let j = j.min(self.strong.len().saturating_sub(1));
        Robustness {
            strong: self.strong.get(j).copied().unwrap_or(f64::NEG_INFINITY),
            weak: self.weak_at(j),
        }
    }

    fn recycle(self, pool: &mut Pool<f64>) {
        pool.give(self.strong);
        pool.give(self.weak);
    }
}

/// Fills a (pooled, empty) buffer with an atom's signal over `0..=H` and its value beyond H,
/// up to the signal length `n`.
type Leaf<'f, T> = dyn Fn(&crate::ir::AtomKind, Vec<T>, usize) -> Result<Vec<T>, Diagnostic> + 'f;

/// `full[split..]`, the part of a ρ_W signal that may differ from ρ_S.
fn tail_of(full: Vec<f64>, split: usize, pool: &mut Pool<f64>) -> Vec<f64> {
    let mut weak = pool.fresh();
    weak.extend_from_slice(&full[split.min(full.len())..]);
    pool.give(full);
    weak
}

/// Evaluates formulas of one arena over one trace. It keeps a few freed signal buffers between
/// calls (memory O(H)), so repeated evaluations do not pay for fresh pages again.
#[derive(Debug)]
pub struct Evaluator<'a> {
    formulas: &'a Formulas,
    regions: &'a [Region],
    samples: &'a Samples,
    /// Atoms' robustness relative to their scale ([`Evaluator::relative`]).
    relative: bool,
    verdict_pool: RefCell<Pool<Verdict>>,
    robustness_pool: RefCell<Pool<f64>>,
}

impl<'a> Evaluator<'a> {
    /// An evaluator over the trace `samples` (y⁰…y^H with H + 1 = `samples.len()`).
    pub fn new(formulas: &'a Formulas, regions: &'a [Region], samples: &'a Samples) -> Self {
        Self {
            formulas,
            regions,
            samples,
            relative: false,
            verdict_pool: RefCell::default(),
            robustness_pool: RefCell::default(),
        }
    }

    /// The same evaluator with every atom's robustness divided by 1 + the magnitude of the
    /// numbers it compares ([`atoms::relative_robustness`]): verdicts are unchanged, and a
    /// robustness of at least −τ means the formula holds when each literal may miss by τ times
    /// its own scale (the re-check of a solver's plan, `synth::recheck`).
    pub fn relative(mut self) -> Self {
        self.relative = true;
        self
    }

    /// The verdict of `root` at every index.
    pub fn verdicts(&self, root: FormulaId) -> Result<Signal<Verdict>, Diagnostic> {
        self.verdicts_of(&[root])?
            .pop()
            .ok_or_else(|| bug("root not evaluated".to_string()))
    }

    /// The verdict signal of each of `roots` (in that order), from one pass over their nodes:
    /// a node shared by several roots is evaluated once.
    pub fn verdicts_of(&self, roots: &[FormulaId]) -> Result<Vec<Signal<Verdict>>, Diagnostic> {
        self.run(roots, &|kind: &crate::ir::AtomKind,
                          mut ext: Vec<Verdict>,
                          n: usize| {
            let t = atoms::truth(kind, self.regions, self.samples)?;
            ext.extend(t.into_iter().map(|b| {
                if b {
                    Verdict::Satisfied
                } else {
                    Verdict::Violated
                }
            }));
            ext.resize(n, Verdict::Undetermined);
            Ok(ext)
        })
    }

    /// The verdict of `root` at index 0.
    pub fn verdict(&self, root: FormulaId) -> Result<Verdict, Diagnostic> {
        Ok(self.verdicts(root)?.at(0))
    }

    /// The robustness pair of `root` at every index.
    pub fn robustness_signal(&self, root: FormulaId) -> Result<Signal<Robustness>, Diagnostic> {
        self.robustness_of(&[root])?
            .pop()
            .ok_or_else(|| bug("root not evaluated".to_string()))
    }

    /// The robustness pair signal of each of `roots` (in that order), from one fused pass over
    /// their nodes: a node shared by several roots is evaluated once.
    pub fn robustness_of(
        &self,
        roots: &[FormulaId],
    ) -> Result<Vec<Signal<Robustness>>, Diagnostic> {
        let robs = self.run_robustness(roots)?;
        Ok(robs
            .into_iter()
            .map(|rob| {
                let ext = (0..rob.strong.len()).map(|j| rob.at(j)).collect();
                self.keep_robustness_buffers(rob);
                Signal {
                    ext,
                    samples: self.samples.len(),
                }
            })
            .collect())
    }

    /// The robustness pair of `root` at index 0.
    pub fn robustness(&self, root: FormulaId) -> Result<Robustness, Diagnostic> {
        let rob = self
            .run_robustness(&[root])?
            .pop()
            .ok_or_else(|| bug("root not evaluated".to_string()))?;
        let r = rob.at(0);
        self.keep_robustness_buffers(rob);
        Ok(r)
    }

    fn keep_robustness_buffers(&self, rob: Rob) {
        if let Ok(mut p) = self.robustness_pool.try_borrow_mut() {
            rob.recycle(&mut p);
        }
    }

    /// The fused robustness pass over the nodes of `roots`: ρ_S over the whole trace for every
    /// node, ρ_W only from the node's split on (see [`Rob`]); one result per root.
    fn run_robustness(&self, roots: &[FormulaId]) -> Result<Vec<Rob>, Diagnostic> {
        let order = self.post_order(roots)?;
        let h1 = self.samples.len();
        let n = h1 + 1 + extension(self.formulas, &order)?;
        let mut uses = self.uses(&order, roots);
        let count = self.formulas.nodes().len();
        let mut sigs: Vec<Option<Rob>> = vec![None; count];
        let mut pool = self
            .robustness_pool
            .try_borrow_mut()
            .map(|mut p| std::mem::take(&mut *p))
            .unwrap_or_default();
        for id in order {
            let kind = self.formulas.kind(id);
            let children = self.formulas.children(id);
            let out = match kind {
                FormulaKind::True | FormulaKind::False => {
                    let v = if matches!(kind, FormulaKind::True) {
                        f64::INFINITY
                    } else {
                        f64::NEG_INFINITY
                    };
                    let mut strong = pool.fresh();
                    strong.resize(n, v);
                    Rob {
                        strong,
                        split: n,
                        weak: pool.fresh(),
                    }
                }
                FormulaKind::Atom(a) => {
                    let kind = &self.formulas.atom(*a).kind;
                    let mut strong = if self.relative {
                        atoms::relative_robustness(kind, self.regions, self.samples)?
                    } else {
                        atoms::robustness(kind, self.regions, self.samples)?
                    };
                    strong.resize(n, f64::NEG_INFINITY);
                    let mut weak = pool.fresh();
                    weak.resize(n - h1, f64::INFINITY);
                    Rob {
                        strong,
                        split: h1,
                        weak,
                    }
                }
                FormulaKind::Not(c) => {
                    let mut r = take(&mut sigs, &mut uses, *c)?;
                    r.strong.iter_mut().for_each(|x| *x = x.neg());
                    r.weak.iter_mut().for_each(|x| *x = x.neg());
                    let split = r.split.min(r.strong.len());
                    r.strong[split..].swap_with_slice(&mut r.weak);
                    r
                }
                FormulaKind::And(cs) | FormulaKind::Or(cs) => {
                    let and = matches!(kind, FormulaKind::And(_));
                    let unit = if and {
                        f64::INFINITY
                    } else {
                        f64::NEG_INFINITY
                    };
                    let kids = cs
                        .iter()
                        .map(|c| borrow(&sigs, *c))
                        .collect::<Result<Vec<_>, _>>()?;
                    let split = kids.iter().map(|k| k.split).min().unwrap_or(n);
                    let mut strong = match kids.first() {
                        Some(k) => pool.copy_of(&k.strong),
                        None => vec![unit; n],
                    };
                    let mut weak = match kids.first() {
                        Some(k) => k.weak_from(split, &mut pool),
                        None => Vec::new(),
                    };
                    for k in kids.iter().skip(1) {
                        combine(&mut strong, &k.strong, and);
                        let kw = k.weak_from(split, &mut pool);
                        combine(&mut weak, &kw, and);
                        pool.give(kw);
                    }
                    Rob {
                        strong,
                        split,
                        weak,
                    }
                }
                FormulaKind::Eventually { interval, body }
                | FormulaKind::Always { interval, body } => {
                    let max = matches!(kind, FormulaKind::Eventually { .. });
                    let k = borrow(&sigs, *body)?;
                    let split = match interval.hi {
                        Bound::Finite(hi) => k.split.saturating_sub(hi as usize),
                        Bound::Unbounded => 0,
                    };
                    let strong = window_of(&k.strong, *interval, max, &mut pool);
                    let mut kw = k.weak_from(split, &mut pool);
                    let weak = match (interval.hi, max) {
                        (Bound::Unbounded, true) => {
                            suffix_in_place(&mut kw, interval.lo as usize, fmax);
                            kw
                        }
                        (Bound::Unbounded, false) => {
                            suffix_in_place(&mut kw, interval.lo as usize, fmin);
                            kw
                        }
                        (Bound::Finite(_), _) => {
                            let weak = window_of(&kw, *interval, max, &mut pool);
                            pool.give(kw);
                            weak
                        }
                    };
                    Rob {
                        strong,
                        split,
                        weak,
                    }
                }
                FormulaKind::Until { lhs, rhs, interval } => {
                    let (k1, k2) = (borrow(&sigs, *lhs)?, borrow(&sigs, *rhs)?);
                    let split = match interval.hi {
                        Bound::Finite(hi) => k1.split.min(k2.split).saturating_sub(hi as usize),
                        Bound::Unbounded => 0,
                    };
                    let strong = until(&k1.strong, &k2.strong, *interval, &mut pool);
                    let (w1, w2) = (
                        k1.weak_from(split, &mut pool),
                        k2.weak_from(split, &mut pool),
                    );
                    let weak = until(&w1, &w2, *interval, &mut pool);
                    pool.give(w1);
                    pool.give(w2);
                    Rob {
                        strong,
                        split,
                        weak,
                    }
                }
                FormulaKind::Once { interval, body }
                | FormulaKind::Historically { interval, body } => {
                    let max = matches!(kind, FormulaKind::Once { .. });
                    let k = borrow(&sigs, *body)?;
                    let strong = past_window_of(&k.strong, *interval, max, &mut pool);
                    let kw = k.weak_from(0, &mut pool);
                    let full = past_window_of(&kw, *interval, max, &mut pool);
                    pool.give(kw);
                    let weak = tail_of(full, k.split, &mut pool);
                    Rob {
                        strong,
                        split: k.split,
                        weak,
                    }
                }
                FormulaKind::Since { lhs, rhs, interval } => {
                    let (k1, k2) = (borrow(&sigs, *lhs)?, borrow(&sigs, *rhs)?);
                    let split = k1.split.min(k2.split);
                    let strong = since(&k1.strong, &k2.strong, *interval, &mut pool);
                    let (w1, w2) = (k1.weak_from(0, &mut pool), k2.weak_from(0, &mut pool));
                    let full = since(&w1, &w2, *interval, &mut pool);
                    pool.give(w1);
                    pool.give(w2);
                    let weak = tail_of(full, split, &mut pool);
                    Rob {
                        strong,
                        split,
                        weak,
                    }
                }
                FormulaKind::Service(_) => {
                    return Err(bug("`service` reached the semantics unexpanded".to_string()));
                }
            };
            if !matches!(kind, FormulaKind::Not(_)) {
                for c in children {
                    uses[c.index()] = uses[c.index()].saturating_sub(1);
                    if uses[c.index()] == 0 {
                        if let Some(r) = sigs[c.index()].take() {
                            r.recycle(&mut pool);
                        }
                    }
                }
            }
            sigs[id.index()] = Some(out);
        }
        let out = roots
            .iter()
            .map(|r| take(&mut sigs, &mut uses, *r))
            .collect::<Result<Vec<_>, _>>();
        for r in sigs.into_iter().flatten() {
            r.recycle(&mut pool);
        }
        if let Ok(mut p) = self.robustness_pool.try_borrow_mut() {
            *p = pool;
        }
        out
    }

    /// How many times each node of `order` is read: once per parent in `order`, plus once per
    /// occurrence in `roots`, so that a root's signal outlives its last parent.
    fn uses(&self, order: &[FormulaId], roots: &[FormulaId]) -> Vec<usize> {
        let mut uses = vec![0usize; self.formulas.nodes().len()];
        for id in order {
            for c in self.formulas.children(*id) {
                uses[c.index()] += 1;
            }
        }
        for r in roots {
            uses[r.index()] += 1;
        }
        uses
    }

    fn run<T: Value>(
        &self,
        roots: &[FormulaId],
        leaf: &Leaf<'_, T>,
    ) -> Result<Vec<Signal<T>>, Diagnostic> {
        let order = self.post_order(roots)?;
        let n = self.samples.len() + 1 + extension(self.formulas, &order)?;
        let count = self.formulas.nodes().len();
        let mut uses = self.uses(&order, roots);
        let mut sigs: Vec<Option<Vec<T>>> = vec![None; count];
        let mut pool = T::pool(self)
            .try_borrow_mut()
            .map(|mut p| std::mem::take(&mut *p))
            .unwrap_or_default();
        for id in order {
            let kind = self.formulas.kind(id);
            let children = self.formulas.children(id);
            let out: Vec<T> = match kind {
                FormulaKind::True => vec![T::TOP; n],
                FormulaKind::False => vec![T::BOT; n],
                FormulaKind::Atom(a) => leaf(&self.formulas.atom(*a).kind, pool.copy_of(&[]), n)?,
                FormulaKind::Not(c) => {
                    let mut v = take(&mut sigs, &mut uses, *c)?;
                    v.iter_mut().for_each(|x| *x = x.neg());
                    v
                }
                FormulaKind::And(cs) | FormulaKind::Or(cs) => {
                    let and = matches!(kind, FormulaKind::And(_));
                    let mut acc = match cs.first() {
                        Some(c) => pool.copy_of(borrow(&sigs, *c)?),
                        None => vec![if and { T::TOP } else { T::BOT }; n],
                    };
                    for c in cs.iter().skip(1) {
                        combine(&mut acc, borrow(&sigs, *c)?, and);
                    }
                    acc
                }
                FormulaKind::Eventually { interval, body } => {
                    window_of(borrow(&sigs, *body)?, *interval, true, &mut pool)
                }
                FormulaKind::Always { interval, body } => {
                    window_of(borrow(&sigs, *body)?, *interval, false, &mut pool)
                }
                FormulaKind::Until { lhs, rhs, interval } => until(
                    borrow(&sigs, *lhs)?,
                    borrow(&sigs, *rhs)?,
                    *interval,
                    &mut pool,
                ),
                FormulaKind::Once { interval, body } => {
                    past_window_of(borrow(&sigs, *body)?, *interval, true, &mut pool)
                }
                FormulaKind::Historically { interval, body } => {
                    past_window_of(borrow(&sigs, *body)?, *interval, false, &mut pool)
                }
                FormulaKind::Since { lhs, rhs, interval } => since(
                    borrow(&sigs, *lhs)?,
                    borrow(&sigs, *rhs)?,
                    *interval,
                    &mut pool,
                ),
                FormulaKind::Service(_) => {
                    return Err(bug("`service` reached the semantics unexpanded".to_string()));
                }
            };
            if !matches!(kind, FormulaKind::Not(_)) {
                for c in children {
                    release(&mut sigs, &mut uses, c, &mut pool);
                }
            }
            sigs[id.index()] = Some(out);
        }
        let out = roots
            .iter()
            .map(|r| {
                take(&mut sigs, &mut uses, *r).map(|ext| Signal {
                    ext,
                    samples: self.samples.len(),
                })
            })
            .collect::<Result<Vec<_>, _>>();
        for v in sigs.into_iter().flatten() {
            pool.give(v);
        }
        if let Ok(mut p) = T::pool(self).try_borrow_mut() {
            *p = pool;
        }
        out
    }

    /// Nodes reachable from `roots`, children before parents, each once
    /// ([`Formulas::post_order`]; an operand on a cycle shows as "evaluated out of order").
    fn post_order(&self, roots: &[FormulaId]) -> Result<Vec<FormulaId>, Diagnostic> {
        if let Some(r) = roots
            .iter()
            .find(|r| r.index() >= self.formulas.nodes().len())
        {
            return Err(bug(format!("formula {r:?} out of range")));
        }
        Ok(self.formulas.post_order(roots))
    }
}

fn borrow<S>(sigs: &[Option<S>], c: FormulaId) -> Result<&S, Diagnostic> {
    sigs[c.index()]
        .as_ref()
        .ok_or_else(|| bug(format!("child {c:?} evaluated out of order")))
}

/// Takes the child's signal, moving it when this is its last use.
fn take<S: Clone>(
    sigs: &mut [Option<S>],
    uses: &mut [usize],
    c: FormulaId,
) -> Result<S, Diagnostic> {
    uses[c.index()] = uses[c.index()].saturating_sub(1);
    let slot = &mut sigs[c.index()];
    let v = if uses[c.index()] == 0 {
        slot.take()
    } else {
        slot.clone()
    };
    v.ok_or_else(|| bug(format!("child {c:?} evaluated out of order")))
}

/// `acc ← acc ∧ b` (`and`) or `acc ← acc ∨ b` elementwise, the branch hoisted out of the loop.
fn combine<T: Value>(acc: &mut [T], b: &[T], and: bool) {
    if and {
        acc.iter_mut().zip(b).for_each(|(a, b)| *a = a.meet(*b));
    } else {
        acc.iter_mut().zip(b).for_each(|(a, b)| *a = a.join(*b));
    }
}

fn release<T: Copy>(
    sigs: &mut [Option<Vec<T>>],
    uses: &mut [usize],
    c: FormulaId,
    pool: &mut Pool<T>,
) {
    uses[c.index()] = uses[c.index()].saturating_sub(1);
    if uses[c.index()] == 0 {
        if let Some(v) = sigs[c.index()].take() {
            pool.give(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::Span;
    use crate::ir::{AtomKind, Cmp, Origin, SignalId, SignalRef};

    use Verdict::{Satisfied as S, Undetermined as U, Violated as V};

    struct Fx {
        f: Formulas,
        s: Samples,
    }

    impl Fx {
        fn new(xs: &[f64]) -> Self {
            let mut s = Samples::new(xs.len());
            s.insert(SignalRef::Plain(SignalId(0)), xs.to_vec())
                .unwrap();
            Self {
                f: Formulas::new(),
                s,
            }
        }

        fn atom(&mut self, cmp: Cmp, rhs: f64) -> FormulaId {
            let a = self.f.add_atom(
                AtomKind::Linear {
                    terms: vec![(SignalRef::Plain(SignalId(0)), 1.0)],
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

        fn always(&mut self, interval: Interval, body: FormulaId) -> FormulaId {
            self.node(FormulaKind::Always { interval, body })
        }

        fn eventually(&mut self, interval: Interval, body: FormulaId) -> FormulaId {
            self.node(FormulaKind::Eventually { interval, body })
        }

        fn verdicts(&self, id: FormulaId) -> Vec<Verdict> {
            let sig = Evaluator::new(&self.f, &[], &self.s).verdicts(id).unwrap();
            let mut v = sig.values().to_vec();
            v.push(sig.beyond());
            v
        }

        fn rob(&self, id: FormulaId) -> Robustness {
            Evaluator::new(&self.f, &[], &self.s)
                .robustness(id)
                .unwrap()
        }
    }

    #[test]
    fn paper_example_always_over_a_short_trace() {
        let mut fx = Fx::new(&[1.0, 1.0, 1.0, 1.0]);
        let p = fx.atom(Cmp::Gt, 0.0);
        let g = fx.always(Interval::bounded(0, 5), p);
        assert_eq!(
            fx.verdicts(g)[0],
            U,
            "cannot be strongly satisfied on y^0:3"
        );
        let r = fx.rob(g);
        assert_eq!((r.strong, r.weak), (f64::NEG_INFINITY, 1.0));
        let mut fx = Fx::new(&[1.0, 1.0, -1.0, 1.0]);
        let p = fx.atom(Cmp::Gt, 0.0);
        let g = fx.always(Interval::bounded(0, 5), p);
        assert_eq!(fx.verdicts(g)[0], V, "can be strongly violated on y^0:3");
        assert_eq!(fx.rob(g).weak, -1.0);
    }

    #[test]
    fn point_intervals() {
        let mut fx = Fx::new(&[-1.0, -1.0, 2.0]);
        let p = fx.atom(Cmp::Gt, 0.0);
        let f00 = fx.eventually(Interval::bounded(0, 0), p);
        let g00 = fx.always(Interval::bounded(0, 0), p);
        let f22 = fx.eventually(Interval::bounded(2, 2), p);
        assert_eq!(fx.verdicts(f00), [V, V, S, U]);
        assert_eq!(fx.verdicts(g00), [V, V, S, U]);
        assert_eq!(fx.verdicts(f22), [S, U, U, U]);
        assert_eq!(fx.rob(f22).strong, 2.0);
    }

    #[test]
    fn one_sample_traces() {
        let mut fx = Fx::new(&[0.0]);
        let gt = fx.atom(Cmp::Gt, 0.0);
        let ge = fx.atom(Cmp::Ge, 0.0);
        assert_eq!(fx.verdicts(gt), [V, U]);
        assert_eq!(fx.verdicts(ge), [S, U]);
        let f = fx.eventually(Interval::bounded(0, 3), gt);
        let g = fx.always(Interval::bounded(0, 3), ge);
        let g0 = fx.always(Interval::bounded(0, 0), ge);
        assert_eq!(fx.verdicts(f)[0], U);
        assert_eq!(fx.verdicts(g)[0], U);
        assert_eq!(fx.verdicts(g0)[0], S);
        let r = fx.rob(ge);
        assert_eq!(
            (r.strong, r.weak),
            (0.0, 0.0),
            "a tie: the sign decides nothing"
        );
    }

    #[test]
    fn until_with_a_positive_lower_bound() {
        let mut fx = Fx::new(&[1.0, 1.0, 3.0, 0.0, 3.0]);
        let pos = fx.atom(Cmp::Gt, 0.0);
        let big = fx.atom(Cmp::Gt, 2.0);
        let u = fx.node(FormulaKind::Until {
            lhs: pos,
            rhs: big,
            interval: Interval::bounded(2, 3),
        });
        let v = fx.verdicts(u);
        assert_eq!(v[0], S, "witness at 2, lhs on [0,2)");
        assert_eq!(v[1], V, "witnesses 3 (not big) and 4 (lhs fails at 3)");
        assert_eq!(v[2], V, "window [4,5]: lhs fails at 3 before every witness");
        assert_eq!(v[3], V, "lhs fails at 3 itself");
        assert_eq!(v[4], U);
        assert_eq!(fx.rob(u).strong, 1.0);
    }

    #[test]
    fn unbounded_operators() {
        let mut fx = Fx::new(&[1.0, 1.0, -1.0]);
        let p = fx.atom(Cmp::Gt, 0.0);
        let n = fx.atom(Cmp::Lt, 0.0);
        let g = fx.always(Interval::unbounded(0), p);
        let f = fx.eventually(Interval::unbounded(0), n);
        let f1 = fx.eventually(Interval::unbounded(1), p);
        let not_n = fx.node(FormulaKind::Not(n));
        let g1 = fx.always(Interval::unbounded(0), not_n);
        let u = fx.node(FormulaKind::Until {
            lhs: p,
            rhs: n,
            interval: Interval::unbounded(0),
        });
        assert_eq!(fx.verdicts(g), [V, V, V, U]);
        assert_eq!(fx.verdicts(f), [S, S, S, U]);
        assert_eq!(fx.verdicts(f1), [S, U, U, U]);
        assert_eq!(fx.verdicts(g1), [V, V, V, U]);
        assert_eq!(fx.verdicts(u), [S, S, S, U]);
        let r = fx.rob(g);
        assert_eq!((r.strong, r.weak), (f64::NEG_INFINITY, -1.0));
    }

    #[test]
    fn ties_at_thresholds_reach_formulas() {
        let mut fx = Fx::new(&[0.0, 0.0]);
        let gt = fx.atom(Cmp::Gt, 0.0);
        let ge = fx.atom(Cmp::Ge, 0.0);
        let g_gt = fx.always(Interval::bounded(0, 1), gt);
        let g_ge = fx.always(Interval::bounded(0, 1), ge);
        assert_eq!(fx.verdicts(g_gt)[0], V);
        assert_eq!(fx.verdicts(g_ge)[0], S);
        assert_eq!(fx.rob(g_gt).weak, 0.0);
    }

    #[test]
    fn windows_agree_with_brute_force() {
        let vals = [S, V, U, V, S, U, U, V, S, S, V];
        let cases = [
            (0, Some(0)),
            (0, Some(2)),
            (1, Some(3)),
            (2, None),
            (9, Some(12)),
            (0, Some(40)),
            (3, Some(4)),
        ];
        for max in [true, false] {
            for (lo, hi) in cases {
                let fast = window(&vals, lo, hi, max, &mut Pool::default());
                let last = vals.len() - 1;
                let brute: Vec<Verdict> = (0..vals.len())
                    .map(|j| {
                        let l = (j + lo).min(last);
                        let r = hi.map_or(last, |h| (j + h).min(last));
                        let w = vals[l..=r].iter().copied();
                        if max { w.max() } else { w.min() }.unwrap()
                    })
                    .collect();
                assert_eq!(fast, brute, "lo {lo} hi {hi:?} max {max}");
            }
        }
    }

    #[test]
    fn chunked_f64_windows_agree_with_naive_min_max() {
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut sig: Vec<f64> = (0..2 * CHUNK + 777)
            .map(|_| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (state >> 40) as f64 - 8_388_608.0
            })
            .collect();
        sig.push(f64::NEG_INFINITY);
        let last = sig.len() - 1;
        let cases = [
            (0, Some(0)),
            (0, Some(20)),
            (5, Some(6)),
            (0, Some(CHUNK - 1)),
            (3, Some(CHUNK + 10)),
            (100, Some(last - 50)),
            (last + 5, Some(last + 9)),
            (0, Some(10 * last)),
            (7, None),
        ];
        let mut pool = Pool::default();
        for max in [true, false] {
            for (lo, hi) in cases {
                let fast = window(&sig, lo, hi, max, &mut pool);
                assert_eq!(fast.len(), sig.len());
                for j in (0..sig.len()).step_by(13).chain(last - 40..=last) {
                    let l = (j + lo).min(last);
                    let r = hi.map_or(last, |h| (j + h).min(last));
                    let w = sig[l..=r].iter().copied();
                    let naive = if max {
                        w.fold(f64::NEG_INFINITY, f64::max)
                    } else {
                        w.fold(f64::INFINITY, f64::min)
                    };
                    assert_eq!(fast[j], naive, "j {j} lo {lo} hi {hi:?} max {max}");
                }
                pool.give(fast);
            }
        }
    }

    #[test]
    fn fused_robustness_equals_the_pair_at_every_index() {
        let xs: Vec<f64> = (0..40).map(|k| ((k * 7) % 11) as f64 - 5.0).collect();
        let mut fx = Fx::new(&xs);
        let p = fx.atom(Cmp::Gt, 0.0);
        let q = fx.atom(Cmp::Lt, 2.0);
        let f = fx.eventually(Interval::bounded(1, 4), p);
        let nq = fx.node(FormulaKind::Not(q));
        let g = fx.always(Interval::bounded(0, 3), nq);
        let and = fx.node(FormulaKind::And(vec![f, g, p]));
        let u = fx.node(FormulaKind::Until {
            lhs: and,
            rhs: q,
            interval: Interval::bounded(2, 6),
        });
        let root = fx.node(FormulaKind::Or(vec![u, nq]));
        let ev = Evaluator::new(&fx.f, &[], &fx.s);
        let sig = ev.robustness_signal(root).unwrap();
        let verdicts = ev.verdicts(root).unwrap();
        for j in 0..=xs.len() {
            let r = sig.at(j);
            assert!(r.strong <= r.weak, "ρ_S ≤ ρ_W at {j}");
            let v = verdicts.at(j);
            if r.strong > 0.0 {
                assert_eq!(v, S, "ρ_S > 0 at {j}");
            }
            if r.weak < 0.0 {
                assert_eq!(v, V, "ρ_W < 0 at {j}");
            }
        }
        assert_eq!(sig.at(0), ev.robustness(root).unwrap());
    }

    #[test]
    fn service_is_an_internal_error() {
        let mut fx = Fx::new(&[0.0]);
        let s = fx.node(FormulaKind::Service(crate::ir::ServiceForm::Strict));
        let err = Evaluator::new(&fx.f, &[], &fx.s).verdict(s).unwrap_err();
        assert_eq!(err.code, crate::diag::codes::E0000_BUG);
    }
}
