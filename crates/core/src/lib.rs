//! # cvasoccer-core
//!
//! System identification and learning for vision-based state space construction
//! (Uchibe, Asada and Hosoda, ICCV 1998):
//!
//! - [`data`]: input/output records in segments, missing samples, channel scaling,
//! - [`cva`]: canonical variate analysis (Larimore) of input/output data,
//! - [`order`]: information criteria (AIC, AICc, BIC, HQ) and the lag search,
//! - [`model`]: the identified state-space model, prediction and the online [`model::StateEstimator`],
//! - [`rl`]: state quantizers and tabular Q-learning,
//! - [`error`]: the crate's error type.
//!
//! Nothing here knows about soccer, physics or Python.

pub mod cva;
pub mod data;
pub mod error;
pub mod kalman;
mod linalg;
pub mod model;
pub mod order;
pub mod rl;
pub mod validation;

pub use error::{Error, Result};
