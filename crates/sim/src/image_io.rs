//! PNG output and a top-down picture of a scene, for snapshots and debugging.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use crate::camera::{BALL_RGB, CameraConfig, FLOOR_RGB, Frame, GOAL_RGB, ROBOT_RGB, WALL_RGB};
use crate::config::RobotConfig;
use crate::error::{Error, Result};
use crate::scene::Scene;

fn io_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io { path: path.display().to_string(), message: e.to_string() }
}

/// Writes a file whole or not at all: `write` fills a temporary file beside `path` (same
/// directory, so on the same file system), which then replaces `path` in one rename. On any
/// error the temporary file is removed and `path` is left as it was: a full disk or a failed
/// encoder never leaves a truncated file under the final name.
///
/// # Errors
/// [`Error::Io`] naming `path` when it has no file name or any step fails.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| io_error(path, "not a file name"))?
        .to_string_lossy()
        .into_owned();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut w = BufWriter::new(File::create(&tmp)?);
        write(&mut w)?;
        w.into_inner().map_err(std::io::IntoInnerError::into_error)?.sync_data()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_error(path, e)
    })
}

fn write_png(
    path: &Path,
    width: usize,
    height: usize,
    data: &[u8],
    colour: png::ColorType,
    channels: usize,
) -> Result<()> {
    let (Ok(w), Ok(h)) = (u32::try_from(width), u32::try_from(height)) else {
        return Err(io_error(path, format!("image too large: {width}x{height}")));
    };
    if width == 0
        || height == 0
        || width.checked_mul(height).and_then(|n| n.checked_mul(channels)) != Some(data.len())
    {
        return Err(Error::InvalidConfig {
            field: "image",
            reason: format!(
                "a {width}x{height} image with {channels} channel(s) needs {} bytes, got {}",
                width.saturating_mul(height).saturating_mul(channels),
                data.len()
            ),
        });
    }
    write_atomic(path, |out| {
        let mut encoder = png::Encoder::new(out, w, h);
        encoder.set_color(colour);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
        writer.write_image_data(data).map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
}

/// Writes an RGB image (`height × width × 3` bytes, row-major) as an 8-bit PNG.
pub fn write_rgb_png(
    path: impl AsRef<Path>,
    width: usize,
    height: usize,
    rgb: &[u8],
) -> Result<()> {
    write_png(path.as_ref(), width, height, rgb, png::ColorType::Rgb, 3)
}

/// Writes a one-byte-per-pixel mask (e.g. from [`crate::vision::Vision::mask`]) as an 8-bit
/// greyscale PNG.
pub fn write_mask_png(
    path: impl AsRef<Path>,
    width: usize,
    height: usize,
    mask: &[u8],
) -> Result<()> {
    write_png(path.as_ref(), width, height, mask, png::ColorType::Grayscale, 1)
}

/// Colour of the area around the field in the top-down view.
const OUTSIDE_RGB: [u8; 3] = [60, 60, 60];
/// Colour of the view cones.
const CONE_RGB: [u8; 3] = [255, 255, 255];
/// Colour of the heading marks on robots.
const HEADING_RGB: [u8; 3] = [0, 0, 0];

struct Canvas<'a> {
    w: usize,
    h: usize,
    rgb: &'a mut [u8],
    scale: f32,
    margin: f32,
    hl: f32,
    hw: f32,
}

impl Canvas<'_> {
    /// World (x, y) to pixel (column, row): +x to the right, +y up.
    fn to_px(&self, x: f32, y: f32) -> [f32; 2] {
        [(x + self.hl) * self.scale + self.margin, (self.hw - y) * self.scale + self.margin]
    }

    fn to_world(&self, c: f32, r: f32) -> [f32; 2] {
        [(c - self.margin) / self.scale - self.hl, self.hw - (r - self.margin) / self.scale]
    }

    fn put(&mut self, c: i64, r: i64, rgb: [u8; 3]) {
        if c >= 0 && r >= 0 && (c as usize) < self.w && (r as usize) < self.h {
            let k = (r as usize * self.w + c as usize) * 3;
            self.rgb[k..k + 3].copy_from_slice(&rgb);
        }
    }

    /// Fills every pixel whose centre's world point satisfies `inside`, within the world box.
    fn fill(
        &mut self,
        lo: [f32; 2],
        hi: [f32; 2],
        rgb: [u8; 3],
        inside: impl Fn(f32, f32) -> bool,
    ) {
        let a = self.to_px(lo[0], hi[1]);
        let b = self.to_px(hi[0], lo[1]);
        let (c0, c1) = (a[0].floor().max(0.0) as i64, (b[0].ceil() as i64).min(self.w as i64));
        let (r0, r1) = (a[1].floor().max(0.0) as i64, (b[1].ceil() as i64).min(self.h as i64));
        for r in r0..r1 {
            for c in c0..c1 {
                let p = self.to_world(c as f32 + 0.5, r as f32 + 0.5);
                if inside(p[0], p[1]) {
                    self.put(c, r, rgb);
                }
            }
        }
    }

    fn line(&mut self, p: [f32; 2], q: [f32; 2], rgb: [u8; 3]) {
        let a = self.to_px(p[0], p[1]);
        let b = self.to_px(q[0], q[1]);
        let steps =
            ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil() as usize).clamp(1, 100_000);
        for s in 0..=steps {
            let t = s as f32 / steps as f32;
            let c = a[0] + t * (b[0] - a[0]);
            let r = a[1] + t * (b[1] - a[1]);
            self.put(c.floor() as i64, r.floor() as i64, rgb);
        }
    }
}

/// Draws `scene` seen from above into a new frame at `px_per_m` pixels per metre: the field, walls,
/// goal, ball, robots (a black tick marks each heading) and each robot's view cone (the rays at
/// ±hfov/2 from its camera, out to the walls' distance scale). Robot `i`'s camera sits as
/// `robots[i]` says (the last entry for robots beyond the list; no cone if `robots` is empty).
pub fn draw_top_down(
    scene: &Scene,
    camera: &CameraConfig,
    robots: &[RobotConfig],
    px_per_m: f32,
) -> Result<Frame> {
    scene.field.validate()?;
    if !(px_per_m.is_finite() && px_per_m > 0.0 && px_per_m <= 2000.0) {
        return Err(Error::InvalidConfig {
            field: "px_per_m",
            reason: format!("must be in (0, 2000], got {px_per_m}"),
        });
    }
    let f = &scene.field;
    let margin = (0.3 * px_per_m).ceil();
    let w = ((f.length + f.goal_depth) * px_per_m + 2.0 * margin).ceil() as usize;
    let h = (f.width * px_per_m + 2.0 * margin).ceil() as usize;
    let mut frame = Frame::black(w, h);
    for px in frame.rgb.chunks_exact_mut(3) {
        px.copy_from_slice(&OUTSIDE_RGB);
    }
    let (hl, hw) = (f.length / 2.0, f.width / 2.0);
    let mut cv = Canvas { w, h, rgb: &mut frame.rgb, scale: px_per_m, margin, hl, hw };
    let t = f.wall_thickness;
    cv.fill([-hl - t, -hw - t], [hl + t, hw + t], WALL_RGB, |_, _| true);
    cv.fill([-hl, -hw], [hl, hw], FLOOR_RGB, |_, _| true);
    let gw = f.goal_width / 2.0;
    cv.fill([hl - 0.001, -gw], [hl + f.goal_depth, gw], GOAL_RGB, |_, _| true);
    if f.field_lines {
        cv.line([0.0, -hw], [0.0, hw], WALL_RGB);
    }
    let b = scene.ball;
    cv.fill(
        [b.x - b.radius, b.y - b.radius],
        [b.x + b.radius, b.y + b.radius],
        BALL_RGB,
        |x, y| (x - b.x).powi(2) + (y - b.y).powi(2) <= b.radius * b.radius,
    );
    let half_fov = camera.hfov_deg.to_radians() / 2.0;
    for (i, body) in scene.robots.iter().enumerate() {
        let p = body.pose;
        let (s, c) = p.heading.sin_cos();
        let (l2, w2) = (body.length / 2.0, body.width / 2.0);
        let r = (l2 * l2 + w2 * w2).sqrt();
        cv.fill([p.x - r, p.y - r], [p.x + r, p.y + r], ROBOT_RGB, |x, y| {
            let (dx, dy) = (x - p.x, y - p.y);
            let u = dx * c + dy * s;
            let v = -dx * s + dy * c;
            u.abs() <= l2 && v.abs() <= w2
        });
        cv.line([p.x, p.y], [p.x + l2 * c, p.y + l2 * s], HEADING_RGB);
        let Some(robot) = robots.get(i).or(robots.last()) else { continue };
        let eye = [p.x + robot.camera_forward * c, p.y + robot.camera_forward * s];
        for side in [-1.0f32, 1.0] {
            let a = p.heading + side * half_fov;
            let (dy, dx) = a.sin_cos();
            let reach = ray_exit(eye, [dx, dy], hl, hw);
            cv.line(eye, [eye[0] + reach * dx, eye[1] + reach * dy], CONE_RGB);
        }
    }
    Ok(frame)
}

/// Distance along the ray from `p` in direction `d` to the boundary of the field
/// `[-hl, hl] × [-hw, hw]` (0 if `p` is outside).
fn ray_exit(p: [f32; 2], d: [f32; 2], hl: f32, hw: f32) -> f32 {
    let axis = |p: f32, d: f32, h: f32| {
        if d > 1e-9 {
            (h - p) / d
        } else if d < -1e-9 {
            (-h - p) / d
        } else {
            f32::INFINITY
        }
    };
    axis(p[0], d[0], hl).min(axis(p[1], d[1], hw)).max(0.0)
}
