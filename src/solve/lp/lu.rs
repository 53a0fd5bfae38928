//! Sparse LU factorisation of a simplex basis with product-form updates.
//!
//! Consumes: the basis columns (sparse, indexed by basis position). Produces: a [`Factor`] that
//! solves `B x = b` ([`Factor::ftran`]) and `Bᵀ y = c` ([`Factor::btran`]) and absorbs basis
//! changes as eta columns ([`Factor::update`]) until the caller refactorises.
//!
//! The factorisation is Gaussian elimination recorded as a list of pivot steps. The bases the
//! relay models meet are mostly slack columns, so the elimination first takes column and row
//! singletons of the active submatrix (which create no fill-in) and only the remaining nucleus is
//! factorised densely with partial pivoting. A step `k` pivots on row `r_k`, basis position
//! `c_k`; its L part lists the multipliers of the rows it eliminates, its U part the entries of
//! row `r_k` in positions pivoted later. With `Lₖ = I − lₖ e_{r_k}ᵀ` the elimination gives
//! `L_K ⋯ L_1 B = U'`, a row- and column-permuted upper triangle.

/// Magnitude below which an entry of a computed factor is dropped.
const DROP: f64 = 1e-14;
/// Smallest acceptable pivot magnitude, relative to the largest entry of its column.
const PIVOT_REL: f64 = 1e-9;
/// Smallest acceptable absolute pivot magnitude.
const PIVOT_ABS: f64 = 1e-11;

/// One elimination step.
#[derive(Clone, Debug)]
struct Step {
    row: usize,
    pos: usize,
    pivot: f64,
    /// `(row, multiplier)` pairs of the rows eliminated by this step.
    lower: Vec<(usize, f64)>,
    /// `(position, value)` pairs of row `row` in positions pivoted later.
    upper: Vec<(usize, f64)>,
}

/// A basis change: position `pos` now holds a column whose representation in the previous
/// basis is `alpha` (`alpha[pos]` is the pivot).
#[derive(Clone, Debug)]
struct Eta {
    pos: usize,
    pivot: f64,
    others: Vec<(usize, f64)>,
}

/// The factorisation could not pivot every position: the listed positions are dependent on the
/// others, and the listed rows received no pivot. Replacing the column at `positions[i]` by the
/// slack of `rows[i]` gives a nonsingular basis.
#[derive(Clone, Debug, PartialEq)]
pub struct Singular {
    /// Basis positions whose columns could not be pivoted.
    pub positions: Vec<usize>,
    /// Rows that received no pivot.
    pub rows: Vec<usize>,
}

/// An LU factorisation of a basis plus its eta file.
#[derive(Clone, Debug)]
pub struct Factor {
    m: usize,
    steps: Vec<Step>,
    etas: Vec<Eta>,
    /// Nonzeros held by the eta file (refactorisation trigger).
    eta_nonzeros: usize,
    /// Nonzeros of the LU factors.
    lu_nonzeros: usize,
}

impl Factor {
    /// Factorises the `m × m` basis whose column at position `p` is `cols[p]` (a list of
    /// `(row, value)` pairs without duplicates).
    pub fn new(m: usize, cols: &[Vec<(usize, f64)>]) -> Result<Self, Singular> {
        debug_assert_eq!(cols.len(), m);
        // Row-wise copy of the pattern for row counts and row singletons.
        let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); m];
        for (p, col) in cols.iter().enumerate() {
            for &(i, v) in col {
                rows[i].push((p, v));
            }
        }
        let mut row_count: Vec<usize> = vec![0; m];
        let mut col_count: Vec<usize> = cols.iter().map(Vec::len).collect();
        let mut row_done = vec![false; m];
        let mut col_done = vec![false; m];
        let mut steps: Vec<Step> = Vec::with_capacity(m);
        // Column singletons: no L part, U part = the rest of the pivot row.
        let mut queue: Vec<usize> = (0..m).filter(|&p| col_count[p] == 1).collect();
        while let Some(p) = queue.pop() {
            if col_done[p] || col_count[p] != 1 {
                continue;
            }
            let Some(&(r, v)) = cols[p].iter().find(|&&(i, _)| !row_done[i]) else {
                continue;
            };
            if v.abs() < PIVOT_ABS {
                continue;
            }
            row_done[r] = true;
            col_done[p] = true;
            let mut upper = Vec::new();
            for &(q, u) in &rows[r] {
                if q != p && !col_done[q] {
                    upper.push((q, u));
                    col_count[q] -= 1;
                    if col_count[q] == 1 {
                        queue.push(q);
                    }
                }
            }
            steps.push(Step {
                row: r,
                pos: p,
                pivot: v,
                lower: Vec::new(),
                upper,
            });
        }
        // Row singletons: L part = the rest of the pivot column, no U part. Active rows have
        // no entries in the positions the column singletons took (those columns had no other
        // active entry), and a row singleton's elimination only touches its own column, so no
        // step here creates fill-in and the nucleus keeps its original entries.
        for (i, count) in row_count.iter_mut().enumerate() {
            *count = rows[i].iter().filter(|&&(q, _)| !col_done[q]).count();
        }
        let mut queue: Vec<usize> = (0..m)
            .filter(|&i| !row_done[i] && row_count[i] == 1)
            .collect();
        while let Some(r) = queue.pop() {
            if row_done[r] || row_count[r] != 1 {
                continue;
            }
            let Some(&(p, v)) = rows[r].iter().find(|&&(q, _)| !col_done[q]) else {
                continue;
            };
            if v.abs() < PIVOT_ABS {
                continue;
            }
            row_done[r] = true;
            col_done[p] = true;
            let mut lower = Vec::new();
            for &(i, a) in &cols[p] {
                if i != r && !row_done[i] {
                    lower.push((i, a / v));
                    row_count[i] -= 1;
                    if row_count[i] == 1 {
                        queue.push(i);
                    }
                }
            }
            steps.push(Step {
                row: r,
                pos: p,
                pivot: v,
                lower,
                upper: Vec::new(),
            });
        }
        // Nucleus: dense LU with partial pivoting on the remaining rows and positions.
        let nrows: Vec<usize> = (0..m).filter(|&i| !row_done[i]).collect();
        let npos: Vec<usize> = (0..m).filter(|&p| !col_done[p]).collect();
        let mut singular = Singular {
            positions: Vec::new(),
            rows: Vec::new(),
        };
        if !npos.is_empty() {
            let k = nrows.len();
            let mut local_row = vec![usize::MAX; m];
            for (a, &i) in nrows.iter().enumerate() {
                local_row[i] = a;
            }
            // dense[c][r]: column-major nucleus.
            let mut dense = vec![vec![0.0; k]; npos.len()];
            for (c, &p) in npos.iter().enumerate() {
                for &(i, v) in &cols[p] {
                    if local_row[i] != usize::MAX {
                        dense[c][local_row[i]] = v;
                    }
                }
            }
            let colnorm: Vec<f64> = dense
                .iter()
                .map(|col| col.iter().fold(0.0f64, |a, &v| a.max(v.abs())))
                .collect();
            let mut row_used = vec![false; k];
            for c in 0..npos.len() {
                let mut best = None;
                let mut best_val = 0.0;
                for (r, &v) in dense[c].iter().enumerate() {
                    if !row_used[r] && v.abs() > best_val {
                        best_val = v.abs();
                        best = Some(r);
                    }
                }
                let Some(r) = best.filter(|_| best_val >= PIVOT_ABS.max(PIVOT_REL * colnorm[c]))
                else {
                    singular.positions.push(npos[c]);
                    continue;
                };
                row_used[r] = true;
                let pivot = dense[c][r];
                let mut lower = Vec::new();
                for (i, &v) in dense[c].iter().enumerate() {
                    if !row_used[i] && v.abs() > DROP {
                        lower.push((i, v / pivot));
                    }
                }
                // Eliminate in the later columns.
                let mut upper = Vec::new();
                for (c2, col2) in dense.iter_mut().enumerate().skip(c + 1) {
                    let u = col2[r];
                    if u.abs() > DROP {
                        upper.push((npos[c2], u));
                        for &(i, l) in &lower {
                            col2[i] -= l * u;
                        }
                    }
                }
                steps.push(Step {
                    row: nrows[r],
                    pos: npos[c],
                    pivot,
                    lower: lower.into_iter().map(|(i, l)| (nrows[i], l)).collect(),
                    upper,
                });
            }
            if !singular.positions.is_empty() {
                singular.rows = (0..k).filter(|&r| !row_used[r]).map(|r| nrows[r]).collect();
                return Err(singular);
            }
        }
        let lu_nonzeros = steps
            .iter()
            .map(|s| 1 + s.lower.len() + s.upper.len())
            .sum();
        Ok(Self {
            m,
            steps,
            etas: Vec::new(),
            eta_nonzeros: 0,
            lu_nonzeros,
        })
    }

    /// Number of rows.
    pub fn dim(&self) -> usize {
        self.m
    }

    /// Updates since the last factorisation.
    pub fn updates(&self) -> usize {
        self.etas.len()
    }

    /// Whether the eta file has grown past the factors' own size (time to refactorise).
    pub fn bloated(&self) -> bool {
        self.eta_nonzeros > 2 * self.lu_nonzeros + 10 * self.m
    }

    /// Solves `B x = b` in place: on entry `b` is indexed by row, on exit `x` by position.
    pub fn ftran(&self, b: &mut [f64], work: &mut Vec<f64>) {
        for s in &self.steps {
            let br = b[s.row];
            if br != 0.0 {
                for &(i, l) in &s.lower {
                    b[i] -= l * br;
                }
            }
        }
        work.clear();
        work.resize(self.m, 0.0);
        for s in self.steps.iter().rev() {
            let mut v = b[s.row];
            for &(q, u) in &s.upper {
                v -= u * work[q];
            }
            work[s.pos] = v / s.pivot;
        }
        b.copy_from_slice(work);
        for e in &self.etas {
            let xp = b[e.pos] / e.pivot;
            if xp != 0.0 {
                for &(i, a) in &e.others {
                    b[i] -= a * xp;
                }
            }
            b[e.pos] = xp;
        }
    }

    /// Solves `Bᵀ y = c` in place: on entry `c` is indexed by position, on exit `y` by row.
    pub fn btran(&self, c: &mut [f64], work: &mut Vec<f64>) {
        for e in self.etas.iter().rev() {
            let mut v = c[e.pos];
            for &(i, a) in &e.others {
                v -= a * c[i];
            }
            c[e.pos] = v / e.pivot;
        }
        work.clear();
        work.resize(self.m, 0.0);
        for s in &self.steps {
            let w = c[s.pos] / s.pivot;
            work[s.row] = w;
            if w != 0.0 {
                for &(q, u) in &s.upper {
                    c[q] -= u * w;
                }
            }
        }
        for s in self.steps.iter().rev() {
            let mut v = work[s.row];
            for &(i, l) in &s.lower {
                v -= l * work[i];
            }
            work[s.row] = v;
        }
        c.copy_from_slice(work);
    }

    /// Records that position `pos` now holds the column whose `ftran` is `alpha`.
    pub fn update(&mut self, pos: usize, alpha: &[f64]) {
        let others: Vec<(usize, f64)> = alpha
            .iter()
            .enumerate()
            .filter(|&(i, &a)| i != pos && a.abs() > DROP)
            .map(|(i, &a)| (i, a))
            .collect();
        self.eta_nonzeros += others.len() + 1;
        self.etas.push(Eta {
            pos,
            pivot: alpha[pos],
            others,
        });
    }
}
