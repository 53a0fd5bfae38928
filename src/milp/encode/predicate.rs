//! Atoms at one planned index, as sets of half-spaces or a ball over the relay's output.
//!
//! Consumes: an atom, its polarity and the explorers' estimates at that index. Produces: a
//! [`Pred`] — a known value and robustness (the atom does not read the relay), a conjunction of closed half-spaces
//! (linear atoms, boxes, polytopes, polyhedral inner balls), a disjunction of closed half-spaces
//! (complements; strict comparisons are encoded closed, so a point on the boundary satisfies both
//! an atom and its complement), or a ball (distance atoms, cone encoding).

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};

use super::DistanceEncoding;
use crate::diag::{Diagnostic, codes};
use crate::ir::{self, AtomKind, Cmp, PosRef, RegionKind, SignalRef};
use crate::semantics::atoms::{self, Samples};

/// Σ a_k y_k ≤ rhs over the relay's output components. `scale` converts robustness into the
/// row's units: the half-space holds with margin r iff Σ a_k y_k + scale·r ≤ rhs (1 for
/// linear atoms and box faces, ‖H_k‖ for a polytope facet, so that r is the checker's
/// robustness; less than the exact value for the approximations of balls). `room` is a lower
/// bound of the region's extent along the row's normal, in the row's units (a box's width on the
/// axis, the distance to an opposite facet; infinite for a lone half-space): the planning margin
/// never takes more than [`MARGIN_SHARE`] of it, so it cannot empty a small region.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Half {
    pub(crate) terms: Vec<(usize, f64)>,
    pub(crate) rhs: f64,
    pub(crate) scale: f64,
    pub(crate) room: f64,
}

/// The largest share of a region's extent (a box's width, a ball's radius, the distance between
/// opposite facets) that the planning margin may take from each side: a region keeps at least
/// half its width, and a degenerate one (width or radius 0) is encoded exactly.
pub(crate) const MARGIN_SHARE: f64 = 0.25;

/// The tightening of a row a·y ≤ b (or a ball of radius b) by the relative margin `mu`:
/// μ(1 + |b|), at most [`MARGIN_SHARE`] of the region's extent `room` along the row.
pub(crate) fn tightening(mu: f64, b: f64, room: f64) -> f64 {
    if mu == 0.0 {
        return 0.0;
    }
    (mu * (1.0 + b.abs())).min(MARGIN_SHARE * room.max(0.0))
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
    /// A polyhedral inner approximation of the ball ‖(y − c)_axes‖₂ ≤ radius over three axes
    /// ([`inner_polytope_3d`]): its half-spaces hold (one binary for all), and the literal is
    /// false where the output box misses the ball itself (a test no single facet makes).
    InnerBall {
        halves: Vec<Half>,
        center: Vec<(usize, f64)>,
        radius: f64,
    },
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
                room: f64::INFINITY,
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
                let room = h - l;
                if l.is_finite() {
                    halves.push(Half {
                        terms: vec![(k, -1.0)],
                        rhs: -l,
                        scale: 1.0,
                        room,
                    });
                }
                if h.is_finite() {
                    halves.push(Half {
                        terms: vec![(k, 1.0)],
                        rhs: *h,
                        scale: 1.0,
                        room,
                    });
                }
            }
            halves_pred(halves, neg)
        }
        RegionKind::Polytope { h, rhs } => {
            let corners = vertices(h, rhs);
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
                    room: facet_room(h, rhs, i, &corners),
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

/// The polytope's extent along facet `i`'s normal, h_i − min over the polytope of H_i·y, or a
/// lower bound of it: the least distance to an opposite facet (H_k = −c·H_i, c > 0, bounds
/// H_i·y from below by −h_k/c), and the least value over the vertices (exact for a bounded
/// polytope, a lower bound otherwise). Infinity when neither exists (the margin then stays
/// μ(1 + |h_i|)).
fn facet_room(h: &DMatrix<f64>, rhs: &DVector<f64>, i: usize, vertices: &[DVector<f64>]) -> f64 {
    let hi = h.row(i);
    let ni = hi.norm();
    if ni == 0.0 {
        return f64::INFINITY;
    }
    let opposite = (0..h.nrows())
        .filter(|&k| k != i)
        .filter_map(|k| {
            let hk = h.row(k);
            let c = -hk.dot(&hi) / (ni * ni);
            let opposite = c > 0.0 && (hk + hi * c).norm() <= 1e-12 * hk.norm();
            opposite.then(|| rhs[i] + rhs[k] / c)
        })
        .fold(f64::INFINITY, f64::min);
    if vertices.is_empty() {
        return opposite;
    }
    let extent = vertices
        .iter()
        .map(|v| rhs[i] - (hi * v)[0])
        .fold(0.0, f64::max);
    extent.min(opposite)
}

/// Most facet subsets [`vertices`] solves; a polytope with more falls back to opposite facets.
const MAX_VERTEX_CANDIDATES: usize = 4096;

/// The vertices of {y : Hy ≤ h} (every point where n facets with independent normals meet and
/// all facets hold), or none when there are more than [`MAX_VERTEX_CANDIDATES`] subsets.
fn vertices(h: &DMatrix<f64>, rhs: &DVector<f64>) -> Vec<DVector<f64>> {
    let (m, n) = h.shape();
    if n == 0 || n > m || subsets(m, n) > MAX_VERTEX_CANDIDATES {
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut pick: Vec<usize> = (0..n).collect();
    loop {
        let a = DMatrix::from_fn(n, n, |r, c| h[(pick[r], c)]);
        let b = DVector::from_fn(n, |r, _| rhs[pick[r]]);
        if let Some(y) = a.lu().solve(&b).filter(|y| y.iter().all(|v| v.is_finite())) {
            let inside = (0..m).all(|k| {
                let row = h.row(k);
                let tol = 1e-9 * (rhs[k].abs() + row.abs().dot(&y.abs().transpose()));
                (row * &y)[0] <= rhs[k] + tol
            });
            if inside {
                out.push(y);
            }
        }
        // The next n-subset of 0..m in lexicographic order.
        let Some(p) = (0..n).rev().find(|&p| pick[p] < m - n + p) else {
            return out;
        };
        pick[p] += 1;
        for q in p + 1..n {
            pick[q] = pick[q - 1] + 1;
        }
    }
}

/// C(m, n), saturating.
fn subsets(m: usize, n: usize) -> usize {
    (0..n).fold(1usize, |acc, k| acc.saturating_mul(m - k) / (k + 1))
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
                room: f64::INFINITY,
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
                        room: f64::INFINITY,
                    },
                    Half {
                        terms: vec![(*k, -1.0)],
                        rhs: -(c + r),
                        scale: 1.0,
                        room: f64::INFINITY,
                    },
                ]
            })
            .collect();
        return Pred::Disj(halves);
    }
    match distance {
        DistanceEncoding::Cone => Pred::Ball { center, radius: r },
        DistanceEncoding::Polyhedral(k) if center.len() == 3 => Pred::InnerBall {
            halves: inner_polytope_3d(&center, r, k),
            center,
            radius: r,
        },
        DistanceEncoding::Polyhedral(k) => Pred::Conj(inner_polytope(&center, r, k)),
    }
}

/// Latitude bands of [`inner_polytope_3d`]: rings at −45°, 0° and 45° between the poles.
const LATITUDE_BANDS: u32 = 4;

/// An inner approximation of a ball over three axes that keeps the two poles of the last axis:
/// the convex hull of the poles and of `k` points on each ring of latitude −45°, 0° and 45°,
/// every one on the sphere (a UV sphere). Its 4k facets are the trapezoids between consecutive
/// rings and the triangles at the poles; facet f has the unit normal n_f at the middle
/// longitude of its sector and lies at distance d_f·r from the centre, so shrinking the ball by
/// ρ shrinks the facet by d_f·ρ (its scale). Splitting the axes into a pair and a singleton
/// ([`inner_polytope`]) would put the top at r/√2: for `service over [x, y, z]` above an
/// explorer on z = 0 with D's floor at z = η, the only servicing point (x̂, ŷ, η) is the pole,
/// which this polytope contains exactly.
fn inner_polytope_3d(center: &[(usize, f64)], r: f64, k: u32) -> Vec<Half> {
    let snap = |v: f64| if v.abs() < 1e-12 { 0.0 } else { v };
    let lat = |j: u32| -PI / 2.0 + PI * f64::from(j) / f64::from(LATITUDE_BANDS);
    let half_sector = (PI / f64::from(k)).cos();
    let mut facets = Vec::new();
    for band in 0..LATITUDE_BANDS {
        let (lo, hi) = (lat(band), lat(band + 1));
        let (s_lo, c_lo) = (snap(lo.sin()), snap(lo.cos()));
        let (s_hi, c_hi) = (snap(hi.sin()), snap(hi.cos()));
        // The vertices at the sector's edges, (c cos θ, c sin θ, s), meet the plane
        // a·(cos θ_m, sin θ_m)·(x, y) + b·z = const for these a and b.
        let a = s_hi - s_lo;
        let b = half_sector * (c_lo - c_hi);
        let norm = a.hypot(b);
        let (a, b) = (a / norm, b / norm);
        // The distance to the centre, from a pole when the band has one (so the pole lies on
        // the facet to the last bit: n_z·r).
        let d = if c_lo == 0.0 {
            a * half_sector * c_lo + b * s_lo
        } else {
            a * half_sector * c_hi + b * s_hi
        };
        for i in 0..k {
            let th = 2.0 * PI * (f64::from(i) + 0.5) / f64::from(k);
            let (s, c) = th.sin_cos();
            facets.push(([snap(a * c), snap(a * s), snap(b)], d));
        }
    }
    let d_min = facets.iter().map(|f| f.1).fold(f64::INFINITY, f64::min);
    facets
        .into_iter()
        .map(|(n, d)| {
            let terms = center
                .iter()
                .zip(n)
                .filter(|(_, a)| *a != 0.0)
                .map(|((ax, _), a)| (*ax, a))
                .collect();
            let offset: f64 = center.iter().zip(n).map(|((_, c), a)| a * c).sum();
            Half {
                terms,
                rhs: d * r + offset,
                scale: d,
                room: (d + d_min) * r,
            }
        })
        .collect()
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
                        room: 2.0 * off,
                    });
                }
            }
            [(a, ca)] => {
                out.push(Half {
                    terms: vec![(*a, 1.0)],
                    rhs: ca + rho,
                    scale: 1.0 / root_g,
                    room: 2.0 * rho,
                });
                out.push(Half {
                    terms: vec![(*a, -1.0)],
                    rhs: rho - ca,
                    scale: 1.0 / root_g,
                    room: 2.0 * rho,
                });
            }
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_margin_never_takes_more_than_a_share_of_the_region() {
        assert_eq!(tightening(0.0, 5.0, 0.0), 0.0);
        assert_eq!(tightening(1e-6, 2.0, 0.0), 0.0);
        assert!((tightening(1e-6, 2.0, 1.0) - 3e-6).abs() < 1e-18);
        assert!((tightening(1e-6, 0.0, 1e-7) - 2.5e-8).abs() < 1e-20);
    }

    #[test]
    fn the_3d_inner_polytope_is_inscribed_and_keeps_the_poles() {
        let center = [(0, 1.0), (1, -2.0), (2, 0.5)];
        let r = 4.0;
        let halves = inner_polytope_3d(&center, r, 16);
        assert_eq!(halves.len(), 64);
        let holds = |p: [f64; 3], tol: f64| {
            halves.iter().all(|h| {
                let v: f64 = h.terms.iter().map(|(k, a)| a * p[*k]).sum();
                v <= h.rhs + tol
            })
        };
        // Both poles hold, and nothing above the top pole or beside it does.
        assert!(holds([1.0, -2.0, 4.5], 1e-12));
        assert!(holds([1.0, -2.0, -3.5], 1e-12));
        assert!(!holds([1.0, -2.0, 4.5 + 1e-9], 0.0));
        assert!(!holds([1.0 + 1e-6, -2.0, 4.5], 0.0));
        // Every point of a grid that satisfies the facets is in the ball; the inner ball of
        // radius d_min·r is inside the polytope.
        let d_min = halves.iter().map(|h| h.scale).fold(f64::INFINITY, f64::min);
        assert!(d_min > 0.85, "inradius {d_min}");
        let mut inside = 0;
        for i in 0..=16 {
            for j in 0..=16 {
                for l in 0..=16 {
                    let q = [
                        -4.0 + 0.5 * f64::from(i),
                        -4.0 + 0.5 * f64::from(j),
                        -4.0 + 0.5 * f64::from(l),
                    ];
                    let p = [1.0 + q[0], -2.0 + q[1], 0.5 + q[2]];
                    let dist = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                    if holds(p, 0.0) {
                        inside += 1;
                        assert!(dist <= r + 1e-12, "{p:?} at {dist}");
                    }
                    if dist < d_min * r - 1e-9 {
                        assert!(holds(p, 1e-12), "{p:?} at {dist}");
                    }
                }
            }
        }
        assert!(inside > 1000, "{inside}");
    }

    #[test]
    fn a_polytope_facet_has_room_to_its_farthest_vertex() {
        // p >= 1, q >= 3, p + q <= 5: the triangle (1, 3), (2, 3), (1, 4).
        let h = DMatrix::from_row_slice(3, 2, &[-1.0, 0.0, 0.0, -1.0, 1.0, 1.0]);
        let rhs = DVector::from_vec(vec![-1.0, -3.0, 5.0]);
        let v = vertices(&h, &rhs);
        assert_eq!(v.len(), 3);
        assert!((facet_room(&h, &rhs, 0, &v) - 1.0).abs() < 1e-12);
        assert!((facet_room(&h, &rhs, 2, &v) - 1.0).abs() < 1e-12);
        // A slab of zero width in the plane has no vertex; its opposite facets give 0.
        let h = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, -2.0, 0.0]);
        let rhs = DVector::from_vec(vec![2.0, -4.0]);
        let v = vertices(&h, &rhs);
        assert!(v.is_empty());
        assert_eq!(facet_room(&h, &rhs, 0, &v), 0.0);
    }
}
