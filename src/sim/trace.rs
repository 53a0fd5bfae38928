//! The recorded trace: one row per step, columns named as the trace checker reads them.
//!
//! Consumes: rows pushed by the closed loop. Produces: column look-ups and a CSV text whose
//! numbers are the shortest text that reads back to the same `f64` ([`crate::ir::print::number`]),
//! so a written trace re-checks exactly as the one in memory and identical runs give
//! byte-identical files.

/// A table of samples with named columns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Trace {
    /// An empty trace with the given columns.
    pub fn new(columns: Vec<String>) -> Self {
        Self {
            columns,
            rows: Vec::new(),
        }
    }

    /// The column names, in order.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The rows, in step order; each has one value per column.
    pub fn rows(&self) -> &[Vec<f64>] {
        &self.rows
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether no row was recorded.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The index of the column called `name`.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The values of the column called `name`, one per row.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.column_index(name)?;
        Some(self.rows.iter().map(|r| r[j]).collect())
    }

    /// Appends a row (shorter rows are padded with zeros, longer ones cut to the columns).
    pub fn push_row(&mut self, mut row: Vec<f64>) {
        row.resize(self.columns.len(), 0.0);
        self.rows.push(row);
    }

    /// Overwrites one value of the last row; does nothing when the trace is empty.
    pub(crate) fn set_last(&mut self, column: usize, value: f64) {
        if let Some(cell) = self.rows.last_mut().and_then(|r| r.get_mut(column)) {
            *cell = value;
        }
    }

    /// The CSV text: a header line, then one line per row, every value in its shortest
    /// round-trip form.
    pub fn to_csv(&self) -> String {
        let mut s = self.columns.join(",");
        s.push('\n');
        for row in &self.rows {
            let cells: Vec<String> = row.iter().map(|v| crate::ir::print::number(*v)).collect();
            s.push_str(&cells.join(","));
            s.push('\n');
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_has_header_and_round_trip_numbers() {
        let mut t = Trace::new(vec!["time".into(), "a.x".into()]);
        t.push_row(vec![0.0, 1.0 / 3.0]);
        t.push_row(vec![0.5]);
        t.set_last(1, -2.0);
        t.push_row(vec![1.0, -0.0]);
        t.push_row(vec![1.5, 1e-7]);
        assert_eq!(
            t.to_csv(),
            "time,a.x\n0,0.3333333333333333\n0.5,-2\n1,0\n1.5,1e-7\n"
        );
        let back = crate::semantics::Trace::parse(&t.to_csv()).unwrap();
        assert_eq!(back.values("a.x").unwrap(), [1.0 / 3.0, -2.0, 0.0, 1e-7]);
        assert_eq!(t.column("a.x"), Some(vec![1.0 / 3.0, -2.0, -0.0, 1e-7]));
        assert_eq!(t.column("b"), None);
    }
}
