//! The data identification works on: input/output records split into segments ([`IoData`]),
//! the gaps of a record with missing samples, and the per-channel offsets and scales
//! ([`Scaling`]) that standardise them.

use faer::{Mat, MatRef};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// One contiguous record of inputs and outputs: `u` is N×m, `y` is N×q, rows are time steps.
#[derive(Debug, Clone, PartialEq)]
pub struct IoSegment {
    /// Inputs (motor commands), one row per time step.
    pub u: Mat<f64>,
    /// Outputs (observed features), one row per time step.
    pub y: Mat<f64>,
}

/// Rows `start..end` of a record cut out by [`IoData::split_missing`] (a missing sample).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Gap {
    /// First missing row.
    pub start: usize,
    /// One past the last missing row.
    pub end: usize,
}

/// Validated input/output data: one or more segments with the same channel counts, all values
/// finite, every segment non-empty.
#[derive(Debug, Clone, PartialEq)]
pub struct IoData {
    segments: Vec<IoSegment>,
    m: usize,
    q: usize,
}

impl IoData {
    /// Validates and wraps the segments.
    ///
    /// # Errors
    /// [`Error::Empty`] for no segments, a segment without rows or no output channels;
    /// [`Error::LengthMismatch`] when `u` and `y` of a segment differ in rows;
    /// [`Error::ChannelMismatch`] when a segment's channel counts differ from segment 0's;
    /// [`Error::NonFinite`] naming segment, row and column of the first NaN or infinity.
    pub fn new(segments: Vec<IoSegment>) -> Result<Self> {
        let Some(first) = segments.first() else {
            return Err(Error::Empty("no segments".into()));
        };
        let (m, q) = (first.u.ncols(), first.y.ncols());
        if q == 0 {
            return Err(Error::Empty("no output channels".into()));
        }
        for (s, seg) in segments.iter().enumerate() {
            if seg.u.nrows() != seg.y.nrows() {
                return Err(Error::LengthMismatch {
                    segment: s,
                    u_rows: seg.u.nrows(),
                    y_rows: seg.y.nrows(),
                });
            }
            if seg.u.ncols() != m {
                return Err(Error::ChannelMismatch {
                    segment: s,
                    what: "input",
                    expected: m,
                    got: seg.u.ncols(),
                });
            }
            if seg.y.ncols() != q {
                return Err(Error::ChannelMismatch {
                    segment: s,
                    what: "output",
                    expected: q,
                    got: seg.y.ncols(),
                });
            }
            if seg.y.nrows() == 0 {
                return Err(Error::Empty(format!("segment {s} has no rows")));
            }
            for (what, mat) in [("u", &seg.u), ("y", &seg.y)] {
                // x·0 is 0 for every finite x and NaN otherwise: one vectorised pass over the
                // columns finds whether there is anything to report, the row scan below where.
                let cols = (0..mat.ncols()).map(|c| mat.col_as_slice(c));
                if !lanes(cols, |x| x * 0.0).is_nan() {
                    continue;
                }
                for row in 0..mat.nrows() {
                    for col in 0..mat.ncols() {
                        let value = mat[(row, col)];
                        if !value.is_finite() {
                            return Err(Error::NonFinite { what, segment: s, row, col, value });
                        }
                    }
                }
            }
        }
        Ok(Self { segments, m, q })
    }

    /// One segment from owned matrices (`u` N×m, `y` N×q).
    ///
    /// # Errors
    /// As [`IoData::new`].
    pub fn single(u: Mat<f64>, y: Mat<f64>) -> Result<Self> {
        Self::new(vec![IoSegment { u, y }])
    }

    /// One segment from flat row-major buffers: `u` holds N·m values, `y` holds N·q values.
    /// With `m = 0`, `u` must be empty and N is taken from `y`.
    ///
    /// # Errors
    /// [`Error::Empty`] for `q = 0`, [`Error::DimensionMismatch`] when a buffer length is not a
    /// multiple of its channel count or the two imply different N, then as [`IoData::new`].
    pub fn from_row_major(u: &[f64], y: &[f64], m: usize, q: usize) -> Result<Self> {
        Self::from_row_major_segments(&[(u, y)], m, q)
    }

    /// Several segments from flat row-major buffers, one `(u, y)` pair per segment.
    ///
    /// # Errors
    /// As [`IoData::from_row_major`].
    pub fn from_row_major_segments(parts: &[(&[f64], &[f64])], m: usize, q: usize) -> Result<Self> {
        if q == 0 {
            return Err(Error::Empty("no output channels".into()));
        }
        let mut segments = Vec::with_capacity(parts.len());
        for (s, &(u, y)) in parts.iter().enumerate() {
            if y.len() % q != 0 {
                return Err(Error::DimensionMismatch {
                    what: "y buffer (a multiple of q)",
                    expected: (y.len() / q) * q,
                    got: y.len(),
                });
            }
            let n = y.len() / q;
            if u.len() != n * m {
                return Err(Error::LengthMismatch {
                    segment: s,
                    u_rows: u.len().checked_div(m).unwrap_or(0),
                    y_rows: n,
                });
            }
            let um = MatRef::from_row_major_slice(u, n, m).to_owned();
            let ym = MatRef::from_row_major_slice(y, n, q).to_owned();
            segments.push(IoSegment { u: um, y: ym });
        }
        Self::new(segments)
    }

    /// One record with missing samples, cut into segments at its missing rows: a row whose `u`
    /// or `y` holds a NaN is missing, the complete rows between missing ones form the segments
    /// (so no window of past and future straddles a gap), and the returned [`Gap`]s say which
    /// rows were cut. An infinite value is not a missing sample and stays an error.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] when `u` and `y` differ in rows, [`Error::Empty`] when every
    /// row is missing or there are no output channels, [`Error::NonFinite`] for an infinity
    /// (row numbers of the original record).
    pub fn split_missing(u: MatRef<'_, f64>, y: MatRef<'_, f64>) -> Result<(Self, Vec<Gap>)> {
        if u.nrows() != y.nrows() {
            return Err(Error::LengthMismatch { segment: 0, u_rows: u.nrows(), y_rows: y.nrows() });
        }
        if y.ncols() == 0 {
            return Err(Error::Empty("no output channels".into()));
        }
        let n = y.nrows();
        let mut missing = vec![false; n];
        for (what, mat) in [("u", u), ("y", y)] {
            for row in 0..n {
                for col in 0..mat.ncols() {
                    let value = mat[(row, col)];
                    if value.is_nan() {
                        missing[row] = true;
                    } else if value.is_infinite() {
                        return Err(Error::NonFinite { what, segment: 0, row, col, value });
                    }
                }
            }
        }
        let mut segments = Vec::new();
        let mut gaps = Vec::new();
        let mut t = 0;
        while t < n {
            let start = t;
            while t < n && missing[t] == missing[start] {
                t += 1;
            }
            if missing[start] {
                gaps.push(Gap { start, end: t });
            } else {
                segments.push(IoSegment {
                    u: u.subrows(start, t - start).to_owned(),
                    y: y.subrows(start, t - start).to_owned(),
                });
            }
        }
        if segments.is_empty() {
            return Err(Error::Empty(format!("every one of the {n} rows has a missing value")));
        }
        Ok((Self::new(segments)?, gaps))
    }

    /// The segments.
    pub fn segments(&self) -> &[IoSegment] {
        &self.segments
    }

    /// Number of input channels m.
    pub fn n_inputs(&self) -> usize {
        self.m
    }

    /// Number of output channels q.
    pub fn n_outputs(&self) -> usize {
        self.q
    }

    /// Total number of samples over all segments.
    pub fn n_samples(&self) -> usize {
        self.segments.iter().map(|s| s.y.nrows()).sum()
    }
}

/// Which offsets are removed from the channels before identification.
///
/// Centring on the sample mean is right for a channel with a real offset (pixel coordinates),
/// but for a channel whose expectation is zero it trades the truth for the sample mean, which
/// slow dynamics keep far from zero: on a zero-mean system with poles near 0.9 and a high
/// signal-to-noise ratio the offset error dominates the one-step prediction error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Centring {
    /// Centre every channel when the data need an offset, else none: when a constant added to
    /// a VARX model fitted on the uncentred data raises its likelihood beyond χ²_q's 99.9 %
    /// quantile (the likelihood-ratio test of an intercept; the VARX past is the one
    /// [`crate::order::PastRule::Arx`] chooses in [`crate::order::identify`], the fit's own lag
    /// in [`crate::cva::fit`]). An output mean that the inputs' means explain through the
    /// dynamics needs no offset; centring one while its inputs keep theirs biases the model.
    /// Decided by [`crate::order::identify`] and [`crate::cva::fit`]; [`Scaling`] alone centres
    /// nothing under `Auto`.
    #[default]
    #[serde(alias = "auto")]
    Auto,
    /// Centre every channel on its sample mean.
    #[serde(alias = "always")]
    Always,
    /// Centre no channel (SIPPY's and MATLAB's default without `detrend`).
    #[serde(alias = "never")]
    Never,
}

/// Per-channel standardisation and the channels kept for identification.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scaling {
    /// Mean of every input channel (original units).
    pub u_mean: Vec<f64>,
    /// Standard deviation of every input channel (1 for dropped channels).
    pub u_std: Vec<f64>,
    /// Mean of every output channel (original units).
    pub y_mean: Vec<f64>,
    /// Standard deviation of every output channel (1 for dropped channels).
    pub y_std: Vec<f64>,
    /// Indices of the input channels used by the model.
    pub kept_inputs: Vec<usize>,
    /// Indices of the output channels used by the model.
    pub kept_outputs: Vec<usize>,
    /// Indices of constant input channels, ignored by the model.
    pub dropped_inputs: Vec<usize>,
    /// Indices of constant output channels, predicted as their mean.
    pub dropped_outputs: Vec<usize>,
}

impl Scaling {
    /// Means and standard deviations over all segments, every channel centred on its mean;
    /// flags constant channels.
    ///
    /// # Errors
    /// [`Error::Empty`] when every output channel is constant (nothing to identify).
    pub fn from_data(data: &IoData, drop_tolerance: f64) -> Result<Self> {
        Self::from_data_centred(data, drop_tolerance, Centring::Always)
    }

    /// As [`Scaling::from_data`], with the offsets chosen by `centre` (see [`Centring`]; `Auto`,
    /// decided by the identification, centres nothing here): a channel that is not centred
    /// keeps offset 0 (its mean is then reported as 0).
    ///
    /// # Errors
    /// As [`Scaling::from_data`].
    pub fn from_data_centred(data: &IoData, drop_tolerance: f64, centre: Centring) -> Result<Self> {
        if data.n_samples() < 2 {
            return Err(Error::TooFewSamples {
                needed: 2,
                got: data.n_samples(),
                lag: 0,
                horizon: 0,
            });
        }
        let n_total = data.n_samples() as f64;
        let mut s = Scaling {
            u_mean: vec![],
            u_std: vec![],
            y_mean: vec![],
            y_std: vec![],
            kept_inputs: vec![],
            kept_outputs: vec![],
            dropped_inputs: vec![],
            dropped_outputs: vec![],
        };
        for (what, count) in [("u", data.n_inputs()), ("y", data.n_outputs())] {
            for ch in 0..count {
                let cols = || {
                    data.segments().iter().map(move |seg| {
                        if what == "u" { seg.u.col_as_slice(ch) } else { seg.y.col_as_slice(ch) }
                    })
                };
                let (mean, std, constant) =
                    channel_stats(&cols, n_total, drop_tolerance, centre, what, ch)?;
                let (means, stds, kept, dropped) = if what == "u" {
                    (&mut s.u_mean, &mut s.u_std, &mut s.kept_inputs, &mut s.dropped_inputs)
                } else {
                    (&mut s.y_mean, &mut s.y_std, &mut s.kept_outputs, &mut s.dropped_outputs)
                };
                means.push(mean);
                stds.push(std);
                if constant { dropped.push(ch) } else { kept.push(ch) }
            }
        }
        if s.kept_outputs.is_empty() {
            return Err(Error::Empty("every output channel is constant".into()));
        }
        Ok(s)
    }

    /// Standardised kept channels z = [u; y] of one segment, row-major N×(m'+q').
    pub(crate) fn standardise(&self, seg: &IoSegment) -> Vec<f64> {
        let n = seg.y.nrows();
        let m = self.kept_inputs.len();
        let d = m + self.kept_outputs.len();
        // Row by row: the writes are contiguous and the d column streams are read in order.
        let mut cols: Vec<(&[f64], f64, f64)> = Vec::with_capacity(d);
        for &c in &self.kept_inputs {
            cols.push((&seg.u.col_as_slice(c)[..n], self.u_mean[c], 1.0 / self.u_std[c]));
        }
        for &c in &self.kept_outputs {
            cols.push((&seg.y.col_as_slice(c)[..n], self.y_mean[c], 1.0 / self.y_std[c]));
        }
        let mut z = Vec::with_capacity(n * d);
        for t in 0..n {
            z.extend(cols.iter().map(|&(col, mean, inv)| (col[t] - mean) * inv));
        }
        z
    }
}

/// Σ f(x) over every value of the columns, in eight lanes (lane i takes the entries i mod 8 of
/// each column), the lanes summed at the end.
#[inline]
fn lanes<'a>(cols: impl Iterator<Item = &'a [f64]>, f: impl Fn(f64) -> f64) -> f64 {
    let mut acc = [0.0; 8];
    for col in cols {
        let mut chunks = col.chunks_exact(8);
        for c in &mut chunks {
            for i in 0..8 {
                acc[i] += f(c[i]);
            }
        }
        for (i, &x) in chunks.remainder().iter().enumerate() {
            acc[i] += f(x);
        }
    }
    acc.iter().sum::<f64>()
}

/// Offset, standard deviation (1 for a constant channel) and constancy of one channel, the
/// columns of every segment given by `cols`. Channels far from unit magnitude are summed in units
/// of their largest |x| so that no sum overflows or underflows; sums run in eight lanes.
///
/// A channel that is not centred gets offset 0.
fn channel_stats<'a, I: Iterator<Item = &'a [f64]>>(
    cols: &dyn Fn() -> I,
    n_total: f64,
    drop_tolerance: f64,
    centre: Centring,
    name: &'static str,
    ch: usize,
) -> Result<(f64, f64, bool)> {
    // The values are finite (validated), so the largest magnitude does not depend on the order.
    let mut lane_max = [0.0_f64; 8];
    for col in cols() {
        let mut chunks = col.chunks_exact(8);
        for c in &mut chunks {
            for i in 0..8 {
                lane_max[i] = lane_max[i].max(c[i].abs());
            }
        }
        for (i, &x) in chunks.remainder().iter().enumerate() {
            lane_max[i] = lane_max[i].max(x.abs());
        }
    }
    let max_abs = lane_max.iter().fold(0.0_f64, |a, &x| a.max(x));
    let too_small = |size: f64| Error::InvalidParameter {
        name,
        reason: format!(
            "channel {ch} varies by {size:e}, too little to standardise in double precision; \
             rescale it"
        ),
    };
    if max_abs > 0.0 && max_abs < f64::MIN_POSITIVE {
        return Err(too_small(max_abs));
    }
    // A power of two, so that the rescaling is exact.
    let unit = if max_abs >= f64::MIN_POSITIVE && !(1e-100..=1e100).contains(&max_abs) {
        2f64.powi(max_abs.log2().floor() as i32)
    } else {
        1.0
    };
    let inv = 1.0 / unit;
    let mean_u = lanes(cols(), |x| x * inv) / n_total;
    let var_u = lanes(cols(), |x| (x * inv - mean_u) * (x * inv - mean_u)) / n_total;
    let (mean, std) = (mean_u * unit, var_u.sqrt() * unit);
    let constant = std <= drop_tolerance * max_abs || std == 0.0 || !std.is_finite();
    if constant {
        return Ok((mean, 1.0, true));
    }
    if !(1.0 / std).is_finite() {
        return Err(too_small(std));
    }
    // `Auto` is decided on the uncentred data by `identify` and `fit` (see [`Centring::Auto`]).
    let offset = if centre == Centring::Always { mean } else { 0.0 };
    Ok((offset, std, false))
}
