//! Colour vision: HSV classification, connected blobs and the image features of section 4.
//!
//! # Pipeline
//!
//! 1. Each pixel is classified as ball (red), goal (blue), robot (yellow) or background by hue,
//!    saturation and value thresholds ([`VisionConfig`]). For speed the rule is evaluated once per
//!    cell of a colour lookup table ([`ColourLut`]): RGB reduced to [`LUT_BITS`] bits per channel,
//!    each cell labelled by the float HSV rule at its centre colour.
//! 2. Each image row is run-length encoded per label, runs of the same label in consecutive rows
//!    are merged with union–find, using **8-connectivity** (runs touching diagonally join).
//! 3. The largest blob of each colour gives the features ([`Features`]).
//!
//! # Feature conventions
//!
//! Pixel `(i, j)` has centre `(i + 0.5, j + 0.5)`; centroids are means of pixel centres, areas are
//! pixel counts (pixels²). The ball radius is `sqrt(area / π)`. The robot width and height are the
//! extent of its blob's bounding box. The goal corners are the extreme blob points along the image
//! diagonals, measured on the outer pixel corners: top-left minimises `x + y`, top-right maximises
//! `x − y`, bottom-right maximises `x + y`, bottom-left minimises `x − y` (ties are averaged); they
//! are listed clockwise from top-left.
//!
//! An object is visible when its largest blob has at least [`VisionConfig::min_area`] pixels.
//! **An object out of view has all its numbers set to zero and its flag false**; last-seen values
//! are never carried over, so downstream identification must split its data at visibility gaps.

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::frame::Frame;

/// Length of the ball feature vector: (cx, cy, area, radius).
pub const BALL_DIM: usize = 4;
/// Length of the goal feature vector: 4 corners (x, y) clockwise from top-left, then cx, cy, area.
pub const GOAL_DIM: usize = 11;
/// Length of the robot feature vector: (cx, cy, area, width, height).
pub const ROBOT_DIM: usize = 5;
/// Length of [`Features::as_array`]: ball, goal and robot vectors, then the three visibility flags.
pub const FEATURE_DIM: usize = BALL_DIM + GOAL_DIM + ROBOT_DIM + 3;
/// Names of the values of [`Features::as_array`], in order.
pub const FEATURE_NAMES: [&str; FEATURE_DIM] = [
    "ball_cx",
    "ball_cy",
    "ball_area",
    "ball_radius",
    "goal_x1",
    "goal_y1",
    "goal_x2",
    "goal_y2",
    "goal_x3",
    "goal_y3",
    "goal_x4",
    "goal_y4",
    "goal_cx",
    "goal_cy",
    "goal_area",
    "robot_cx",
    "robot_cy",
    "robot_area",
    "robot_width",
    "robot_height",
    "ball_visible",
    "goal_visible",
    "robot_visible",
];

/// Bits kept per RGB channel by the colour lookup table.
pub const LUT_BITS: u32 = 5;
/// Number of cells of the colour lookup table.
pub const LUT_SIZE: usize = 1 << (3 * LUT_BITS);

/// The label of a pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum ColourClass {
    /// Anything else.
    #[serde(alias = "background")]
    Background = 0,
    /// Red: the ball.
    #[serde(alias = "ball")]
    Ball = 1,
    /// Blue: the goal.
    #[serde(alias = "goal")]
    Goal = 2,
    /// Yellow: a robot.
    #[serde(alias = "robot")]
    Robot = 3,
}

impl ColourClass {
    /// The three object classes, in feature order.
    pub const OBJECTS: [Self; 3] = [Self::Ball, Self::Goal, Self::Robot];

    /// The class with label byte `v` (unknown bytes are background).
    #[must_use]
    pub fn from_u8(v: u8) -> Self {
        match v {
            1 => Self::Ball,
            2 => Self::Goal,
            3 => Self::Robot,
            _ => Self::Background,
        }
    }
}

/// A box in HSV space. Hue in degrees `[0, 360)`; if `hue_min_deg > hue_max_deg` the range wraps
/// through 0 (as red does). Saturation and value in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HsvRange {
    /// Lowest hue (degrees), inclusive.
    pub hue_min_deg: f32,
    /// Highest hue (degrees), inclusive.
    pub hue_max_deg: f32,
    /// Lowest saturation, inclusive.
    pub sat_min: f32,
    /// Lowest value, inclusive.
    pub val_min: f32,
}

impl HsvRange {
    /// Whether `hsv = [h (deg), s, v]` lies in the range.
    #[must_use]
    pub fn contains(&self, hsv: [f32; 3]) -> bool {
        let [h, s, v] = hsv;
        let hue_ok = if self.hue_min_deg <= self.hue_max_deg {
            h >= self.hue_min_deg && h <= self.hue_max_deg
        } else {
            h >= self.hue_min_deg || h <= self.hue_max_deg
        };
        hue_ok && s >= self.sat_min && v >= self.val_min
    }

    fn validate(&self, field: &'static str) -> Result<()> {
        let ok = |x: f32, lo: f32, hi: f32| x.is_finite() && x >= lo && x <= hi;
        if !(ok(self.hue_min_deg, 0.0, 360.0)
            && ok(self.hue_max_deg, 0.0, 360.0)
            && ok(self.sat_min, 0.0, 1.0)
            && ok(self.val_min, 0.0, 1.0))
        {
            return Err(Error::InvalidConfig {
                field,
                reason: format!(
                    "hues must be in [0, 360] and saturation, value in [0, 1], got {self:?}"
                ),
            });
        }
        Ok(())
    }
}

/// Colour thresholds and blob filtering.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct VisionConfig {
    /// Red ball.
    pub ball: HsvRange,
    /// Blue goal.
    pub goal: HsvRange,
    /// Yellow robot.
    pub robot: HsvRange,
    /// Smallest blob (pixels) that makes an object visible.
    pub min_area: u32,
}

impl Default for VisionConfig {
    fn default() -> Self {
        Self {
            ball: HsvRange { hue_min_deg: 340.0, hue_max_deg: 20.0, sat_min: 0.5, val_min: 0.2 },
            goal: HsvRange { hue_min_deg: 200.0, hue_max_deg: 260.0, sat_min: 0.5, val_min: 0.2 },
            robot: HsvRange { hue_min_deg: 35.0, hue_max_deg: 75.0, sat_min: 0.5, val_min: 0.3 },
            min_area: 4,
        }
    }
}

impl VisionConfig {
    /// Checks every threshold; returns the first problem found.
    pub fn validate(&self) -> Result<()> {
        self.ball.validate("vision.ball")?;
        self.goal.validate("vision.goal")?;
        self.robot.validate("vision.robot")?;
        if self.min_area == 0 {
            return Err(Error::InvalidConfig {
                field: "vision.min_area",
                reason: "must be at least 1".to_owned(),
            });
        }
        Ok(())
    }

    /// The float HSV rule: the class of colour `rgb`. Where ranges overlap, ball wins over goal,
    /// goal over robot.
    #[must_use]
    pub fn classify(&self, rgb: [u8; 3]) -> ColourClass {
        let hsv = rgb_to_hsv(rgb);
        if self.ball.contains(hsv) {
            ColourClass::Ball
        } else if self.goal.contains(hsv) {
            ColourClass::Goal
        } else if self.robot.contains(hsv) {
            ColourClass::Robot
        } else {
            ColourClass::Background
        }
    }
}

/// RGB bytes to `[hue (degrees, [0, 360)), saturation, value]` (saturation and value in `[0, 1]`;
/// grey has hue 0 and saturation 0).
#[must_use]
pub fn rgb_to_hsv(rgb: [u8; 3]) -> [f32; 3] {
    let [r, g, b] = rgb.map(|c| f32::from(c) / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let delta = max - min;
    let v = max;
    let s = if max > 0.0 { delta / max } else { 0.0 };
    if delta <= 0.0 {
        return [0.0, s, v];
    }
    let h = if max == r {
        60.0 * ((g - b) / delta)
    } else if max == g {
        60.0 * ((b - r) / delta + 2.0)
    } else {
        60.0 * ((r - g) / delta + 4.0)
    };
    let h = if h < 0.0 { h + 360.0 } else { h };
    [if h >= 360.0 { h - 360.0 } else { h }, s, v]
}

/// The colour lookup table: [`LUT_BITS`] bits per channel → class, built from the float HSV rule
/// evaluated at each cell's centre colour.
#[derive(Clone)]
pub struct ColourLut {
    table: Box<[u8; LUT_SIZE]>,
}

impl std::fmt::Debug for ColourLut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ColourLut").field("bits", &LUT_BITS).finish_non_exhaustive()
    }
}

impl ColourLut {
    /// Builds the table from `config`'s float rule ([`VisionConfig::classify`]).
    #[must_use]
    pub fn new(config: &VisionConfig) -> Self {
        let mut table = Box::new([0u8; LUT_SIZE]);
        for (k, cell) in table.iter_mut().enumerate() {
            *cell = config.classify(Self::cell_centre(k)) as u8;
        }
        Self { table }
    }

    /// The cell holding colour `rgb`.
    #[must_use]
    #[inline]
    pub fn index(rgb: [u8; 3]) -> usize {
        let s = 8 - LUT_BITS;
        (usize::from(rgb[0] >> s) << (2 * LUT_BITS))
            | (usize::from(rgb[1] >> s) << LUT_BITS)
            | usize::from(rgb[2] >> s)
    }

    /// The centre colour of cell `index` (taken modulo the table size).
    #[must_use]
    pub fn cell_centre(index: usize) -> [u8; 3] {
        let s = 8 - LUT_BITS;
        let mask = (1usize << LUT_BITS) - 1;
        let half = 1u8 << (s - 1);
        let chan = |shift: u32| (((index >> shift) & mask) as u8) << s | half;
        [chan(2 * LUT_BITS), chan(LUT_BITS), chan(0)]
    }

    /// The class of colour `rgb`.
    #[must_use]
    #[inline]
    pub fn get(&self, rgb: [u8; 3]) -> ColourClass {
        ColourClass::from_u8(self.table[Self::index(rgb) & (LUT_SIZE - 1)])
    }

    /// The raw table: label bytes ([`ColourClass`] as `u8`) per cell.
    #[must_use]
    pub fn table(&self) -> &[u8] {
        &self.table[..]
    }
}

/// The statistics of one connected blob.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Pixel count.
    pub area: u32,
    /// Mean of pixel centres `(x, y)`.
    pub centroid: [f32; 2],
    /// Bounding box `[x0, y0, x1, y1]` in pixel-corner coordinates (`x1`, `y1` exclusive).
    pub bbox: [u32; 4],
    /// Extreme points along the diagonals, clockwise from top-left (see the module docs).
    pub corners: [[f32; 2]; 4],
}

/// The image features of one frame. Out-of-view objects: zeros and flag false.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Features {
    /// Ball: (cx, cy, area, radius = sqrt(area/π)).
    pub ball: [f32; BALL_DIM],
    /// Goal: corners (x, y) clockwise from top-left, then (cx, cy, area).
    pub goal: [f32; GOAL_DIM],
    /// Other robot: (cx, cy, area, width, height).
    pub robot: [f32; ROBOT_DIM],
    /// Whether the ball is in view.
    pub ball_visible: bool,
    /// Whether the goal is in view.
    pub goal_visible: bool,
    /// Whether another robot is in view.
    pub robot_visible: bool,
}

impl Features {
    /// Ball, goal and robot vectors, then the visibility flags as 0 or 1.
    #[must_use]
    pub fn as_array(&self) -> [f32; FEATURE_DIM] {
        let mut out = [0.0; FEATURE_DIM];
        out[..BALL_DIM].copy_from_slice(&self.ball);
        out[BALL_DIM..BALL_DIM + GOAL_DIM].copy_from_slice(&self.goal);
        out[BALL_DIM + GOAL_DIM..BALL_DIM + GOAL_DIM + ROBOT_DIM].copy_from_slice(&self.robot);
        let flags = [self.ball_visible, self.goal_visible, self.robot_visible];
        for (k, f) in flags.iter().enumerate() {
            out[BALL_DIM + GOAL_DIM + ROBOT_DIM + k] = f32::from(u8::from(*f));
        }
        out
    }

    /// The inverse of [`Features::as_array`]: a flag above ½ means in view.
    #[must_use]
    pub fn from_array(a: &[f32; FEATURE_DIM]) -> Self {
        let (g, r, f) = (BALL_DIM, BALL_DIM + GOAL_DIM, BALL_DIM + GOAL_DIM + ROBOT_DIM);
        let mut out = Self::default();
        out.ball.copy_from_slice(&a[..g]);
        out.goal.copy_from_slice(&a[g..r]);
        out.robot.copy_from_slice(&a[r..f]);
        out.ball_visible = a[f] > 0.5;
        out.goal_visible = a[f + 1] > 0.5;
        out.robot_visible = a[f + 2] > 0.5;
        out
    }
}

/// Pixels compared at once by [`Block`]: 24 bytes, three machine words.
const BLOCK: usize = 8;

/// [`BLOCK`] copies of one colour as three little-endian machine words, for fast run detection.
struct Block([u64; 3]);

impl Block {
    #[inline]
    fn of(px: [u8; 3]) -> Self {
        // Bytes p0 p1 p2 repeated over 24 bytes, cut into three words.
        let c = u64::from(px[0]) | u64::from(px[1]) << 8 | u64::from(px[2]) << 16;
        Self([
            c | c << 24 | c << 48,
            c >> 16 | c << 8 | c << 32 | c << 56,
            c >> 8 | c << 16 | c << 40,
        ])
    }

    /// Whether `rgb` (at least `3 * BLOCK` bytes) starts with `BLOCK` pixels of this colour.
    #[inline]
    fn matches(&self, rgb: &[u8]) -> bool {
        (word(rgb) ^ self.0[0]) | (word(&rgb[8..]) ^ self.0[1]) | (word(&rgb[16..]) ^ self.0[2])
            == 0
    }
}

/// The first 8 bytes of `b` as a little-endian word.
#[inline]
fn word(b: &[u8]) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&b[..8]);
    u64::from_le_bytes(w)
}

/// Labels one row a stretch of identical colours at a time, up to `limit` stretches; returns
/// how many pixels it labelled.
fn label_stretches(
    table: &[u8; LUT_SIZE],
    pixels: &[[u8; 3]],
    labels: &mut [u8],
    limit: usize,
) -> usize {
    let rgb = pixels.as_flattened();
    let mut stretches = 0;
    let mut i = 0;
    while i < pixels.len() {
        if stretches == limit {
            return i;
        }
        let px = pixels[i];
        let label = table[ColourLut::index(px) & (LUT_SIZE - 1)];
        labels[i] = label;
        let mut k = i + 1;
        while k < pixels.len() && k - i < BLOCK && pixels[k] == px {
            labels[k] = label;
            k += 1;
        }
        if k - i == BLOCK {
            // A long stretch: BLOCK pixels at a time, then one at a time.
            let block = Block::of(px);
            while let Some(next) = rgb.get(3 * k..3 * (k + BLOCK))
                && block.matches(next)
            {
                k += BLOCK;
            }
            while k < pixels.len() && pixels[k] == px {
                k += 1;
            }
            labels[i + BLOCK..k].fill(label);
        }
        stretches += 1;
        i = k;
    }
    i
}

/// Fails unless `labels` holds a non-empty `width × height` image.
fn check_label_size(width: usize, height: usize, labels: &[u8]) -> Result<()> {
    if width == 0 || height == 0 || width.checked_mul(height) != Some(labels.len()) {
        return Err(Error::InvalidConfig {
            field: "labels",
            reason: format!(
                "a {width}x{height} image needs {} labels, got {}",
                width.saturating_mul(height),
                labels.len()
            ),
        });
    }
    Ok(())
}

/// The runs of a `width`-wide label image (each row only in its extent, when given) and the index
/// of each row's first run (then the total).
fn collect_runs(
    labels: &[u8],
    width: usize,
    extents: Option<&[[u32; 2]]>,
    runs: &mut Vec<Run>,
    row_start: &mut Vec<u32>,
) {
    runs.clear();
    row_start.clear();
    for (j, row) in labels.chunks_exact(width).enumerate() {
        row_start.push(runs.len() as u32);
        let (lo, hi) = match extents {
            Some(e) => (e[j][0] as usize, (e[j][1] as usize).min(width)),
            None => (0, width),
        };
        if lo < hi {
            push_runs(&row[lo..hi], lo as u32, j as u32, runs);
        }
    }
    row_start.push(runs.len() as u32);
}

/// Labels compared at once by [`all_equal`].
const WIDE: usize = 32;

/// Whether the first [`WIDE`] bytes of `labels` all equal `class` (a reduction without early exit,
/// which vectorises).
#[inline]
fn all_equal(labels: &[u8], class: u8) -> bool {
    labels[..WIDE].iter().fold(0u8, |acc, &b| acc | (b ^ class)) == 0
}

/// Appends the runs (maximal stretches of one non-background label) of row `y`, whose pixels from
/// `x` on `labels` holds (any pixels around them are background).
fn push_runs(labels: &[u8], x: u32, y: u32, runs: &mut Vec<Run>) {
    let mut i = 0;
    while i < labels.len() {
        let class = labels[i];
        let same = u64::from_le_bytes([class; 8]);
        let mut k = i;
        // Long runs (a row of background is one) WIDE labels at a time, then eight.
        while let Some(next) = labels.get(k..k + WIDE)
            && all_equal(next, class)
        {
            k += WIDE;
        }
        // Eight at a time: the first label that differs is the lowest non-zero byte of the
        // difference (little-endian); then one at a time (at once done after a difference).
        while let Some(next) = labels.get(k..k + 8) {
            let diff = word(next) ^ same;
            if diff != 0 {
                k += (diff.trailing_zeros() / 8) as usize;
                break;
            }
            k += 8;
        }
        while k < labels.len() && labels[k] == class {
            k += 1;
        }
        if class != 0 {
            runs.push(Run { y, x0: x + i as u32, x1: x + k as u32, class });
        }
        i = k;
    }
}

#[derive(Debug, Clone, Copy)]
struct Run {
    y: u32,
    x0: u32,
    x1: u32,
    class: u8,
}

/// Extreme point along one diagonal direction, with ties averaged.
#[derive(Debug, Clone, Copy)]
struct Extreme {
    key: i64,
    sx: i64,
    sy: i64,
    n: i64,
}

impl Extreme {
    const EMPTY: Self = Self { key: i64::MIN, sx: 0, sy: 0, n: 0 };

    /// Offers point `(x, y)` with score `key` (larger wins).
    fn offer(&mut self, key: i64, x: i64, y: i64) {
        if key > self.key {
            *self = Self { key, sx: x, sy: y, n: 1 };
        } else if key == self.key {
            self.sx += x;
            self.sy += y;
            self.n += 1;
        }
    }

    fn point(&self) -> [f32; 2] {
        if self.n == 0 {
            return [0.0, 0.0];
        }
        [(self.sx as f64 / self.n as f64) as f32, (self.sy as f64 / self.n as f64) as f32]
    }
}

#[derive(Debug, Clone, Copy)]
struct Acc {
    area: u64,
    sx: u64,
    sy: u64,
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
    /// Top-left, top-right, bottom-right, bottom-left.
    ext: [Extreme; 4],
}

impl Acc {
    const EMPTY: Self = Self {
        area: 0,
        sx: 0,
        sy: 0,
        x0: u32::MAX,
        y0: u32::MAX,
        x1: 0,
        y1: 0,
        ext: [Extreme::EMPTY; 4],
    };

    fn add_run(&mut self, r: &Run) {
        let len = u64::from(r.x1 - r.x0);
        self.area += len;
        self.sx += (u64::from(r.x0) + u64::from(r.x1) - 1) * len;
        self.sy += u64::from(r.y) * len;
        self.x0 = self.x0.min(r.x0);
        self.x1 = self.x1.max(r.x1);
        self.y0 = self.y0.min(r.y);
        self.y1 = self.y1.max(r.y + 1);
        let (x0, x1, y, y1) =
            (i64::from(r.x0), i64::from(r.x1), i64::from(r.y), i64::from(r.y) + 1);
        self.ext[0].offer(-(x0 + y), x0, y);
        self.ext[1].offer(x1 - y, x1, y);
        self.ext[2].offer(x1 + y1, x1, y1);
        self.ext[3].offer(-(x0 - y1), x0, y1);
    }

    fn blob(&self) -> Blob {
        let a = self.area as f64;
        Blob {
            area: self.area as u32,
            // sx holds twice the sum of pixel indices.
            centroid: [
                (self.sx as f64 / (2.0 * a) + 0.5) as f32,
                (self.sy as f64 / a + 0.5) as f32,
            ],
            bbox: [self.x0, self.y0, self.x1, self.y1],
            corners: [
                self.ext[0].point(),
                self.ext[1].point(),
                self.ext[2].point(),
                self.ext[3].point(),
            ],
        }
    }
}

/// Colour segmentation and feature extraction with buffers reused across frames (they grow only
/// when the image size grows).
#[derive(Debug, Clone)]
pub struct Vision {
    config: VisionConfig,
    lut: ColourLut,
    width: usize,
    height: usize,
    /// Labels of the last frame, unless it was measured from another buffer (`borrowed`).
    labels: Vec<u8>,
    /// The last frame's labels were not copied: [`Vision::labels`] rebuilds them from the runs.
    borrowed: bool,
    rebuilt: OnceLock<Vec<u8>>,
    runs: Vec<Run>,
    row_start: Vec<u32>,
    parent: Vec<u32>,
    /// Per blob (in the order of their roots), its root run and statistics.
    acc: Vec<(u32, Acc)>,
    /// Per run that is a root, its blob's index in `acc`.
    slot: Vec<u32>,
    blobs: [Option<Blob>; 3],
}

impl Vision {
    /// Validates `config` and builds the lookup table.
    pub fn new(config: &VisionConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config: config.clone(),
            lut: ColourLut::new(config),
            width: 0,
            height: 0,
            labels: Vec::new(),
            borrowed: false,
            rebuilt: OnceLock::new(),
            runs: Vec::new(),
            row_start: Vec::new(),
            parent: Vec::new(),
            acc: Vec::new(),
            slot: Vec::new(),
            blobs: [None; 3],
        })
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &VisionConfig {
        &self.config
    }

    /// The lookup table in use.
    #[must_use]
    pub fn lut(&self) -> &ColourLut {
        &self.lut
    }

    /// Labels of the last frame, row-major, one [`ColourClass`] byte per pixel.
    #[must_use]
    pub fn labels(&self) -> &[u8] {
        if !self.borrowed {
            return &self.labels;
        }
        self.rebuilt.get_or_init(|| {
            // Every pixel outside the runs is background.
            let mut labels = vec![0; self.width * self.height];
            for r in &self.runs {
                let row = r.y as usize * self.width;
                labels[row + r.x0 as usize..row + r.x1 as usize].fill(r.class);
            }
            labels
        })
    }

    /// Size `(width, height)` of the last frame.
    #[must_use]
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Writes the mask of `class` in the last frame into `out`: 255 where the label is `class`,
    /// else 0.
    pub fn mask(&self, class: ColourClass, out: &mut Vec<u8>) {
        out.clear();
        out.extend(self.labels().iter().map(|&l| if l == class as u8 { 255 } else { 0 }));
    }

    /// The largest blob of `class` in the last frame (even if smaller than `min_area`).
    #[must_use]
    pub fn blob(&self, class: ColourClass) -> Option<&Blob> {
        match class {
            ColourClass::Background => None,
            c => self.blobs[c as usize - 1].as_ref(),
        }
    }

    /// Segments `frame` and computes its features. Fails if the frame's sizes disagree with its
    /// buffer.
    pub fn process(&mut self, frame: &Frame) -> Result<Features> {
        frame.check()?;
        self.own_labels();
        self.segment(frame);
        self.connect();
        self.measure();
        Ok(self.features())
    }

    /// Computes the features of an image already labelled: `labels` holds one [`ColourClass`]
    /// byte per pixel, row-major (as [`crate::camera::Camera::render_labels`] gives; bytes other
    /// than the object classes form no blob). The same features as [`Vision::process`] on an image
    /// whose lookup labels these are. Fails unless `labels` has `width * height` bytes and both
    /// sides are non-zero.
    pub fn process_labels(
        &mut self,
        width: usize,
        height: usize,
        labels: &[u8],
    ) -> Result<Features> {
        check_label_size(width, height, labels)?;
        self.own_labels();
        self.labels.clear();
        self.labels.extend_from_slice(labels);
        self.width = width;
        self.height = height;
        collect_runs(&self.labels, width, None, &mut self.runs, &mut self.row_start);
        self.connect();
        self.measure();
        Ok(self.features())
    }

    /// [`Vision::process_labels`] without copying `labels`: [`Vision::labels`] rebuilds them
    /// from the runs if asked. `extents`, when given, holds per row the pixels `[lo, hi)` outside
    /// which every label is background (as [`crate::camera::Camera`] records them); only those
    /// are read.
    pub(crate) fn process_label_extents(
        &mut self,
        width: usize,
        height: usize,
        labels: &[u8],
        extents: Option<&[[u32; 2]]>,
    ) -> Result<Features> {
        check_label_size(width, height, labels)?;
        self.borrowed = true;
        self.rebuilt = OnceLock::new();
        self.width = width;
        self.height = height;
        let extents = extents.filter(|e| e.len() == height);
        collect_runs(labels, width, extents, &mut self.runs, &mut self.row_start);
        self.connect();
        self.measure();
        Ok(self.features())
    }

    /// Makes `self.labels` the label buffer again (before it is written).
    fn own_labels(&mut self) {
        self.borrowed = false;
        self.rebuilt = OnceLock::new();
    }

    fn segment(&mut self, frame: &Frame) {
        let (w, h) = (frame.width, frame.height);
        self.width = w;
        self.height = h;
        self.labels.resize(w * h, 0);
        self.runs.clear();
        self.row_start.clear();
        let table = &*self.lut.table;
        // Rendered images are mostly flat: there the class is looked up once per stretch of
        // identical colours. A row with more than w/4 stretches (noise) is finished pixel by
        // pixel, a loop without data-dependent branches, and so are the next rows up to the
        // next eighth, which tries stretches again.
        let mut flat = true;
        for j in 0..h {
            self.row_start.push(self.runs.len() as u32);
            let (pixels, _) = frame.rgb[j * w * 3..(j + 1) * w * 3].as_chunks::<3>();
            let labels = &mut self.labels[j * w..(j + 1) * w];
            let done = if flat || j % 8 == 0 {
                let done = label_stretches(table, pixels, labels, w / 4);
                flat = done == w;
                done
            } else {
                0
            };
            for (&px, l) in pixels[done..].iter().zip(labels[done..].iter_mut()) {
                *l = table[ColourLut::index(px) & (LUT_SIZE - 1)];
            }
            push_runs(labels, 0, j as u32, &mut self.runs);
        }
        self.row_start.push(self.runs.len() as u32);
    }

    fn find(parent: &mut [u32], mut k: u32) -> u32 {
        while parent[k as usize] != k {
            let p = parent[k as usize];
            parent[k as usize] = parent[p as usize];
            k = p;
        }
        k
    }

    fn connect(&mut self) {
        let n = self.runs.len();
        self.parent.clear();
        self.parent.extend(0..n as u32);
        for j in 1..self.height {
            let (p0, p1) = (self.row_start[j - 1] as usize, self.row_start[j] as usize);
            let c1 = self.row_start[j + 1] as usize;
            let mut a = p0;
            for b in p1..c1 {
                let rb = self.runs[b];
                // Runs of the row above that end left of rb (not even diagonally touching) cannot
                // touch any later run of this row either.
                while a < p1 && self.runs[a].x1 < rb.x0 {
                    a += 1;
                }
                let mut k = a;
                while k < p1 && self.runs[k].x0 <= rb.x1 {
                    if self.runs[k].class == rb.class {
                        let ra = Self::find(&mut self.parent, k as u32);
                        let rr = Self::find(&mut self.parent, b as u32);
                        if ra != rr {
                            let (lo, hi) = if ra < rr { (ra, rr) } else { (rr, ra) };
                            self.parent[hi as usize] = lo;
                        }
                    }
                    k += 1;
                }
            }
        }
    }

    fn measure(&mut self) {
        let n = self.runs.len();
        self.acc.clear();
        self.slot.clear();
        self.slot.resize(n, u32::MAX);
        for k in 0..n {
            let root = Self::find(&mut self.parent, k as u32) as usize;
            // A root is the first run of its blob (unions keep the smaller index), so blobs are
            // numbered in the order of their roots.
            if self.slot[root] == u32::MAX {
                self.slot[root] = self.acc.len() as u32;
                self.acc.push((root as u32, Acc::EMPTY));
            }
            let run = self.runs[k];
            self.acc[self.slot[root] as usize].1.add_run(&run);
        }
        let mut best: [Option<usize>; 3] = [None; 3];
        for (b, (root, acc)) in self.acc.iter().enumerate() {
            let c = self.runs[*root as usize].class as usize;
            if !(1..=3).contains(&c) {
                continue;
            }
            let slot = &mut best[c - 1];
            if slot.is_none_or(|s| acc.area > self.acc[s].1.area) {
                *slot = Some(b);
            }
        }
        self.blobs = best.map(|b| b.map(|k| self.acc[k].1.blob()));
    }

    fn features(&self) -> Features {
        let min = self.config.min_area;
        let seen = |k: usize| self.blobs[k].filter(|b| b.area >= min);
        let mut f = Features::default();
        if let Some(b) = seen(0) {
            let a = b.area as f32;
            f.ball = [b.centroid[0], b.centroid[1], a, (a / std::f32::consts::PI).sqrt()];
            f.ball_visible = true;
        }
        if let Some(b) = seen(1) {
            for (k, c) in b.corners.iter().enumerate() {
                f.goal[2 * k] = c[0];
                f.goal[2 * k + 1] = c[1];
            }
            f.goal[8] = b.centroid[0];
            f.goal[9] = b.centroid[1];
            f.goal[10] = b.area as f32;
            f.goal_visible = true;
        }
        if let Some(b) = seen(2) {
            f.robot = [
                b.centroid[0],
                b.centroid[1],
                b.area as f32,
                (b.bbox[2] - b.bbox[0]) as f32,
                (b.bbox[3] - b.bbox[1]) as f32,
            ];
            f.robot_visible = true;
        }
        f
    }
}
