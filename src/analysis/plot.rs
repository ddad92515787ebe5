//! A small log-log line chart rendered straight to an RGB image.
//!
//! `rtx converge` needs one plot of error against time. A plotting crate
//! would pull in a font stack and system font lookup; this module draws
//! lines, markers and a built-in 5x7 pixel font (upper-case letters, digits
//! and a little punctuation), which is all the chart needs.

use image::{Rgb, RgbImage};

/// One line of the chart: a label and its (x, y) points, both > 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

const WIDTH: u32 = 960;
const HEIGHT: u32 = 640;
const LEFT: i32 = 110;
const RIGHT: i32 = 30;
const TOP: i32 = 60;
const BOTTOM: i32 = 80;
const TEXT_SCALE: i32 = 2;

const PALETTE: [[u8; 3]; 8] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];

/// Draws `series` on logarithmic axes.
pub fn log_log_chart(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> RgbImage {
    let mut canvas = Canvas {
        image: RgbImage::from_pixel(WIDTH, HEIGHT, Rgb([255, 255, 255])),
    };
    let points = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|(x, y)| *x > 0.0 && *y > 0.0);
    let (mut x_min, mut x_max, mut y_min, mut y_max) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in points {
        x_min = x_min.min(x.log10());
        x_max = x_max.max(x.log10());
        y_min = y_min.min(y.log10());
        y_max = y_max.max(y.log10());
    }
    if x_min > x_max {
        (x_min, x_max, y_min, y_max) = (0.0, 1.0, 0.0, 1.0);
    }
    let (x_low, x_high) = (x_min.floor(), x_max.ceil().max(x_min.floor() + 1.0));
    let (y_low, y_high) = (y_min.floor(), y_max.ceil().max(y_min.floor() + 1.0));
    let plot_width = WIDTH as i32 - LEFT - RIGHT;
    let plot_height = HEIGHT as i32 - TOP - BOTTOM;
    let to_pixel = |x: f64, y: f64| -> (i32, i32) {
        let px = LEFT as f64 + (x.log10() - x_low) / (x_high - x_low) * plot_width as f64;
        let py = (TOP + plot_height) as f64 - (y.log10() - y_low) / (y_high - y_low) * plot_height as f64;
        (px.round() as i32, py.round() as i32)
    };

    let grid = [225, 225, 225];
    let axis = [60, 60, 60];
    for decade in x_low as i32..=x_high as i32 {
        let (px, _) = to_pixel(10f64.powi(decade), 10f64.powf(y_low));
        canvas.line(px, TOP, px, TOP + plot_height, grid, 1);
        let label = decade_label(decade);
        let text_width = text_width(&label);
        canvas.text(px - text_width / 2, TOP + plot_height + 12, &label, axis);
    }
    for decade in y_low as i32..=y_high as i32 {
        let (_, py) = to_pixel(10f64.powf(x_low), 10f64.powi(decade));
        canvas.line(LEFT, py, LEFT + plot_width, py, grid, 1);
        let label = decade_label(decade);
        canvas.text(LEFT - 12 - text_width(&label), py - 7, &label, axis);
    }
    canvas.line(LEFT, TOP, LEFT, TOP + plot_height, axis, 2);
    canvas.line(
        LEFT,
        TOP + plot_height,
        LEFT + plot_width,
        TOP + plot_height,
        axis,
        2,
    );
    canvas.text(LEFT, 20, title, axis);
    canvas.text(
        LEFT + plot_width / 2 - text_width(x_label) / 2,
        HEIGHT as i32 - 36,
        x_label,
        axis,
    );
    canvas.text(10, TOP - 30, y_label, axis);

    for (index, line) in series.iter().enumerate() {
        let color = PALETTE[index % PALETTE.len()];
        let pixels: Vec<(i32, i32)> = line
            .points
            .iter()
            .filter(|(x, y)| *x > 0.0 && *y > 0.0)
            .map(|(x, y)| to_pixel(*x, *y))
            .collect();
        for pair in pixels.windows(2) {
            canvas.line(pair[0].0, pair[0].1, pair[1].0, pair[1].1, color, 2);
        }
        for (px, py) in &pixels {
            canvas.square(*px, *py, 4, color);
        }
    }

    // Legend, top right inside the plot area.
    let legend_width = series.iter().map(|s| text_width(&s.label)).max().unwrap_or(0) + 50;
    let legend_x = LEFT + plot_width - legend_width - 10;
    let mut legend_y = TOP + 10;
    for (index, line) in series.iter().enumerate() {
        let color = PALETTE[index % PALETTE.len()];
        canvas.line(legend_x, legend_y + 7, legend_x + 30, legend_y + 7, color, 3);
        canvas.text(legend_x + 40, legend_y, &line.label, [30, 30, 30]);
        legend_y += 22;
    }
    canvas.image
}

/// `10^decade` written as a plain decimal where short, else as `1E-5`.
fn decade_label(decade: i32) -> String {
    match decade {
        -4..=-1 => format!("0.{}1", "0".repeat((-decade - 1) as usize)),
        0..=4 => format!("1{}", "0".repeat(decade as usize)),
        _ => format!("1E{decade}"),
    }
}

/// Least-squares slope of `log y` against `log x`, if at least two points.
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if logs.len() < 2 {
        return None;
    }
    let n = logs.len() as f64;
    let mean_x = logs.iter().map(|p| p.0).sum::<f64>() / n;
    let mean_y = logs.iter().map(|p| p.1).sum::<f64>() / n;
    let covariance: f64 = logs.iter().map(|p| (p.0 - mean_x) * (p.1 - mean_y)).sum();
    let variance: f64 = logs.iter().map(|p| (p.0 - mean_x).powi(2)).sum();
    (variance > 0.0).then(|| covariance / variance)
}

fn text_width(text: &str) -> i32 {
    text.chars().count() as i32 * 6 * TEXT_SCALE
}

struct Canvas {
    image: RgbImage,
}

impl Canvas {
    fn put(&mut self, x: i32, y: i32, color: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as u32) < self.image.width() && (y as u32) < self.image.height() {
            self.image.put_pixel(x as u32, y as u32, Rgb(color));
        }
    }

    fn square(&mut self, x: i32, y: i32, half: i32, color: [u8; 3]) {
        for dy in -half..=half {
            for dx in -half..=half {
                self.put(x + dx, y + dy, color);
            }
        }
    }

    /// A line of the given thickness (Bresenham with a square brush).
    fn line(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, color: [u8; 3], thickness: i32) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut error) = (x0, y0, dx + dy);
        let brush = (thickness - 1) / 2;
        loop {
            for oy in -brush..=thickness / 2 {
                for ox in -brush..=thickness / 2 {
                    self.put(x + ox, y + oy, color);
                }
            }
            if x == x1 && y == y1 {
                break;
            }
            let doubled = 2 * error;
            if doubled >= dy {
                error += dy;
                x += sx;
            }
            if doubled <= dx {
                error += dx;
                y += sy;
            }
        }
    }

    fn text(&mut self, x: i32, y: i32, text: &str, color: [u8; 3]) {
        for (index, character) in text.chars().enumerate() {
            let rows = glyph(character.to_ascii_uppercase());
            let origin_x = x + index as i32 * 6 * TEXT_SCALE;
            for (row, bits) in rows.iter().enumerate() {
                for column in 0..5 {
                    if bits & (0x10 >> column) != 0 {
                        for sy in 0..TEXT_SCALE {
                            for sx in 0..TEXT_SCALE {
                                self.put(
                                    origin_x + column * TEXT_SCALE + sx,
                                    y + row as i32 * TEXT_SCALE + sy,
                                    color,
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}

/// 5x7 glyphs, one 5-bit row each, leftmost pixel in bit 4.
fn glyph(character: char) -> [u8; 7] {
    match character {
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        ',' => [0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '+' => [0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00],
        '=' => [0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        '/' => [0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00],
        ':' => [0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00],
        '^' => [0x04, 0x0A, 0x11, 0x00, 0x00, 0x00, 0x00],
        '%' => [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03],
        _ => [0x00; 7],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_of_a_power_law_is_its_exponent() {
        let points: Vec<(f64, f64)> = [1.0f64, 2.0, 4.0, 8.0]
            .iter()
            .map(|x| (*x, 3.0 * x.powf(-0.5)))
            .collect();
        assert!((log_log_slope(&points).expect("slope") + 0.5).abs() < 1e-12);
        assert!(log_log_slope(&points[..1]).is_none());
    }

    #[test]
    fn chart_draws_each_series_in_its_colour() {
        let series = vec![
            Series {
                label: "A".into(),
                points: vec![(0.01, 0.1), (0.1, 0.03)],
            },
            Series {
                label: "B".into(),
                points: vec![(0.02, 0.2), (0.2, 0.01)],
            },
        ];
        let image = log_log_chart("T", "X", "Y", &series);
        for colour in &PALETTE[..2] {
            assert!(
                image.pixels().any(|p| p.0 == *colour),
                "colour {colour:?} missing"
            );
        }
    }

    #[test]
    fn decade_labels_read_naturally() {
        assert_eq!(decade_label(-2), "0.01");
        assert_eq!(decade_label(0), "1");
        assert_eq!(decade_label(2), "100");
        assert_eq!(decade_label(-6), "1E-6");
    }
}
