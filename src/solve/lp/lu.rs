//! Sparse LU factorisation of a simplex basis with Forrest–Tomlin updates.
//!
//! Consumes: the basis columns (sparse, indexed by basis position). Produces: a [`Factor`] that
//! solves `B x = b` ([`Factor::ftran`]) and `Bᵀ y = c` ([`Factor::btran`]) and absorbs basis
//! changes ([`Factor::update`]) until the caller refactorises.
//!
//! The factorisation is Gaussian elimination recorded as a list of pivot steps. The bases the
//! relay models meet are mostly slack columns, so the elimination first takes column and row
//! singletons of the active submatrix (which create no fill-in) and only the remaining nucleus is
//! factorised densely with partial pivoting. A step `k` pivots on row `r_k`, basis position
//! `c_k`; its L part lists the multipliers of the rows it eliminates, its U part the entries of
//! row `r_k` in positions pivoted later. With `Lₖ = I − lₖ e_{r_k}ᵀ` the elimination gives
//! `L_K ⋯ L_1 B = U'`, a row- and column-permuted upper triangle.
//!
//! Updates follow Forrest and Tomlin: the replaced column of `U` becomes the entering column
//! transformed by `L` (and earlier updates) only, which on these models is nearly as sparse as
//! the column itself, where the product form would store the fully solved `B⁻¹ a_q` (about a
//! quarter of the rows on the paper's N = 20 models). An update is checked against the pivot
//! the simplex computed (the determinant identity `d = α_p · u_tt`) and reported unstable when
//! they disagree.

/// Magnitude below which an entry of a computed factor is dropped.
const DROP: f64 = 1e-14;
/// Smallest acceptable pivot magnitude, relative to the largest entry of its column.
const PIVOT_REL: f64 = 1e-9;
/// Smallest acceptable absolute pivot magnitude.
const PIVOT_ABS: f64 = 1e-11;

/// One elimination step of the factorisation (before conversion to [`Factor`]'s arrays).
struct Step {
    row: usize,
    pos: usize,
    pivot: f64,
    /// `(row, multiplier)` pairs of the rows eliminated by this step.
    lower: Vec<(usize, f64)>,
    /// `(position, value)` pairs of row `row` in positions pivoted later.
    upper: Vec<(usize, f64)>,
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

/// A basis change that [`Factor::update`] could not absorb stably: refactorise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unstable;

/// An LU factorisation of a basis with Forrest–Tomlin updates.
///
/// `U` is kept as a list of *steps* (a row, a basis position, a pivot) in triangular order:
/// the entries of a step's row lie in columns of steps later in [`Factor::order`]. Entries of
/// the factorisation's own rows are stored once, flat ([`Factor::u_start`]); entries that
/// updates add are kept per row ([`Factor::extra`]). An update replaces the column of one
/// step by the *spike* `R L a_q` (the entering column transformed by `L` and the row etas so
/// far), moves that step's row and the new column to the end of the order, and eliminates the
/// row's entries with a new row eta `R = I − e_r μᵀ`, so that `R_s ⋯ R_1 L B = U`.
#[derive(Clone, Debug)]
pub struct Factor {
    m: usize,
    /// Per step: its row, its basis position and its pivot. Steps `0..n_orig` come from the
    /// factorisation, later ones from updates; a replaced step stays but leaves `order`.
    row_of: Vec<usize>,
    pos_of: Vec<usize>,
    pivot: Vec<f64>,
    n_orig: usize,
    /// The live steps in triangular order.
    order: Vec<usize>,
    /// The live step of each basis position.
    step_of_pos: Vec<usize>,
    /// `U` entries of the factorisation's steps: step `k`'s row holds `u_val[e]` in the column
    /// of step `u_step[e]` for `e` in `u_start[k]..u_start[k + 1]` (entries in replaced
    /// steps' columns are stale and meet a zero or are never read).
    u_start: Vec<usize>,
    u_step: Vec<usize>,
    u_val: Vec<f64>,
    /// `U` entries added by updates, per row: `(step, value)`.
    extra: Vec<Vec<(usize, f64)>>,
    /// The same `U` by columns, for [`Factor::backward`]: step `k`'s column holds `col_val[e]`
    /// in row `col_row[e]` for `e` in `col_start[k]..col_start[k + 1]`, the factorisation's
    /// entries for `k < n_orig`, an update's spike (without its pivot row) after. Entries of a
    /// replaced step's row stay, harmless: that row's live step is later in the order, so the
    /// solve has read the row before they touch it.
    col_start: Vec<usize>,
    col_row: Vec<usize>,
    col_val: Vec<f64>,
    /// `L` as elimination operations in order: row `l_row[k]` is subtracted, times
    /// `l_val[e]`, from row `l_idx[e]` for `e` in `l_start[k]..l_start[k + 1]`.
    l_row: Vec<usize>,
    l_start: Vec<usize>,
    l_idx: Vec<usize>,
    l_val: Vec<f64>,
    /// Row etas in order: `b[eta_row[k]] −= Σ eta_val[e] · b[eta_idx[e]]`.
    eta_row: Vec<usize>,
    eta_start: Vec<usize>,
    eta_idx: Vec<usize>,
    eta_val: Vec<f64>,
    /// Nonzeros added by updates (refactorisation trigger).
    update_nonzeros: usize,
    /// Nonzeros of the LU factors.
    lu_nonzeros: usize,
    /// Step-indexed and row-indexed scratch of [`Factor::update`].
    scratch: Vec<f64>,
    dense: Vec<f64>,
}

impl Factor {
    /// Factorises the `m × m` basis whose column at position `p` is `cols[p]` (a list of
    /// `(row, value)` pairs without duplicates).
    pub fn new<C: AsRef<[(usize, f64)]>>(m: usize, cols: &[C]) -> Result<Self, Singular> {
        debug_assert_eq!(cols.len(), m);
        let cols: Vec<&[(usize, f64)]> = cols.iter().map(AsRef::as_ref).collect();
        // Row-wise copy of the pattern for row counts and row singletons, in one array (row
        // `i` is `row_entries[row_start[i]..row_start[i + 1]]`, positions ascending).
        let mut row_start = vec![0usize; m + 1];
        for &(i, _) in cols.iter().flat_map(|c| c.iter()) {
            row_start[i + 1] += 1;
        }
        for i in 0..m {
            row_start[i + 1] += row_start[i];
        }
        let mut fill = row_start.clone();
        let mut row_entries = vec![(0usize, 0.0); row_start[m]];
        for (p, col) in cols.iter().enumerate() {
            for &(i, v) in *col {
                row_entries[fill[i]] = (p, v);
                fill[i] += 1;
            }
        }
        let rows = |i: usize| &row_entries[row_start[i]..row_start[i + 1]];
        let mut row_count: Vec<usize> = vec![0; m];
        let mut col_count: Vec<usize> = cols.iter().map(|c| c.len()).collect();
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
            for &(q, u) in rows(r) {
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
            *count = rows(i).iter().filter(|&&(q, _)| !col_done[q]).count();
        }
        let mut queue: Vec<usize> = (0..m)
            .filter(|&i| !row_done[i] && row_count[i] == 1)
            .collect();
        while let Some(r) = queue.pop() {
            if row_done[r] || row_count[r] != 1 {
                continue;
            }
            let Some(&(p, v)) = rows(r).iter().find(|&&(q, _)| !col_done[q]) else {
                continue;
            };
            if v.abs() < PIVOT_ABS {
                continue;
            }
            row_done[r] = true;
            col_done[p] = true;
            let mut lower = Vec::new();
            for &(i, a) in cols[p] {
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
                for &(i, v) in cols[p] {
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
        Ok(Self::assemble(m, &steps))
    }

    /// Converts the elimination steps into the factor's arrays.
    fn assemble(m: usize, steps: &[Step]) -> Self {
        let mut step_of_pos = vec![0; m];
        for (k, st) in steps.iter().enumerate() {
            step_of_pos[st.pos] = k;
        }
        let mut f = Self {
            m,
            row_of: steps.iter().map(|st| st.row).collect(),
            pos_of: steps.iter().map(|st| st.pos).collect(),
            pivot: steps.iter().map(|st| st.pivot).collect(),
            n_orig: steps.len(),
            order: (0..steps.len()).collect(),
            step_of_pos,
            u_start: Vec::with_capacity(steps.len() + 1),
            u_step: Vec::new(),
            u_val: Vec::new(),
            extra: vec![Vec::new(); m],
            col_start: Vec::new(),
            col_row: Vec::new(),
            col_val: Vec::new(),
            l_row: Vec::new(),
            l_start: vec![0],
            l_idx: Vec::new(),
            l_val: Vec::new(),
            eta_row: Vec::new(),
            eta_start: vec![0],
            eta_idx: Vec::new(),
            eta_val: Vec::new(),
            update_nonzeros: 0,
            lu_nonzeros: 0,
            scratch: Vec::new(),
            dense: Vec::new(),
        };
        f.u_start.push(0);
        for st in steps {
            for &(q, u) in &st.upper {
                f.u_step.push(f.step_of_pos[q]);
                f.u_val.push(u);
            }
            f.u_start.push(f.u_step.len());
            if !st.lower.is_empty() {
                f.l_row.push(st.row);
                for &(i, l) in &st.lower {
                    f.l_idx.push(i);
                    f.l_val.push(l);
                }
                f.l_start.push(f.l_idx.len());
            }
        }
        f.lu_nonzeros = steps.len() + f.u_val.len() + f.l_val.len();
        // Transpose U's rows into columns (counting sort by step).
        let mut count = vec![0usize; steps.len() + 1];
        for &k in &f.u_step {
            count[k + 1] += 1;
        }
        for k in 0..steps.len() {
            count[k + 1] += count[k];
        }
        f.col_start.clone_from(&count);
        f.col_row = vec![0; f.u_step.len()];
        f.col_val = vec![0.0; f.u_step.len()];
        for (k, st) in steps.iter().enumerate() {
            for e in f.u_start[k]..f.u_start[k + 1] {
                let c = f.u_step[e];
                f.col_row[count[c]] = st.row;
                f.col_val[count[c]] = f.u_val[e];
                count[c] += 1;
            }
        }
        f
    }

    /// Number of rows.
    pub fn dim(&self) -> usize {
        self.m
    }

    /// Updates since the last factorisation.
    pub fn updates(&self) -> usize {
        self.row_of.len() - self.n_orig
    }

    /// Whether the updates have grown past the factors' own size (time to refactorise).
    pub fn bloated(&self) -> bool {
        self.update_nonzeros > self.lu_nonzeros + 4 * self.m
    }

    /// Applies `L` and the row etas to the row-indexed `b`.
    fn forward(&self, b: &mut [f64]) {
        for k in 0..self.l_row.len() {
            let br = b[self.l_row[k]];
            if br != 0.0 {
                for e in self.l_start[k]..self.l_start[k + 1] {
                    b[self.l_idx[e]] -= self.l_val[e] * br;
                }
            }
        }
        for k in 0..self.eta_row.len() {
            let mut v = 0.0;
            for e in self.eta_start[k]..self.eta_start[k + 1] {
                v += self.eta_val[e] * b[self.eta_idx[e]];
            }
            b[self.eta_row[k]] -= v;
        }
    }

    /// Solves `U x = b` (`b` row-indexed on entry, `x` position-indexed on exit), column by
    /// column from the last step: a zero component skips its column, so the work follows
    /// the nonzeros of `x` (about a quarter of the rows for the simplex's columns on the
    /// paper's models) rather than all of `U`.
    fn backward(&self, b: &mut [f64], work: &mut Vec<f64>) {
        work.clear();
        work.resize(self.row_of.len(), 0.0);
        for &k in self.order.iter().rev() {
            let v = b[self.row_of[k]];
            if v != 0.0 {
                let x = v / self.pivot[k];
                work[k] = x;
                for e in self.col_start[k]..self.col_start[k + 1] {
                    b[self.col_row[e]] -= self.col_val[e] * x;
                }
            }
        }
        for &k in &self.order {
            b[self.pos_of[k]] = work[k];
        }
    }

    /// Solves `B x = b` in place: on entry `b` is indexed by row, on exit `x` by position.
    pub fn ftran(&self, b: &mut [f64], work: &mut Vec<f64>) {
        self.forward(b);
        self.backward(b, work);
    }

    /// [`Factor::ftran`] that also returns, in `spike`, the nonzeros of the transformed column
    /// [`Factor::update`] needs when this column enters the basis.
    pub fn ftran_spike(&self, b: &mut [f64], work: &mut Vec<f64>, spike: &mut Vec<(usize, f64)>) {
        self.forward(b);
        spike.clear();
        spike.extend(
            b.iter()
                .enumerate()
                .filter(|&(_, &v)| v.abs() > DROP)
                .map(|(i, &v)| (i, v)),
        );
        self.backward(b, work);
    }

    /// Solves `Bᵀ y = c` in place: on entry `c` is indexed by position, on exit `y` by row.
    pub fn btran(&self, c: &mut [f64], work: &mut Vec<f64>) {
        work.clear();
        work.resize(self.row_of.len(), 0.0);
        for &k in &self.order {
            work[k] = c[self.pos_of[k]];
        }
        for &k in &self.order {
            let w = work[k];
            if w != 0.0 {
                let w = w / self.pivot[k];
                work[k] = w;
                if k < self.n_orig {
                    for e in self.u_start[k]..self.u_start[k + 1] {
                        work[self.u_step[e]] -= self.u_val[e] * w;
                    }
                }
                for &(kk, u) in &self.extra[self.row_of[k]] {
                    work[kk] -= u * w;
                }
            }
        }
        for &k in &self.order {
            c[self.row_of[k]] = work[k];
        }
        for k in (0..self.eta_row.len()).rev() {
            let w = c[self.eta_row[k]];
            if w != 0.0 {
                for e in self.eta_start[k]..self.eta_start[k + 1] {
                    c[self.eta_idx[e]] -= self.eta_val[e] * w;
                }
            }
        }
        for k in (0..self.l_row.len()).rev() {
            let mut v = c[self.l_row[k]];
            for e in self.l_start[k]..self.l_start[k + 1] {
                v -= self.l_val[e] * c[self.l_idx[e]];
            }
            c[self.l_row[k]] = v;
        }
    }

    /// Records that position `pos` now holds the column whose [`Factor::ftran_spike`] gave
    /// `spike` and whose `ftran` has `alpha_pos` at `pos`. On [`Unstable`] the factor is no
    /// longer valid and must be rebuilt.
    pub fn update(
        &mut self,
        pos: usize,
        alpha_pos: f64,
        spike: &[(usize, f64)],
    ) -> Result<(), Unstable> {
        let t = self.step_of_pos[pos];
        let r = self.row_of[t];
        let at = self
            .order
            .iter()
            .position(|&k| k == t)
            .expect("a live step is in the order");
        self.order.remove(at);
        // Row r's entries (in columns after t), to be eliminated.
        let mut res = std::mem::take(&mut self.scratch);
        res.clear();
        res.resize(self.row_of.len(), 0.0);
        if t < self.n_orig {
            for e in self.u_start[t]..self.u_start[t + 1] {
                res[self.u_step[e]] += self.u_val[e];
            }
        }
        for (kk, u) in self.extra[r].drain(..) {
            res[kk] += u;
        }
        let mut dense_spike = std::mem::take(&mut self.dense);
        dense_spike.clear();
        dense_spike.resize(self.m, 0.0);
        for &(i, v) in spike {
            dense_spike[i] = v;
        }
        let mut diag = dense_spike[r];
        let eta_first = self.eta_idx.len();
        for &k in &self.order[at..] {
            let v = res[k];
            if v.abs() <= DROP {
                continue;
            }
            let mu = v / self.pivot[k];
            let rk = self.row_of[k];
            self.eta_idx.push(rk);
            self.eta_val.push(mu);
            diag -= mu * dense_spike[rk];
            if k < self.n_orig {
                for e in self.u_start[k]..self.u_start[k + 1] {
                    res[self.u_step[e]] -= mu * self.u_val[e];
                }
            }
            for &(kk, u) in &self.extra[rk] {
                res[kk] -= mu * u;
            }
        }
        self.scratch = res;
        self.dense = dense_spike;
        let expected = alpha_pos * self.pivot[t];
        if diag.abs() < PIVOT_ABS || (diag - expected).abs() > 1e-6 * expected.abs().max(1.0) {
            self.eta_idx.truncate(eta_first);
            self.eta_val.truncate(eta_first);
            return Err(Unstable);
        }
        if self.eta_idx.len() > eta_first {
            self.eta_row.push(r);
            self.eta_start.push(self.eta_idx.len());
        }
        let new = self.row_of.len();
        self.row_of.push(r);
        self.pos_of.push(pos);
        self.pivot.push(diag);
        self.step_of_pos[pos] = new;
        self.order.push(new);
        for &(i, v) in spike {
            if i != r {
                self.extra[i].push((new, v));
                self.col_row.push(i);
                self.col_val.push(v);
            }
        }
        self.col_start.push(self.col_row.len());
        self.update_nonzeros += spike.len() + self.eta_idx.len() - eta_first;
        Ok(())
    }
}
