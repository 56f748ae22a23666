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

/// Every difference between two JSON documents (file name `file`): numbers agree within `rel_tol`
/// relative, everything else exactly; a value present in one and absent in the other differs.
/// The `row` of a difference is 0 and its `column` the dotted path (`claims.3.mean`).
pub fn compare_json(
    file: &str,
    stored: &serde_json::Value,
    fresh: &serde_json::Value,
    rel_tol: f64,
) -> Vec<Difference> {
    use serde_json::Value;
    fn walk(path: String, a: Option<&Value>, b: Option<&Value>, tol: f64, out: &mut Vec<(String, String, String)>) {
        let child = |k: &str| if path.is_empty() { k.to_string() } else { format!("{path}.{k}") };
        match (a, b) {
            (Some(Value::Object(x)), Some(Value::Object(y))) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.sort();
                keys.dedup();
                keys.into_iter().for_each(|k| walk(child(k), x.get(k), y.get(k), tol, out));
            }
            (Some(Value::Array(x)), Some(Value::Array(y))) => {
                (0..x.len().max(y.len())).for_each(|i| walk(child(&(i + 1).to_string()), x.get(i), y.get(i), tol, out))
            }
            (Some(Value::Number(x)), Some(Value::Number(y))) => {
                let (x, y) = (x.as_f64().unwrap_or(f64::NAN), y.as_f64().unwrap_or(f64::NAN));
                if !cells_agree(&x.to_string(), &y.to_string(), tol) {
                    out.push((path, x.to_string(), y.to_string()));
                }
            }
            // Numbers written as text (the claims' cells) agree as numbers do.
            (Some(Value::String(x)), Some(Value::String(y))) => {
                if !cells_agree(x, y, tol) {
                    out.push((path, x.clone(), y.clone()));
                }
            }
            (x, y) if x == y => {}
            (x, y) => {
                let show = |v: Option<&Value>| v.map_or_else(|| "(absent)".to_string(), Value::to_string);
                out.push((path, show(x), show(y)));
            }
        }
    }
    let mut found = Vec::new();
    walk(String::new(), Some(stored), Some(fresh), rel_tol, &mut found);
    found
        .into_iter()
        .map(|(column, stored, fresh)| Difference { file: file.to_string(), row: 0, column, stored, fresh })
        .collect()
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
