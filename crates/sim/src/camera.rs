//! The robot's colour camera: a pinhole model and a software rasterizer.
//!
//! # Geometry
//!
//! The camera sits on a robot at [`RobotConfig::camera_height`] above the floor and
//! [`RobotConfig::camera_forward`] ahead of the robot centre, looks along the robot heading and is
//! pitched by [`RobotConfig::camera_tilt_deg`] (a negative tilt looks down, as in the paper's −26°).
//! Camera axes: x right, y down, z forward (the optical axis). Intrinsics:
//! `fx = (W/2) / tan(hfov/2)`, `fy = (H/2) / tan(vfov/2)`, principal point at the image centre
//! `(W/2, H/2)`. Pixel `(i, j)` covers `[i, i+1) × [j, j+1)`; its centre is `(i + 0.5, j + 0.5)`, so
//! a point projecting to `(u, v)` lands in pixel `(floor(u), floor(v))`.
//!
//! # What is drawn
//!
//! A grey background (sky, and whatever lies beyond the walls), the green floor of the field
//! (optionally the white centre line), the white inner faces of the four walls with the goal gap,
//! the blue goal panel in that gap, the other robots as yellow boxes (their visible faces, shaded per
//! face) and the red ball as a shaded sphere (per-pixel ray–sphere intersection inside its projected
//! bounding box, so its outline and depth are perspective-correct). The viewer's own body is not
//! drawn. Polygons are clipped against the near plane in camera space and filled by scanline with
//! exact perspective-correct inverse depth (`1/z` is affine in pixel coordinates on a plane).
//!
//! Draw order and depth: the floor and its lines are painted first without depth (nothing in the
//! field can be behind the floor), the walls and the goal panel write depth without testing (from
//! inside the convex field they never overlap each other), robots and the ball are depth-tested.
//!
//! # Noise
//!
//! [`NoiseMode::Sim`] renders the clean image and draws nothing from the generator.
//! [`NoiseMode::Real`] adds, per frame and in this order of draws: camera vibration (Gaussian pan,
//! tilt and roll jitter), a per-channel colour gain, then per-pixel triangular intensity noise; the
//! ball is also drawn with its apparent centre displaced by a rotating eccentricity whose phase
//! follows the ball position divided by its radius (as a ball with an off-centre centroid rolls).

// Negated comparisons are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::config::{RobotConfig, non_negative, positive};
use crate::error::{Error, Result};
use crate::scene::{Pose2, Scene};
use crate::vision::ColourLut;

/// The image a camera renders (see [`crate::frame`], shared with the vision that reads it).
pub use crate::frame::Frame;

/// Background colour: above the horizon and beyond the walls.
pub const SKY_RGB: [u8; 3] = [150, 152, 160];
/// Floor of the field.
pub const FLOOR_RGB: [u8; 3] = [40, 140, 60];
/// Field lines.
pub const LINE_RGB: [u8; 3] = [240, 240, 240];
/// Walls.
pub const WALL_RGB: [u8; 3] = [235, 235, 235];
/// Goal panel.
pub const GOAL_RGB: [u8; 3] = [30, 70, 200];
/// Ball (fully lit; shading darkens it down to [`BALL_AMBIENT`] of this).
pub const BALL_RGB: [u8; 3] = [215, 30, 30];
/// Robot bodies (fully lit; side faces are shaded darker).
pub const ROBOT_RGB: [u8; 3] = [230, 200, 40];
/// Fraction of the ball colour kept on its unlit side.
pub const BALL_AMBIENT: f32 = 0.6;

/// Half width of the centre line on the floor (m), drawn when `FieldConfig::field_lines` is set.
const LINE_HALF_WIDTH: f32 = 0.015;
/// Largest image side accepted by [`CameraConfig::validate`].
pub const MAX_IMAGE_SIDE: usize = 4096;

/// Whether the camera renders a clean image or imitates a real camera's defects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum NoiseMode {
    /// Clean, exactly reproducible image; draws nothing from the generator.
    #[default]
    #[serde(alias = "sim")]
    Sim,
    /// Pixel noise, colour jitter, camera vibration and ball eccentricity.
    #[serde(alias = "real")]
    Real,
}

/// Camera settings. Defaults follow the paper (section 5.2): 67° × 60° field of view. The tilt
/// belongs to the mount on each robot ([`RobotConfig::camera_tilt_deg`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CameraConfig {
    /// Image width (pixels).
    pub width: usize,
    /// Image height (pixels).
    pub height: usize,
    /// Horizontal field of view (degrees), in (0, 180).
    pub hfov_deg: f32,
    /// Vertical field of view (degrees), in (0, 180).
    pub vfov_deg: f32,
    /// Near clipping distance along the optical axis (m).
    pub near: f32,
    /// Clean or noisy rendering.
    pub noise: NoiseMode,
    /// Real mode: amplitude of the per-pixel triangular noise, in intensity levels (0–255 scale).
    pub pixel_noise: f32,
    /// Real mode: half-range of the per-frame, per-channel relative gain (0.04 = ±4 %).
    pub colour_jitter: f32,
    /// Real mode: standard deviation of the per-frame pan, tilt and roll jitter (degrees).
    pub vibration_deg: f32,
    /// Real mode: offset of the ball's apparent centre, as a fraction of its radius.
    pub ball_eccentricity: f32,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            width: 160,
            height: 120,
            hfov_deg: 67.0,
            vfov_deg: 60.0,
            near: 0.01,
            noise: NoiseMode::Sim,
            pixel_noise: 6.0,
            colour_jitter: 0.04,
            vibration_deg: 0.3,
            ball_eccentricity: 0.1,
        }
    }
}

impl CameraConfig {
    /// Checks every setting; returns the first problem found.
    pub fn validate(&self) -> Result<()> {
        for (field, side) in [("camera.width", self.width), ("camera.height", self.height)] {
            if side == 0 || side > MAX_IMAGE_SIDE {
                return Err(Error::InvalidConfig {
                    field,
                    reason: format!("must be in 1..={MAX_IMAGE_SIDE}, got {side}"),
                });
            }
        }
        for (field, fov) in [("camera.hfov_deg", self.hfov_deg), ("camera.vfov_deg", self.vfov_deg)]
        {
            if !(fov.is_finite() && fov > 0.0 && fov < 180.0) {
                return Err(Error::InvalidConfig {
                    field,
                    reason: format!("must be finite and in (0, 180), got {fov}"),
                });
            }
        }
        positive("camera.near", self.near)?;
        non_negative("camera.pixel_noise", self.pixel_noise)?;
        non_negative("camera.colour_jitter", self.colour_jitter)?;
        non_negative("camera.vibration_deg", self.vibration_deg)?;
        non_negative("camera.ball_eccentricity", self.ball_eccentricity)?;
        if self.colour_jitter >= 1.0 {
            return Err(Error::InvalidConfig {
                field: "camera.colour_jitter",
                reason: format!("must be below 1, got {}", self.colour_jitter),
            });
        }
        Ok(())
    }

    /// Focal lengths in pixels, `(fx, fy)`.
    #[must_use]
    pub fn focal_lengths(&self) -> (f32, f32) {
        let fx = (self.width as f32 / 2.0) / (self.hfov_deg.to_radians() / 2.0).tan();
        let fy = (self.height as f32 / 2.0) / (self.vfov_deg.to_radians() / 2.0).tan();
        (fx, fy)
    }
}

type V3 = [f32; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Camera position and orthonormal axes in the world frame.
#[derive(Debug, Clone, Copy)]
struct View {
    origin: V3,
    right: V3,
    down: V3,
    forward: V3,
}

impl View {
    fn to_camera(self, p: V3) -> V3 {
        let d = sub(p, self.origin);
        [dot(d, self.right), dot(d, self.down), dot(d, self.forward)]
    }

    fn dir_to_camera(self, d: V3) -> V3 {
        [dot(d, self.right), dot(d, self.down), dot(d, self.forward)]
    }
}

/// How a polygon interacts with the depth buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DepthMode {
    /// Paint only (floor layer).
    None,
    /// Paint and write depth, no test (walls and goal).
    Write,
    /// Test, then paint and write depth (robots).
    Test,
}

/// Indices of the preallocated colour rows used for fast span fills.
#[derive(Debug, Clone, Copy)]
enum Fill {
    Sky = 0,
    Floor = 1,
    Line = 2,
    Wall = 3,
    Goal = 4,
}

const FILL_COLOURS: [[u8; 3]; 5] = [SKY_RGB, FLOOR_RGB, LINE_RGB, WALL_RGB, GOAL_RGB];

/// Colour of a polygon: a preallocated fill row or an arbitrary (shaded) colour.
#[derive(Debug, Clone, Copy)]
enum Paint {
    Fill(Fill),
    Rgb([u8; 3]),
}

/// Where a frame is painted: the RGB image, or the colour class of each pixel (what the vision's
/// lookup table gives the colour that would have been painted there).
#[derive(Clone, Copy)]
enum Target<'a> {
    Rgb,
    Labels(&'a ColourLut),
}

/// An empty row extent (see `Camera::extent`): unions with `min`/`max` start from it.
const NO_EXTENT: [u32; 2] = [u32::MAX, 0];

/// Most depth-writing spans recorded per row before the row's depth is written out.
const MAX_ROW_SPANS: usize = 8;

/// A span of a depth-writing polygon on one row: pixels `i0..i1` get `w0 + a * (i - i0)`.
#[derive(Debug, Clone, Copy, Default)]
struct DepthSpan {
    i0: u32,
    i1: u32,
    w0: f32,
    a: f32,
}

impl DepthSpan {
    /// The inverse depth of pixel `i0 + s`, as every writer and bound computes it.
    #[inline]
    fn at(&self, s: u32) -> f32 {
        self.w0 + self.a * s as f32
    }
}

/// An edge of a projected polygon, crossing the centres of rows `j0..j1`.
#[derive(Debug, Clone, Copy, Default)]
struct Edge {
    /// Its upper end point.
    x0: f32,
    y0: f32,
    /// `dx / dy`.
    slope: f32,
    j0: u32,
    j1: u32,
}

impl Edge {
    /// Where the edge crosses the centre line of row `j`.
    #[inline]
    fn x(&self, j: u32) -> f32 {
        self.x0 + (j as f32 + 0.5 - self.y0) * self.slope
    }
}

/// A polygon clipped to the near plane and projected: the rows `r0..r1` it may cover, its edges
/// (at most 8, the clipped quad's), its inverse-depth plane.
#[derive(Debug, Clone, Copy)]
struct Outline {
    edges: [Edge; 8],
    n: usize,
    plane: DepthPlane,
    r0: u32,
    r1: u32,
}

impl Outline {
    /// The pixels of row `j` whose centres the polygon covers (as [`Camera::scan`] finds them).
    #[inline]
    fn pixels(&self, j: u32, width: f32) -> (usize, usize) {
        let (mut l, mut r) = (f32::INFINITY, f32::NEG_INFINITY);
        for e in &self.edges[..self.n] {
            if e.j0 <= j && j < e.j1 {
                let x = e.x(j);
                l = l.min(x);
                r = r.max(x);
            }
        }
        let lo = ceil_u32(l - 0.5, width);
        (lo as usize, ceil_u32(r - 0.5, width).max(lo) as usize)
    }
}

/// Inverse depth on a polygon's plane: `w(x, y) = a x + b y + c` in pixel coordinates.
#[derive(Debug, Clone, Copy)]
struct DepthPlane {
    a: f32,
    b: f32,
    c: f32,
}

impl DepthPlane {
    /// `w(x, y)` raised by more than the rounding of any way a row of an image `width` pixels
    /// wide computes it (from its value at a span's start, `w0 + a s`): an upper bound on what the
    /// plane writes at pixel centre `(x, y)`.
    #[inline]
    fn bound(&self, x: f32, y: f32, width: usize) -> f32 {
        let size = self.a.abs() * width as f32 + self.b.abs() * y.abs() + self.c.abs();
        self.a * x + self.b * y + self.c + 16.0 * f32::EPSILON * size
    }
}

/// A pinhole camera with preallocated colour and depth buffers, reused every frame.
#[derive(Debug, Clone)]
pub struct Camera {
    config: CameraConfig,
    camera_height: f32,
    camera_forward: f32,
    /// Pitch of the optical axis (rad), from the mount.
    tilt: f32,
    fx: f32,
    fy: f32,
    cx: f32,
    cy: f32,
    frame: Frame,
    /// Inverse depth `1/z` per pixel; 0 where nothing with depth was drawn. Pixels of a row are
    /// written out only where something depth-tested is drawn (`valid`), and at the end of an
    /// image.
    depth: Vec<f32>,
    /// Per row, the spans the walls and the goal (depth written, never tested) and the robots'
    /// faces in front of them left on it, in drawing order, until the row is written out.
    row_spans: Vec<DepthSpan>,
    row_span_count: Vec<u8>,
    /// Per row, the pixels `lo..hi` of `depth` written out (`lo >= hi`: none).
    valid: Vec<[u32; 2]>,
    /// Walls of the background's class in a label image that only they would paint over: their
    /// depth, written out row by row with the spans, before them.
    deferred: Vec<Outline>,
    /// Class labels of the last [`Camera::render_labels`], row-major.
    labels: Vec<u8>,
    /// Per row, pixels `lo..hi` outside which `labels` holds `labels_bg` (`lo >= hi`: the whole
    /// row does). Rendering labels clears only these stretches of the previous image.
    extent: Vec<[u32; 2]>,
    /// The class `labels` holds outside `extent`, when known.
    labels_bg: Option<u8>,
    span_l: Vec<f32>,
    span_r: Vec<f32>,
    /// The pixels `span_i0[j]..span_i1[j]` of row `j` whose centres lie in `[span_l, span_r)`.
    span_i0: Vec<u32>,
    span_i1: Vec<u32>,
    /// One image row of each fill colour, copied into spans.
    fill_rows: Vec<Vec<u8>>,
    /// Real mode: two random bytes per colour value, drawn in bulk each frame.
    noise: Vec<u8>,
    /// One row of the ball's inverse depths (−∞ off the ball) and shades.
    ball_inv: Vec<f32>,
    ball_shade: Vec<f32>,
}

impl Camera {
    /// A camera with the given settings, mounted as `robot` says. Validates both configs.
    pub fn new(config: &CameraConfig, robot: &RobotConfig) -> Result<Self> {
        config.validate()?;
        robot.validate()?;
        let (w, h) = (config.width, config.height);
        let (fx, fy) = config.focal_lengths();
        let fill_rows = FILL_COLOURS.iter().map(|c| c.repeat(w)).collect();
        Ok(Self {
            config: config.clone(),
            camera_height: robot.camera_height,
            camera_forward: robot.camera_forward,
            tilt: robot.camera_tilt_deg.to_radians(),
            fx,
            fy,
            cx: w as f32 / 2.0,
            cy: h as f32 / 2.0,
            frame: Frame::black(w, h),
            depth: vec![0.0; w * h],
            row_spans: vec![DepthSpan::default(); h * MAX_ROW_SPANS],
            row_span_count: vec![0; h],
            valid: vec![NO_EXTENT; h],
            deferred: Vec::new(),
            labels: Vec::new(),
            extent: vec![NO_EXTENT; h],
            labels_bg: None,
            span_l: vec![0.0; h],
            span_r: vec![0.0; h],
            span_i0: vec![0; h],
            span_i1: vec![0; h],
            fill_rows,
            noise: Vec::new(),
            ball_inv: vec![0.0; w],
            ball_shade: vec![0.0; w],
        })
    }

    /// The settings this camera was built with.
    #[must_use]
    pub fn config(&self) -> &CameraConfig {
        &self.config
    }

    /// Intrinsics `(fx, fy, cx, cy)` in pixels.
    #[must_use]
    pub fn intrinsics(&self) -> (f32, f32, f32, f32) {
        (self.fx, self.fy, self.cx, self.cy)
    }

    /// The last rendered frame.
    #[must_use]
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    /// Inverse depth `1/z` (z along the optical axis, m) of the last frame, row-major; 0 on the floor
    /// and the background, which are never in front of anything. Complete after
    /// [`Camera::render`], unspecified after a sim-mode [`Camera::render_labels`].
    #[must_use]
    pub fn inverse_depth(&self) -> &[f32] {
        &self.depth
    }

    /// Camera centre in the world frame for a robot at `pose`.
    #[must_use]
    pub fn position(&self, pose: &Pose2) -> [f32; 3] {
        let (s, c) = pose.heading.sin_cos();
        [pose.x + self.camera_forward * c, pose.y + self.camera_forward * s, self.camera_height]
    }

    fn view(&self, pose: &Pose2, pan: f32, tilt: f32, roll: f32) -> View {
        let origin = self.position(pose);
        let (sh, ch) = (pose.heading + pan).sin_cos();
        let (sp, cp) = (self.tilt + tilt).sin_cos();
        let forward = [cp * ch, cp * sh, sp];
        let right0 = [sh, -ch, 0.0];
        let up0 = [-sp * ch, -sp * sh, cp];
        let (sr, cr) = roll.sin_cos();
        let right = [
            cr * right0[0] + sr * up0[0],
            cr * right0[1] + sr * up0[1],
            cr * right0[2] + sr * up0[2],
        ];
        let up = cross(right, forward);
        View { origin, right, down: [-up[0], -up[1], -up[2]], forward }
    }

    /// Projects the world point `p` into the image of the (noise-free) camera on a robot at
    /// `viewer_pose`: pixel coordinates (origin top-left, x right, y down), possibly outside the
    /// image. `None` if the point is not in front of the near plane.
    #[must_use]
    pub fn project(&self, viewer_pose: &Pose2, p: [f32; 3]) -> Option<[f32; 2]> {
        let view = self.view(viewer_pose, 0.0, 0.0, 0.0);
        let q = view.to_camera(p);
        if !(q[2] > self.config.near) {
            return None;
        }
        Some([self.cx + self.fx * q[0] / q[2], self.cy + self.fy * q[1] / q[2]])
    }

    /// Renders `scene` from the camera of robot `viewer` (whose own body is not drawn).
    ///
    /// Fails if `viewer` is not a robot of the scene or the scene holds non-finite or non-positive
    /// sizes. In [`NoiseMode::Sim`] nothing is drawn from `rng`.
    pub fn render<R: Rng + ?Sized>(
        &mut self,
        scene: &Scene,
        viewer: usize,
        rng: &mut R,
    ) -> Result<&Frame> {
        let pose = viewer_pose(scene, viewer)?;
        Ok(self.render_from(scene, &pose, Some(viewer), rng))
    }

    /// Renders `scene` from the camera of a robot at `pose`, skipping robot `skip` (if any).
    /// The scene is not checked: non-finite values give an unspecified image, never a panic.
    pub fn render_from<R: Rng + ?Sized>(
        &mut self,
        scene: &Scene,
        pose: &Pose2,
        skip: Option<usize>,
        rng: &mut R,
    ) -> &Frame {
        self.paint(scene, pose, skip, rng, Target::Rgb);
        let h = self.config.height;
        for j in 0..h {
            self.depth_row(j);
        }
        &self.frame
    }

    /// Renders `scene` from the camera of robot `viewer` as [`Camera::render`] does, but keeps for
    /// each pixel only its colour class: `lut`'s class of the colour [`Camera::render`] would
    /// paint there (so the labels are exactly what [`crate::vision::Vision::process`] finds in
    /// that image). In [`NoiseMode::Sim`] the RGB image is never made: the frame buffer keeps its
    /// last contents and [`Camera::inverse_depth`] is left unspecified; in [`NoiseMode::Real`] the noisy image is rendered (with the same draws) and
    /// classified pixel by pixel.
    ///
    /// Fails as [`Camera::render`] does.
    pub fn render_labels<R: Rng + ?Sized>(
        &mut self,
        scene: &Scene,
        viewer: usize,
        lut: &ColourLut,
        rng: &mut R,
    ) -> Result<&[u8]> {
        let (w, h) = (self.config.width, self.config.height);
        if self.labels.len() != w * h {
            self.labels.resize(w * h, 0);
            self.labels_bg = None;
        }
        if self.config.noise == NoiseMode::Real {
            self.render(scene, viewer, rng)?;
            let table = lut.table();
            let (pixels, _) = self.frame.rgb.as_chunks::<3>();
            for (l, &px) in self.labels.iter_mut().zip(pixels) {
                *l = table[ColourLut::index(px) & (table.len() - 1)];
            }
            self.extent.fill([0, w as u32]);
            self.labels_bg = None;
            return Ok(&self.labels);
        }
        let pose = viewer_pose(scene, viewer)?;
        self.paint(scene, &pose, Some(viewer), rng, Target::Labels(lut));
        Ok(&self.labels)
    }

    /// Class labels of the last [`Camera::render_labels`] (empty before the first).
    #[must_use]
    pub fn labels(&self) -> &[u8] {
        &self.labels
    }

    /// Per row of the last [`Camera::render_labels`], the pixels `[lo, hi)` outside which every
    /// label is 0 (background; `lo >= hi`: the whole row is, `hi` may exceed the width), or
    /// `None` when that is not known.
    pub(crate) fn label_extents(&self) -> Option<&[[u32; 2]]> {
        (self.labels_bg == Some(0)).then_some(&self.extent[..])
    }

    /// Sets every label to `bg`: only the stretches the last image changed when it had the same
    /// background. Leaves every row's extent empty.
    fn clear_labels(&mut self, bg: u8) {
        let w = self.config.width;
        if self.labels_bg == Some(bg) {
            for (row, &[lo, hi]) in self.labels.chunks_exact_mut(w).zip(&self.extent) {
                let hi = (hi as usize).min(w);
                if (lo as usize) < hi {
                    row[lo as usize..hi].fill(bg);
                }
            }
        } else {
            self.labels.fill(bg);
        }
        self.extent.fill(NO_EXTENT);
        self.labels_bg = Some(bg);
    }

    /// Records that row `j` may hold labels other than the background in pixels `i0..i1`.
    #[inline]
    fn extend(&mut self, j: usize, i0: usize, i1: usize) {
        let e = &mut self.extent[j];
        e[0] = e[0].min(i0 as u32);
        e[1] = e[1].max(i1 as u32);
    }

    /// Writes out the depth of pixels `i0..i1` of row `j` (and any between them and those
    /// already written) from the walls and spans recorded on it, each pixel once per frame.
    #[inline]
    fn depth_range(&mut self, j: usize, i0: usize, i1: usize) {
        let [lo, hi] = self.valid[j];
        let (lo, hi) = (lo as usize, hi as usize);
        if lo >= hi {
            self.write_depth(j, i0, i1);
            self.valid[j] = [i0 as u32, i1 as u32];
        } else if i0 < lo || i1 > hi {
            let (a, b) = (i0.min(lo), i1.max(hi));
            self.write_depth(j, a, lo);
            self.write_depth(j, hi, b);
            self.valid[j] = [a as u32, b as u32];
        }
    }

    /// An upper bound on the inverse depth of pixels `i0..i1` of row `j` (0 if nothing with depth
    /// covers them), without writing it out: the largest of what is written out there and of the
    /// recorded spans' values at the ends of their stretches in `i0..i1` (each is linear along the
    /// row) and of the deferred walls' planes at the ends of `i0..i1`; the walls only if `walls`.
    fn depth_bound(&self, j: usize, i0: usize, i1: usize, walls: bool) -> f32 {
        let w = self.config.width;
        let mut m = 0.0f32;
        let [lo, hi] = self.valid[j];
        let (a, b) = (i0.max(lo as usize), i1.min(hi as usize));
        if a < b {
            m = self.depth[j * w + a..j * w + b].iter().fold(m, |m, &z| m.max(z));
        }
        if walls {
            // A wall's plane at the ends of i0..i1 bounds its pixels there, even where it does not
            // reach them.
            let (xa, xb, y) = (i0 as f32 + 0.5, (i1 - 1) as f32 + 0.5, j as f32 + 0.5);
            for outline in &self.deferred {
                if outline.r0 as usize <= j && j < outline.r1 as usize {
                    m = m.max(outline.plane.bound(xa, y, w)).max(outline.plane.bound(xb, y, w));
                }
            }
        }
        let n = usize::from(self.row_span_count[j]);
        for span in &self.row_spans[j * MAX_ROW_SPANS..j * MAX_ROW_SPANS + n] {
            let (s0, s1) = (span.i0 as usize, span.i1 as usize);
            let (lo, hi) = (s0.max(i0), s1.min(i1));
            if lo < hi {
                m = m.max(span.at((lo - s0) as u32)).max(span.at((hi - 1 - s0) as u32));
            }
        }
        m
    }

    /// Records `span` on row `j` to be written out with the row's depth, unless the row's depth
    /// is already partly written out or holds [`MAX_ROW_SPANS`] spans; whether it did.
    fn defer_span(&mut self, j: usize, span: DepthSpan) -> bool {
        let n = usize::from(self.row_span_count[j]);
        let [lo, hi] = self.valid[j];
        if lo < hi || n >= MAX_ROW_SPANS {
            return false;
        }
        self.row_spans[j * MAX_ROW_SPANS + n] = span;
        self.row_span_count[j] += 1;
        true
    }

    /// The whole of row `j`'s depth ([`Camera::depth_range`]).
    fn depth_row(&mut self, j: usize) {
        self.depth_range(j, 0, self.config.width);
    }

    /// Writes the depth of pixels `a..b` of row `j`: 0, then the deferred walls' and the recorded
    /// spans' in drawing order, each pixel `i` of a span starting at `i0` getting
    /// `w0 + slope * (i - i0)` as when the span is written whole.
    fn write_depth(&mut self, j: usize, a: usize, b: usize) {
        if a >= b {
            return;
        }
        let w = self.config.width;
        let row = &mut self.depth[j * w..(j + 1) * w];
        row[a..b].fill(0.0);
        // A span i0..i1 whose pixels from i0 get w0 + slope * s, limited to a..b.
        let mut put = |span: DepthSpan| {
            let i0 = span.i0 as usize;
            let (lo, hi) = (i0.max(a), (span.i1 as usize).min(b));
            if lo < hi {
                // A u32 counter: its conversion to f32 vectorises, a usize's does not.
                for (s, z) in ((lo - i0) as u32..).zip(row[lo..hi].iter_mut()) {
                    *z = span.at(s);
                }
            }
        };
        for outline in &self.deferred {
            if !(outline.r0 as usize <= j && j < outline.r1 as usize) {
                continue;
            }
            let (i0, i1) = outline.pixels(j as u32, w as f32);
            // As draw_polygon would have recorded it.
            let p = outline.plane;
            let w0 = p.a * (i0 as f32 + 0.5) + p.b * (j as f32 + 0.5) + p.c;
            put(DepthSpan { i0: i0 as u32, i1: i1 as u32, w0, a: p.a });
        }
        let n = usize::from(self.row_span_count[j]);
        for &span in &self.row_spans[j * MAX_ROW_SPANS..j * MAX_ROW_SPANS + n] {
            put(span);
        }
    }

    fn paint<R: Rng + ?Sized>(
        &mut self,
        scene: &Scene,
        pose: &Pose2,
        skip: Option<usize>,
        rng: &mut R,
        target: Target,
    ) {
        let real = self.config.noise == NoiseMode::Real;
        let (pan, tilt, roll) = if real {
            let s = self.config.vibration_deg.to_radians();
            let pan: f32 = rng.sample(StandardNormal);
            let tilt: f32 = rng.sample(StandardNormal);
            let roll: f32 = rng.sample(StandardNormal);
            (s * pan, s * tilt, s * roll)
        } else {
            (0.0, 0.0, 0.0)
        };
        let view = self.view(pose, pan, tilt, roll);
        self.row_span_count.fill(0);
        self.valid.fill(NO_EXTENT);
        self.deferred.clear();
        self.draw_floor(&view, scene, target);
        self.draw_walls(&view, scene, target);
        for (k, body) in scene.robots.iter().enumerate() {
            if Some(k) != skip {
                self.draw_box(&view, body, target);
            }
        }
        self.draw_ball(&view, scene, real, target);
        if real && matches!(target, Target::Rgb) {
            self.add_noise(rng);
        }
    }

    fn draw_floor(&mut self, view: &View, scene: &Scene, target: Target) {
        let (hl, hw) = (scene.field.length / 2.0, scene.field.width / 2.0);
        let floor = [[-hl, -hw, 0.0], [hl, -hw, 0.0], [hl, hw, 0.0], [-hl, hw, 0.0]];
        let (w, h) = (self.config.width, self.config.height);
        let flat = match target {
            Target::Rgb => None,
            Target::Labels(lut) => {
                Some(lut.get(SKY_RGB) as u8).filter(|&sky| sky == lut.get(FLOOR_RGB) as u8)
            }
        };
        if let Some(label) = flat {
            // Sky and floor look alike to the vision: no need to know where the floor is.
            self.clear_labels(label);
        } else {
            let rows = self.scan(view, &floor).map(|(r, _)| r);
            let (r0, r1) = rows.unwrap_or((0, 0));
            for j in 0..h {
                let (i0, i1) = if j >= r0 && j < r1 {
                    (self.span_i0[j] as usize, self.span_i1[j] as usize)
                } else {
                    (0, 0)
                };
                match target {
                    Target::Rgb => {
                        let row = &mut self.frame.rgb[j * w * 3..(j + 1) * w * 3];
                        let sky = &self.fill_rows[Fill::Sky as usize];
                        let grass = &self.fill_rows[Fill::Floor as usize];
                        row[..i0 * 3].copy_from_slice(&sky[..i0 * 3]);
                        row[i0 * 3..i1 * 3].copy_from_slice(&grass[i0 * 3..i1 * 3]);
                        row[i1 * 3..].copy_from_slice(&sky[i1 * 3..]);
                    }
                    Target::Labels(lut) => {
                        let (sky, grass) = (lut.get(SKY_RGB) as u8, lut.get(FLOOR_RGB) as u8);
                        let row = &mut self.labels[j * w..(j + 1) * w];
                        row[..i0].fill(sky);
                        row[i0..i1].fill(grass);
                        row[i1..].fill(sky);
                        // The floor's class is not the sky's (else the image is flat).
                        self.extent[j] = if i0 < i1 { [i0 as u32, i1 as u32] } else { NO_EXTENT };
                    }
                }
            }
            if let Target::Labels(lut) = target {
                self.labels_bg = Some(lut.get(SKY_RGB) as u8);
            }
        }
        if scene.field.field_lines {
            let line = [
                [-LINE_HALF_WIDTH, -hw, 0.0],
                [LINE_HALF_WIDTH, -hw, 0.0],
                [LINE_HALF_WIDTH, hw, 0.0],
                [-LINE_HALF_WIDTH, hw, 0.0],
            ];
            self.draw_polygon(view, &line, Paint::Fill(Fill::Line), DepthMode::None, target);
        }
    }

    fn draw_walls(&mut self, view: &View, scene: &Scene, target: Target) {
        let f = &scene.field;
        let (hl, hw, wh) = (f.length / 2.0, f.width / 2.0, f.wall_height);
        let gw = (f.goal_width / 2.0).min(hw);
        let wall = |a: [f32; 2], b: [f32; 2], top: f32| {
            [[a[0], a[1], 0.0], [b[0], b[1], 0.0], [b[0], b[1], top], [a[0], a[1], top]]
        };
        let quads = [
            wall([-hl, -hw], [hl, -hw], wh),
            wall([-hl, hw], [hl, hw], wh),
            wall([-hl, -hw], [-hl, hw], wh),
            wall([hl, -hw], [hl, -gw], wh),
            wall([hl, gw], [hl, hw], wh),
        ];
        // Walls that would paint the background over an image of nothing but background change
        // only the depth, which matters only on the rows something depth-tested is drawn on.
        let defer = match target {
            Target::Labels(lut) => {
                Some(lut.get(WALL_RGB) as u8) == self.labels_bg
                    && self.extent.iter().all(|e| e[0] >= e[1])
            }
            Target::Rgb => false,
        };
        for q in &quads {
            if !defer {
                self.draw_polygon(view, q, Paint::Fill(Fill::Wall), DepthMode::Write, target);
            } else if let Some(outline) = self.outline(view, q) {
                self.deferred.push(outline);
            }
        }
        let goal = scene.goal_corners();
        self.draw_polygon(view, &goal, Paint::Fill(Fill::Goal), DepthMode::Write, target);
    }

    fn draw_box(&mut self, view: &View, body: &crate::scene::RobotBody, target: Target) {
        let (s, c) = body.pose.heading.sin_cos();
        let (hl, hw, top) = (body.length / 2.0, body.width / 2.0, body.height);
        let corner =
            |u: f32, v: f32, z: f32| [body.pose.x + u * c - v * s, body.pose.y + u * s + v * c, z];
        let b = [
            corner(hl, hw, 0.0),
            corner(-hl, hw, 0.0),
            corner(-hl, -hw, 0.0),
            corner(hl, -hw, 0.0),
        ];
        let t = [
            corner(hl, hw, top),
            corner(-hl, hw, top),
            corner(-hl, -hw, top),
            corner(hl, -hw, top),
        ];
        // (face, outward normal, shade)
        let faces: [([V3; 4], V3, f32); 5] = [
            (t, [0.0, 0.0, 1.0], 1.0),
            ([b[0], b[3], t[3], t[0]], [c, s, 0.0], 0.85),
            ([b[2], b[1], t[1], t[2]], [-c, -s, 0.0], 0.75),
            ([b[1], b[0], t[0], t[1]], [-s, c, 0.0], 0.8),
            ([b[3], b[2], t[2], t[3]], [s, -c, 0.0], 0.7),
        ];
        for (quad, normal, shade) in &faces {
            if dot(sub(view.origin, quad[0]), *normal) <= 0.0 {
                continue;
            }
            let rgb = ROBOT_RGB.map(|v| (f32::from(v) * shade + 0.5) as u8);
            self.draw_polygon(view, quad, Paint::Rgb(rgb), DepthMode::Test, target);
        }
    }

    fn draw_ball(&mut self, view: &View, scene: &Scene, real: bool, target: Target) {
        let ball = scene.ball;
        let r = ball.radius;
        let mut centre = [ball.x, ball.y, r];
        if real && r > 0.0 {
            let e = self.config.ball_eccentricity * r;
            centre[0] += e * (ball.x / r).sin();
            centre[1] += e * (ball.y / r).sin();
        }
        let q = view.to_camera(centre);
        let near = self.config.near;
        if !(q[2] + r > near) || !(r > 0.0) {
            return;
        }
        let (w, h) = (self.config.width, self.config.height);
        let (x0, x1, y0, y1) = if q[2] - r > near {
            let (xl, xh) = tangent_range(q[0], q[2], r);
            let (yl, yh) = tangent_range(q[1], q[2], r);
            (
                clamp_index((self.cx + self.fx * xl).floor(), w),
                ceil_index(self.cx + self.fx * xh, w),
                clamp_index((self.cy + self.fy * yl).floor(), h),
                ceil_index(self.cy + self.fy * yh, h),
            )
        } else {
            (0, w, 0, h)
        };
        let light = view.dir_to_camera(LIGHT_DIR);
        let cc = dot(q, q) - r * r;
        if !(cc > 0.0) {
            return;
        }
        let inv_r = 1.0 / r;
        let (inv_fx, inv_fy) = (1.0 / self.fx, 1.0 / self.fy);
        let base = BALL_RGB.map(f32::from);
        let colour = |shade: f32| base.map(|c| (c * shade + 0.5) as u8);
        // Labels: the class of every shade up to `safe` is `ball_label`; brighter (only by
        // rounding) is looked up.
        let (ball_label, safe) = match target {
            Target::Rgb => (0, f32::NEG_INFINITY),
            Target::Labels(lut) => ball_label(lut, colour),
        };
        // Labels where nothing drawn so far can be in front of the ball need neither its depth
        // nor its shade: every hit is in front of the near plane (the whole ball is), no shade
        // exceeds `safe` (the brightest shade is 1, and its rounding error is far below the margin),
        // and a hit's 1/t is at least `far_inv`: a pixel is the ball's exactly where its ray hits
        // the sphere (`disc >= 0`).
        let bright_bound =
            BALL_AMBIENT + (1.0 - BALL_AMBIENT) * (1.0 + 1e-5 * (1.0 + dot(q, q).sqrt() * inv_r));
        let unshaded = matches!(target, Target::Labels(_))
            && q[2] - r > 2.0 * near
            && q[0] * q[0] - cc < -1e-3 * cc
            && safe >= bright_bound;
        let far_inv = (1.0 - 1e-4) / (q[2] + r);
        // Along a row (fixed yn) the ray d = (xn, yn, 1) meets the sphere where
        // disc(xn) = (d.q)^2 - (d.d) cc >= 0, a quadratic A xn^2 + B xn + C with A = r^2 - q1^2 - q2^2.
        let qa = q[0] * q[0] - cc;
        // Each row's span, every row at once (a loop without branches, so that it vectorises).
        let (cx, cy, fx, wf) = (self.cx, self.cy, self.fx, w as f32);
        let spans = self.span_i0[y0..y1].iter_mut().zip(self.span_i1[y0..y1].iter_mut());
        if qa < 0.0 {
            for (j, (a, b)) in (y0 as u32..).zip(spans) {
                let yn = (j as f32 + 0.5 - cy) * inv_fy;
                let e = yn * q[1] + q[2];
                let s2 = yn * yn + 1.0;
                let qb = 2.0 * q[0] * e;
                let qc = e * e - s2 * cc;
                let dd = qb * qb - 4.0 * qa * qc;
                let root = dd.sqrt();
                // qa < 0: the smaller root comes with +root.
                let lo = (-qb + root) / (2.0 * qa);
                let hi = (-qb - root) / (2.0 * qa);
                // The pixels whose centres lie in [lo, hi), clamped to the row; none if no root.
                let l = ceil_u32(cx + fx * lo - 0.5, wf);
                let h = ceil_u32(cx + fx * hi - 0.5, wf).max(l);
                let real = dd >= 0.0;
                *a = if real { l } else { 0 };
                *b = if real { h } else { 0 };
            }
        } else {
            for (a, b) in spans {
                (*a, *b) = (x0 as u32, x1 as u32);
            }
        }
        // The deferred walls, bounded over the ball's whole box at once (inverse depth is linear
        // on each, so its largest value there is at a corner): when they are all behind the
        // ball, rows need not look at them.
        let walls_behind = unshaded && {
            let (xa, xb) = (x0 as f32 + 0.5, x1.max(x0 + 1) as f32 - 0.5);
            let (ya, yb) = (y0 as f32 + 0.5, y1.max(y0 + 1) as f32 - 0.5);
            self.deferred.iter().all(|o| {
                let v = |x: f32, y: f32| o.plane.bound(x, y, w);
                let m = v(xa, ya).max(v(xb, ya)).max(v(xa, yb)).max(v(xb, yb));
                (o.r1 as usize) <= y0 || (o.r0 as usize) >= y1 || m < far_inv
            })
        };
        for j in y0..y1 {
            let yn = (j as f32 + 0.5 - self.cy) * inv_fy;
            let e = yn * q[1] + q[2];
            let s2 = yn * yn + 1.0;
            let (i0, i1) = (self.span_i0[j] as usize, self.span_i1[j] as usize);
            let (i0, i1) = (i0.max(x0), i1.min(x1));
            if i0 >= i1 {
                continue;
            }
            // The ray d through pixel i: (xn, d.q, d.d, disc).
            let quadratic = |i: usize| {
                let xn = ((i as u32) as f32 + 0.5 - cx) * inv_fx;
                let bq = xn * q[0] + e;
                let a = xn * xn + s2;
                (xn, bq, a, bq * bq - a * cc)
            };
            // Its parameter t at the front hit (in camera z units), whether it hits in front of
            // the near plane, and the shade there.
            let ray = |i: usize| {
                let (xn, bq, a, disc) = quadratic(i);
                let t = (bq - disc.max(0.0).sqrt()) / a;
                // A NaN disc or t fails both tests, as it must.
                let hit = disc >= 0.0 && t > near;
                let lit = ((t * xn - q[0]) * light[0]
                    + (t * yn - q[1]) * light[1]
                    + (t - q[2]) * light[2])
                    * inv_r;
                (t, hit, BALL_AMBIENT + (1.0 - BALL_AMBIENT) * lit.max(0.0))
            };
            if unshaded && self.depth_bound(j, i0, i1, !walls_behind) < far_inv {
                self.extend(j, i0, i1);
                let disc = |i: usize| quadratic(i).3;
                // The computed disc is within `tol` of the exact quadratic of the computed xn
                // (a few roundings of terms no larger than these), which is concave (`qa < 0`,
                // with a margin) and xn grows with i: between two pixels whose disc exceeds
                // 2 tol, every pixel's is positive. Only the ends are tested one by one.
                let xa = quadratic(i0).0.abs().max(quadratic(i1 - 1).0.abs());
                let b = xa * q[0].abs() + e.abs();
                let tol = 16.0 * f32::EPSILON * (b * b + (xa * xa + s2) * cc);
                let out = &mut self.labels[j * w + i0..j * w + i1];
                let (mut lo, mut hi) = (0, out.len());
                while lo < hi {
                    let d = disc(i0 + lo);
                    out[lo] = if d >= 0.0 { ball_label } else { out[lo] };
                    lo += 1;
                    if d > 2.0 * tol {
                        break;
                    }
                }
                while lo < hi {
                    let d = disc(i0 + hi - 1);
                    out[hi - 1] = if d >= 0.0 { ball_label } else { out[hi - 1] };
                    hi -= 1;
                    if d > 2.0 * tol {
                        break;
                    }
                }
                out[lo..hi].fill(ball_label);
                continue;
            }
            if let Target::Labels(lut) = target {
                self.depth_range(j, i0, i1);
                self.extend(j, i0, i1);
                let row = j * w;
                let depth = &self.depth[row + i0..row + i1];
                if depth.iter().fold(0, |acc, z| acc | z.to_bits()) == 0 {
                    // Nothing with depth behind this span: the depth test 1/t > 0 of a hit
                    // is t < ∞ (t > near > 0), and the ball's depth is never read again.
                    let out = &mut self.labels[row + i0..row + i1];
                    let mut bright = false;
                    for (i, o) in (i0..).zip(out.iter_mut()) {
                        let (t, hit, shade) = ray(i);
                        let paint = hit & (t < f32::INFINITY);
                        bright |= paint & !(shade <= safe);
                        *o = if paint { ball_label } else { *o };
                    }
                    if bright {
                        for (i, o) in (i0..).zip(out.iter_mut()) {
                            let (t, hit, shade) = ray(i);
                            if hit && t < f32::INFINITY && !(shade <= safe) {
                                *o = lut.get(colour(shade)) as u8;
                            }
                        }
                    }
                    continue;
                }
            }
            // Two passes: the ray–sphere hits and shades of the whole span first (no branch, so
            // the loop vectorises), then the depth test and the writes.
            let inv_span = &mut self.ball_inv[..i1 - i0];
            let shade_span = &mut self.ball_shade[..i1 - i0];
            // Whether a hit is brighter than `safe` (a painted pixel is a hit).
            let mut bright = false;
            for (i, (iv, sh)) in (i0..).zip(inv_span.iter_mut().zip(shade_span.iter_mut())) {
                let (t, hit, shade) = ray(i);
                *iv = if hit { 1.0 / t } else { f32::NEG_INFINITY };
                *sh = shade;
                bright |= hit & !(shade <= safe);
            }
            self.depth_range(j, i0, i1);
            if matches!(target, Target::Labels(_)) {
                self.extend(j, i0, i1);
            }
            let row = j * w;
            let depth = &mut self.depth[row + i0..row + i1];
            let (inv_span, shade_span) = (&self.ball_inv[..i1 - i0], &self.ball_shade[..i1 - i0]);
            match target {
                Target::Rgb => {
                    let out = &mut self.frame.rgb[(row + i0) * 3..(row + i1) * 3];
                    let (out, _) = out.as_chunks_mut::<3>();
                    for (((z, o), &inv), &shade) in depth
                        .iter_mut()
                        .zip(out.iter_mut())
                        .zip(inv_span.iter())
                        .zip(shade_span.iter())
                    {
                        // -inf (no hit) never passes: depths are >= 0.
                        if inv > *z {
                            *z = inv;
                            *o = colour(shade);
                        }
                    }
                }
                Target::Labels(_) if !bright => {
                    // One class for every painted pixel: a branchless loop.
                    let out = &mut self.labels[row + i0..row + i1];
                    for ((z, o), &inv) in depth.iter_mut().zip(out.iter_mut()).zip(inv_span.iter())
                    {
                        let paint = inv > *z;
                        *z = if paint { inv } else { *z };
                        *o = if paint { ball_label } else { *o };
                    }
                }
                Target::Labels(lut) => {
                    let out = &mut self.labels[row + i0..row + i1];
                    for (((z, o), &inv), &shade) in depth
                        .iter_mut()
                        .zip(out.iter_mut())
                        .zip(inv_span.iter())
                        .zip(shade_span.iter())
                    {
                        if inv > *z {
                            *z = inv;
                            *o = if shade <= safe {
                                ball_label
                            } else {
                                lut.get(colour(shade)) as u8
                            };
                        }
                    }
                }
            }
        }
    }

    fn add_noise<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let j = self.config.colour_jitter;
        // Fixed point: gains in 1/256, noise amplitude in 1/65536 of a level per triangular unit.
        let gain = |u: f32| ((1.0 + j * (2.0 * u - 1.0)) * 256.0).round() as i32;
        let gains = [gain(rng.random()), gain(rng.random()), gain(rng.random())];
        let amp = (self.config.pixel_noise / 255.0 * 65536.0).round() as i32;
        // Pixel noise needs two random bytes per colour value: they come from a SplitMix64 stream
        // seeded once per frame by the caller's generator (a statistical, not cryptographic, need),
        // filled in bulk so that the per-value loop below has no dependency chain.
        self.noise.resize(2 * self.frame.rgb.len().next_multiple_of(8), 0);
        let mut state = rng.next_u64();
        for chunk in self.noise.chunks_exact_mut(8) {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            chunk.copy_from_slice(&(z ^ (z >> 31)).to_le_bytes());
        }
        // Value i gets gain gains[i % 3] and noise a[i] + b[i] − 255 (triangular on [−255, 255]);
        // blocks of 48 values (a multiple of 3) keep the gain pattern fixed so the loop vectorises.
        const BLOCK: usize = 48;
        let pattern: [i32; BLOCK] = std::array::from_fn(|k| gains[k % 3]);
        let n = self.frame.rgb.len();
        let (a, b) = self.noise[..2 * n].split_at(n);
        let noisy = |v: u8, g: i32, x: u8, y: u8| {
            let tri = i32::from(x) + i32::from(y) - 255;
            (((i32::from(v) * g + 128) >> 8) + ((tri * amp + 32768) >> 16)).clamp(0, 255) as u8
        };
        let (v_blocks, v_rest) = self.frame.rgb.as_chunks_mut::<BLOCK>();
        let (a_blocks, a_rest) = a.as_chunks::<BLOCK>();
        let (b_blocks, b_rest) = b.as_chunks::<BLOCK>();
        for ((v, x), y) in v_blocks.iter_mut().zip(a_blocks).zip(b_blocks) {
            for k in 0..BLOCK {
                v[k] = noisy(v[k], pattern[k], x[k], y[k]);
            }
        }
        for (k, ((v, &x), &y)) in v_rest.iter_mut().zip(a_rest).zip(b_rest).enumerate() {
            *v = noisy(*v, pattern[k], x, y);
        }
    }

    /// Clips `poly` (world coordinates) to the near plane, projects it and fills `span_l`/`span_r`
    /// for the covered rows. Returns the row range and the inverse-depth plane.
    fn scan(&mut self, view: &View, poly: &[V3]) -> Option<((usize, usize), DepthPlane)> {
        let outline = self.outline(view, poly)?;
        let (r0, r1) = (outline.r0 as usize, outline.r1 as usize);
        self.span_l[r0..r1].fill(f32::INFINITY);
        self.span_r[r0..r1].fill(f32::NEG_INFINITY);
        for e in &outline.edges[..outline.n] {
            let (j0, j1) = (e.j0 as usize, e.j1 as usize);
            let rows = self.span_l[j0..j1].iter_mut().zip(self.span_r[j0..j1].iter_mut());
            // A u32 row counter: its conversion to f32 vectorises, a usize's does not.
            for (j, (l, r)) in (e.j0..).zip(rows) {
                let x = e.x(j);
                *l = l.min(x);
                *r = r.max(x);
            }
        }
        // The covered pixels of each row, all rows at once (a loop that vectorises).
        let wf = self.config.width as f32;
        let spans = self.span_l[r0..r1].iter().zip(&self.span_r[r0..r1]);
        let pixels = self.span_i0[r0..r1].iter_mut().zip(self.span_i1[r0..r1].iter_mut());
        for ((&l, &r), (i0, i1)) in spans.zip(pixels) {
            let lo = ceil_u32(l - 0.5, wf);
            *i0 = lo;
            *i1 = ceil_u32(r - 0.5, wf).max(lo);
        }
        Some(((r0, r1), outline.plane))
    }

    /// Clips `poly` (world coordinates) to the near plane and projects it: its rows, edges and
    /// inverse-depth plane.
    fn outline(&self, view: &View, poly: &[V3]) -> Option<Outline> {
        let near = self.config.near;
        let mut cam = [[0.0f32; 3]; 8];
        let n_in = poly.len().min(4);
        for (k, p) in poly.iter().take(n_in).enumerate() {
            cam[k] = view.to_camera(*p);
        }
        // Sutherland–Hodgman against z >= near.
        let mut clipped = [[0.0f32; 3]; 8];
        let mut n = 0;
        for k in 0..n_in {
            let a = cam[k];
            let b = cam[(k + 1) % n_in];
            let (ina, inb) = (a[2] >= near, b[2] >= near);
            if ina {
                clipped[n] = a;
                n += 1;
            }
            if ina != inb {
                let t = (near - a[2]) / (b[2] - a[2]);
                clipped[n] = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), near];
                n += 1;
            }
        }
        if n < 3 {
            return None;
        }
        let normal = cross(sub(clipped[1], clipped[0]), sub(clipped[2], clipped[0]));
        let d = dot(normal, clipped[0]);
        if !(d.abs() > 1e-9) {
            return None;
        }
        let plane = DepthPlane {
            a: normal[0] / (self.fx * d),
            b: normal[1] / (self.fy * d),
            c: (normal[2] - normal[0] * self.cx / self.fx - normal[1] * self.cy / self.fy) / d,
        };
        let mut px = [[0.0f32; 2]; 8];
        let (mut ymin, mut ymax) = (f32::INFINITY, f32::NEG_INFINITY);
        let (mut xmin, mut xmax) = (f32::INFINITY, f32::NEG_INFINITY);
        for k in 0..n {
            let p = clipped[k];
            px[k] = [self.cx + self.fx * p[0] / p[2], self.cy + self.fy * p[1] / p[2]];
            ymin = ymin.min(px[k][1]);
            ymax = ymax.max(px[k][1]);
            xmin = xmin.min(px[k][0]);
            xmax = xmax.max(px[k][0]);
        }
        // Wholly left or right of every pixel centre (an edge's crossings lie between its ends,
        // up to rounding far below the margin): no row has a pixel.
        let wf = self.config.width as f32;
        let margin = 1e-3 * (1.0 + xmin.abs().max(xmax.abs()));
        if xmax + margin < 0.5 || xmin - margin > wf - 0.5 {
            return None;
        }
        let h = self.config.height;
        let r0 = ceil_index(ymin - 0.5, h);
        let r1 = ceil_index(ymax - 0.5, h);
        if r0 >= r1 {
            return None;
        }
        let mut outline =
            Outline { edges: [Edge::default(); 8], n: 0, plane, r0: r0 as u32, r1: r1 as u32 };
        for k in 0..n {
            let (mut a, mut b) = (px[k], px[(k + 1) % n]);
            if a[1] == b[1] {
                continue;
            }
            if a[1] > b[1] {
                std::mem::swap(&mut a, &mut b);
            }
            let j0 = ceil_index(a[1] - 0.5, h).max(r0);
            let j1 = ceil_index(b[1] - 0.5, h).min(r1);
            if j0 >= j1 {
                continue;
            }
            let slope = (b[0] - a[0]) / (b[1] - a[1]);
            outline.edges[outline.n] =
                Edge { x0: a[0], y0: a[1], slope, j0: j0 as u32, j1: j1 as u32 };
            outline.n += 1;
        }
        Some(outline)
    }

    fn draw_polygon(
        &mut self,
        view: &View,
        poly: &[V3],
        paint: Paint,
        mode: DepthMode,
        target: Target,
    ) {
        let Some(((r0, r1), plane)) = self.scan(view, poly) else {
            return;
        };
        let w = self.config.width;
        let rgb = match paint {
            Paint::Fill(fill) => FILL_COLOURS[fill as usize],
            Paint::Rgb(rgb) => rgb,
        };
        let label = match target {
            Target::Rgb => 0,
            Target::Labels(lut) => lut.get(rgb) as u8,
        };
        for j in r0..r1 {
            let (i0, i1) = (self.span_i0[j] as usize, self.span_i1[j] as usize);
            if i0 >= i1 {
                continue;
            }
            let row = j * w;
            let w0 = plane.a * (i0 as f32 + 0.5) + plane.b * (j as f32 + 0.5) + plane.c;
            match (paint, mode) {
                (Paint::Fill(fill), DepthMode::None | DepthMode::Write) => {
                    match target {
                        Target::Rgb => {
                            let src = &self.fill_rows[fill as usize][i0 * 3..i1 * 3];
                            self.frame.rgb[(row + i0) * 3..(row + i1) * 3].copy_from_slice(src);
                        }
                        Target::Labels(_) => {
                            // Background over background changes nothing.
                            let [lo, hi] = self.extent[j];
                            let touches = (i0 as u32) < hi && lo < i1 as u32;
                            if Some(label) != self.labels_bg || touches {
                                self.labels[row + i0..row + i1].fill(label);
                            }
                            if Some(label) != self.labels_bg {
                                self.extend(j, i0, i1);
                            }
                        }
                    }
                    if mode == DepthMode::Write {
                        // Kept for later when it can be: most rows never need their depth.
                        let span = DepthSpan { i0: i0 as u32, i1: i1 as u32, w0, a: plane.a };
                        if !self.defer_span(j, span) {
                            self.depth_row(j);
                            // A u32 counter: its conversion to f32 vectorises, a usize's does not.
                            for (s, z) in (0u32..).zip(self.depth[row + i0..row + i1].iter_mut()) {
                                *z = w0 + plane.a * s as f32;
                            }
                        }
                    }
                }
                (_, DepthMode::Test) if matches!(target, Target::Labels(_)) => {
                    // In front of everything drawn on the row so far (its nearest point is at an
                    // end: inverse depth is monotone along the span): it wins every test, and its
                    // depth can wait with the walls' for a row that needs it.
                    let span = DepthSpan { i0: i0 as u32, i1: i1 as u32, w0, a: plane.a };
                    let front = w0.min(span.at((i1 - 1 - i0) as u32));
                    if front > self.depth_bound(j, i0, i1, true) && self.defer_span(j, span) {
                        self.extend(j, i0, i1);
                        self.labels[row + i0..row + i1].fill(label);
                        continue;
                    }
                    self.depth_range(j, i0, i1);
                    self.extend(j, i0, i1);
                    // Branchless, so that it vectorises.
                    let depth = &mut self.depth[row + i0..row + i1];
                    let out = &mut self.labels[row + i0..row + i1];
                    for (s, (z, l)) in (0u32..).zip(depth.iter_mut().zip(out.iter_mut())) {
                        let inv = span.at(s);
                        let keep = inv <= *z;
                        *z = if keep { *z } else { inv };
                        *l = if keep { *l } else { label };
                    }
                }
                _ => {
                    if mode != DepthMode::None {
                        self.depth_range(j, i0, i1);
                    }
                    if matches!(target, Target::Labels(_)) {
                        self.extend(j, i0, i1);
                    }
                    for i in i0..i1 {
                        let inv = w0 + plane.a * ((i - i0) as u32) as f32;
                        let k = row + i;
                        if mode == DepthMode::Test && inv <= self.depth[k] {
                            continue;
                        }
                        if mode != DepthMode::None {
                            self.depth[k] = inv;
                        }
                        match target {
                            Target::Rgb => self.frame.rgb[k * 3..k * 3 + 3].copy_from_slice(&rgb),
                            Target::Labels(_) => self.labels[k] = label,
                        }
                    }
                }
            }
        }
    }
}

/// The class `lut` gives every shade of the ball from the unlit [`BALL_AMBIENT`] to fully lit
/// (`colour` maps a shade to the painted colour), and the brightest shade that class is certain
/// for: when every lookup cell between the colours of the two shades has that class (each
/// channel is a non-decreasing function of the shade, so those cells hold every colour between),
/// the brightest shade painted in the fully lit colour (shades above 1 come only from rounding),
/// else −∞ (every shade is looked up).
fn ball_label(lut: &ColourLut, colour: impl Fn(f32) -> [u8; 3]) -> (u8, f32) {
    let (lo, hi) = (colour(BALL_AMBIENT + (1.0 - BALL_AMBIENT) * 0.0), colour(1.0));
    let shift = 8 - crate::vision::LUT_BITS;
    let label = lut.get(lo) as u8;
    let cells = |c: usize| (lo[c] >> shift)..=(hi[c] >> shift);
    for r in cells(0) {
        for g in cells(1) {
            for b in cells(2) {
                if lut.get([r << shift, g << shift, b << shift]) as u8 != label {
                    return (label, f32::NEG_INFINITY);
                }
            }
        }
    }
    // The largest shade whose colour is still the fully lit one (colour is monotone).
    let (mut lit, mut dim) = (1.0f32.to_bits(), 2.0f32.to_bits());
    if colour(f32::from_bits(dim)) == hi {
        return (label, 2.0);
    }
    while dim - lit > 1 {
        let mid = lit + (dim - lit) / 2;
        if colour(f32::from_bits(mid)) == hi {
            lit = mid;
        } else {
            dim = mid;
        }
    }
    (label, f32::from_bits(lit))
}

/// Direction towards the light (world frame, unnormalised is fine for the sign; normalised here).
const LIGHT_DIR: V3 = [0.267_261_24, 0.534_522_5, 0.801_783_7];

/// Range of `X/Z` over a circle of radius `r` centred at `(x, z)` seen from the origin (`z > r`).
fn tangent_range(x: f32, z: f32, r: f32) -> (f32, f32) {
    let den = z * z - r * r;
    let root = r * (x * x + den).max(0.0).sqrt();
    ((x * z - root) / den, (x * z + root) / den)
}

/// Converts a (possibly non-finite) pixel bound to an index in `0..=n`.
fn clamp_index(v: f32, n: usize) -> usize {
    if v.is_nan() {
        return 0;
    }
    v.clamp(0.0, n as f32) as usize
}

/// `clamp_index(v.ceil(), n)` without the library call (baseline x86-64 has no rounding
/// instruction): clamping first and rounding up the non-negative result is the same for an
/// integer bound.
#[inline]
fn ceil_index(v: f32, n: usize) -> usize {
    // n <= MAX_IMAGE_SIDE: exact as f32 and in u32.
    ceil_u32(v, n as f32) as usize
}

/// [`ceil_index`] with the bound `n` as a float, in a form that vectorises (and, unlike a `usize`
/// conversion, is one instruction): `max` and `min` take a NaN to 0, whose ceiling is 0, and the
/// clamped value is exact in `u32`.
#[inline]
fn ceil_u32(v: f32, n: f32) -> u32 {
    let c = v.max(0.0).min(n);
    let t = c as u32;
    t + u32::from((t as f32) < c)
}

/// The pose of robot `viewer` of a checked `scene` ([`check_scene`]): what [`Camera::render`]
/// and [`Camera::render_labels`] render from.
fn viewer_pose(scene: &Scene, viewer: usize) -> Result<Pose2> {
    let Some(body) = scene.robots.get(viewer) else {
        return Err(Error::InvalidConfig {
            field: "viewer",
            reason: format!(
                "robot index {viewer} out of range: the scene has {} robots",
                scene.robots.len()
            ),
        });
    };
    check_scene(scene)?;
    Ok(body.pose)
}

fn check_scene(scene: &Scene) -> Result<()> {
    scene.field.validate()?;
    let b = &scene.ball;
    if !(b.x.is_finite() && b.y.is_finite()) {
        return Err(Error::InvalidConfig {
            field: "scene.ball",
            reason: format!("position must be finite, got ({}, {})", b.x, b.y),
        });
    }
    positive("scene.ball.radius", b.radius)?;
    for r in &scene.robots {
        let p = r.pose;
        if !(p.x.is_finite() && p.y.is_finite() && p.heading.is_finite()) {
            return Err(Error::InvalidConfig {
                field: "scene.robots.pose",
                reason: format!("must be finite, got ({}, {}, {})", p.x, p.y, p.heading),
            });
        }
        positive("scene.robots.length", r.length)?;
        positive("scene.robots.width", r.width)?;
        positive("scene.robots.height", r.height)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{ceil_index, ceil_u32, clamp_index};

    #[test]
    fn ceil_u32_is_the_clamped_library_ceiling() {
        let mut values = vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0, 0.0, 1e-7, -1e-7];
        for k in -200..=2200 {
            let v = k as f32 * 0.0625;
            values.extend([v, v.next_up(), v.next_down(), v + 0.5, v * 1e3]);
        }
        for n in [1, 120, 160, 4095, 4096] {
            for &v in &values {
                let want = clamp_index(v.ceil(), n);
                assert_eq!(ceil_u32(v, n as f32) as usize, want, "v = {v}, n = {n}");
            }
        }
    }

    #[test]
    fn ceil_index_is_the_clamped_library_ceiling() {
        let mut values = vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0, 0.0, 1e-7, -1e-7];
        for k in -200..=2200 {
            let v = k as f32 * 0.0625;
            values.extend([v, v.next_up(), v.next_down(), v + 0.5]);
        }
        for n in [1, 120, 160] {
            for &v in &values {
                assert_eq!(ceil_index(v, n), clamp_index(v.ceil(), n), "v = {v}, n = {n}");
            }
        }
    }
}
