//! Line plots for the report, drawn into an RGB buffer and written as PNG: a title, axis labels,
//! numbered ticks at round values, and a legend naming each series. Text uses the 8 × 8
//! bitmap glyphs of `font8x8`, so the plots need no font files.

use std::path::Path;

use font8x8::{BASIC_FONTS, GREEK_FONTS, LATIN_FONTS, UnicodeFonts};

use cvasoccer_sim::error::Result;
use cvasoccer_sim::image_io::write_rgb_png;

/// One series of a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Its name in the legend; empty: not listed.
    pub label: String,
    /// Its (x, y) points; non-finite ones are skipped.
    pub points: Vec<(f64, f64)>,
    /// Its colour.
    pub colour: [u8; 3],
}

/// A line plot: white background, a grey grid at round tick values, one coloured polyline per
/// series.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    /// Width (pixels).
    pub width: usize,
    /// Height (pixels).
    pub height: usize,
    /// Title above the plot area; empty: none.
    pub title: String,
    /// Label under the x axis; empty: none.
    pub x_label: String,
    /// Label beside the y axis (written upwards); empty: none.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// Fixed y range; `None`: the data range.
    pub y_range: Option<(f64, f64)>,
}

/// Colours of the plots, in the order series are usually added.
pub const PLOT_COLOURS: [[u8; 3]; 6] =
    [[200, 40, 40], [30, 90, 200], [30, 150, 60], [200, 140, 20], [130, 50, 160], [90, 90, 90]];

/// Colour of text and axes.
pub const INK: [u8; 3] = [40, 40, 40];
const GRID: [u8; 3] = [225, 225, 225];
const ZERO_LINE: [u8; 3] = [150, 150, 150];
/// Glyph size (pixels).
const GLYPH: usize = 8;
/// Space between a tick label or a title and what it labels (pixels).
const GAP: usize = 4;

/// The pixel rectangle of the plot area: left, top, right, bottom (inclusive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Area {
    /// Left edge.
    pub left: f64,
    /// Top edge.
    pub top: f64,
    /// Right edge.
    pub right: f64,
    /// Bottom edge.
    pub bottom: f64,
}

/// The axis ranges a plot shows.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ranges {
    x: (f64, f64),
    y: (f64, f64),
}

impl LinePlot {
    /// An empty plot with no text.
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width: width.max(16),
            height: height.max(16),
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            series: Vec::new(),
            y_range: None,
        }
    }

    /// Sets the title.
    #[must_use]
    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.title = title.into();
        self
    }

    /// Sets the axis labels.
    #[must_use]
    pub fn labels(mut self, x: impl Into<String>, y: impl Into<String>) -> Self {
        self.x_label = x.into();
        self.y_label = y.into();
        self
    }

    /// Adds a series named `label` (empty: left out of the legend).
    #[must_use]
    pub fn with(
        mut self,
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        colour: [u8; 3],
    ) -> Self {
        self.series.push(Series { label: label.into(), points, colour });
        self
    }

    /// Fixes the y range.
    #[must_use]
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// The axis ranges: the finite data's, or the fixed y range; never empty.
    fn ranges(&self) -> Ranges {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in self.series.iter().flat_map(|s| s.points.iter()) {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        if let Some((lo, hi)) = self.y_range {
            (y0, y1) = (lo, hi);
        }
        let nonempty = |lo: f64, hi: f64| {
            if lo > hi {
                (0.0, 1.0)
            } else if hi - lo < 1e-12 {
                (lo, lo + 1.0)
            } else {
                (lo, hi)
            }
        };
        Ranges { x: nonempty(x0, x1), y: nonempty(y0, y1) }
    }

    /// Where the plot area lies: room on the left for the y label and the y tick labels, below
    /// for the x tick labels and the x label, above for the title.
    #[must_use]
    pub fn area(&self) -> Area {
        let r = self.ranges();
        let widest = ticks(r.y).iter().map(|t| t.1.chars().count()).max().unwrap_or(0);
        let y_label = if self.y_label.is_empty() { 0 } else { GLYPH + GAP };
        let left = GAP + y_label + widest * GLYPH + GAP;
        let top = if self.title.is_empty() { GAP + GLYPH / 2 } else { GAP + GLYPH + GAP };
        let x_label = if self.x_label.is_empty() { 0 } else { GLYPH + GAP };
        let bottom = GAP + GLYPH + GAP + x_label;
        // Room for half of the last x tick label on the right.
        let last = ticks(r.x).last().map_or(0, |t| t.1.chars().count());
        let right = (last * GLYPH / 2).max(GAP) + GAP;
        Area {
            left: left as f64,
            top: top as f64,
            right: (self.width.saturating_sub(right + 1)).max(left + 1) as f64,
            bottom: (self.height.saturating_sub(bottom + 1)).max(top + 1) as f64,
        }
    }

    /// Renders the plot (`height × width × 3` bytes).
    #[must_use]
    pub fn render(&self) -> Vec<u8> {
        let mut c =
            Canvas { w: self.width, h: self.height, px: vec![255u8; self.width * self.height * 3] };
        let r = self.ranges();
        let a = self.area();
        let (pw, ph) = (a.right - a.left, a.bottom - a.top);
        let to_px = |x: f64, y: f64| -> (f64, f64) {
            (
                a.left + (x - r.x.0) / (r.x.1 - r.x.0) * pw,
                a.top + (1.0 - (y - r.y.0) / (r.y.1 - r.y.0)) * ph,
            )
        };
        // Grid lines and labels at the ticks.
        for (x, label) in ticks(r.x) {
            let (gx, _) = to_px(x, r.y.0);
            c.line((gx, a.top), (gx, a.bottom), GRID);
            let half = label.chars().count() * GLYPH / 2;
            c.text(&label, (gx as usize).saturating_sub(half), a.bottom as usize + GAP, INK);
        }
        for (y, label) in ticks(r.y) {
            let (_, gy) = to_px(r.x.0, y);
            c.line((a.left, gy), (a.right, gy), GRID);
            let width = label.chars().count() * GLYPH;
            let top = (gy as usize).saturating_sub(GLYPH / 2);
            c.text(&label, (a.left as usize).saturating_sub(GAP + width), top, INK);
        }
        if r.y.0 < 0.0 && r.y.1 > 0.0 {
            let (_, zy) = to_px(r.x.0, 0.0);
            c.line((a.left, zy), (a.right, zy), ZERO_LINE);
        }
        c.line((a.left, a.bottom), (a.right, a.bottom), INK);
        c.line((a.left, a.top), (a.left, a.bottom), INK);
        for s in &self.series {
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .map(|&(x, y)| to_px(x, y.clamp(r.y.0, r.y.1)))
                .collect();
            for pair in pts.windows(2) {
                c.line(pair[0], pair[1], s.colour);
            }
            if pts.len() == 1 {
                c.line(pts[0], pts[0], s.colour);
            }
        }
        self.legend(&mut c, a);
        let centred = |text: &str, lo: f64, hi: f64| {
            let mid = (lo + hi) / 2.0;
            (mid as usize).saturating_sub(text.chars().count() * GLYPH / 2)
        };
        if !self.title.is_empty() {
            c.text(&self.title, centred(&self.title, 0.0, self.width as f64), GAP, INK);
        }
        if !self.x_label.is_empty() {
            let y = a.bottom as usize + GAP + GLYPH + GAP;
            c.text(&self.x_label, centred(&self.x_label, a.left, a.right), y, INK);
        }
        if !self.y_label.is_empty() {
            // Written upwards: it starts at the bottom of its span.
            let len = self.y_label.chars().count() * GLYPH;
            let bottom = ((a.top + a.bottom) / 2.0) as usize + len / 2;
            c.text_up(&self.y_label, GAP, bottom.min(self.height.saturating_sub(1)), INK);
        }
        c.px
    }

    /// The legend in the plot area's top-right corner: a short line in each named series'
    /// colour, then its name, on a white box.
    fn legend(&self, c: &mut Canvas, a: Area) {
        let named: Vec<&Series> = self.series.iter().filter(|s| !s.label.is_empty()).collect();
        let Some(widest) = named.iter().map(|s| s.label.chars().count()).max() else { return };
        let swatch = 2 * GLYPH;
        let row = GLYPH + GAP;
        let box_w = GAP + swatch + GAP + widest * GLYPH + GAP;
        let box_h = GAP + named.len() * row;
        let x0 = (a.right as usize).saturating_sub(box_w + GAP);
        let y0 = a.top as usize + GAP;
        c.fill(x0, y0, box_w, box_h, [255, 255, 255]);
        for (i, s) in named.iter().enumerate() {
            let y = y0 + GAP + i * row;
            let mid = (y + GLYPH / 2) as f64;
            c.line(((x0 + GAP) as f64, mid), ((x0 + GAP + swatch) as f64, mid), s.colour);
            c.text(&s.label, x0 + GAP + swatch + GAP, y, INK);
        }
    }

    /// Renders and writes the plot as a PNG.
    pub fn write(&self, path: &Path) -> Result<()> {
        write_rgb_png(path, self.width, self.height, &self.render())
    }
}

/// Ticks of an axis: "nice" values (1, 2 or 5 times a power of ten apart, two to five steps over
/// `range`) inside `range`, and their labels with as many decimals as the step needs.
fn ticks(range: (f64, f64)) -> Vec<(f64, String)> {
    let rough = (range.1 - range.0) / 5.0;
    let power = 10f64.powf(rough.log10().floor());
    let step =
        [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * power).find(|&s| s >= rough).unwrap_or(rough);
    let decimals = (-step.log10().floor()).clamp(0.0, 6.0) as usize;
    let first = (range.0 / step).ceil() as i64;
    let last = (range.1 / step + 1e-9).floor() as i64;
    (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            // k = 0 is written "0", never "-0.0".
            let label =
                if k == 0 { format!("{:.decimals$}", 0.0) } else { format!("{v:.decimals$}") };
            (v, label)
        })
        .collect()
}

/// An RGB pixel buffer.
struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    fn set(&mut self, x: usize, y: usize, c: [u8; 3]) {
        if x < self.w && y < self.h {
            let k = (y * self.w + x) * 3;
            self.px[k..k + 3].copy_from_slice(&c);
        }
    }

    fn fill(&mut self, x: usize, y: usize, w: usize, h: usize, c: [u8; 3]) {
        for yy in y..y + h {
            for xx in x..x + w {
                self.set(xx, yy, c);
            }
        }
    }

    /// A 2-pixel-wide line (simple DDA).
    fn line(&mut self, a: (f64, f64), b: (f64, f64), c: [u8; 3]) {
        let steps = (b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil().max(1.0) as usize;
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            let (x, y) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)] {
                let (px, py) = ((x + dx).round(), (y + dy).round());
                if px >= 0.0 && py >= 0.0 {
                    self.set(px as usize, py as usize, c);
                }
            }
        }
    }

    /// Text with its top-left corner at (x, y) (see [`glyph_rows`] for the characters drawn).
    fn text(&mut self, s: &str, x: usize, y: usize, c: [u8; 3]) {
        for (i, rows) in text_glyphs(s).into_iter().enumerate() {
            self.glyph(&rows, |gx, gy| (x + i * GLYPH + gx, y + gy), c);
        }
    }

    /// Text written upwards, its baseline on the right, starting at (x, bottom).
    fn text_up(&mut self, s: &str, x: usize, bottom: usize, c: [u8; 3]) {
        for (i, rows) in text_glyphs(s).into_iter().enumerate() {
            let start = bottom.saturating_sub(i * GLYPH);
            self.glyph(&rows, |gx, gy| (x + gy, start.saturating_sub(gx)), c);
        }
    }

    /// Sets the pixels of a glyph, placing glyph pixel (column, row) at `at(column, row)`.
    fn glyph(&mut self, rows: &[u8; 8], at: impl Fn(usize, usize) -> (usize, usize), c: [u8; 3]) {
        for (gy, bits) in rows.iter().enumerate() {
            for gx in 0..GLYPH {
                if bits >> gx & 1 == 1 {
                    let (x, y) = at(gx, gy);
                    self.set(x, y, c);
                }
            }
        }
    }
}

/// The 8×8 glyph of `ch`: ASCII, Latin-1 (±, ½, ², ×) and Greek (λ, μ, σ) from font8x8, the
/// minus sign and dashes as a hyphen, an ellipsis as three dots, and an outlined box for any
/// other character, so that nothing drops out silently.
fn glyph_rows(ch: char) -> [u8; 8] {
    const ELLIPSIS: [u8; 8] = [0, 0, 0, 0, 0, 0, 0x49, 0];
    const MISSING: [u8; 8] = [0x7E, 0x42, 0x42, 0x42, 0x42, 0x42, 0x7E, 0];
    let dash = matches!(ch, '\u{2212}' | '\u{2013}' | '\u{2014}');
    let ch = if dash { '-' } else { ch };
    if ch == '\u{2026}' {
        return ELLIPSIS;
    }
    BASIC_FONTS
        .get(ch)
        .or_else(|| LATIN_FONTS.get(ch))
        .or_else(|| GREEK_FONTS.get(ch))
        .unwrap_or(MISSING)
}

/// One glyph per character cell of `s`: a combining circumflex (R̂) puts a hat on the cell
/// before it instead of taking a cell.
fn text_glyphs(s: &str) -> Vec<[u8; 8]> {
    // A short bar over the letter's centre columns.
    const HAT: u8 = 0x1C;
    let mut out: Vec<[u8; 8]> = Vec::new();
    for ch in s.chars() {
        match (ch, out.last_mut()) {
            ('\u{0302}', Some(last)) => {
                // Lower the letter one row (its bottom row is the font's blank one) and put
                // the hat in the top row.
                last.rotate_right(1);
                last[0] = HAT;
            }
            _ => out.push(glyph_rows(ch)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::{glyph_rows, text_glyphs, ticks};

    #[test]
    fn the_report_symbols_have_glyphs() {
        let blank = [0u8; 8];
        let missing = glyph_rows('\u{2603}');
        for ch in ['λ', 'μ', 'σ', '±', '½', '²', '×', '−', '–', '…', 'a', 'R'] {
            let g = glyph_rows(ch);
            assert!(g != blank && g != missing, "{ch:?} has no glyph");
        }
        assert_ne!(missing, blank, "an unknown character is drawn as a box, not dropped");
        // R̂ is one cell: the R with a hat.
        let hat = text_glyphs("R\u{0302}");
        assert_eq!(hat.len(), 1);
        let pixels = |g: &[u8; 8]| g.iter().map(|r| r.count_ones()).sum::<u32>();
        assert!(pixels(&hat[0]) > pixels(&glyph_rows('R')));
        assert_eq!(text_glyphs("log|R\u{0302}|").len(), 6);
    }

    fn labels(range: (f64, f64)) -> Vec<String> {
        ticks(range).into_iter().map(|t| t.1).collect()
    }

    #[test]
    fn ticks_are_round_values_inside_the_range() {
        assert_eq!(labels((0.0, 1.0)), ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        assert_eq!(labels((-10.0, 10.0)), ["-10", "-5", "0", "5", "10"]);
        assert_eq!(labels((150.0, 3000.0)), ["1000", "2000", "3000"]);
        assert_eq!(labels((1.0, 10.0)), ["2", "4", "6", "8", "10"]);
        assert_eq!(labels((-0.3, 0.25)), ["-0.2", "0.0", "0.2"]);
    }
}
