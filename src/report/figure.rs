//! A figure's result files (docs/choices.md §4): the panels or heatmaps of `report::plot`, drawn
//! by `report::render` as `<stem>.svg` and `<stem>.png` with the `plots` feature; without it a run
//! writes its CSV and JSON files and no figures.

#[cfg(not(feature = "plots"))]
use super::plot::{Heatmap, Panel};
#[cfg(feature = "plots")]
pub use super::render::Drawable;

/// Something drawn into one cell of a figure's row (without the `plots` feature, never drawn).
#[cfg(not(feature = "plots"))]
pub trait Drawable {}
#[cfg(not(feature = "plots"))]
impl Drawable for Panel {}
#[cfg(not(feature = "plots"))]
impl Drawable for Heatmap {}

/// A figure in both formats, `<stem>.svg` and `<stem>.png`, as result files (none without the
/// `plots` feature).
pub fn figure_files<T: Drawable>(stem: &str, title: &str, items: &[T]) -> Vec<(String, Vec<u8>)> {
    #[cfg(feature = "plots")]
    return super::render::figure_files(stem, title, items);
    #[cfg(not(feature = "plots"))]
    {
        let _ = (stem, title, items);
        Vec::new()
    }
}
