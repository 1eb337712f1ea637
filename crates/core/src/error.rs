//! Errors of the identification and learning core.

/// Everything that can go wrong in `cvasoccer-core`. No input makes the crate panic: bad input
/// comes back as one of these, naming the problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is outside its valid range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter { name: &'static str, reason: String },
    /// Two arrays that must have the same number of rows do not.
    #[error("mismatched lengths in segment {segment}: u has {u_rows} rows, y has {y_rows}")]
    LengthMismatch { segment: usize, u_rows: usize, y_rows: usize },
    /// Segments disagree on the number of input or output channels.
    #[error("segment {segment} has {got} {what} channels, segment 0 has {expected}")]
    ChannelMismatch { segment: usize, what: &'static str, expected: usize, got: usize },
    /// A value is NaN or infinite.
    #[error("non-finite value {value} in {what} at segment {segment}, row {row}, column {col}")]
    NonFinite { what: &'static str, segment: usize, row: usize, col: usize, value: f64 },
    /// There is no data at all, or a segment (or channel set) is empty.
    #[error("empty data: {0}")]
    Empty(String),
    /// Too few samples for the requested lag and horizon.
    #[error(
        "too few samples for lag l = {lag} and horizon k = {horizon}: need at least {needed} usable \
         windows, got {got}"
    )]
    TooFewSamples { needed: usize, got: usize, lag: usize, horizon: usize },
    /// The requested state order is not possible for the data.
    #[error("state order {order} out of range: must be in 1..={max}")]
    OrderOutOfRange { order: usize, max: usize },
    /// A vector handed to a model or learner has the wrong length.
    #[error("wrong dimension for {what}: expected {expected}, got {got}")]
    DimensionMismatch { what: &'static str, expected: usize, got: usize },
    /// A long call was cancelled by its caller's flag.
    #[error("cancelled")]
    Cancelled,
    /// A linear-algebra step failed (a matrix that should be positive definite is not).
    #[error("numerical failure in {0}")]
    Numerical(String),
}

/// `Result` with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
