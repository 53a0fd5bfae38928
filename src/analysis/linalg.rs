//! Small dense linear-algebra helpers shared by the passes: checked decompositions that return
//! `None` instead of panicking, and the row-by-row serialisation of matrices used by the report.

use nalgebra::{Complex, DMatrix, DVector, SVD, Schur, SymmetricEigen};

/// Iteration cap of the nalgebra decompositions (they return `None` past it).
const MAX_ITER: usize = 10_000;

/// Whether every entry is finite.
pub(crate) fn all_finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// Singular values in descending order, or `None` when the SVD does not converge.
pub(crate) fn singular_values(m: &DMatrix<f64>) -> Option<DVector<f64>> {
    if m.is_empty() {
        return Some(DVector::zeros(0));
    }
    if !all_finite(m) {
        return None;
    }
    SVD::try_new(m.clone(), false, false, f64::EPSILON, MAX_ITER).map(|s| s.singular_values)
}

/// The largest singular value S_max(M) (0 for an empty matrix).
pub(crate) fn s_max(m: &DMatrix<f64>) -> Option<f64> {
    singular_values(m).map(|s| s.iter().copied().fold(0.0, f64::max))
}

/// Eigenvalues of a symmetric matrix in ascending order.
pub(crate) fn sym_eigenvalues(m: &DMatrix<f64>) -> Option<Vec<f64>> {
    if !all_finite(m) || !m.is_square() {
        return None;
    }
    let eig = SymmetricEigen::try_new(m.clone(), f64::EPSILON, MAX_ITER)?;
    let mut v: Vec<f64> = eig.eigenvalues.iter().copied().collect();
    v.sort_by(f64::total_cmp);
    Some(v)
}

/// Eigenvalues of a general square matrix, sorted by real then imaginary part.
pub(crate) fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    if !all_finite(m) || !m.is_square() {
        return None;
    }
    if m.is_empty() {
        return Some(Vec::new());
    }
    let schur = Schur::try_new(m.clone(), f64::EPSILON, MAX_ITER)?;
    let mut v: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    Some(v)
}

/// The matrix exponential, or `None` when an entry is not finite (before or after).
pub(crate) fn expm(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    if !all_finite(m) || !m.is_square() {
        return None;
    }
    if m.is_empty() {
        return Some(m.clone());
    }
    let e = m.exp();
    all_finite(&e).then_some(e)
}

/// (M + Mᵀ)/2.
pub(crate) fn symmetrise(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Serialises a matrix as a list of rows (serde `serialize_with`).
pub(crate) fn ser_rows<S: serde::Serializer>(m: &DMatrix<f64>, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(m.nrows()))?;
    for r in 0..m.nrows() {
        let row: Vec<f64> = m.row(r).iter().copied().collect();
        seq.serialize_element(&row)?;
    }
    seq.end()
}

/// Serialises an optional matrix as a list of rows or `null`.
pub(crate) fn ser_opt_rows<S: serde::Serializer>(
    m: &Option<DMatrix<f64>>,
    s: S,
) -> Result<S::Ok, S::Error> {
    match m {
        Some(m) => ser_rows(m, s),
        None => s.serialize_none(),
    }
}

/// Serialises complex numbers as `{"re": …, "im": …}` objects.
pub(crate) fn ser_complex<S: serde::Serializer>(
    v: &[Complex<f64>],
    s: S,
) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    #[derive(serde::Serialize)]
    struct C {
        re: f64,
        im: f64,
    }
    let mut seq = s.serialize_seq(Some(v.len()))?;
    for c in v {
        seq.serialize_element(&C { re: c.re, im: c.im })?;
    }
    seq.end()
}

/// Formats a number at the report's fixed precision (4 decimals, no negative zero).
pub(crate) fn fmt_num(v: f64) -> String {
    let s = format!("{v:.4}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// Formats a complex number as `a ± bi` at fixed precision.
pub(crate) fn fmt_complex(c: Complex<f64>) -> String {
    let im = fmt_num(c.im.abs());
    if im.chars().all(|ch| ch == '0' || ch == '.') {
        fmt_num(c.re)
    } else if c.im < 0.0 {
        format!("{} - {im}i", fmt_num(c.re))
    } else {
        format!("{} + {im}i", fmt_num(c.re))
    }
}

/// Renders a matrix row by row, each line indented by `indent`, columns right-aligned.
pub(crate) fn fmt_matrix(m: &DMatrix<f64>, indent: &str) -> String {
    let cells: Vec<Vec<String>> = (0..m.nrows())
        .map(|r| m.row(r).iter().map(|v| fmt_num(*v)).collect())
        .collect();
    let width = cells.iter().flatten().map(String::len).max().unwrap_or(0);
    let mut out = String::new();
    for row in cells {
        out.push_str(indent);
        let line: Vec<String> = row.iter().map(|c| format!("{c:>width$}")).collect();
        out.push_str(&line.join("  "));
        out.push('\n');
    }
    if m.nrows() == 0 {
        out.push_str(indent);
        out.push_str("(empty)\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn s_max_of_diagonal_is_largest_absolute_entry() {
        let m = DMatrix::from_row_slice(2, 2, &[-3.0, 0.0, 0.0, 2.0]);
        assert!((s_max(&m).unwrap_or(0.0) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn eigenvalues_of_rotation_are_imaginary() {
        let m = DMatrix::from_row_slice(2, 2, &[0.0, -2.0, 2.0, 0.0]);
        let e = eigenvalues(&m).unwrap_or_default();
        assert_eq!(e.len(), 2);
        assert!(
            e.iter()
                .all(|c| c.re.abs() < 1e-12 && (c.im.abs() - 2.0).abs() < 1e-12)
        );
    }

    #[test]
    fn non_finite_input_gives_none() {
        let m = DMatrix::from_row_slice(1, 1, &[f64::NAN]);
        assert!(expm(&m).is_none());
        assert!(eigenvalues(&m).is_none());
        assert!(s_max(&m).is_none());
    }

    #[test]
    fn numbers_print_at_fixed_precision_without_negative_zero() {
        assert_eq!(fmt_num(-0.00001), "0.0000");
        assert_eq!(fmt_num(0.23386), "0.2339");
        assert_eq!(fmt_complex(Complex::new(-1.0, -0.5)), "-1.0000 - 0.5000i");
        let m = DMatrix::from_row_slice(2, 2, &[1.0, -10.0, 0.5, 2.0]);
        assert_eq!(
            fmt_matrix(&m, "  "),
            "    1.0000  -10.0000\n    0.5000    2.0000\n"
        );
    }
}
