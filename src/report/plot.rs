//! Plots of result curves with error bars, drawn like the paper's figures (SPEC §4): SVG and PNG
//! through plotters. Fixed strategies are dotted, active learning is solid, as in Figures 4 and 6.

use plotters::prelude::*;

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

/// One panel: axes, title and lines.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The lines.
    pub lines: Vec<Line>,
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

/// The picture size of a figure with `panels` side by side.
fn size(panels: &[Panel]) -> (u32, u32) {
    ((480 * panels.len() as u32).max(640), 420)
}

/// Draws the title and the panels side by side (one row) onto `root`.
fn draw<DB: DrawingBackend>(root: DrawingArea<DB, plotters::coord::Shift>, title: &str, panels: &[Panel]) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(|e| e.to_string())?;
    for (panel, area) in panels.iter().zip(root.split_evenly((1, panels.len()))) {
        draw_panel(&area, panel).map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Renders `panels` side by side (one row) into an SVG document.
pub fn render_svg(title: &str, panels: &[Panel]) -> Result<String, String> {
    let mut svg = String::new();
    draw(SVGBackend::with_string(&mut svg, size(panels)).into_drawing_area(), title, panels)?;
    Ok(svg)
}

/// Renders the same figure as a PNG image (text through the system's fonts, via fontconfig).
pub fn render_png(title: &str, panels: &[Panel]) -> Result<Vec<u8>, String> {
    let (w, h) = size(panels);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    draw(BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area(), title, panels)?;
    let mut png_bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut png_bytes, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(&rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(png_bytes)
}

/// A figure in both formats: `<stem>.svg` and `<stem>.png`, as result files.
pub fn figure_files(stem: &str, title: &str, panels: &[Panel]) -> Vec<(String, Vec<u8>)> {
    let svg = render_svg(title, panels).expect("an SVG renders into memory");
    let png = render_png(title, panels).expect("a PNG renders into memory");
    vec![(format!("{stem}.svg"), svg.into_bytes()), (format!("{stem}.png"), png)]
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, plotters::coord::Shift>, panel: &Panel) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let xs = panel.lines.iter().flat_map(|l| l.points.iter().map(|p| p.0));
    let (x_min, x_max) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    let ys = panel.lines.iter().flat_map(|l| l.points.iter().flat_map(|p| [p.1 - p.2, p.1 + p.2]));
    let (y_min, y_max) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
    let pad_y = ((y_max - y_min) * 0.08).max(1e-9);
    let pad_x = ((x_max - x_min) * 0.04).max(0.5);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d((x_min - pad_x)..(x_max + pad_x), (y_min - pad_y)..(y_max + pad_y))?;
    let mut distinct: Vec<f64> = panel.lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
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
            line.points.iter().map(|&(x, m, e)| ErrorBar::new_vertical(x, m - e, m, m + e, colour.filled(), 6)),
        )?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()?;
    Ok(())
}
