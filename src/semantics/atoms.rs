//! Numeric evaluation of atomic propositions on sampled signals.
//!
//! Consumes: an [`ir::AtomKind`](crate::ir::AtomKind), the mission's regions and a [`Samples`]
//! table (one column per [`SignalRef`]). Produces, per sample index, the atom's Boolean value and
//! its space robustness ρ, with `ρ > 0 ⇒ true` and `ρ < 0 ⇒ false`. At `ρ = 0` the Boolean value
//! is decided by the comparison itself: non-strict comparisons (`<=`, `>=`, region membership of
//! the closed region, `dist <= d`) are true, strict ones (`<`, `>`) false.

use std::collections::BTreeMap;
use std::sync::Arc;

use crate::diag::{Diagnostic, codes};
use crate::ir::{AtomKind, Cmp, PosRef, Region, RegionKind, SignalRef};

/// Sampled values of the scalar signals a set of atoms reads: y⁰…y^H, column by column.
#[derive(Clone, Debug, Default)]
pub struct Samples {
    len: usize,
    /// Shared, so a prefix costs no copy; each holds at least `len` values.
    columns: BTreeMap<SignalRef, Arc<Vec<f64>>>,
}

impl PartialEq for Samples {
    /// The same length and the same visible values, column by column.
    fn eq(&self, other: &Samples) -> bool {
        self.len == other.len
            && self.columns.len() == other.columns.len()
            && self
                .columns
                .keys()
                .all(|k| self.column(*k) == other.column(*k))
    }
}

impl Samples {
    /// An empty table of `len` samples (indices `0..len`).
    pub fn new(len: usize) -> Self {
        Self {
            len,
            columns: BTreeMap::new(),
        }
    }

    /// Number of samples H + 1.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there is no sample.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Sets the column of `signal`; fails when its length differs from [`Samples::len`].
    pub fn insert(&mut self, signal: SignalRef, values: Vec<f64>) -> Result<(), Diagnostic> {
        self.insert_shared(signal, Arc::new(values))
    }

    /// [`Samples::insert`] of a column shared with its owner (a trace's column: no copy).
    pub fn insert_shared(
        &mut self,
        signal: SignalRef,
        values: Arc<Vec<f64>>,
    ) -> Result<(), Diagnostic> {
        if values.len() != self.len {
            return Err(bug(format!(
                "column of length {} in a table of {} samples",
                values.len(),
                self.len
            )));
        }
        self.columns.insert(signal, values);
        Ok(())
    }

    /// The column of `signal`, if present.
    pub fn column(&self, signal: SignalRef) -> Option<&[f64]> {
        self.columns
            .get(&signal)
            .map(|v| &v[..self.len.min(v.len())])
    }

    /// The first `len` samples only (the prefix y⁰…y^{len−1}); shares the columns, no copy.
    pub fn prefix(&self, len: usize) -> Samples {
        Samples {
            len: len.min(self.len),
            columns: self.columns.clone(),
        }
    }

    fn need(&self, signal: SignalRef) -> Result<&[f64], Diagnostic> {
        self.column(signal)
            .ok_or_else(|| bug(format!("no samples for signal {signal:?}")))
    }

    fn point(
        &self,
        pos: PosRef,
        axes: impl Iterator<Item = usize>,
    ) -> Result<Vec<&[f64]>, Diagnostic> {
        axes.map(|k| self.need(component(pos, k))).collect()
    }
}

/// The scalar signal holding output component `k` of the point `pos`.
pub fn component(pos: PosRef, k: usize) -> SignalRef {
    match pos {
        PosRef::Relay => SignalRef::Relay(k),
        PosRef::Est(e) => SignalRef::Est(e, k),
        PosRef::True(e) => SignalRef::True(e, k),
    }
}

/// Every scalar signal the atom reads, ascending.
pub fn signals_of(kind: &AtomKind, regions: &[Region]) -> Vec<SignalRef> {
    let mut out: Vec<SignalRef> = match kind {
        AtomKind::Linear { terms, .. } => terms.iter().map(|(s, _)| *s).collect(),
        AtomKind::InRegion { pos, region } | AtomKind::Outside { pos, region } => {
            let dim = regions.get(region.index()).map_or(0, Region::dim);
            (0..dim).map(|k| component(*pos, k)).collect()
        }
        AtomKind::Dist { a, b, axes, .. } => axes
            .iter()
            .flat_map(|k| [component(*a, *k), component(*b, *k)])
            .collect(),
    };
    out.sort();
    out.dedup();
    out
}

pub(crate) fn bug(what: String) -> Diagnostic {
    Diagnostic::error(codes::E0000_BUG, format!("internal error: {what}"))
        .with_help("this is a bug in mtlc; please report it with the mission and the trace")
}

fn compare(lhs: f64, cmp: Cmp, rhs: f64) -> bool {
    match cmp {
        Cmp::Lt => lhs < rhs,
        Cmp::Le => lhs <= rhs,
        Cmp::Gt => lhs > rhs,
        Cmp::Ge => lhs >= rhs,
    }
}

fn margin(lhs: f64, cmp: Cmp, rhs: f64) -> f64 {
    match cmp {
        Cmp::Lt | Cmp::Le => rhs - lhs,
        Cmp::Gt | Cmp::Ge => lhs - rhs,
    }
}

/// The quantity an atom compares, per sample, and how it is turned into a verdict.
enum Measure {
    /// `value ⋈ rhs`.
    Compare(Vec<f64>, Cmp, f64),
    /// Signed distance to the closed set (≥ 0 inside), true iff ≥ 0; for `outside` the negated
    /// distance to the region.
    Inside(Vec<f64>),
}

fn measure(kind: &AtomKind, regions: &[Region], s: &Samples) -> Result<Measure, Diagnostic> {
    let n = s.len();
    match kind {
        AtomKind::Linear { terms, cmp, rhs } => {
            let mut lhs = vec![0.0; n];
            for (sig, c) in terms {
                let col = s.need(*sig)?;
                for (acc, v) in lhs.iter_mut().zip(col) {
                    *acc += c * v;
                }
            }
            Ok(Measure::Compare(lhs, *cmp, *rhs))
        }
        AtomKind::Dist {
            a,
            b,
            axes,
            cmp,
            bound,
        } => {
            let pa = s.point(*a, axes.iter().copied())?;
            let pb = s.point(*b, axes.iter().copied())?;
            let mut sq = vec![0.0; n];
            for (ca, cb) in pa.iter().zip(&pb) {
                for ((acc, x), y) in sq.iter_mut().zip(*ca).zip(*cb) {
                    let d = x - y;
                    *acc += d * d;
                }
            }
            let d = sq.into_iter().map(f64::sqrt).collect();
            Ok(Measure::Compare(d, *cmp, *bound))
        }
        AtomKind::InRegion { pos, region } | AtomKind::Outside { pos, region } => {
            let r = regions
                .get(region.index())
                .ok_or_else(|| bug(format!("region {region:?} out of range")))?;
            let p = s.point(*pos, 0..r.dim())?;
            let mut d = signed_distance(&r.kind, &p, n);
            if matches!(kind, AtomKind::Outside { .. }) {
                // Outside the closed complement's measure is the negated signed distance: ≥ 0
                // exactly off the interior, so the boundary belongs to both.
                d.iter_mut().for_each(|v| *v = -*v);
            }
            Ok(Measure::Inside(d))
        }
    }
}

fn signed_distance(kind: &RegionKind, p: &[&[f64]], n: usize) -> Vec<f64> {
    match kind {
        RegionKind::Box { lo, hi } => {
            let mut out = vec![f64::INFINITY; n];
            for (k, col) in p.iter().enumerate() {
                for (o, y) in out.iter_mut().zip(*col) {
                    *o = o.min(y - lo[k]).min(hi[k] - y);
                }
            }
            out
        }
        RegionKind::Ball { center, radius } => {
            let mut sq = vec![0.0; n];
            for (k, col) in p.iter().enumerate() {
                for (o, y) in sq.iter_mut().zip(*col) {
                    let d = y - center[k];
                    *o += d * d;
                }
            }
            sq.into_iter().map(|q| radius - q.sqrt()).collect()
        }
        RegionKind::Polytope { h, rhs } => {
            let mut out = vec![f64::INFINITY; n];
            for row in 0..h.nrows() {
                let norm = h.row(row).norm();
                let mut hy = vec![0.0; n];
                for (k, col) in p.iter().enumerate() {
                    let c = h[(row, k)];
                    for (o, y) in hy.iter_mut().zip(*col) {
                        *o += c * y;
                    }
                }
                for (o, v) in out.iter_mut().zip(hy) {
                    let slack = rhs[row] - v;
                    let term = if norm > 0.0 {
                        slack / norm
                    } else if slack >= 0.0 {
                        f64::INFINITY
                    } else {
                        f64::NEG_INFINITY
                    };
                    *o = o.min(term);
                }
            }
            out
        }
    }
}

/// The atom's Boolean value at every sample index.
pub fn truth(kind: &AtomKind, regions: &[Region], s: &Samples) -> Result<Vec<bool>, Diagnostic> {
    Ok(match measure(kind, regions, s)? {
        Measure::Compare(v, cmp, rhs) => v.into_iter().map(|x| compare(x, cmp, rhs)).collect(),
        Measure::Inside(v) => v.into_iter().map(|x| x >= 0.0).collect(),
    })
}

/// The atom's space robustness at every sample index.
pub fn robustness(
    kind: &AtomKind,
    regions: &[Region],
    s: &Samples,
) -> Result<Vec<f64>, Diagnostic> {
    Ok(match measure(kind, regions, s)? {
        Measure::Compare(v, cmp, rhs) => v.into_iter().map(|x| margin(x, cmp, rhs)).collect(),
        Measure::Inside(v) => v,
    })
}

/// Tolerance of reading a literal off a trace, relative to the data's scale ([`holds_within`]):
/// the re-checks of plans and runs (`synth::recheck`), and, for plans encoded exactly
/// (`MarginScope::Complements`), the closed loop's reading of its recorded history and its
/// service test. Solvers meet constraints only to their tolerance, so a plan on a region's
/// boundary can miss it by 1e-12, and by 1e-9 when its outputs are 1e3.
pub const CHECK_TOL: f64 = 1e-6;

/// Whether a literal of robustness `rho`, comparing numbers of magnitude `scale` ([`scale`]),
/// holds within `tol` relative to that scale: ρ ≥ −tol · (1 + s), the way solvers define a
/// row's feasibility. The 1 is the absolute floor: a miss of at most `tol` always passes. The
/// one rule of every tolerant reading ([`CHECK_TOL`]); a relative robustness ρ / (1 + s)
/// ([`relative_robustness`]) is read with `scale` 0.
pub fn holds_within(rho: f64, scale: f64, tol: f64) -> bool {
    rho >= -tol * (1.0 + scale)
}

/// |v|, and 0 for a non-finite bound.
fn fin(v: f64) -> f64 {
    if v.is_finite() { v.abs() } else { 0.0 }
}

/// The [`scale`] of a distance atom ‖a − b‖ ⋈ `bound` at one sample, from the pairs (aₖ, bₖ) of
/// its axes: ‖(|aₖ| + |bₖ|)ₖ‖₂ + |bound|.
pub fn dist_scale(pairs: impl IntoIterator<Item = (f64, f64)>, bound: f64) -> f64 {
    pairs
        .into_iter()
        .map(|(a, b)| (fin(a) + fin(b)).powi(2))
        .sum::<f64>()
        .sqrt()
        + fin(bound)
}

/// The magnitude of the numbers the atom compares at every sample index: for `Σ cₖ sₖ ⋈ rhs`
/// it is |rhs| + Σ |cₖ sₖ|, the scale by which solvers measure a row's violation (a row is
/// feasible when its residual is at most tol · (1 + |rhs| + Σ |aᵢ xᵢ|)); for a region the same
/// sum for the face its signed distance is taken at (a box's |yₖ| + |boundₖ|, a polytope's row
/// divided by its norm like the distance), for a ball and a distance the point's and the
/// centre's magnitudes plus the radius. Non-finite bounds contribute nothing. Always ≥ 0.
pub fn scale(kind: &AtomKind, regions: &[Region], s: &Samples) -> Result<Vec<f64>, Diagnostic> {
    let n = s.len();
    let mut out = vec![0.0; n];
    match kind {
        AtomKind::Linear { terms, rhs, .. } => {
            out.iter_mut().for_each(|o| *o = fin(*rhs));
            for (sig, c) in terms {
                for (o, v) in out.iter_mut().zip(s.need(*sig)?) {
                    *o += fin(c * v);
                }
            }
        }
        AtomKind::Dist {
            a, b, axes, bound, ..
        } => {
            let pa = s.point(*a, axes.iter().copied())?;
            let pb = s.point(*b, axes.iter().copied())?;
            for (t, o) in out.iter_mut().enumerate() {
                *o = dist_scale(pa.iter().zip(&pb).map(|(ca, cb)| (ca[t], cb[t])), *bound);
            }
        }
        AtomKind::InRegion { pos, region } | AtomKind::Outside { pos, region } => {
            let r = regions
                .get(region.index())
                .ok_or_else(|| bug(format!("region {region:?} out of range")))?;
            let p = s.point(*pos, 0..r.dim())?;
            match &r.kind {
                RegionKind::Box { lo, hi } => {
                    // The face the signed distance is taken at (the smallest slack) decides.
                    let mut slack = vec![f64::INFINITY; n];
                    for (k, col) in p.iter().enumerate() {
                        for ((o, best), y) in out.iter_mut().zip(&mut slack).zip(*col) {
                            for (d, b) in [(y - lo[k], lo[k]), (hi[k] - y, hi[k])] {
                                if d < *best {
                                    *best = d;
                                    *o = fin(*y) + fin(b);
                                }
                            }
                        }
                    }
                }
                RegionKind::Ball { center, radius } => {
                    for (k, col) in p.iter().enumerate() {
                        for (o, y) in out.iter_mut().zip(*col) {
                            let m = fin(*y) + fin(center[k]);
                            *o += m * m;
                        }
                    }
                    out.iter_mut().for_each(|o| *o = o.sqrt() + fin(*radius));
                }
                RegionKind::Polytope { h, rhs } => {
                    // The row the signed distance is taken at (the smallest slack) decides.
                    let mut slack = vec![f64::INFINITY; n];
                    for row in 0..h.nrows() {
                        let norm = h.row(row).norm();
                        if norm == 0.0 || !norm.is_finite() {
                            continue;
                        }
                        let mut hy = vec![0.0; n];
                        let mut sum = vec![fin(rhs[row]); n];
                        for (k, col) in p.iter().enumerate() {
                            let c = h[(row, k)];
                            for ((v, acc), y) in hy.iter_mut().zip(&mut sum).zip(*col) {
                                *v += c * y;
                                *acc += fin(c * y);
                            }
                        }
                        for (((o, best), v), a) in out.iter_mut().zip(&mut slack).zip(hy).zip(sum) {
                            let d = (rhs[row] - v) / norm;
                            if d < *best {
                                *best = d;
                                *o = a / norm;
                            }
                        }
                    }
                }
            }
        }
    }
    Ok(out)
}

/// The atom's robustness relative to its scale, ρ / (1 + [`scale`]), at every sample index:
/// the same sign as [`robustness`] (so the same verdicts), in units of the numbers compared. A
/// formula's robustness computed from these is at least −τ exactly when the formula holds
/// with every literal relaxed by τ · (1 + its own scale), the per-row tolerance of a solver.
pub fn relative_robustness(
    kind: &AtomKind,
    regions: &[Region],
    s: &Samples,
) -> Result<Vec<f64>, Diagnostic> {
    let mut rho = robustness(kind, regions, s)?;
    for (r, sc) in rho.iter_mut().zip(scale(kind, regions, s)?) {
        if sc.is_finite() {
            *r /= 1.0 + sc;
        }
    }
    Ok(rho)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::Span;
    use crate::ir::{ExplorerId, Spanned};
    use nalgebra::{DMatrix, DVector};

    fn region(kind: RegionKind) -> Region {
        Region {
            name: Spanned::new("r".to_string(), Span::default()),
            kind,
            span: Span::default(),
        }
    }

    fn relay_xy(xs: &[f64], ys: &[f64]) -> Samples {
        let mut s = Samples::new(xs.len());
        s.insert(SignalRef::Relay(0), xs.to_vec()).unwrap();
        s.insert(SignalRef::Relay(1), ys.to_vec()).unwrap();
        s
    }

    #[test]
    fn strict_and_non_strict_differ_at_ties() {
        let s = relay_xy(&[-1.0, 0.0, 1.0], &[0.0; 3]);
        let atom = |cmp| AtomKind::Linear {
            terms: vec![(SignalRef::Relay(0), 1.0)],
            cmp,
            rhs: 0.0,
        };
        assert_eq!(
            truth(&atom(Cmp::Gt), &[], &s).unwrap(),
            [false, false, true]
        );
        assert_eq!(truth(&atom(Cmp::Ge), &[], &s).unwrap(), [false, true, true]);
        assert_eq!(
            truth(&atom(Cmp::Lt), &[], &s).unwrap(),
            [true, false, false]
        );
        assert_eq!(truth(&atom(Cmp::Le), &[], &s).unwrap(), [true, true, false]);
        assert_eq!(
            robustness(&atom(Cmp::Le), &[], &s).unwrap(),
            [1.0, 0.0, -1.0]
        );
        assert_eq!(
            robustness(&atom(Cmp::Gt), &[], &s).unwrap(),
            [-1.0, 0.0, 1.0]
        );
    }

    #[test]
    fn scale_is_the_size_of_the_numbers_compared() {
        let s = relay_xy(&[-3.0, 0.5, 1e6], &[0.0; 3]);
        let atom = AtomKind::Linear {
            terms: vec![(SignalRef::Relay(0), 2.0)],
            cmp: Cmp::Le,
            rhs: -1.0,
        };
        assert_eq!(scale(&atom, &[], &s).unwrap(), [7.0, 2.0, 2e6 + 1.0]);
        let rel = relative_robustness(&atom, &[], &s).unwrap();
        assert_eq!(rel, [5.0 / 8.0, -2.0 / 3.0, (-1.0 - 2e6) / (2e6 + 2.0)]);
        // A box's scale is that of the face its signed distance is taken at.
        let b = region(RegionKind::Box {
            lo: DVector::from_vec(vec![10.0, -1.0]),
            hi: DVector::from_vec(vec![20.0, 1.0]),
        });
        let inside = AtomKind::InRegion {
            pos: PosRef::Relay,
            region: crate::ir::RegionId::from_index(0),
        };
        let s = relay_xy(&[11.0, 15.0], &[0.0, 0.5]);
        // Sample 0: the face x = 10 (slack 1, the first of the ties): |11| + |10|; sample 1:
        // the face y = 1 (slack 0.5): |0.5| + |1|.
        assert_eq!(scale(&inside, &[b], &s).unwrap(), [21.0, 1.5]);
    }

    #[test]
    fn regions_are_closed_with_signed_distance() {
        let s = relay_xy(&[0.5, 1.0, 2.0], &[0.5, 0.5, 0.5]);
        let unit_box = region(RegionKind::Box {
            lo: DVector::from_vec(vec![0.0, 0.0]),
            hi: DVector::from_vec(vec![1.0, 1.0]),
        });
        let ball = region(RegionKind::Ball {
            center: DVector::from_vec(vec![0.0, 0.5]),
            radius: 1.0,
        });
        let poly = region(RegionKind::Polytope {
            h: DMatrix::from_row_slice(1, 2, &[3.0, 4.0]),
            rhs: DVector::from_vec(vec![5.0]),
        });
        let regions = [unit_box, ball, poly];
        let inside = |r: u32| AtomKind::InRegion {
            pos: PosRef::Relay,
            region: crate::ir::RegionId(r),
        };
        assert_eq!(
            truth(&inside(0), &regions, &s).unwrap(),
            [true, true, false]
        );
        assert_eq!(
            robustness(&inside(0), &regions, &s).unwrap(),
            [0.5, 0.0, -1.0]
        );
        assert_eq!(
            truth(&inside(1), &regions, &s).unwrap(),
            [true, true, false]
        );
        assert_eq!(
            robustness(&inside(1), &regions, &s).unwrap(),
            [0.5, 0.0, -1.0]
        );
        let rho = robustness(&inside(2), &regions, &s).unwrap();
        assert!((rho[0] - 0.3).abs() < 1e-12 && rho[1] == 0.0 && (rho[2] + 0.6).abs() < 1e-12);
        assert_eq!(
            truth(&inside(2), &regions, &s).unwrap(),
            [true, true, false]
        );
        // `outside` is the closed complement: the boundary (index 1) is in both, its
        // robustness is the negated signed distance.
        for r in 0..3 {
            let outside = AtomKind::Outside {
                pos: PosRef::Relay,
                region: crate::ir::RegionId(r),
            };
            assert_eq!(
                truth(&outside, &regions, &s).unwrap(),
                [false, true, true],
                "region {r}"
            );
            let neg: Vec<f64> = robustness(&inside(r), &regions, &s)
                .unwrap()
                .iter()
                .map(|v| -v)
                .collect();
            assert_eq!(robustness(&outside, &regions, &s).unwrap(), neg);
        }
    }

    #[test]
    fn distance_on_chosen_axes() {
        let e = ExplorerId(0);
        let mut s = relay_xy(&[0.0, 3.0], &[0.0, 0.0]);
        s.insert(SignalRef::Est(e, 0), vec![0.0, 0.0]).unwrap();
        s.insert(SignalRef::Est(e, 1), vec![4.0, 4.0]).unwrap();
        let dist = |axes: Vec<usize>, cmp| AtomKind::Dist {
            a: PosRef::Relay,
            b: PosRef::Est(e),
            axes,
            cmp,
            bound: 4.0,
        };
        assert_eq!(
            robustness(&dist(vec![0, 1], Cmp::Le), &[], &s).unwrap(),
            [0.0, -1.0]
        );
        assert_eq!(
            truth(&dist(vec![0, 1], Cmp::Le), &[], &s).unwrap(),
            [true, false]
        );
        assert_eq!(
            truth(&dist(vec![0, 1], Cmp::Lt), &[], &s).unwrap(),
            [false, false]
        );
        assert_eq!(
            robustness(&dist(vec![0], Cmp::Ge), &[], &s).unwrap(),
            [-4.0, -1.0]
        );
    }

    #[test]
    fn missing_signal_is_an_internal_error() {
        let s = Samples::new(2);
        let atom = AtomKind::Linear {
            terms: vec![(SignalRef::Relay(0), 1.0)],
            cmp: Cmp::Gt,
            rhs: 0.0,
        };
        let err = truth(&atom, &[], &s).unwrap_err();
        assert_eq!(err.code, codes::E0000_BUG);
        assert!(
            Samples::new(2)
                .insert(SignalRef::Relay(0), vec![1.0])
                .is_err()
        );
    }
}
