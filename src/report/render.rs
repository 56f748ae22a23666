//! Drawing figures (the `plots` feature): [`super::plot`]'s panels and heatmaps as SVG and PNG
//! through plotters. Fixed strategies are dotted, active learning is solid, as in Figures 4 and 6.

use super::error::ReportError;
use plotters::prelude::*;

use super::plot::{Heatmap, Panel};

/// Something drawn into one cell of a figure's row: a curve panel or a heatmap.
pub trait Drawable {
    /// The width of one cell, pixels.
    const WIDTH: u32;
    /// Draws itself into `area`.
    fn draw_on<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>;
}

impl Drawable for Panel {
    const WIDTH: u32 = 480;
    fn draw_on<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        draw_panel(area, self)
    }
}

impl Drawable for Heatmap {
    const WIDTH: u32 = 420;
    fn draw_on<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        draw_heatmap(area, self)
    }
}

/// A figure in both formats: `<stem>.svg` and `<stem>.png`, as result files.
pub fn figure_files<T: Drawable>(stem: &str, title: &str, items: &[T]) -> Vec<(String, Vec<u8>)> {
    let svg = render_svg(title, items).expect("an SVG renders into memory");
    let png = render_png(title, items).expect("a PNG renders into memory");
    vec![(format!("{stem}.svg"), svg.into_bytes()), (format!("{stem}.png"), png)]
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// A tick label without trailing zeros: `2` rather than `2.0`, `0.95` rather than `0.950`.
fn tick_label(x: &f64) -> String {
    let text = format!("{x:.3}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The picture size of a figure with `items` side by side.
fn size<T: Drawable>(items: &[T]) -> (u32, u32) {
    ((T::WIDTH * items.len() as u32).max(640), 420)
}

/// Draws the title and the items side by side (one row) onto `root`.
fn draw<DB: DrawingBackend, T: Drawable>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    items: &[T],
) -> Result<(), ReportError> {
    let plot = |e: &dyn std::fmt::Display| ReportError::Plot(e.to_string());
    root.fill(&WHITE).map_err(|e| plot(&e))?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(|e| plot(&e))?;
    for (item, area) in items.iter().zip(root.split_evenly((1, items.len()))) {
        item.draw_on(&area).map_err(|e| plot(&e))?;
    }
    root.present().map_err(|e| plot(&e))
}

/// Renders `items` side by side (one row) into an SVG document.
pub fn render_svg<T: Drawable>(title: &str, items: &[T]) -> Result<String, ReportError> {
    let mut svg = String::new();
    draw(SVGBackend::with_string(&mut svg, size(items)).into_drawing_area(), title, items)?;
    Ok(svg)
}

/// Renders the same figure as a PNG image (text through the system's fonts, via fontconfig).
pub fn render_png<T: Drawable>(title: &str, items: &[T]) -> Result<Vec<u8>, ReportError> {
    let (w, h) = size(items);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    draw(BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area(), title, items)?;
    let mut png_bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut png_bytes, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let plot = |e: png::EncodingError| ReportError::Plot(e.to_string());
    let mut writer = encoder.write_header().map_err(plot)?;
    writer.write_image_data(&rgb).map_err(plot)?;
    writer.finish().map_err(plot)?;
    Ok(png_bytes)
}

/// Half the smallest gap between distinct x values, at most 0.5 (so the outermost error bars
/// clear the frame without widening the axis far beyond the data).
fn x_padding(distinct: &[f64]) -> f64 {
    let gap = distinct.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
    if gap.is_finite() {
        (gap / 2.0).min(0.5)
    } else {
        0.5
    }
}

/// The corner of the panel whose quarter holds the fewest points (ties in the order lower right,
/// upper left, upper right, lower left), so that the legend hides as little as possible.
fn legend_corner(panel: &Panel, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> SeriesLabelPosition {
    let points: Vec<(f64, f64)> = panel
        .lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| ((p.0 - x0) / (x1 - x0), (p.1 - y0) / (y1 - y0))))
        .collect();
    let corners = [
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    let count = |right: bool, upper: bool| {
        points
            .iter()
            .filter(|(x, y)| (if right { *x > 0.55 } else { *x < 0.45 }) && (if upper { *y > 0.5 } else { *y < 0.5 }))
            .count()
    };
    let (best, _) = corners
        .into_iter()
        .map(|(pos, r, u)| (pos, count(r, u)))
        .fold((SeriesLabelPosition::LowerRight, usize::MAX), |best, c| if c.1 < best.1 { c } else { best });
    best
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let xs = panel.lines.iter().flat_map(|l| l.points.iter().map(|p| p.0));
    let (x_min, x_max) =
        xs.filter(|x| x.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    let (x_min, x_max) = if x_min <= x_max { (x_min, x_max) } else { (0.0, 1.0) };
    // An undefined error bar (one trial has no spread: NaN) is drawn as none.
    let bar = |e: f64| if e.is_finite() { e } else { 0.0 };
    let ys = panel.lines.iter().flat_map(|l| l.points.iter().flat_map(|p| [p.1 - bar(p.2), p.1 + bar(p.2)]));
    let ys = ys.chain(panel.references.iter().map(|r| r.1)).filter(|y| y.is_finite());
    let (y_min, y_max) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
    // No finite value at all: an empty unit range rather than an infinite one (plotters would
    // never finish placing its ticks).
    let (y_min, y_max) = if y_min <= y_max { (y_min, y_max) } else { (0.0, 1.0) };
    let pad_y = ((y_max - y_min) * 0.08).max(1e-9);
    let mut distinct: Vec<f64> = panel.lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    let pad_x = x_padding(&distinct);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d((x_min - pad_x)..(x_max + pad_x), (y_min - pad_y)..(y_max + pad_y))?;
    chart
        .configure_mesh()
        .x_labels(distinct.len().clamp(2, 12))
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .x_label_formatter(&tick_label)
        .light_line_style(WHITE)
        .draw()?;
    for (i, line) in panel.lines.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let style = colour.stroke_width(2);
        let points: Vec<(f64, f64)> = line.points.iter().map(|p| (p.0, p.1)).collect();
        let series = if line.dashed {
            chart.draw_series(DashedLineSeries::new(points.clone(), 6, 4, style))?
        } else {
            chart.draw_series(LineSeries::new(points.clone(), style))?
        };
        series
            .label(&line.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart.draw_series(
            line.points
                .iter()
                .map(|&(x, m, e)| ErrorBar::new_vertical(x, m - bar(e), m, m + bar(e), colour.filled(), 6)),
        )?;
    }
    for (label, y) in &panel.references {
        let grey = RGBColor(110, 110, 110);
        let ends = vec![(x_min - pad_x, *y), (x_max + pad_x, *y)];
        chart
            .draw_series(DashedLineSeries::new(ends, 2, 4, grey.stroke_width(1)))?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(1)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(legend_corner(panel, (x_min - pad_x, x_max + pad_x), (y_min - pad_y, y_max + pad_y)))
        .draw()?;
    Ok(())
}

/// The colour of `v` on the heatmap's scale over [lo, hi].
fn heat_colour(v: f64, lo: f64, hi: f64, diverging: bool) -> RGBColor {
    let mix = |a: (f64, f64, f64), b: (f64, f64, f64), t: f64| {
        let t = t.clamp(0.0, 1.0);
        RGBColor((a.0 + (b.0 - a.0) * t) as u8, (a.1 + (b.1 - a.1) * t) as u8, (a.2 + (b.2 - a.2) * t) as u8)
    };
    let white = (255.0, 255.0, 255.0);
    if diverging {
        let m = lo.abs().max(hi.abs()).max(1e-12);
        if v < 0.0 {
            mix(white, (49.0, 104.0, 178.0), -v / m)
        } else {
            mix(white, (202.0, 60.0, 50.0), v / m)
        }
    } else {
        mix((247.0, 251.0, 255.0), (8.0, 81.0, 156.0), (v - lo) / (hi - lo).max(1e-12))
    }
}

fn draw_heatmap<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    map: &Heatmap,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (nx, ny) = (map.xs.len(), map.ys.len());
    let mut chart = ChartBuilder::on(area)
        .caption(&map.title, ("sans-serif", 15))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)?;
    let (xs, ys) = (map.xs.clone(), map.ys.clone());
    let at = move |values: &[f64], t: f64| values.get(t.floor() as usize).map(tick_label).unwrap_or_default();
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(nx * 2 + 1)
        .y_labels(ny * 2 + 1)
        .x_label_formatter(&|t| if t.fract() == 0.5 { at(&xs, *t) } else { String::new() })
        .y_label_formatter(&|t| if t.fract() == 0.5 { at(&ys, *t) } else { String::new() })
        .x_desc(&map.x_label)
        .y_desc(&map.y_label)
        .draw()?;
    let finite: Vec<f64> = map.cells.iter().flatten().copied().filter(|v| v.is_finite()).collect();
    let (lo, hi) = finite.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    for (i, row) in map.cells.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            if !v.is_finite() {
                continue;
            }
            let (x, y) = (j as f64, i as f64);
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x, y), (x + 1.0, y + 1.0)],
                heat_colour(v, lo, hi, map.diverging).filled(),
            )))?;
            let mark = if map.marked.get(i).and_then(|r| r.get(j)).copied().unwrap_or(false) { "*" } else { "" };
            let text = format!("{v:.1}{mark}");
            chart.draw_series(std::iter::once(Text::new(
                text,
                (x + 0.5, y + 0.5),
                ("sans-serif", 13).into_font().color(&BLACK).pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                )),
            )))?;
        }
    }
    Ok(())
}
