//! The soccer world, a batch of worlds, and a task, for Python.

use cvasoccer_sim::perception::{Soccer, SoccerConfig, SoccerSnapshot, Viewers};
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::{Outcome, Task, TaskConfig, TaskKind};
use cvasoccer_sim::vision::{FEATURE_DIM, Features};
use cvasoccer_sim::world::{NUM_ROBOTS, StepEvents};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{
    config_err, detached, guard, parse_config, parse_config_onto, shape_err, sim_err, to_json,
    value_err,
};

/// Default configuration of the world, cameras and vision, as JSON.
#[pyfunction]
pub fn default_world_config() -> PyResult<String> {
    to_json(&SoccerConfig::default())
}

/// Default configuration of a task, as JSON.
#[pyfunction]
pub fn default_task_config(kind: &str) -> PyResult<String> {
    let kind = parse_kind(kind)?;
    to_json(&TaskConfig::of(kind))
}

pub fn parse_kind(kind: &str) -> PyResult<TaskKind> {
    match kind {
        "shoot" => Ok(TaskKind::Shoot),
        "pass" => Ok(TaskKind::Pass),
        _ => Err(value_err(format!("task must be 'shoot' or 'pass', got {kind:?}"))),
    }
}

pub(crate) fn action(i: i64) -> PyResult<Action> {
    usize::try_from(i)
        .ok()
        .and_then(Action::from_index)
        .ok_or_else(|| value_err(format!("action must be an integer in 0..7, got {i}")))
}

fn features_array<'py>(py: Python<'py>, f: &Features) -> Bound<'py, PyArray1<f32>> {
    f.as_array().to_vec().into_pyarray(py)
}

fn events_dict<'py>(py: Python<'py>, e: &StepEvents) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("goal", e.goal)?;
    d.set_item("ball_in_goal", e.ball_in_goal)?;
    d.set_item("ball_touched", e.ball_touched.to_vec())?;
    d.set_item("robot_hit_wall", e.robot_hit_wall.to_vec())?;
    d.set_item("robots_collided", e.robots_collided)?;
    Ok(d)
}

fn frame_array<'py>(
    py: Python<'py>,
    soccer: &Soccer,
    robot: usize,
) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let eye =
        soccer.eye(robot).ok_or_else(|| value_err(format!("robot must be 0 or 1, got {robot}")))?;
    let f = eye.frame();
    let a = Array3::from_shape_vec((f.height, f.width, 3), f.rgb.clone())
        .map_err(|e| value_err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

fn poses_array<'py>(py: Python<'py>, soccer: &Soccer) -> Bound<'py, PyArray2<f64>> {
    let p = soccer.poses();
    Array2::from_shape_fn((NUM_ROBOTS, 3), |(i, j)| f64::from([p[i].x, p[i].y, p[i].heading][j]))
        .into_pyarray(py)
}

fn ball_array<'py>(py: Python<'py>, soccer: &Soccer) -> Bound<'py, PyArray1<f64>> {
    let w = soccer.world();
    let (p, v) = (w.ball_position(), w.ball_velocity());
    Array1::from_vec(vec![p[0], p[1], v[0], v[1]].into_iter().map(f64::from).collect())
        .into_pyarray(py)
}

/// The soccer world with both robots' cameras.
#[pyclass(module = "cvasoccer._cvasoccer", name = "Soccer")]
#[derive(Debug)]
pub struct World {
    inner: Soccer,
}

/// A complete world state, restorable bit for bit.
#[pyclass(module = "cvasoccer._cvasoccer", frozen)]
#[derive(Debug)]
pub struct Snapshot {
    inner: SoccerSnapshot,
}

#[pymethods]
impl Snapshot {
    /// The snapshot as JSON: the world's journal since its last reset (each step's actions and
    /// each placement), the settings, the noise generators and a CRC-32. ConfigError when the
    /// world took more than 262,144 steps since its last reset.
    fn to_json(&self) -> PyResult<String> {
        self.inner.to_json().map_err(sim_err)
    }
    /// A snapshot from [`Snapshot::to_json`]: checked (format, checksum, configuration), then
    /// rebuilt by replaying its journal in a fresh world, which must end at the recorded body
    /// states. Nothing in the text reaches the physics unchecked; replaying takes about 4 µs per
    /// recorded step.
    #[staticmethod]
    fn from_json(py: Python<'_>, s: &str) -> PyResult<Snapshot> {
        detached(py, || {
            SoccerSnapshot::from_json(s).map(|inner| Snapshot { inner }).map_err(sim_err)
        })
    }
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((slf.get_type().getattr("from_json")?, (slf.get().to_json()?,)))
    }
}

#[pymethods]
impl World {
    #[new]
    #[pyo3(signature = (config_json=None, seed=0))]
    fn new(config_json: Option<&str>, seed: u64) -> PyResult<Self> {
        let config: SoccerConfig = parse_config(config_json)?;
        guard(|| Soccer::new(config, seed).map(|inner| World { inner }).map_err(sim_err))
    }
    /// Back to the start state with a new seed.
    fn reset(&mut self, seed: u64) -> PyResult<()> {
        guard(|| self.inner.reset(seed).map_err(sim_err))
    }
    /// One step with both robots' action indices (0..7); both cameras render. Releases the GIL
    /// while it runs.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        shooter: i64,
        passer: i64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let actions = [action(shooter)?, action(passer)?];
        let inner = &mut self.inner;
        let e = detached(py, || inner.step(actions, Viewers::All).map_err(sim_err))?;
        events_dict(py, &e)
    }
    /// Robot `robot`'s last camera frame, H × W × 3 uint8.
    fn frame<'py>(&self, py: Python<'py>, robot: usize) -> PyResult<Bound<'py, PyArray3<u8>>> {
        frame_array(py, &self.inner, robot)
    }
    /// Robot `robot`'s image features (23 float32: ball 4, goal 11, robot 5, 3 visibility flags).
    fn features<'py>(&self, py: Python<'py>, robot: usize) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let f = self
            .inner
            .features(robot)
            .ok_or_else(|| value_err(format!("robot must be 0 or 1, got {robot}")))?;
        Ok(features_array(py, f))
    }
    /// True poses (x, y, heading) of both robots, 2 × 3.
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        poses_array(py, &self.inner)
    }
    /// Ball (x, y, vx, vy).
    #[getter]
    fn ball<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        ball_array(py, &self.inner)
    }
    /// Steps since the last reset.
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.world().steps()
    }
    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.world().time()
    }
    /// The configuration as JSON.
    fn config_json(&self) -> PyResult<String> {
        to_json(self.inner.config())
    }
    /// Places the ball (x, y) with velocity (vx, vy); re-renders both cameras.
    fn place_ball(&mut self, x: f32, y: f32, vx: f32, vy: f32) -> PyResult<()> {
        guard(|| {
            self.inner.world_mut().set_ball([x, y], [vx, vy]).map_err(sim_err)?;
            self.inner.observe(Viewers::All).map_err(sim_err)
        })
    }
    /// Places robot `robot` at (x, y, heading); re-renders both cameras.
    fn place_robot(&mut self, robot: usize, x: f32, y: f32, heading: f32) -> PyResult<()> {
        guard(|| {
            let pose = cvasoccer_sim::scene::Pose2::new(x, y, heading);
            self.inner.world_mut().set_robot_pose(robot, pose).map_err(sim_err)?;
            self.inner.observe(Viewers::All).map_err(sim_err)
        })
    }
    /// The complete state.
    fn snapshot(&self) -> Snapshot {
        Snapshot { inner: self.inner.snapshot() }
    }
    /// Restores a state from [`World::snapshot`].
    fn restore(&mut self, snapshot: &Snapshot) -> PyResult<()> {
        guard(|| self.inner.restore(&snapshot.inner).map_err(sim_err))
    }
}

/// Refuses, before anything is allocated, a batch of `n` worlds with `config`'s cameras whose
/// estimated memory exceeds [`MAX_BATCH_BYTES`]: about 16 bytes per camera pixel (image, masks,
/// depth and label buffers) for both cameras and 100 kB of physics per world, plus
/// `extra_per_world` bytes (output buffers). `what` names the batch's members in the message.
pub(crate) fn check_batch_memory(
    n: usize,
    what: &str,
    config: &SoccerConfig,
    extra_per_world: usize,
) -> PyResult<()> {
    let pixels = config.camera.width.saturating_mul(config.camera.height);
    let per_world =
        pixels.saturating_mul(2 * 16).saturating_add(100_000).saturating_add(extra_per_world);
    if n > MAX_BATCH_BYTES / per_world {
        return Err(config_err(
            format!(
                "a batch of {n} {what} with {}x{} cameras needs about {} MB, more than the \
                 limit of {} MB (n at most {})",
                config.camera.width,
                config.camera.height,
                n.saturating_mul(per_world) >> 20,
                MAX_BATCH_BYTES >> 20,
                MAX_BATCH_BYTES / per_world
            ),
            None,
        ));
    }
    Ok(())
}

/// Many worlds stepped in one call (no Python work per world).
#[pyclass(module = "cvasoccer._cvasoccer", name = "SoccerBatch")]
#[derive(Debug)]
pub struct WorldBatch {
    worlds: Vec<Soccer>,
}

/// Memory budget of one [`WorldBatch`] (bytes).
const MAX_BATCH_BYTES: usize = 8 << 30;

#[pymethods]
impl WorldBatch {
    #[new]
    #[pyo3(signature = (n, config_json=None, seed=0))]
    fn new(py: Python<'_>, n: usize, config_json: Option<&str>, seed: u64) -> PyResult<Self> {
        if n == 0 {
            return Err(value_err("a batch needs at least one world".into()));
        }
        let config: SoccerConfig = parse_config(config_json)?;
        check_batch_memory(n, "worlds", &config, 0)?;
        let worlds = detached(py, || {
            (0..n)
                .map(|i| Soccer::new(config.clone(), seed.wrapping_add(i as u64)).map_err(sim_err))
                .collect::<PyResult<Vec<_>>>()
        })?;
        Ok(Self { worlds })
    }
    /// Number of worlds.
    fn __len__(&self) -> usize {
        self.worlds.len()
    }
    /// Resets world i with seed `seed + i`.
    fn reset(&mut self, py: Python<'_>, seed: u64) -> PyResult<()> {
        let worlds = &mut self.worlds;
        detached(py, || {
            for (i, w) in worlds.iter_mut().enumerate() {
                w.reset(seed.wrapping_add(i as u64)).map_err(sim_err)?;
            }
            Ok(())
        })
    }
    /// Steps every world with `actions` (n × 2 action indices, flattened row-major) and returns
    /// the features, n × 2 × 23 float32.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, i64>,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let a = actions.as_array();
        let n = self.worlds.len();
        if a.len() != n * NUM_ROBOTS {
            return Err(shape_err(format!(
                "actions must have shape ({n}, 2), got {} values",
                a.len()
            )));
        }
        let acts = a.iter().map(|&i| action(i)).collect::<PyResult<Vec<_>>>()?;
        let worlds = &mut self.worlds;
        let out = detached(py, || {
            let mut out = Array3::<f32>::zeros((n, NUM_ROBOTS, FEATURE_DIM));
            for (i, w) in worlds.iter_mut().enumerate() {
                w.step([acts[2 * i], acts[2 * i + 1]], Viewers::All).map_err(sim_err)?;
                for r in 0..NUM_ROBOTS {
                    if let Some(f) = w.features(r) {
                        for (j, v) in f.as_array().iter().enumerate() {
                            out[[i, r, j]] = *v;
                        }
                    }
                }
            }
            Ok(out)
        })?;
        Ok(out.into_pyarray(py))
    }
}

/// The world and task configurations of a task of `kind` (`"shoot"` or `"pass"`): JSON with
/// fields left out taking the defaults (the task's own defaults when no task JSON is given).
pub(crate) fn task_configs(
    kind: &str,
    world_config_json: Option<&str>,
    task_config_json: Option<&str>,
) -> PyResult<(SoccerConfig, TaskConfig)> {
    let kind = parse_kind(kind)?;
    let soccer: SoccerConfig = parse_config(world_config_json)?;
    let mut task = match task_config_json {
        Some(json) => parse_config_onto(&TaskConfig::of(kind), json)?,
        None => TaskConfig::of(kind),
    };
    task.kind = kind;
    Ok((soccer, task))
}

/// A shooting or passing episode seen by the learner.
#[pyclass(module = "cvasoccer._cvasoccer")]
#[derive(Debug)]
pub struct TaskEnv {
    inner: Task,
}

fn outcome_name(o: Option<Outcome>) -> Option<&'static str> {
    o.map(|o| match o {
        Outcome::Success => "success",
        Outcome::OutOfPlay => "out_of_play",
        Outcome::Timeout => "timeout",
    })
}

#[pymethods]
impl TaskEnv {
    #[new]
    #[pyo3(signature = (kind, world_config_json=None, task_config_json=None, seed=0))]
    fn new(
        kind: &str,
        world_config_json: Option<&str>,
        task_config_json: Option<&str>,
        seed: u64,
    ) -> PyResult<Self> {
        let (soccer, task) = task_configs(kind, world_config_json, task_config_json)?;
        guard(|| Task::new(soccer, task, seed).map(|inner| TaskEnv { inner }).map_err(sim_err))
    }
    /// Starts an episode.
    fn reset(&mut self, seed: u64) -> PyResult<()> {
        guard(|| self.inner.reset(seed).map_err(sim_err))
    }
    /// One learner step: returns (reward, outcome or None). The camera renders when the step's
    /// features or frame are first asked for.
    fn step(&mut self, action_index: i64) -> PyResult<(f64, Option<&'static str>)> {
        let a = action(action_index)?;
        let t = guard(|| self.inner.step_unseen(a).map_err(sim_err))?;
        Ok((t.reward, outcome_name(t.outcome)))
    }
    /// The learner's current features (23 float32).
    fn features<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let f = guard(|| self.inner.look().copied().map_err(sim_err))?;
        Ok(features_array(py, &f))
    }
    /// The learner's current camera frame.
    fn frame<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        guard(|| self.inner.look().map(|_| ()).map_err(sim_err))?;
        frame_array(py, self.inner.soccer(), self.inner.learner())
    }
    /// Index of the learning robot.
    #[getter]
    fn learner(&self) -> usize {
        self.inner.learner()
    }
    /// Episode step limit.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.inner.config().max_steps
    }
    /// Steps in this episode.
    #[getter]
    fn steps(&self) -> u32 {
        self.inner.steps()
    }
    /// True poses (x, y, heading) of both robots, 2 × 3.
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        poses_array(py, self.inner.soccer())
    }
    /// Ball (x, y, vx, vy).
    #[getter]
    fn ball<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        ball_array(py, self.inner.soccer())
    }
}
