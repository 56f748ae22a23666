//! Regression comparison of result tables: same columns and rows, text cells equal, numeric
//! cells equal to a relative tolerance. A mismatch is reported as a readable table of what moved.

use crate::report::files::Table;

/// One cell that differs between the stored and the fresh table.
#[derive(Clone, Debug, PartialEq)]
pub struct Difference {
    /// File the cell belongs to.
    pub file: String,
    /// Data row (1-based, header excluded), 0 for the header or the row count.
    pub row: usize,
    /// Column name.
    pub column: String,
    /// The stored text.
    pub stored: String,
    /// The fresh text.
    pub fresh: String,
}

impl Difference {
    /// |fresh − stored| / max(|stored|, tiny), when both are numbers.
    pub fn relative(&self) -> Option<f64> {
        let (a, b) = (self.stored.parse::<f64>().ok()?, self.fresh.parse::<f64>().ok()?);
        Some((b - a).abs() / a.abs().max(f64::MIN_POSITIVE))
    }
}

/// True when two cells agree: equal text, or numbers within `rel_tol` relative (absolute below 1e-300).
fn cells_agree(a: &str, b: &str, rel_tol: f64) -> bool {
    if a == b {
        return true;
    }
    match (a.parse::<f64>(), b.parse::<f64>()) {
        (Ok(x), Ok(y)) if x.is_finite() && y.is_finite() => (x - y).abs() <= rel_tol * x.abs().max(y.abs()).max(1e-300),
        _ => false,
    }
}

/// Every difference between `stored` and `fresh` (file name `file`).
pub fn compare_tables(file: &str, stored: &Table, fresh: &Table, rel_tol: f64) -> Vec<Difference> {
    let diff = |row: usize, column: &str, stored: String, fresh: String| Difference {
        file: file.to_string(),
        row,
        column: column.to_string(),
        stored,
        fresh,
    };
    if stored.header != fresh.header {
        return vec![diff(0, "(header)", stored.header.join(","), fresh.header.join(","))];
    }
    let mut out = Vec::new();
    if stored.rows.len() != fresh.rows.len() {
        out.push(diff(0, "(rows)", stored.rows.len().to_string(), fresh.rows.len().to_string()));
    }
    for (i, (a, b)) in stored.rows.iter().zip(&fresh.rows).enumerate() {
        for ((col, x), y) in stored.header.iter().zip(a).zip(b) {
            if !cells_agree(x, y, rel_tol) {
                out.push(diff(i + 1, col, x.clone(), y.clone()));
            }
        }
    }
    out
}

/// A readable table of differences (at most `limit` lines, then a count of the rest).
pub fn render(differences: &[Difference], limit: usize) -> String {
    let mut s =
        format!("{:<28} {:>5}  {:<22} {:>24} {:>24} {:>10}\n", "file", "row", "column", "stored", "now", "rel.diff");
    for d in differences.iter().take(limit) {
        let rel = d.relative().map_or("-".to_string(), |r| format!("{r:.3e}"));
        s += &format!("{:<28} {:>5}  {:<22} {:>24} {:>24} {:>10}\n", d.file, d.row, d.column, d.stored, d.fresh, rel);
    }
    if differences.len() > limit {
        s += &format!("… and {} more differences\n", differences.len() - limit);
    }
    s
}
