//! Atoms at one planned index, as sets of half-spaces or a ball over the relay's output.
//!
//! Consumes: an atom, its polarity and the explorers' estimates at that index. Produces: a
//! [`Pred`] — a known value and robustness (the atom does not read the relay), a conjunction of closed half-spaces
//! (linear atoms, boxes, polytopes, polyhedral inner balls), a disjunction of closed half-spaces
//! (complements; strict comparisons are encoded closed, so a point on the boundary satisfies both
//! an atom and its complement), or a ball (distance atoms, cone encoding).

use std::f64::consts::PI;

use nalgebra::DVector;

use super::DistanceEncoding;
use crate::diag::{Diagnostic, codes};
use crate::ir::{self, AtomKind, Cmp, PosRef, RegionKind, SignalRef};
use crate::semantics::atoms::{self, Samples};

/// Σ a_k y_k ≤ rhs over the relay's output components. `scale` converts robustness into the
/// row's units: the half-space holds with margin r iff Σ a_k y_k + scale·r ≤ rhs (1 for
/// linear atoms and box faces, ‖H_k‖ for a polytope facet, so that r is the checker's
/// robustness; less than the exact value for the approximations of balls).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Half {
    pub(crate) terms: Vec<(usize, f64)>,
    pub(crate) rhs: f64,
    pub(crate) scale: f64,
}

/// An atom at one index.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Pred {
    /// Known value (the atom does not read the relay) and its robustness, as the checker
    /// computes them.
    Known { holds: bool, rho: f64 },
    /// All half-spaces hold (one binary for all).
    Conj(Vec<Half>),
    /// Some half-space holds (one literal per half-space).
    Disj(Vec<Half>),
    /// ‖(y − c)_axes‖₂ ≤ radius; `center` pairs an output component with cₖ.
    Ball {
        center: Vec<(usize, f64)>,
        radius: f64,
    },
}

fn is_upper(cmp: Cmp) -> bool {
    matches!(cmp, Cmp::Lt | Cmp::Le)
}

fn unplannable(atom: &ir::Atom, what: &str) -> Diagnostic {
    Diagnostic::error(
        codes::E0403_UNPLANNABLE,
        format!("this atom reads {what}, which the plan cannot predict"),
    )
    .with_label(atom.span, "read here")
    .with_help(
        "planned specs may read only the relay's output and the explorers' estimates `est(e)`",
    )
}

/// The value and robustness of an atom that does not read the relay's (planned) output, by the
/// checker's own atom semantics on one sample of the estimates (the relay's components, read
/// only by a distance of the relay to itself, are 0 there).
fn known_value(
    m: &ir::Mission,
    atom: &ir::Atom,
    neg: bool,
    est: &[Vec<DVector<f64>>],
    q: usize,
) -> Result<Pred, Diagnostic> {
    let mut s = Samples::new(1);
    for sig in atoms::signals_of(&atom.kind, &m.regions) {
        let v = match sig {
            SignalRef::Relay(_) => 0.0,
            SignalRef::Est(e, k) => est
                .get(e.index())
                .and_then(|v| v.get(q))
                .and_then(|y| y.get(k))
                .copied()
                .ok_or_else(|| super::bug(format!("no estimate `{}`({k})", e.0)))?,
            SignalRef::True(..) => return Err(unplannable(atom, "a true explorer position")),
            SignalRef::Plain(_) => return Err(unplannable(atom, "a plain signal")),
        };
        s.insert(sig, vec![v])?;
    }
    let holds = atoms::truth(&atom.kind, &m.regions, &s)?[0];
    let rho = atoms::robustness(&atom.kind, &m.regions, &s)?[0];
    Ok(if neg {
        Pred::Known {
            holds: !holds,
            rho: -rho,
        }
    } else {
        Pred::Known { holds, rho }
    })
}

/// The point a position reference stands for at the index: `None` for the relay's (variable)
/// output, the estimate otherwise.
fn point<'e>(
    atom: &ir::Atom,
    p: PosRef,
    est: &'e [Vec<DVector<f64>>],
    q: usize,
) -> Result<Option<&'e DVector<f64>>, Diagnostic> {
    match p {
        PosRef::Relay => Ok(None),
        PosRef::Est(e) => est
            .get(e.index())
            .and_then(|v| v.get(q))
            .map(Some)
            .ok_or_else(|| super::bug(format!("no estimate for explorer {} at {q}", e.0))),
        PosRef::True(_) => Err(unplannable(atom, "a true explorer position")),
    }
}

/// The atom `atom` (negated when `neg`) at horizon offset `q`.
pub(crate) fn classify(
    m: &ir::Mission,
    atom: &ir::Atom,
    neg: bool,
    est: &[Vec<DVector<f64>>],
    q: usize,
    distance: DistanceEncoding,
) -> Result<Pred, Diagnostic> {
    match &atom.kind {
        AtomKind::Linear { terms, cmp, rhs } => {
            let mut ys = Vec::new();
            let mut known = 0.0;
            for (s, c) in terms {
                match s {
                    SignalRef::Relay(k) => ys.push((*k, *c)),
                    SignalRef::Est(e, k) => {
                        let v = est
                            .get(e.index())
                            .and_then(|v| v.get(q))
                            .and_then(|y| y.get(*k))
                            .ok_or_else(|| super::bug(format!("no estimate `{}`({k})", e.0)))?;
                        known += c * v;
                    }
                    SignalRef::True(..) => {
                        return Err(unplannable(atom, "a true explorer position"));
                    }
                    SignalRef::Plain(_) => return Err(unplannable(atom, "a plain signal")),
                }
            }
            if ys.is_empty() {
                return known_value(m, atom, neg, est, q);
            }
            let upper = is_upper(*cmp) != neg;
            let sign = if upper { 1.0 } else { -1.0 };
            Ok(Pred::Conj(vec![Half {
                terms: ys.iter().map(|(k, c)| (*k, sign * c)).collect(),
                rhs: sign * (rhs - known),
                scale: 1.0,
            }]))
        }
        AtomKind::InRegion { pos, region } | AtomKind::Outside { pos, region } => {
            let reg = m
                .regions
                .get(region.index())
                .ok_or_else(|| super::bug(format!("region {} out of range", region.0)))?;
            // `outside R` is the closed complement; `!(p in R)` the open one. Both are encoded
            // closed (a boundary point satisfies an atom and its complement), so `outside` is
            // encoded exactly as a negated `in`.
            let outside = matches!(atom.kind, AtomKind::Outside { .. });
            match point(atom, *pos, est, q)? {
                Some(_) => known_value(m, atom, neg, est, q),
                None => Ok(region_pred(&reg.kind, neg != outside, distance)),
            }
        }
        AtomKind::Dist {
            a,
            b,
            axes,
            cmp,
            bound,
        } => {
            let pa = point(atom, *a, est, q)?;
            let pb = point(atom, *b, est, q)?;
            let center = match (pa, pb) {
                (None, None) | (Some(_), Some(_)) => return known_value(m, atom, neg, est, q),
                (Some(p), None) | (None, Some(p)) => p,
            };
            let center: Vec<(usize, f64)> = axes
                .iter()
                .map(|k| (*k, center.get(*k).copied().unwrap_or(0.0)))
                .collect();
            Ok(ball_pred(center, *bound, is_upper(*cmp) == neg, distance))
        }
    }
}

fn region_pred(kind: &RegionKind, neg: bool, distance: DistanceEncoding) -> Pred {
    match kind {
        RegionKind::Box { lo, hi } => {
            let mut halves = Vec::new();
            for (k, (l, h)) in lo.iter().zip(hi.iter()).enumerate() {
                if l.is_finite() {
                    halves.push(Half {
                        terms: vec![(k, -1.0)],
                        rhs: -l,
                        scale: 1.0,
                    });
                }
                if h.is_finite() {
                    halves.push(Half {
                        terms: vec![(k, 1.0)],
                        rhs: *h,
                        scale: 1.0,
                    });
                }
            }
            halves_pred(halves, neg)
        }
        RegionKind::Polytope { h, rhs } => {
            let halves = rhs
                .iter()
                .enumerate()
                .take(h.nrows())
                .map(|(i, b)| Half {
                    terms: (0..h.ncols())
                        .map(|k| (k, h[(i, k)]))
                        .filter(|(_, a)| *a != 0.0)
                        .collect(),
                    rhs: *b,
                    scale: h.row(i).norm(),
                })
                .collect();
            halves_pred(halves, neg)
        }
        RegionKind::Ball { center, radius } => ball_pred(
            center.iter().copied().enumerate().collect(),
            *radius,
            neg,
            distance,
        ),
    }
}

/// A conjunction of half-spaces, or for the complement the disjunction of the flipped ones.
fn halves_pred(halves: Vec<Half>, neg: bool) -> Pred {
    if !neg {
        return Pred::Conj(halves);
    }
    Pred::Disj(
        halves
            .into_iter()
            .map(|h| Half {
                terms: h.terms.iter().map(|(k, a)| (*k, -a)).collect(),
                rhs: -h.rhs,
                scale: h.scale,
            })
            .collect(),
    )
}

/// The ball ‖(y − c)‖ ≤ r, or for `outside` the complement of its bounding box (a polyhedral
/// outer bound of the ball, so being outside it implies being outside the ball).
fn ball_pred(center: Vec<(usize, f64)>, r: f64, outside: bool, distance: DistanceEncoding) -> Pred {
    if outside {
        let halves = center
            .iter()
            .flat_map(|(k, c)| {
                [
                    Half {
                        terms: vec![(*k, 1.0)],
                        rhs: c - r,
                        scale: 1.0,
                    },
                    Half {
                        terms: vec![(*k, -1.0)],
                        rhs: -(c + r),
                        scale: 1.0,
                    },
                ]
            })
            .collect();
        return Pred::Disj(halves);
    }
    match distance {
        DistanceEncoding::Cone => Pred::Ball { center, radius: r },
        DistanceEncoding::Polyhedral(k) => Pred::Conj(inner_polytope(&center, r, k)),
    }
}

/// An inner approximation of the ball: the axes are split into pairs (and one singleton for an
/// odd count); each of the g groups gets radius r/√g (so the product lies in the ball), a pair
/// the inscribed regular K-gon, a singleton the interval. Shrinking every group's radius by
/// ρ/√g shrinks the ball by ρ, hence the scales (a lower bound of the robustness).
fn inner_polytope(center: &[(usize, f64)], r: f64, k: u32) -> Vec<Half> {
    let groups: Vec<&[(usize, f64)]> = center.chunks(2).collect();
    let root_g = (groups.len().max(1) as f64).sqrt();
    let rho = r / root_g;
    let mut out = Vec::new();
    for g in groups {
        match g {
            [(a, ca), (b, cb)] => {
                let off = rho * (PI / f64::from(k)).cos();
                for i in 0..k {
                    let th = 2.0 * PI * f64::from(i) / f64::from(k);
                    let (s, c) = th.sin_cos();
                    // cos(π/2) is 6e-17, not 0: drop such round-off so axis-aligned facets
                    // read `y <= ..` and the model gets no spurious non-zeros.
                    let snap = |v: f64| if v.abs() < 1e-12 { 0.0 } else { v };
                    let (s, c) = (snap(s), snap(c));
                    let terms = [(*a, c), (*b, s)]
                        .into_iter()
                        .filter(|t| t.1 != 0.0)
                        .collect();
                    out.push(Half {
                        terms,
                        rhs: off + c * ca + s * cb,
                        scale: (PI / f64::from(k)).cos() / root_g,
                    });
                }
            }
            [(a, ca)] => {
                out.push(Half {
                    terms: vec![(*a, 1.0)],
                    rhs: ca + rho,
                    scale: 1.0 / root_g,
                });
                out.push(Half {
                    terms: vec![(*a, -1.0)],
                    rhs: rho - ca,
                    scale: 1.0 / root_g,
                });
            }
            _ => {}
        }
    }
    out
}
