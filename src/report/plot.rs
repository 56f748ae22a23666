//! Figures of result curves with error bars, drawn like the paper's figures (docs/choices.md §4):
//! what a figure shows (panels of lines, heatmaps). Drawing them, SVG and PNG through plotters,
//! is `report::render` (the `plots` feature); `report::figure` turns them into result files.

/// One line of a panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    /// Legend label.
    pub label: String,
    /// (x, mean, error-bar half-width) points.
    pub points: Vec<(f64, f64, f64)>,
    /// Drawn dashed (the paper's fixed strategies).
    pub dashed: bool,
}

/// One panel: axes, title, lines and horizontal reference levels.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The lines.
    pub lines: Vec<Line>,
    /// Horizontal reference levels (legend label, y), drawn dotted in grey across the panel.
    pub references: Vec<(String, f64)>,
}

/// A heatmap of one value per cell of a two-axis grid, with a mark on chosen cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Heatmap {
    /// Panel title.
    pub title: String,
    /// x-axis label (the grid's second axis).
    pub x_label: String,
    /// y-axis label (the grid's first axis).
    pub y_label: String,
    /// The x values, left to right.
    pub xs: Vec<f64>,
    /// The y values, bottom to top.
    pub ys: Vec<f64>,
    /// `cells[i][j]`: the value at (`xs[j]`, `ys[i]`); NaN leaves a cell blank.
    pub cells: Vec<Vec<f64>>,
    /// `marked[i][j]`: draw a `*` after the value (a significant difference).
    pub marked: Vec<Vec<bool>>,
    /// Colour around zero (blue negative, red positive) instead of a sequential scale.
    pub diverging: bool,
}
