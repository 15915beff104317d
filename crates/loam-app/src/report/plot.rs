//! Log-log plots with `plotters` into an RGB buffer, written as PNG with the `png` crate: points
//! (measurements, optionally a Pareto front ringed and joined) and curves (laws, as lines).
//! Text is drawn by `ab_glyph` with DejaVu Sans bundled in the binary (`assets/`, Bitstream Vera
//! licence), so a machine without system fonts draws the same picture.

use std::collections::BTreeSet;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

/// The bundled font (DejaVu Sans 2.37, see `assets/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// One point of a panel.
#[derive(Clone, Debug)]
pub struct Point {
    /// x (drawn at the axis minimum when not positive).
    pub x: f64,
    /// y (drawn at the axis minimum when not positive).
    pub y: f64,
    /// Whether it is on the Pareto front (ringed and joined by the front's line).
    pub front: bool,
    /// The series it belongs to: its colour and its legend entry.
    pub series: String,
    /// A short label written beside the point, e.g. `K=2`.
    pub tag: String,
}

/// One panel of the figure.
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The points.
    pub points: Vec<Point>,
    /// The curves, drawn as lines under the points.
    pub curves: Vec<Curve>,
}

/// A curve of a panel: a law drawn as a line through its samples.
#[derive(Clone, Debug)]
pub struct Curve {
    /// The series it belongs to: its colour and its legend entry.
    pub series: String,
    /// Its samples (x, y), joined in this order; a law with a jump is two curves of one series.
    pub samples: Vec<(f64, f64)>,
}

/// `n` ≥ 2 values from `lo` to `hi` (both positive), evenly spaced on a log axis: the x of a
/// curve's samples.
pub fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let n = n.max(2);
    (0..n).map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64)).collect()
}

/// One line of the legend: a series and how it is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendEntry {
    /// The series' name.
    pub series: String,
    /// It has points (a dot in the legend).
    pub dots: bool,
    /// It has curves (a line in the legend).
    pub line: bool,
}

/// What the legend lists for `panels`: each series drawn, as dots and/or a line, in the
/// colours' order; and whether a Pareto front is drawn (some point is on it).
pub fn legend_entries(panels: &[Panel]) -> (Vec<LegendEntry>, bool) {
    let names: BTreeSet<&str> = panels.iter().flat_map(|p| p.points.iter().map(|q| q.series.as_str()).chain(p.curves.iter().map(|c| c.series.as_str()))).collect();
    let entries = names
        .into_iter()
        .map(|name| LegendEntry {
            series: name.to_string(),
            dots: panels.iter().any(|p| p.points.iter().any(|q| q.series == name)),
            line: panels.iter().any(|p| p.curves.iter().any(|c| c.series == name)),
        })
        .collect();
    (entries, panels.iter().any(|p| p.points.iter().any(|q| q.front)))
}

/// Colours that stay apart on white (Tableau 10).
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn register() -> Result<(), String> {
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *ONCE.get_or_init(|| register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err("the bundled font does not load".into())
    }
}

/// The colour of `series` among `all` (in their sorted order).
pub fn colour(all: &[String], series: &str) -> RGBColor {
    let i = all.iter().position(|s| s == series).unwrap_or(0);
    COLOURS[i % COLOURS.len()]
}

/// A log axis range over the positive values, padded by a fifth of a decade on each side.
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.filter(|v| v.is_finite() && *v > 0.0).fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return 0.1..10.0;
    }
    let (lo, hi) = if hi / lo < 10.0 { (lo / 3.0, hi * 3.0) } else { (lo, hi) };
    let pad = 10f64.powf(0.2);
    lo / pad..hi * pad
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn draw_panel(area: &Area, p: &Panel, series: &[String]) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<_>| e.to_string();
    let samples = || p.curves.iter().flat_map(|c| c.samples.iter().copied());
    let xr = log_range(p.points.iter().map(|q| q.x).chain(samples().map(|s| s.0)));
    let yr = log_range(p.points.iter().map(|q| q.y).chain(samples().map(|s| s.1)));
    let (x0, y0) = (xr.start, yr.start);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FAMILY, 18))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(xr.log_scale(), yr.log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_labels(8)
        .y_labels(8)
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 14))
        .x_label_formatter(&|v| format!("{}", (v * 1000.0).round() / 1000.0))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(err)?;
    let at = |q: &Point| (if q.x > 0.0 { q.x } else { x0 }, if q.y > 0.0 { q.y } else { y0 });
    for c in &p.curves {
        let line = c.samples.iter().copied().filter(|&(x, y)| x > 0.0 && y > 0.0);
        chart.draw_series(LineSeries::new(line, colour(series, &c.series).stroke_width(CURVE_WIDTH))).map_err(err)?;
    }
    let mut front: Vec<(f64, f64)> = p.points.iter().filter(|q| q.front).map(at).collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart.draw_series(LineSeries::new(front, BLACK.mix(0.5).stroke_width(1))).map_err(err)?;
    for s in series.iter().filter(|s| p.points.iter().any(|q| &q.series == *s)) {
        let c = colour(series, s);
        let pts: Vec<&Point> = p.points.iter().filter(|q| &q.series == s).collect();
        chart.draw_series(pts.iter().map(|q| Circle::new(at(q), 5, c.filled()))).map_err(err)?;
        chart.draw_series(pts.iter().filter(|q| q.front).map(|q| Circle::new(at(q), 9, BLACK.stroke_width(2)))).map_err(err)?;
        let font = (FAMILY, 11).into_font().color(&c);
        chart
            .draw_series(pts.iter().map(|q| EmptyElement::at(at(q)) + Text::new(q.tag.clone(), (7, -12), font.clone())))
            .map_err(err)?;
    }
    Ok(())
}

/// Width of a curve's line, pixels.
const CURVE_WIDTH: u32 = 2;

/// The legend, in a column right of the panels: each series as it is drawn (a dot, a line, or
/// a line through a dot), then the front's marks when a front is drawn.
fn draw_legend(area: &Area, series: &[String], entries: &[LegendEntry], front: bool) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<_>| e.to_string();
    let font = (FAMILY, 13).into_font().color(&BLACK);
    area.draw_text("legend", &(FAMILY, 14).into_font().color(&BLACK), (12, 36)).map_err(err)?;
    let row = |i: usize| 62 + 22 * i as i32;
    for (i, e) in entries.iter().enumerate() {
        let c = colour(series, &e.series);
        if e.line {
            area.draw(&PathElement::new(vec![(8, row(i)), (32, row(i))], c.stroke_width(CURVE_WIDTH))).map_err(err)?;
        }
        if e.dots {
            area.draw(&Circle::new((20, row(i)), 5, c.filled())).map_err(err)?;
        }
        area.draw_text(&e.series, &font, (38, row(i) - 7)).map_err(err)?;
    }
    if front {
        let y = row(entries.len()) + 6;
        area.draw(&Circle::new((20, y), 9, BLACK.stroke_width(2))).map_err(err)?;
        area.draw(&PathElement::new(vec![(8, y + 22), (32, y + 22)], BLACK.mix(0.5))).map_err(err)?;
        area.draw_text("pareto front:", &font, (38, y - 7)).map_err(err)?;
        area.draw_text("ringed, joined", &font, (38, y + 15)).map_err(err)?;
    }
    Ok(())
}

/// Width of the legend column.
pub const LEGEND_W: u32 = 150;

/// Renders `panels` in a grid of `cols` columns, each `pw` x `ph` pixels (less a legend column
/// at the right), with a caption line below; points and curves are coloured by series, points
/// labelled.
pub fn render(panels: &[Panel], cols: usize, pw: usize, ph: usize, caption: &str) -> Result<Vec<u8>, String> {
    register()?;
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let (w, h) = ((cols * pw) as u32, (rows * ph + 30) as u32);
    let (entries, front) = legend_entries(panels);
    let series: Vec<String> = entries.iter().map(|e| e.series.clone()).collect();
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| e.to_string();
        root.fill(&WHITE).map_err(err)?;
        let (top, footer) = root.split_vertically((rows * ph) as u32);
        let (grid, legend) = top.split_horizontally(w.saturating_sub(LEGEND_W));
        draw_legend(&legend, &series, &entries, front)?;
        for (p, area) in panels.iter().zip(grid.split_evenly((rows, cols))) {
            draw_panel(&area, p, &series)?;
        }
        footer.draw_text(caption, &(FAMILY, 14).into_font().color(&BLACK), (10, 8)).map_err(err)?;
        root.present().map_err(err)?;
    }
    encode_rgb(&rgb, w, h)
}

fn encode_rgb(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(rgb).map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())?;
    }
    Ok(bytes)
}

/// Marks the Pareto front of (time, error) points: those no other point beats on both (lower
/// or equal time and strictly lower error, or strictly lower time and equal error).
pub fn pareto(points: &[(f64, f64)]) -> Vec<bool> {
    points
        .iter()
        .map(|&(t, e)| !points.iter().any(|&(t2, e2)| (t2 <= t && e2 < e) || (t2 < t && e2 <= e)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pareto_keeps_the_non_dominated() {
        let p = [(1.0, 5.0), (2.0, 3.0), (3.0, 4.0), (4.0, 1.0), (1.5, 5.0)];
        assert_eq!(pareto(&p), vec![true, true, false, true, false]);
    }

    #[test]
    fn render_writes_a_png_of_the_right_size_with_coloured_series() {
        let pt = |x, y, front, series: &str, tag: &str| Point { x, y, front, series: series.into(), tag: tag.into() };
        let panel = Panel {
            title: "test".into(),
            x_label: "ms per step".into(),
            y_label: "error (m)".into(),
            points: vec![pt(0.5, 0.1, true, "K", "K=2"), pt(5.0, 0.01, true, "dt", "dt=1/30"), pt(2.0, 0.2, false, "K", "K=3"), pt(1.0, 0.0, false, "base", "base")],
            curves: Vec::new(),
        };
        let bytes = render(&[panel], 1, 400, 300, "caption").unwrap();
        // Left for a look: the temp folder's loam-plot-test.png.
        let _ = std::fs::write(std::env::temp_dir().join("loam-plot-test.png"), &bytes);
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let (w, h) = (reader.info().width, reader.info().height);
        assert_eq!((w, h), (400, 330));
        let mut px = vec![0; reader.output_buffer_size()];
        reader.next_frame(&mut px).unwrap();
        // Each series' colour appears (its points and its legend entry).
        for c in [COLOURS[0], COLOURS[1], COLOURS[2]] {
            assert!(px.chunks_exact(3).any(|p| p == [c.0, c.1, c.2]), "colour {c:?} drawn");
        }
        // Text was drawn: dark pixels in the caption strip.
        let caption_dark = px[(300 * 400 * 3)..].chunks_exact(3).filter(|p| p[0] < 100 && p[1] < 100 && p[2] < 100).count();
        assert!(caption_dark > 20, "caption text drawn ({caption_dark} dark pixels)");
    }
}
