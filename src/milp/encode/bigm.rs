//! Interval reachability of the relay's outputs, the source of every big-M.
//!
//! Consumes: Ā₀, B̄₀, C₀, D₀, x₀^ℓ, the input and state bounds and N. Produces: for q = 1..=N
//! (q = 0..=N with feedthrough) a box containing every output y^{ℓ+q} the dynamics can reach —
//! X_{q+1} = (Ā X_q ⊕ B̄ U) ∩ X_bounds, Y_q = C X_q ⊕ D U in interval arithmetic — and, per half-space or ball over such a box, the tightest
//! constant M with `a·y − b ≤ M` on the box.

use nalgebra::{DMatrix, DVector};

use crate::ir::Range;

/// Interval image of the box `x` under `m` (zero coefficients contribute nothing, so an
/// unbounded component that is not read stays harmless).
fn image(m: &DMatrix<f64>, x: &[Range]) -> Vec<Range> {
    (0..m.nrows())
        .map(|i| {
            let (mut lo, mut hi) = (0.0, 0.0);
            for (k, r) in x.iter().enumerate() {
                let a = m[(i, k)];
                if a == 0.0 {
                    continue;
                }
                let (p, q) = (a * r.lo, a * r.hi);
                lo += p.min(q);
                hi += p.max(q);
            }
            Range { lo, hi }
        })
        .collect()
}

/// Component k of a box; a component the relay does not have is unbounded (lowering rejects such
/// atoms, and an unbounded component ends in E0404 rather than a panic).
fn component(boxy: &[Range], k: usize) -> Range {
    boxy.get(k).copied().unwrap_or(Range::FREE)
}

/// The relay's matrices and bounds that reachability reads.
pub(crate) struct Reach<'a> {
    pub(crate) a: &'a DMatrix<f64>,
    pub(crate) b: &'a DMatrix<f64>,
    pub(crate) c: &'a DMatrix<f64>,
    /// The feedthrough D, when the outputs read the inputs.
    pub(crate) d: Option<&'a DMatrix<f64>>,
    pub(crate) inputs: &'a [Range],
    pub(crate) states: &'a [Range],
}

/// The output boxes Y_1..Y_N (entry q−1), or with feedthrough Y_0..Y_N (entry q), where
/// Y_q = C X_q ⊕ D U.
pub(crate) fn reach(r: &Reach<'_>, x0: &DVector<f64>, n: usize) -> Vec<Vec<Range>> {
    let mut x: Vec<Range> = x0.iter().map(|v| Range { lo: *v, hi: *v }).collect();
    let bu = image(r.b, r.inputs);
    let du = r.d.map(|d| image(d, r.inputs));
    let output = |x: &[Range]| {
        let cx = image(r.c, x);
        match &du {
            Some(du) => cx
                .iter()
                .zip(du)
                .map(|(p, q)| Range {
                    lo: p.lo + q.lo,
                    hi: p.hi + q.hi,
                })
                .collect(),
            None => cx,
        }
    };
    let mut out = Vec::with_capacity(n + 1);
    if du.is_some() {
        out.push(output(&x));
    }
    for _ in 0..n {
        let ax = image(r.a, &x);
        x = ax
            .iter()
            .zip(&bu)
            .zip(r.states)
            .map(|((p, q), s)| Range {
                lo: (p.lo + q.lo).max(s.lo),
                hi: (p.hi + q.hi).min(s.hi),
            })
            .collect();
        out.push(output(&x));
    }
    out
}

/// max and min of `Σ aₖ y_k` over the box (terms index the box).
pub(crate) fn linear_range(terms: &[(usize, f64)], boxy: &[Range]) -> Range {
    let idx: Vec<usize> = terms.iter().map(|(k, _)| *k).collect();
    let coeffs = DMatrix::from_row_iterator(1, terms.len(), terms.iter().map(|(_, a)| *a));
    let sub: Vec<Range> = idx.iter().map(|k| component(boxy, *k)).collect();
    image(&coeffs, &sub)
        .first()
        .copied()
        .unwrap_or(Range { lo: 0.0, hi: 0.0 })
}

/// min and max of ‖(y − c)_axes‖₂ over the box.
pub(crate) fn distance_range(center: &[(usize, f64)], boxy: &[Range]) -> Range {
    let (mut lo, mut hi) = (0.0_f64, 0.0_f64);
    for (k, c) in center {
        let r = component(boxy, *k);
        let near = if *c < r.lo {
            r.lo - c
        } else if *c > r.hi {
            c - r.hi
        } else {
            0.0
        };
        let far = (r.lo - c).abs().max((r.hi - c).abs());
        lo += near * near;
        hi += far * far;
    }
    Range {
        lo: lo.sqrt(),
        hi: hi.sqrt(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn di() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        (
            DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 1.0]),
            DMatrix::from_row_slice(2, 1, &[0.5, 1.0]),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        )
    }

    #[test]
    fn double_integrator_reach_is_q_squared_over_two() {
        let (a, b, c) = di();
        let x0 = DVector::zeros(2);
        let u = [Range { lo: -1.0, hi: 1.0 }];
        let r = Reach {
            a: &a,
            b: &b,
            c: &c,
            d: None,
            inputs: &u,
            states: &[Range::FREE; 2],
        };
        let boxes = reach(&r, &x0, 5);
        for (i, bx) in boxes.iter().enumerate() {
            let q = (i + 1) as f64;
            assert!((bx[0].hi - q * q / 2.0).abs() < 1e-12, "{q}: {:?}", bx[0]);
            assert!((bx[0].lo + q * q / 2.0).abs() < 1e-12);
        }
    }

    #[test]
    fn state_bounds_cut_and_free_inputs_give_infinite_boxes() {
        let (a, b, c) = di();
        let x0 = DVector::zeros(2);
        let u = [Range { lo: -1.0, hi: 1.0 }];
        let v = [Range::FREE, Range { lo: -0.5, hi: 0.5 }];
        let boxes = reach(
            &Reach {
                a: &a,
                b: &b,
                c: &c,
                d: None,
                inputs: &u,
                states: &v,
            },
            &x0,
            4,
        );
        // p₁ ∈ ±0.5 and each later step adds at most 0.5 (velocity) + 0.5 (input)
        assert!((boxes[3][0].hi - 3.5).abs() < 1e-12, "{:?}", boxes[3][0]);
        let free = reach(
            &Reach {
                a: &a,
                b: &b,
                c: &c,
                d: None,
                inputs: &[Range::FREE],
                states: &[Range::FREE; 2],
            },
            &x0,
            2,
        );
        assert!(free[1][0].hi.is_infinite() && free[1][0].lo.is_infinite());
    }

    #[test]
    fn feedthrough_adds_the_input_box_from_index_zero() {
        let (a, b, c) = di();
        let d = DMatrix::from_row_slice(1, 1, &[2.0]);
        let u = [Range { lo: -1.0, hi: 1.0 }];
        let r = Reach {
            a: &a,
            b: &b,
            c: &c,
            d: Some(&d),
            inputs: &u,
            states: &[Range::FREE; 2],
        };
        let boxes = reach(&r, &DVector::zeros(2), 3);
        assert_eq!(boxes.len(), 4, "Y_0..Y_3");
        for (q, bx) in boxes.iter().enumerate() {
            let q = q as f64;
            assert!(
                (bx[0].hi - (q * q / 2.0 + 2.0)).abs() < 1e-12,
                "{q}: {:?}",
                bx[0]
            );
        }
    }

    #[test]
    fn ranges_over_a_box() {
        let bx = [Range { lo: -1.0, hi: 2.0 }, Range { lo: 0.0, hi: 1.0 }];
        let r = linear_range(&[(0, 2.0), (1, -1.0)], &bx);
        assert_eq!((r.lo, r.hi), (-3.0, 4.0));
        let d = distance_range(&[(0, 3.0), (1, 0.5)], &bx);
        assert!((d.lo - 1.0).abs() < 1e-12);
        assert!((d.hi - (16.0_f64 + 0.25).sqrt()).abs() < 1e-12);
    }
}
