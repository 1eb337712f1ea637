//! The image a camera renders and the vision segments: RGB bytes, row-major.

use crate::error::{Error, Result};

/// An RGB image, `height × width × 3` bytes, row-major, origin top-left.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Width (pixels).
    pub width: usize,
    /// Height (pixels).
    pub height: usize,
    /// Pixel `(x, y)` channel `c` is at `rgb[(y * width + x) * 3 + c]`.
    pub rgb: Vec<u8>,
}

impl Frame {
    /// A frame from raw bytes; fails unless `rgb.len() == width * height * 3` and both sides are
    /// non-zero.
    pub fn new(width: usize, height: usize, rgb: Vec<u8>) -> Result<Self> {
        let frame = Self { width, height, rgb };
        frame.check()?;
        Ok(frame)
    }

    /// A black frame.
    #[must_use]
    pub fn black(width: usize, height: usize) -> Self {
        Self { width, height, rgb: vec![0; width * height * 3] }
    }

    /// Checks that the sizes agree with the buffer.
    pub fn check(&self) -> Result<()> {
        if self.width == 0 || self.height == 0 {
            return Err(Error::InvalidConfig {
                field: "frame",
                reason: format!("empty image {}x{}", self.width, self.height),
            });
        }
        let expected = self.width.checked_mul(self.height).and_then(|n| n.checked_mul(3));
        if expected != Some(self.rgb.len()) {
            return Err(Error::InvalidConfig {
                field: "frame.rgb",
                reason: format!(
                    "a {}x{} RGB image needs {} bytes, got {}",
                    self.width,
                    self.height,
                    self.width.saturating_mul(self.height).saturating_mul(3),
                    self.rgb.len()
                ),
            });
        }
        Ok(())
    }

    /// The colour of pixel `(x, y)`, or `None` outside the image.
    #[must_use]
    pub fn pixel(&self, x: usize, y: usize) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let k = (y * self.width + x) * 3;
        self.rgb.get(k..k + 3).map(|p| [p[0], p[1], p[2]])
    }
}
