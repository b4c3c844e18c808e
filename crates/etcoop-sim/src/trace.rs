//! What a run produces: a columnar table with one row per controller sample. Metrics are pure
//! functions of it and reports only read it (style.md §10). Column names are documented in
//! `docs/outputs.md`; arms and joints are numbered from 1 as in the paper.
use std::io::Write;

/// A table of named `f64` columns, stored row-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Column names.
    pub names: Vec<String>,
    /// Row-major values (`rows × names.len()`).
    pub data: Vec<f64>,
}

impl Trace {
    /// Empty trace with these columns and room for `rows` rows.
    pub fn new(names: Vec<String>, rows: usize) -> Self {
        let n = names.len();
        Trace {
            names,
            data: Vec::with_capacity(rows * n),
        }
    }

    /// Number of columns.
    pub fn ncols(&self) -> usize {
        self.names.len()
    }

    /// Number of rows.
    pub fn nrows(&self) -> usize {
        if self.names.is_empty() {
            0
        } else {
            self.data.len() / self.names.len()
        }
    }

    /// Index of a column.
    pub fn col_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// A column as a new vector (allocates; for metrics and reports).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.col_index(name)?;
        let n = self.ncols();
        Some(self.data.iter().skip(c).step_by(n).copied().collect())
    }

    /// Row `r`.
    pub fn row(&self, r: usize) -> &[f64] {
        let n = self.ncols();
        &self.data[r * n..(r + 1) * n]
    }

    /// Append one row (must have `ncols` values).
    pub fn push_row(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.ncols());
        self.data.extend_from_slice(row);
    }

    /// Write as CSV (header + rows; numbers in Rust's shortest round-trip form, so the file is
    /// byte-identical for identical runs).
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        writeln!(w, "{}", self.names.join(","))?;
        let n = self.ncols();
        let mut line = String::with_capacity(n * 24);
        for r in 0..self.nrows() {
            line.clear();
            for (c, v) in self.row(r).iter().enumerate() {
                if c > 0 {
                    line.push(',');
                }
                use std::fmt::Write as _;
                let _ = write!(line, "{v}");
            }
            writeln!(w, "{line}")?;
        }
        Ok(())
    }
}
