//! What each robot perceives: its own camera and colour vision, mounted on the physical world.
//!
//! An [`Eye`] is one robot's camera plus its vision pipeline, with preallocated buffers and its own
//! seeded generator (used only in [`NoiseMode::Real`]). In [`NoiseMode::Sim`] an observation goes
//! from the scene straight to the colour classes of the pixels
//! ([`Camera::render_labels`]): the RGB image is rendered only if [`Eye::frame`] asks for it, and
//! is then the same image. [`Soccer`]
//! bundles the [`World`] with one eye per robot: step the physics, then every robot sees the new
//! scene. It is the unit the tasks, the experiments and the Python `World` are built on.

use std::sync::{Mutex, OnceLock, PoisonError};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::camera::{Camera, CameraConfig, Frame, NoiseMode};
use crate::error::{Error, Result};
use crate::robot::Action;
use crate::scene::{Pose2, Scene};
use crate::vision::{Features, Vision, VisionConfig};
use crate::world::{NUM_ROBOTS, StepEvents, World, WorldConfig, WorldRecord, WorldSnapshot};

/// Seed offset of robot i's camera noise generator, so that the eyes and the world draw from
/// independent streams of one user seed.
const EYE_SEED_OFFSET: u64 = 0x9E37_79B9_7F4A_7C15;

/// Configuration of the world and of both robots' cameras and vision.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct SoccerConfig {
    /// Physics, field and robots.
    pub world: WorldConfig,
    /// Both robots' cameras (the paper's robots carry the same camera; each robot's mount and
    /// tilt are in its `world.robots` entry).
    pub camera: CameraConfig,
    /// Colour thresholds.
    pub vision: VisionConfig,
}

impl SoccerConfig {
    /// Checks every sub-configuration; returns the first problem found.
    pub fn validate(&self) -> Result<()> {
        self.world.validate()?;
        self.camera.validate()?;
        self.vision.validate()
    }
}

/// One robot's camera and vision.
#[derive(Debug)]
pub struct Eye {
    camera: Camera,
    vision: Vision,
    rng: ChaCha8Rng,
    features: Features,
    /// Sim mode: the scene and viewer of the last observation, whose image was not made.
    unrendered: Option<(Scene, usize)>,
    /// That image, rendered on the first request.
    image: OnceLock<Frame>,
    /// The camera that renders it (a copy of `camera`, made on the first request).
    painter: Mutex<Option<Camera>>,
}

impl Eye {
    /// An eye on robot `robot` of the world (its camera mount), with noise stream `seed`. Errors
    /// if `robot` is not a robot index.
    pub fn new(config: &SoccerConfig, robot: usize, seed: u64) -> Result<Self> {
        let mount = config.world.robots.get(robot).ok_or_else(|| crate::Error::InvalidConfig {
            field: "robot index",
            reason: format!("must be < {NUM_ROBOTS}, got {robot}"),
        })?;
        Ok(Self {
            camera: Camera::new(&config.camera, mount)?,
            vision: Vision::new(&config.vision)?,
            rng: ChaCha8Rng::seed_from_u64(seed),
            features: Features::default(),
            unrendered: None,
            image: OnceLock::new(),
            painter: Mutex::new(None),
        })
    }

    /// Renders `scene` from robot `viewer`'s camera and extracts the image features. In
    /// [`NoiseMode::Sim`] only the pixels' colour classes are made (the features are those of
    /// the image); [`Eye::frame`] renders the image itself when asked.
    pub fn observe(&mut self, scene: &Scene, viewer: usize) -> Result<Features> {
        self.image.take();
        if self.camera.config().noise == NoiseMode::Sim {
            let (w, h) = (self.camera.config().width, self.camera.config().height);
            let lut = self.vision.lut();
            self.camera.render_labels(scene, viewer, lut, &mut self.rng)?;
            let (labels, extents) = (self.camera.labels(), self.camera.label_extents());
            self.features = self.vision.process_label_extents(w, h, labels, extents)?;
            match &mut self.unrendered {
                Some((seen, v)) => {
                    seen.field.clone_from(&scene.field);
                    seen.ball = scene.ball;
                    seen.robots.clone_from(&scene.robots);
                    *v = viewer;
                }
                None => self.unrendered = Some((scene.clone(), viewer)),
            }
        } else {
            self.unrendered = None;
            let frame = self.camera.render(scene, viewer, &mut self.rng)?;
            self.features = self.vision.process(frame)?;
        }
        Ok(self.features)
    }

    /// The image of the last observation (in [`NoiseMode::Sim`] rendered on the first call after
    /// it, the very image the features were measured on).
    #[must_use]
    pub fn frame(&self) -> &Frame {
        let Some((scene, viewer)) = &self.unrendered else {
            return self.camera.frame();
        };
        self.image.get_or_init(|| {
            let mut painter = self.painter.lock().unwrap_or_else(PoisonError::into_inner);
            let camera = painter.get_or_insert_with(|| self.camera.clone());
            // Sim mode draws nothing from the generator; the observation checked the scene.
            let mut unused = ChaCha8Rng::seed_from_u64(0);
            camera
                .render(scene, *viewer, &mut unused)
                .map_or_else(|_| self.camera.frame().clone(), Clone::clone)
        })
    }

    /// The features of the last observation.
    #[must_use]
    pub fn features(&self) -> &Features {
        &self.features
    }

    /// The camera. In [`NoiseMode::Sim`] its frame buffer is not the last observation's image:
    /// [`Eye::frame`] is.
    #[must_use]
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The vision pipeline (label masks of the last frame).
    #[must_use]
    pub fn vision(&self) -> &Vision {
        &self.vision
    }

    fn reseed(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.features = Features::default();
    }
}

/// Which robots render their camera after a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Viewers {
    /// Both robots (what the Python `World` does).
    #[serde(alias = "all")]
    All,
    /// Only robot i (a learner that alone needs its eyes: half the rendering).
    #[serde(alias = "only")]
    Only(usize),
    /// No camera (physics only).
    #[serde(alias = "none")]
    None,
}

/// The full state of a [`Soccer`], restorable bit for bit, with the camera and vision settings
/// it was taken under.
#[derive(Debug, Clone)]
pub struct SoccerSnapshot {
    world: WorldSnapshot,
    camera: CameraConfig,
    vision: VisionConfig,
    eye_rngs: [ChaCha8Rng; NUM_ROBOTS],
    features: [Features; NUM_ROBOTS],
}

/// The serialised state: the world's record (its journal since the last reset), the camera and
/// vision settings, the eyes' noise generators and their last features.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SoccerRecord {
    world: WorldRecord,
    camera: CameraConfig,
    vision: VisionConfig,
    eye_rngs: [ChaCha8Rng; NUM_ROBOTS],
    features: [Features; NUM_ROBOTS],
}

/// Format name and version of serialised snapshots ([`SoccerSnapshot::to_json`]).
pub const SNAPSHOT_FORMAT: &str = "cvasoccer-snapshot";
/// Version of the serialised snapshot format; other versions are refused. Version 2 carries the
/// journal since the last reset instead of rapier's internal state.
pub const SNAPSHOT_VERSION: u32 = 2;
/// Largest serialised snapshot accepted (bytes). A snapshot is about 3 kB plus two bytes per
/// step since the last reset (at most [`crate::world::MAX_JOURNAL_STEPS`]) and about 130 per
/// placement.
pub const MAX_SNAPSHOT_BYTES: usize = 16 << 20;

/// The serialised form: the state as a JSON string and its CRC-32.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Envelope {
    format: String,
    version: u32,
    crc32: u32,
    state: String,
}

/// The world with one [`Eye`] per robot.
#[derive(Debug)]
pub struct Soccer {
    config: SoccerConfig,
    world: World,
    eyes: [Eye; NUM_ROBOTS],
    scene: Scene,
}

fn eye_seed(seed: u64, robot: usize) -> u64 {
    seed ^ EYE_SEED_OFFSET.wrapping_mul(robot as u64 + 1)
}

impl Soccer {
    /// Builds the world and both eyes from a validated `config`, and renders the first frames.
    pub fn new(config: SoccerConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        let world = World::new(config.world.clone(), seed)?;
        let eyes =
            [Eye::new(&config, 0, eye_seed(seed, 0))?, Eye::new(&config, 1, eye_seed(seed, 1))?];
        let scene = world.scene();
        let mut soccer = Self { config, world, eyes, scene };
        soccer.observe(Viewers::All)?;
        Ok(soccer)
    }

    /// Back to the start state with a new `seed` (start jitter and camera noise streams).
    pub fn reset(&mut self, seed: u64) -> Result<()> {
        self.world.reset(seed);
        for (i, eye) in self.eyes.iter_mut().enumerate() {
            eye.reseed(eye_seed(seed, i));
        }
        self.observe(Viewers::All)
    }

    /// One physics step with both robots' actions, then the chosen robots look.
    pub fn step(&mut self, actions: [Action; NUM_ROBOTS], viewers: Viewers) -> Result<StepEvents> {
        let events = self.world.step(actions);
        self.observe(viewers)?;
        Ok(events)
    }

    /// Renders the current scene for the chosen robots and updates their features.
    pub fn observe(&mut self, viewers: Viewers) -> Result<()> {
        self.world.scene_into(&mut self.scene);
        match viewers {
            Viewers::All => {
                for (i, eye) in self.eyes.iter_mut().enumerate() {
                    eye.observe(&self.scene, i)?;
                }
            }
            Viewers::Only(i) => {
                let n = self.eyes.len();
                let eye = self.eyes.get_mut(i).ok_or_else(|| crate::Error::InvalidConfig {
                    field: "viewer",
                    reason: format!("robot index {i} out of range: there are {n} robots"),
                })?;
                eye.observe(&self.scene, i)?;
            }
            Viewers::None => {}
        }
        Ok(())
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &SoccerConfig {
        &self.config
    }

    /// The physical world.
    #[must_use]
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The physical world, for placing bodies. Call [`Soccer::observe`] after moving things so
    /// that the features follow.
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// Robot `i`'s eye (panics never: out-of-range `i` gives `None`).
    #[must_use]
    pub fn eye(&self, i: usize) -> Option<&Eye> {
        self.eyes.get(i)
    }

    /// Robot `i`'s features from its last observation.
    #[must_use]
    pub fn features(&self, i: usize) -> Option<&Features> {
        self.eyes.get(i).map(Eye::features)
    }

    /// The scene last rendered.
    #[must_use]
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// True poses of both robots.
    #[must_use]
    pub fn poses(&self) -> [Pose2; NUM_ROBOTS] {
        self.world.robot_poses()
    }

    /// The complete state (world, camera noise generators, last features).
    #[must_use]
    pub fn snapshot(&self) -> SoccerSnapshot {
        SoccerSnapshot {
            world: self.world.snapshot(),
            camera: self.config.camera.clone(),
            vision: self.config.vision.clone(),
            eye_rngs: [self.eyes[0].rng.clone(), self.eyes[1].rng.clone()],
            features: [self.eyes[0].features, self.eyes[1].features],
        }
    }

    /// Restores a state taken by [`Soccer::snapshot`]; the continuation is bit-identical. The frame
    /// buffers keep their contents until the next observation renders new ones.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] when the snapshot was taken under another configuration (world,
    /// camera or vision): build a world from [`SoccerSnapshot::config`] to restore it.
    pub fn restore(&mut self, snapshot: &SoccerSnapshot) -> Result<()> {
        for (part, same) in [
            ("world", snapshot.world.config() == &self.config.world),
            ("camera", snapshot.camera == self.config.camera),
            ("vision", snapshot.vision == self.config.vision),
        ] {
            if !same {
                return Err(Error::InvalidConfig {
                    field: "snapshot",
                    reason: format!(
                        "taken under another {part} configuration than this world's; build a \
                         world from the snapshot's config to restore it"
                    ),
                });
            }
        }
        self.world.restore(snapshot.world_snapshot());
        self.world.scene_into(&mut self.scene);
        for (i, eye) in self.eyes.iter_mut().enumerate() {
            eye.rng = snapshot.eye_rngs[i].clone();
            eye.features = snapshot.features[i];
        }
        Ok(())
    }
}

impl SoccerSnapshot {
    /// The world part of the snapshot.
    #[must_use]
    pub fn world_snapshot(&self) -> &WorldSnapshot {
        &self.world
    }

    /// The configuration the snapshot was taken under.
    #[must_use]
    pub fn config(&self) -> SoccerConfig {
        SoccerConfig {
            world: self.world.config().clone(),
            camera: self.camera.clone(),
            vision: self.vision.clone(),
        }
    }

    /// The snapshot as JSON: format name, version, the state and its CRC-32. The state is the
    /// world's journal since its last reset (see [`crate::world::WorldRecord`]), not rapier's
    /// internal structures.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] when the world took more than
    /// [`crate::world::MAX_JOURNAL_STEPS`] steps since its last reset.
    pub fn to_json(&self) -> Result<String> {
        let fail = |e: serde_json::Error| Error::Internal(format!("serialising a snapshot: {e}"));
        let record = SoccerRecord {
            world: self.world.record()?,
            camera: self.camera.clone(),
            vision: self.vision.clone(),
            eye_rngs: self.eye_rngs.clone(),
            features: self.features,
        };
        let state = serde_json::to_string(&record).map_err(fail)?;
        let envelope = Envelope {
            format: SNAPSHOT_FORMAT.into(),
            version: SNAPSHOT_VERSION,
            crc32: crc32fast::hash(state.as_bytes()),
            state,
        };
        serde_json::to_string(&envelope).map_err(fail)
    }

    /// A snapshot from [`SoccerSnapshot::to_json`]. Nothing in the text reaches the physics
    /// directly: after the envelope checks (at most [`MAX_SNAPSHOT_BYTES`], this format and
    /// version, an intact CRC-32) and the camera and vision settings, the world is rebuilt by
    /// [`crate::world::WorldRecord::replay`] (its configuration validated, every placement
    /// checked, the replayed body states equal to the recorded ones).
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming what is wrong.
    pub fn from_json(text: &str) -> Result<Self> {
        let bad = |reason: String| Error::InvalidConfig { field: "snapshot", reason };
        if text.len() > MAX_SNAPSHOT_BYTES {
            return Err(bad(format!(
                "{} bytes, more than the limit of {MAX_SNAPSHOT_BYTES}",
                text.len()
            )));
        }
        let envelope: Envelope = serde_json::from_str(text)
            .map_err(|e| bad(format!("not a serialised snapshot: {e}")))?;
        if envelope.format != SNAPSHOT_FORMAT || envelope.version != SNAPSHOT_VERSION {
            return Err(bad(format!(
                "format {:?} version {}, expected {SNAPSHOT_FORMAT:?} version {SNAPSHOT_VERSION}",
                envelope.format, envelope.version
            )));
        }
        if crc32fast::hash(envelope.state.as_bytes()) != envelope.crc32 {
            return Err(bad(
                "the checksum does not match: the snapshot was modified or corrupted".into()
            ));
        }
        let record: SoccerRecord = serde_json::from_str(&envelope.state)
            .map_err(|e| bad(format!("not a serialised snapshot: {e}")))?;
        record.camera.validate()?;
        record.vision.validate()?;
        if !record.features.iter().all(|f| f.as_array().iter().all(|x| x.is_finite())) {
            return Err(bad("a recorded feature is not finite".into()));
        }
        Ok(SoccerSnapshot {
            world: record.world.replay()?,
            camera: record.camera,
            vision: record.vision,
            eye_rngs: record.eye_rngs,
            features: record.features,
        })
    }
}
