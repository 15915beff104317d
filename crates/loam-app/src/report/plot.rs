//! A small log-log scatter plot drawn into an RGB buffer and written with the `png` crate, with
//! a built-in 3x5 bitmap font for titles and axis labels.

/// One point: x, y, whether it is on the Pareto front.
pub type Point = (f64, f64, bool);

/// One panel of the figure.
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Points; non-positive values are drawn at the axis minimum.
    pub points: Vec<Point>,
}

/// An RGB image.
pub struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

const BLACK: [u8; 3] = [20, 20, 20];
const GREY: [u8; 3] = [200, 200, 200];
const BLUE: [u8; 3] = [40, 90, 200];
const RED: [u8; 3] = [210, 40, 30];

/// 3x5 glyphs, rows top to bottom, 3 bits each (MSB left).
fn glyph(c: char) -> [u8; 5] {
    match c.to_ascii_lowercase() {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 3, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 2, 2],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        'a' => [2, 5, 7, 5, 5],
        'b' => [6, 5, 6, 5, 6],
        'c' => [3, 4, 4, 4, 3],
        'd' => [6, 5, 5, 5, 6],
        'e' => [7, 4, 6, 4, 7],
        'f' => [7, 4, 6, 4, 4],
        'g' => [3, 4, 5, 5, 3],
        'h' => [5, 5, 7, 5, 5],
        'i' => [7, 2, 2, 2, 7],
        'j' => [1, 1, 1, 5, 2],
        'k' => [5, 5, 6, 5, 5],
        'l' => [4, 4, 4, 4, 7],
        'm' => [5, 7, 7, 5, 5],
        'n' => [6, 5, 5, 5, 5],
        'o' => [2, 5, 5, 5, 2],
        'p' => [6, 5, 6, 4, 4],
        'q' => [2, 5, 5, 6, 3],
        'r' => [6, 5, 6, 5, 5],
        's' => [3, 4, 2, 1, 6],
        't' => [7, 2, 2, 2, 2],
        'u' => [5, 5, 5, 5, 7],
        'v' => [5, 5, 5, 5, 2],
        'w' => [5, 5, 7, 7, 5],
        'x' => [5, 5, 2, 5, 5],
        'y' => [5, 5, 2, 2, 2],
        'z' => [7, 1, 2, 4, 7],
        '.' => [0, 0, 0, 0, 2],
        ',' => [0, 0, 0, 2, 4],
        '-' => [0, 0, 7, 0, 0],
        '+' => [0, 2, 7, 2, 0],
        '=' => [0, 7, 0, 7, 0],
        '/' => [1, 1, 2, 4, 4],
        '(' => [1, 2, 2, 2, 1],
        ')' => [4, 2, 2, 2, 4],
        ':' => [0, 2, 0, 2, 0],
        '^' => [2, 5, 0, 0, 0],
        '*' => [0, 5, 2, 5, 0],
        _ => [0; 5],
    }
}

impl Canvas {
    /// A white canvas.
    pub fn new(w: usize, h: usize) -> Self {
        Self { w, h, px: vec![255; w * h * 3] }
    }

    fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 3;
            self.px[i..i + 3].copy_from_slice(&c);
        }
    }

    fn line(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
        let n = (x1 - x0).abs().max((y1 - y0).abs()).max(1);
        for i in 0..=n {
            self.set(x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * i / n, c);
        }
    }

    fn disc(&mut self, x: i64, y: i64, r: i64, c: [u8; 3]) {
        for dy in -r..=r {
            for dx in -r..=r {
                if dx * dx + dy * dy <= r * r {
                    self.set(x + dx, y + dy, c);
                }
            }
        }
    }

    fn ring(&mut self, x: i64, y: i64, r: i64, c: [u8; 3]) {
        for dy in -r..=r {
            for dx in -r..=r {
                let d = dx * dx + dy * dy;
                if d <= r * r && d >= (r - 1) * (r - 1) {
                    self.set(x + dx, y + dy, c);
                }
            }
        }
    }

    /// Draws `text` with its top-left at (x, y), `scale` pixels per font pixel.
    pub fn text(&mut self, x: i64, y: i64, text: &str, scale: i64, c: [u8; 3]) {
        for (i, ch) in text.chars().enumerate() {
            let g = glyph(ch);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..3 {
                    if bits & (4 >> col) != 0 {
                        for sy in 0..scale {
                            for sx in 0..scale {
                                self.set(x + (i as i64 * 4 + col) * scale + sx, y + row as i64 * scale + sy, c);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Draws `text` rotated a quarter turn (reading bottom to top), its bottom-left at (x, y).
    pub fn text_up(&mut self, x: i64, y: i64, text: &str, scale: i64, c: [u8; 3]) {
        for (i, ch) in text.chars().enumerate() {
            let g = glyph(ch);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..3 {
                    if bits & (4 >> col) != 0 {
                        for sy in 0..scale {
                            for sx in 0..scale {
                                self.set(x + row as i64 * scale + sx, y - (i as i64 * 4 + col) * scale - sy, c);
                            }
                        }
                    }
                }
            }
        }
    }

    /// PNG bytes.
    pub fn png(&self) -> Result<Vec<u8>, String> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.w as u32, self.h as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut writer = enc.write_header().map_err(|e| e.to_string())?;
            writer.write_image_data(&self.px).map_err(|e| e.to_string())?;
        }
        Ok(out)
    }
}

/// Decades spanning the positive values (at least one).
fn decades(values: impl Iterator<Item = f64>) -> (i32, i32) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| *v > 0.0 && v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0, 1);
    }
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    (a, b.max(a + 1))
}

fn tick_label(e: i32) -> String {
    if (-3..=3).contains(&e) {
        let v = 10f64.powi(e);
        if e >= 0 {
            format!("{v:.0}")
        } else {
            format!("{v:.*}", (-e) as usize)
        }
    } else {
        format!("1e{e}")
    }
}

/// Draws one panel into the rectangle (x0, y0, w, h).
fn draw_panel(c: &mut Canvas, p: &Panel, x0: i64, y0: i64, w: i64, h: i64) {
    let (left, right, top, bottom) = (x0 + 70, x0 + w - 20, y0 + 40, y0 + h - 50);
    let (xa, xb) = decades(p.points.iter().map(|q| q.0));
    let (ya, yb) = decades(p.points.iter().map(|q| q.1));
    let px = |v: f64| {
        let t = (v.max(10f64.powi(xa)).log10() - xa as f64) / (xb - xa) as f64;
        left + (t * (right - left) as f64).round() as i64
    };
    let py = |v: f64| {
        let t = (v.max(10f64.powi(ya)).log10() - ya as f64) / (yb - ya) as f64;
        bottom - (t * (bottom - top) as f64).round() as i64
    };
    for e in xa..=xb {
        let x = px(10f64.powi(e));
        c.line(x, top, x, bottom, GREY);
        let l = tick_label(e);
        c.text(x - l.len() as i64 * 4, bottom + 8, &l, 2, BLACK);
    }
    for e in ya..=yb {
        let y = py(10f64.powi(e));
        c.line(left, y, right, y, GREY);
        let l = tick_label(e);
        c.text(left - 8 - l.len() as i64 * 8, y - 5, &l, 2, BLACK);
    }
    c.line(left, bottom, right, bottom, BLACK);
    c.line(left, top, left, bottom, BLACK);
    c.text(x0 + 70, y0 + 10, &p.title, 3, BLACK);
    c.text((left + right) / 2 - p.x_label.len() as i64 * 4, bottom + 30, &p.x_label, 2, BLACK);
    c.text_up(x0 + 8, (top + bottom) / 2 + p.y_label.len() as i64 * 4, &p.y_label, 2, BLACK);
    let mut front: Vec<(f64, f64)> = p.points.iter().filter(|q| q.2).map(|q| (q.0, q.1)).collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    for pair in front.windows(2) {
        c.line(px(pair[0].0), py(pair[0].1), px(pair[1].0), py(pair[1].1), RED);
    }
    for q in &p.points {
        c.disc(px(q.0), py(q.1), 3, BLUE);
        if q.2 {
            c.ring(px(q.0), py(q.1), 7, RED);
        }
    }
}

/// Renders `panels` in a grid of `cols` columns, each `pw` x `ph` pixels, with a caption line.
pub fn render(panels: &[Panel], cols: usize, pw: usize, ph: usize, caption: &str) -> Result<Vec<u8>, String> {
    let rows = panels.len().div_ceil(cols.max(1));
    let mut c = Canvas::new(cols * pw, rows * ph + 30);
    for (i, p) in panels.iter().enumerate() {
        draw_panel(&mut c, p, ((i % cols) * pw) as i64, ((i / cols) * ph) as i64, pw as i64, ph as i64);
    }
    c.text(10, (rows * ph + 8) as i64, caption, 2, BLACK);
    c.png()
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
    fn render_writes_a_png_of_the_right_size() {
        let panel = Panel {
            title: "test".into(),
            x_label: "ms per step".into(),
            y_label: "error (m)".into(),
            points: vec![(0.5, 0.1, true), (5.0, 0.01, true), (2.0, 0.2, false), (1.0, 0.0, false)],
        };
        let bytes = render(&[panel], 1, 400, 300, "caption").unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let reader = decoder.read_info().unwrap();
        let info = reader.info();
        assert_eq!((info.width, info.height), (400, 330));
    }
}
