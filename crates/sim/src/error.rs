//! Errors of the soccer world.

/// Everything that can go wrong in `cvasoccer-sim`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A configuration value is out of range.
    #[error("invalid config `{field}`: {reason}")]
    InvalidConfig { field: &'static str, reason: String },
    /// An error from the identification or learning core.
    #[error(transparent)]
    Core(#[from] cvasoccer_core::Error),
    /// Identifying an observed object's model failed (too little in-view data, say).
    #[error("identifying the {object}'s model: {source}")]
    Identify {
        /// The object ("ball", "goal", "robot").
        object: &'static str,
        /// What the identification reported.
        source: cvasoccer_core::Error,
    },
    /// A long run was cancelled (Ctrl-C from Python, or the caller's flag).
    #[error("cancelled")]
    Cancelled,
    /// A task was stepped after its episode ended.
    #[error("the episode has ended; call reset() first")]
    EpisodeOver,
    /// A file could not be written or read.
    #[error("i/o error on {path}: {message}")]
    Io { path: String, message: String },
    /// Something that cannot fail did (a value of ours that does not serialise): a bug.
    #[error("internal error (a bug, please report it): {0}")]
    Internal(String),
}

/// `Result` with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
