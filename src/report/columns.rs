//! Result tables with typed columns (docs/choices.md §4, "Result files"): every CSV file of a
//! run is built as a [`Columns`], whose columns each declare what they hold (a count, a number,
//! a label), and is written from it. A front end reads the columns themselves, so Python gets
//! int64, float64 and str arrays from the types (docs/python.md §7.4), never by guessing them
//! from CSV text.

use std::borrow::Cow;

use crate::report::error::ReportError;

/// How a column of numbers is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Notation {
    /// Rust's shortest round-trip form (`1`, `0.0001`), as every result number is written
    /// ([`crate::report::files::num`]).
    Shortest,
    /// The csv crate's form for a float (`1.0`, `1e-7`): claims' p-values are written so.
    Ryu,
}

/// What a column holds: its kind, and the cells, missing ones as `None` (an empty CSV cell).
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// Counts and indices (never missing).
    Int(Vec<i64>),
    /// Counts that may be missing (a fixed strategy's `chosen_k`).
    OptInt(Vec<Option<i64>>),
    /// Numbers, written in their notation.
    Float(Vec<Option<f64>>, Notation),
    /// Labels.
    Text(Vec<Option<String>>),
}

impl Values {
    /// The cells as numbers, a missing one NaN (a front end's float array); `None` for labels.
    pub fn numbers(&self) -> Option<Vec<f64>> {
        let nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
        match self {
            Values::Int(v) => Some(v.iter().map(|&n| n as f64).collect()),
            Values::OptInt(v) => Some(v.iter().map(|n| nan(n.map(|n| n as f64))).collect()),
            Values::Float(v, _) => Some(v.iter().copied().map(nan).collect()),
            Values::Text(_) => None,
        }
    }

    /// The kind of these values.
    pub fn kind(&self) -> Kind {
        match self {
            Values::Int(_) => Kind::Int,
            Values::OptInt(_) => Kind::OptInt,
            Values::Float(_, Notation::Shortest) => Kind::Float,
            Values::Float(_, Notation::Ryu) => Kind::RyuFloat,
            Values::Text(_) => Kind::Text,
        }
    }
}

/// The kind of a column, declared with its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// [`Values::Int`].
    Int,
    /// [`Values::OptInt`].
    OptInt,
    /// [`Values::Float`] in [`Notation::Shortest`].
    Float,
    /// [`Values::Float`] in [`Notation::Ryu`].
    RyuFloat,
    /// [`Values::Text`].
    Text,
}

/// One cell of a row being added.
#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    /// A count or index.
    Int(i64),
    /// A number.
    Float(f64),
    /// A label.
    Text(String),
    /// A missing value.
    Empty,
}

impl From<usize> for Cell {
    fn from(n: usize) -> Self {
        Cell::Int(i64::try_from(n).unwrap_or(i64::MAX))
    }
}

impl From<u64> for Cell {
    fn from(n: u64) -> Self {
        Cell::Int(i64::try_from(n).unwrap_or(i64::MAX))
    }
}

impl From<f64> for Cell {
    fn from(x: f64) -> Self {
        Cell::Float(x)
    }
}

impl From<String> for Cell {
    fn from(s: String) -> Self {
        Cell::Text(s)
    }
}

impl From<&str> for Cell {
    fn from(s: &str) -> Self {
        Cell::Text(s.to_string())
    }
}

impl<T: Into<Cell>> From<Option<T>> for Cell {
    fn from(x: Option<T>) -> Self {
        x.map_or(Cell::Empty, Into::into)
    }
}

/// One named column.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// Its name in the header.
    pub name: String,
    /// Its cells.
    pub values: Values,
}

impl Column {
    fn text(&self, row: usize) -> Cow<'_, str> {
        match &self.values {
            Values::Int(v) => Cow::Owned(v[row].to_string()),
            Values::OptInt(v) => v[row].map_or(Cow::Borrowed(""), |n| Cow::Owned(n.to_string())),
            Values::Float(v, notation) => match (v[row], notation) {
                (None, _) => Cow::Borrowed(""),
                (Some(x), Notation::Shortest) => Cow::Owned(crate::report::files::num(x)),
                (Some(x), Notation::Ryu) => Cow::Owned(ryu::Buffer::new().format(x).to_string()),
            },
            Values::Text(v) => v[row].as_deref().map_or(Cow::Borrowed(""), Cow::Borrowed),
        }
    }

    /// Whether `cell` fits the column's kind.
    fn fits(&self, cell: &Cell) -> bool {
        matches!(
            (&self.values, cell),
            (Values::Int(_), Cell::Int(_))
                | (Values::OptInt(_), Cell::Int(_) | Cell::Empty)
                | (Values::Float(..), Cell::Float(_) | Cell::Empty)
                | (Values::Text(_), Cell::Text(_) | Cell::Empty)
        )
    }

    /// Appends `cell`, which [`Column::fits`] accepted.
    fn push(&mut self, cell: Cell) {
        match (&mut self.values, cell) {
            (Values::Int(v), Cell::Int(n)) => v.push(n),
            (Values::OptInt(v), Cell::Int(n)) => v.push(Some(n)),
            (Values::Float(v, _), Cell::Float(x)) => v.push(Some(x)),
            (Values::Text(v), Cell::Text(s)) => v.push(Some(s)),
            (Values::OptInt(v), _) => v.push(None),
            (Values::Float(v, _), _) => v.push(None),
            (Values::Text(v), _) => v.push(None),
            (Values::Int(_), cell) => unreachable!("an Int column was given {cell:?} after fits() refused it"),
        }
    }
}

/// A table of typed columns, filled a row at a time.
#[derive(Clone, Debug, PartialEq)]
pub struct Columns {
    columns: Vec<Column>,
    rows: usize,
}

impl Columns {
    /// An empty table with these columns; two columns of one name are refused (a front end reads
    /// the columns by name).
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = (S, Kind)>) -> Result<Self, ReportError> {
        let columns: Vec<Column> = header
            .into_iter()
            .map(|(name, kind)| Column {
                name: name.into(),
                values: match kind {
                    Kind::Int => Values::Int(Vec::new()),
                    Kind::OptInt => Values::OptInt(Vec::new()),
                    Kind::Float => Values::Float(Vec::new(), Notation::Shortest),
                    Kind::RyuFloat => Values::Float(Vec::new(), Notation::Ryu),
                    Kind::Text => Values::Text(Vec::new()),
                },
            })
            .collect();
        if let Some((i, c)) = columns.iter().enumerate().find(|(i, c)| columns[..*i].iter().any(|d| d.name == c.name)) {
            return Err(ReportError::table(
                "a result table",
                format!("column {} is named `{}` as an earlier one", i + 1, c.name),
            ));
        }
        Ok(Self { columns, rows: 0 })
    }

    /// Appends a row, one cell per column in header order. A row of another length, or a cell
    /// that does not fit its column's kind, is refused and the table is left as it was.
    pub fn push(&mut self, row: Vec<Cell>) -> Result<(), ReportError> {
        if row.len() != self.columns.len() {
            let reason = format!("a row of {} cells for {} columns", row.len(), self.columns.len());
            return Err(ReportError::table("a result table", reason));
        }
        if let Some((column, cell)) = self.columns.iter().zip(&row).find(|(c, cell)| !c.fits(cell)) {
            let reason = format!("of kind {:?} cannot hold {cell:?}", column.values.kind());
            return Err(ReportError::table(format!("column {}", column.name), reason));
        }
        for (column, cell) in self.columns.iter_mut().zip(row) {
            column.push(cell);
        }
        self.rows += 1;
        Ok(())
    }

    /// The columns, in header order.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// The number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The table as CSV text: the header, then one line per row.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(self.columns.iter().map(|c| c.name.as_str())).expect("writing to memory");
        for row in 0..self.rows {
            w.write_record(self.columns.iter().map(|c| c.text(row).into_owned())).expect("writing to memory");
        }
        String::from_utf8(w.into_inner().expect("writing to memory")).expect("CSV of UTF-8 cells")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Columns {
        let mut t = Columns::new([
            ("k", Kind::Int),
            ("chosen", Kind::OptInt),
            ("mean", Kind::Float),
            ("p", Kind::RyuFloat),
            ("label", Kind::Text),
        ])
        .unwrap();
        t.push(vec![3usize.into(), Some(2usize).into(), 1.0.into(), 1e-7.into(), "a,b".into()]).unwrap();
        t.push(vec![4usize.into(), None::<usize>.into(), Cell::Empty, 0.5.into(), Cell::Empty]).unwrap();
        t
    }

    #[test]
    fn cells_are_written_in_their_columns_notation_and_missing_ones_empty() {
        assert_eq!(sample().to_csv(), "k,chosen,mean,p,label\n3,2,1,1e-7,\"a,b\"\n4,,,0.5,\n");
    }

    #[test]
    fn the_columns_keep_their_kinds_for_a_front_end() {
        let t = sample();
        assert_eq!(t.rows(), 2);
        assert_eq!(t.columns()[0].values, Values::Int(vec![3, 4]));
        assert_eq!(t.columns()[1].values, Values::OptInt(vec![Some(2), None]));
        assert_eq!(t.columns()[2].values, Values::Float(vec![Some(1.0), None], Notation::Shortest));
        assert_eq!(t.columns()[4].values, Values::Text(vec![Some("a,b".into()), None]));
        let numbers = t.columns()[1].values.numbers().unwrap();
        assert_eq!(numbers[0], 2.0);
        assert!(numbers[1].is_nan());
        assert_eq!(t.columns()[0].values.numbers(), Some(vec![3.0, 4.0]));
        assert_eq!(t.columns()[4].values.numbers(), None);
    }

    #[test]
    fn a_cell_of_another_kind_or_a_short_row_is_refused_and_changes_nothing() {
        let mut t = sample();
        let e = t.push(vec![1.5.into(), Cell::Empty, Cell::Empty, Cell::Empty, Cell::Empty]).unwrap_err().to_string();
        assert!(e.starts_with("column k: of kind Int cannot hold Float(1.5)"), "{e}");
        // The first cells fit: nothing of the refused row may stay behind.
        let e = t.push(vec![5usize.into(), Cell::Empty, 2.0.into(), 0.1.into(), Cell::Int(1)]).unwrap_err().to_string();
        assert!(e.starts_with("column label: of kind Text"), "{e}");
        let e = t.push(vec![5usize.into()]).unwrap_err().to_string();
        assert!(e.contains("a row of 1 cells for 5 columns"), "{e}");
        assert_eq!(t, sample());
    }

    #[test]
    fn an_empty_table_is_its_header() {
        assert_eq!(Columns::new([("a", Kind::Int), ("b", Kind::Text)]).unwrap().to_csv(), "a,b\n");
    }

    #[test]
    fn two_columns_of_one_name_are_refused() {
        let e = Columns::new([("a", Kind::Int), ("b", Kind::Text), ("a", Kind::Float)]).unwrap_err().to_string();
        assert_eq!(e, "a result table: column 3 is named `a` as an earlier one");
    }
}
