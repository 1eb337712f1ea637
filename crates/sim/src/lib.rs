//! # cvasoccer-sim
//!
//! The soccer world of Uchibe, Asada and Hosoda (ICCV 1998), section 4:
//!
//! - [`config`]: sizes and physical constants with documented defaults,
//! - [`scene`]: the geometry a camera sees at one instant,
//! - [`world`] and [`robot`]: rapier2d physics and the four-wheel-steering car with its 7 actions,
//! - [`agents`]: scripted behaviours (stationary, random walk, move-to-ball, passer),
//! - [`camera`]: a pinhole camera and software rasterizer,
//! - [`vision`]: HSV colour segmentation and image features,
//! - [`perception`]: each robot's camera and vision mounted on the world ([`perception::Soccer`]),
//! - [`task`]: the shooting and passing tasks.
//!
//! The paper's pipeline and experiments, built on this world, are in `cvasoccer-experiments`.

pub mod agents;
pub mod camera;
pub mod config;
pub mod error;
pub mod frame;
pub mod image_io;
pub mod perception;
pub mod robot;
pub mod scene;
pub mod task;
pub mod vision;
pub mod world;

pub use error::{Error, Result};

/// The README's examples, compiled and run as doctests so that they stay true.
#[doc = include_str!("../../../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
