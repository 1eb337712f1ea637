//! Many tasks of one kind stepped in one call, with Gymnasium's three autoreset modes.
//!
//! A [`TaskBatch`] holds `n` independent [`Task`]s. One `step` call validates every input first
//! (shapes, action range, finished episodes), then steps all tasks without the GIL, on the rayon
//! pool (in a plain loop when the pool has one thread): each task writes only its own rows of
//! the outputs and draws only from its own generators, so the results are the same bit for bit
//! whatever the number of threads.
//!
//! Autoreset (what happens to a task whose episode has ended):
//!
//! - `"next_step"`: the next `step` resets it with its reset seed instead of stepping it (reward
//!   0, not terminated, not truncated);
//! - `"same_step"`: the `step` that ends it also resets it with its reset seed; the final
//!   features (and frame) are returned beside the new episode's first ones;
//! - `"disabled"`: stepping it is an `InvalidInputError` until `reset` with a mask resets it.

use cvasoccer_sim::Error as SimError;
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::{Outcome, Task};
use cvasoccer_sim::vision::FEATURE_DIM;
use numpy::ndarray::{Array1, Array2, Array3, Array4};
use numpy::{
    Element, IntoPyArray, PyArray1, PyArray2, PyArray4, PyReadonlyArrayDyn, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::errors::{detached, internal_err, shape_err, sim_err, value_err};
use crate::world::{action, check_batch_memory, task_configs};

/// What happens to a task whose episode has ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Autoreset {
    NextStep,
    SameStep,
    Disabled,
}

impl Autoreset {
    fn parse(s: &str) -> PyResult<Self> {
        match s {
            "next_step" => Ok(Self::NextStep),
            "same_step" => Ok(Self::SameStep),
            "disabled" => Ok(Self::Disabled),
            _ => Err(value_err(format!(
                "autoreset must be 'next_step', 'same_step' or 'disabled', got {s:?}"
            ))),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::NextStep => "next_step",
            Self::SameStep => "same_step",
            Self::Disabled => "disabled",
        }
    }
}

/// Outcome codes of the `outcome` arrays: 0 the episode goes on.
fn outcome_code(o: Option<Outcome>) -> i8 {
    match o {
        None => 0,
        Some(Outcome::Success) => 1,
        Some(Outcome::OutOfPlay) => 2,
        Some(Outcome::Timeout) => 3,
    }
}

/// One task's result of one batch step (the scalars; features and frames go to their rows).
#[derive(Debug, Clone, Copy, Default)]
struct Slot {
    reward: f64,
    terminated: bool,
    truncated: bool,
    outcome: i8,
    steps: u32,
    /// The task was reset in this step (autoreset).
    reset: bool,
    /// Steps of the episode that ended in this step ("same_step" autoreset; 0 otherwise).
    final_steps: u32,
}

/// One task's rows of a step's outputs.
#[derive(Debug)]
struct Rows<'a> {
    features: &'a mut [f32],
    final_features: Option<&'a mut [f32]>,
    frame: Option<&'a mut [u8]>,
    final_frame: Option<&'a mut [u8]>,
}

fn copy_features(task: &Task, out: &mut [f32]) {
    out.copy_from_slice(&task.features().as_array());
}

/// Copies the learner's last frame into `out` (H × W × 3 bytes).
fn copy_frame(task: &Task, out: &mut [u8]) -> Result<(), SimError> {
    let rgb = task.soccer().eye(task.learner()).map(|eye| eye.frame().rgb.as_slice());
    match rgb {
        Some(rgb) if rgb.len() == out.len() => {
            out.copy_from_slice(rgb);
            Ok(())
        }
        _ => Err(SimError::InvalidConfig {
            field: "camera",
            reason: format!("the learner's frame is not the {} bytes of the camera", out.len()),
        }),
    }
}

/// Steps (or, under autoreset, resets) one task and writes its rows.
fn step_one(
    task: &mut Task,
    action: Action,
    reset_seed: u64,
    mode: Autoreset,
    rows: Rows<'_>,
) -> Result<Slot, SimError> {
    let mut slot = Slot::default();
    if task.is_done() && mode == Autoreset::NextStep {
        task.reset(reset_seed)?;
        slot.reset = true;
    } else {
        let t = task.step(action)?;
        slot.reward = t.reward;
        slot.outcome = outcome_code(t.outcome);
        slot.terminated = matches!(t.outcome, Some(Outcome::Success | Outcome::OutOfPlay));
        slot.truncated = t.outcome == Some(Outcome::Timeout);
        if t.done() && mode == Autoreset::SameStep {
            if let Some(out) = rows.final_features {
                copy_features(task, out);
            }
            if let Some(out) = rows.final_frame {
                copy_frame(task, out)?;
            }
            slot.final_steps = task.steps();
            task.reset(reset_seed)?;
            slot.reset = true;
        }
    }
    slot.steps = task.steps();
    copy_features(task, rows.features);
    if let Some(out) = rows.frame {
        copy_frame(task, out)?;
    }
    Ok(slot)
}

/// `obj` as a vector of `n` values of dtype `dtype`, or a clear error.
fn read_vector<T: Element + Copy>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    dtype: &str,
    shape: &[usize],
) -> PyResult<Vec<T>> {
    let arr: PyReadonlyArrayDyn<'_, T> = obj.extract().map_err(|_| {
        value_err(format!("{name} must be a numpy array of dtype {dtype}, got {}", describe(obj)))
    })?;
    if arr.shape() != shape {
        return Err(shape_err(format!("{name} must have shape {shape:?}, got {:?}", arr.shape())));
    }
    // Read through the strides: C- and Fortran-ordered arrays and views all read correctly.
    Ok(arr.as_array().iter().copied().collect())
}

/// What `obj` is, for an error message: "an array of dtype float64", "type list".
fn describe(obj: &Bound<'_, PyAny>) -> String {
    match obj.cast::<PyUntypedArray>() {
        Ok(a) => format!("an array of dtype {}", a.dtype()),
        Err(_) => match obj.get_type().name() {
            Ok(name) => format!("type {name}"),
            Err(_) => "another type".to_string(),
        },
    }
}

fn read_actions(obj: &Bound<'_, PyAny>, shape: &[usize]) -> PyResult<Vec<Action>> {
    read_vector::<i64>(obj, "actions", "int64", shape)?.into_iter().map(action).collect()
}

/// "the episode of task 3 has ended", "the episodes of tasks 0, 2 have ended" (at most 8 named).
fn ended(tasks: &[usize]) -> String {
    let shown: Vec<String> = tasks.iter().take(8).map(ToString::to_string).collect();
    let more =
        if tasks.len() > 8 { format!(" and {} more", tasks.len() - 8) } else { String::new() };
    match tasks {
        [one] => format!("the episode of task {one} has ended"),
        _ => format!("the episodes of tasks {}{more} have ended", shown.join(", ")),
    }
}

/// `n` tasks of one kind and configuration, stepped in one call.
#[pyclass(module = "cvasoccer._cvasoccer")]
#[derive(Debug)]
pub struct TaskBatch {
    tasks: Vec<Task>,
    autoreset: Autoreset,
    frames: bool,
    /// Frame height, width (pixels).
    shape: (usize, usize),
}

impl TaskBatch {
    fn frame_len(&self) -> usize {
        self.shape.0 * self.shape.1 * 3
    }

    fn frames_array(&self, buf: Vec<u8>) -> PyResult<Array4<u8>> {
        let (h, w) = self.shape;
        Array4::from_shape_vec((self.tasks.len(), h, w, 3), buf)
            .map_err(|e| internal_err(e.to_string()))
    }

    /// The indices of finished episodes among `indices`.
    fn finished(&self, indices: impl Iterator<Item = usize>) -> Vec<usize> {
        indices.filter(|&i| self.tasks[i].is_done()).collect()
    }

    /// Checks a step's actions and reset seeds; returns them.
    fn step_inputs(
        &self,
        actions: &Bound<'_, PyAny>,
        reset_seeds: Option<&Bound<'_, PyAny>>,
        shape: &[usize],
    ) -> PyResult<(Vec<Action>, Vec<u64>)> {
        let acts = read_actions(actions, shape)?;
        let seeds = match (reset_seeds, self.autoreset) {
            (Some(s), _) => read_vector::<u64>(s, "reset_seeds", "uint64", shape)?,
            (None, Autoreset::Disabled) => vec![0; acts.len()],
            (None, mode) => {
                return Err(value_err(format!(
                    "reset_seeds are needed with autoreset {:?} (the seeds of the episodes \
                     that start in this step)",
                    mode.name()
                )));
            }
        };
        if self.autoreset == Autoreset::Disabled {
            let done = self.finished(0..self.tasks.len());
            if !done.is_empty() {
                return Err(value_err(format!(
                    "{} and autoreset is disabled; reset first (reset with a mask)",
                    ended(&done)
                )));
            }
        }
        Ok((acts, seeds))
    }
}

#[pymethods]
impl TaskBatch {
    #[new]
    #[pyo3(signature = (
        n, kind, world_config_json=None, task_config_json=None, seed=0,
        autoreset="next_step", frames=false
    ))]
    fn new(
        py: Python<'_>,
        n: usize,
        kind: &str,
        world_config_json: Option<&str>,
        task_config_json: Option<&str>,
        seed: u64,
        autoreset: &str,
        frames: bool,
    ) -> PyResult<Self> {
        if n == 0 {
            return Err(value_err("a batch needs at least one task".into()));
        }
        let autoreset = Autoreset::parse(autoreset)?;
        let (soccer, task) = task_configs(kind, world_config_json, task_config_json)?;
        let shape = (soccer.camera.height, soccer.camera.width);
        // The frame outputs of one step: the frames and, when episodes end, the final ones.
        let frame_outputs = match (frames, autoreset) {
            (false, _) => 0,
            (true, Autoreset::SameStep) => 2,
            (true, _) => 1,
        };
        let extra = frame_outputs * 3 * shape.0.saturating_mul(shape.1);
        check_batch_memory(n, "tasks", &soccer, extra)?;
        let tasks = detached(py, || {
            map_tasks((0..n).collect(), |i| {
                Task::new(soccer.clone(), task.clone(), seed.wrapping_add(i as u64))
            })
            .map_err(sim_err)
        })?;
        Ok(Self { tasks, autoreset, frames, shape })
    }

    /// Number of tasks.
    fn __len__(&self) -> usize {
        self.tasks.len()
    }

    /// The autoreset mode: "next_step", "same_step" or "disabled".
    #[getter]
    fn autoreset(&self) -> &'static str {
        self.autoreset.name()
    }

    /// Whether `step` and `reset` return the learners' frames.
    #[getter]
    fn returns_frames(&self) -> bool {
        self.frames
    }

    /// Index of the learning robot.
    #[getter]
    fn learner(&self) -> usize {
        self.tasks[0].learner()
    }

    /// Episode step limit.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.tasks[0].config().max_steps
    }

    /// Steps in each task's episode, (n,) int64.
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        Array1::from_iter(self.tasks.iter().map(|t| i64::from(t.steps()))).into_pyarray(py)
    }

    /// Whether each task's episode has ended, (n,) bool.
    #[getter]
    fn done<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        Array1::from_iter(self.tasks.iter().map(Task::is_done)).into_pyarray(py)
    }

    /// The learners' current features, (n, 23) float32.
    fn features<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let mut out = Array2::<f32>::zeros((self.tasks.len(), FEATURE_DIM));
        for (task, mut row) in self.tasks.iter().zip(out.rows_mut()) {
            for (o, v) in row.iter_mut().zip(task.features().as_array()) {
                *o = v;
            }
        }
        out.into_pyarray(py)
    }

    /// The learners' current camera frames, (n, H, W, 3) uint8.
    fn frames<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray4<u8>>> {
        let len = self.frame_len();
        let mut buf = vec![0u8; self.tasks.len() * len];
        for (task, out) in self.tasks.iter().zip(buf.chunks_mut(len)) {
            copy_frame(task, out).map_err(sim_err)?;
        }
        Ok(self.frames_array(buf)?.into_pyarray(py))
    }

    /// Starts new episodes: task i with `seeds[i]` ((n,) uint64), every task or, with `mask`
    /// ((n,) bool), those where it is true. Returns {"features": (n, 23) float32 of every task,
    /// "steps": (n,) int64, and "frames": (n, H, W, 3) uint8 when the batch returns frames}.
    #[pyo3(signature = (seeds, mask=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: &Bound<'py, PyAny>,
        mask: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.tasks.len();
        let seeds = read_vector::<u64>(seeds, "seeds", "uint64", &[n])?;
        let mask = match mask {
            Some(m) => read_vector::<bool>(m, "mask", "bool", &[n])?,
            None => vec![true; n],
        };
        let tasks = &mut self.tasks;
        detached(py, || {
            let work = tasks.iter_mut().zip(seeds.into_iter().zip(mask)).collect();
            map_tasks(work, |(task, (seed, on))| if on { task.reset(seed) } else { Ok(()) })
                .map_err(sim_err)
        })?;
        let d = PyDict::new(py);
        d.set_item("features", self.features(py))?;
        d.set_item("steps", self.steps(py))?;
        if self.frames {
            d.set_item("frames", self.frames(py)?)?;
        }
        Ok(d)
    }

    /// One step of every task: task i takes `actions[i]` ((n,) int64, 0..7) and, when its
    /// episode starts anew in this step (autoreset), the seed `reset_seeds[i]` ((n,) uint64;
    /// needed unless autoreset is disabled). Releases the GIL for the whole batch.
    ///
    /// Returns a dict of arrays over the tasks: "features" (n, 23) float32, "rewards" float64,
    /// "terminated", "truncated" bool, "outcome" int8 (0 going on, 1 success, 2 out of play,
    /// 3 timeout), "steps" int64 (the episode's steps after this one), "autoreset" bool (the
    /// task was reset in this step), with "same_step" autoreset "final_features" (n, 23) and
    /// "final_steps" int64 (the features and length of the episode that ended; zeros where none
    /// ended), and when the batch returns
    /// frames "frames" (n, H, W, 3) uint8 (and "final_frames" with "same_step").
    ///
    /// Every input is checked before any task moves: a wrong shape is a ShapeError, an action
    /// out of range or, with autoreset disabled, a finished episode an InvalidInputError.
    #[pyo3(signature = (actions, reset_seeds=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        reset_seeds: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.tasks.len();
        let (acts, seeds) = self.step_inputs(actions, reset_seeds, &[n])?;
        let (mode, frames, flen) = (self.autoreset, self.frames, self.frame_len());
        let same = mode == Autoreset::SameStep;
        let mut features = vec![0f32; n * FEATURE_DIM];
        let mut final_features = vec![0f32; if same { n * FEATURE_DIM } else { 0 }];
        let mut frame_buf = vec![0u8; if frames { n * flen } else { 0 }];
        let mut final_frame_buf = vec![0u8; if frames && same { n * flen } else { 0 }];
        let rows = split_rows(
            n,
            &mut features,
            &mut final_features,
            &mut frame_buf,
            &mut final_frame_buf,
            flen,
        );
        let tasks = &mut self.tasks;
        let slots = detached(py, || {
            let work = tasks.iter_mut().zip(rows).zip(acts.into_iter().zip(seeds)).collect();
            map_tasks(work, |((task, rows), (a, seed))| step_one(task, a, seed, mode, rows))
                .map_err(sim_err)
        })?;
        let d = PyDict::new(py);
        let features = Array2::from_shape_vec((n, FEATURE_DIM), features)
            .map_err(|e| internal_err(e.to_string()))?;
        d.set_item("features", features.into_pyarray(py))?;
        set_slots(py, &d, slots.iter(), same)?;
        if same {
            let f = Array2::from_shape_vec((n, FEATURE_DIM), final_features)
                .map_err(|e| internal_err(e.to_string()))?;
            d.set_item("final_features", f.into_pyarray(py))?;
        }
        if frames {
            d.set_item("frames", self.frames_array(frame_buf)?.into_pyarray(py))?;
            if same {
                d.set_item("final_frames", self.frames_array(final_frame_buf)?.into_pyarray(py))?;
            }
        }
        Ok(d)
    }

    /// `T` steps in one call, with no Python work between them: step t is
    /// `step(actions[t], reset_seeds[t])` (both (T, n); `reset_seeds` needed unless autoreset
    /// is disabled), run in the same order, and the result is the same bit for bit. Returns the
    /// arrays of `step` stacked over the steps ((T, n), (T, n, 23)), without frames. With
    /// autoreset disabled, an episode that ends before the last step is an InvalidInputError,
    /// raised after the step that ended it, with every task left after that step.
    #[pyo3(signature = (actions, reset_seeds=None))]
    fn rollout<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        reset_seeds: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.tasks.len();
        let arr = actions.cast::<PyUntypedArray>().map_err(|_| {
            value_err(format!(
                "actions must be a numpy array of dtype int64, got {}",
                describe(actions)
            ))
        })?;
        let steps = match arr.shape() {
            [t, m] if *m == n => *t,
            s => return Err(shape_err(format!("actions must have shape (T, {n}), got {s:?}"))),
        };
        let (acts, seeds) = self.step_inputs(actions, reset_seeds, &[steps, n])?;
        let mode = self.autoreset;
        let same = mode == Autoreset::SameStep;
        let row = n * FEATURE_DIM;
        let mut features = vec![0f32; steps * row];
        let mut final_features = vec![0f32; if same { steps * row } else { 0 }];
        let tasks = &mut self.tasks;
        let (slots, taken) = detached(py, || {
            let mut slots: Vec<Slot> = Vec::with_capacity(steps * n);
            let mut final_rows = final_features.chunks_mut(row.max(1));
            for (t, step_rows) in features.chunks_mut(row.max(1)).enumerate() {
                if mode == Autoreset::Disabled && tasks.iter().any(Task::is_done) {
                    return Ok((slots, t));
                }
                let rows = split_rows(
                    n,
                    step_rows,
                    final_rows.next().unwrap_or(&mut []),
                    &mut [],
                    &mut [],
                    0,
                );
                let at = t * n..(t + 1) * n;
                let work = tasks
                    .iter_mut()
                    .zip(rows)
                    .zip(acts[at.clone()].iter().zip(&seeds[at]))
                    .collect();
                slots.extend(
                    map_tasks(work, |((task, rows), (&a, &seed))| {
                        step_one(task, a, seed, mode, rows)
                    })
                    .map_err(sim_err)?,
                );
            }
            Ok((slots, steps))
        })?;
        if taken < steps {
            let done: Vec<usize> = (0..n).filter(|&i| self.tasks[i].is_done()).collect();
            return Err(value_err(format!(
                "{} at step {} of {steps} and autoreset is disabled",
                ended(&done),
                taken
            )));
        }
        let d = PyDict::new(py);
        let cube = |v: Vec<f32>| {
            Array3::from_shape_vec((steps, n, FEATURE_DIM), v)
                .map_err(|e| internal_err(e.to_string()))
        };
        d.set_item("features", cube(features)?.into_pyarray(py))?;
        let slot = |t: usize, i: usize| slots[t * n + i];
        d.set_item("rewards", grid(steps, n, |t, i| slot(t, i).reward).into_pyarray(py))?;
        d.set_item("terminated", grid(steps, n, |t, i| slot(t, i).terminated).into_pyarray(py))?;
        d.set_item("truncated", grid(steps, n, |t, i| slot(t, i).truncated).into_pyarray(py))?;
        d.set_item("outcome", grid(steps, n, |t, i| slot(t, i).outcome).into_pyarray(py))?;
        d.set_item("steps", grid(steps, n, |t, i| i64::from(slot(t, i).steps)).into_pyarray(py))?;
        d.set_item("autoreset", grid(steps, n, |t, i| slot(t, i).reset).into_pyarray(py))?;
        if same {
            d.set_item("final_features", cube(final_features)?.into_pyarray(py))?;
            d.set_item(
                "final_steps",
                grid(steps, n, |t, i| i64::from(slot(t, i).final_steps)).into_pyarray(py),
            )?;
        }
        Ok(d)
    }
}

/// `f` over every task's work item, in order: on the rayon pool when it has more than one
/// thread, else in a plain loop on the calling thread (which saves handing every step to a pool
/// thread). Each item touches only its own task and output rows, so the results are the same
/// either way.
fn map_tasks<I: Send, O: Send>(
    items: Vec<I>,
    f: impl Fn(I) -> Result<O, SimError> + Sync + Send,
) -> Result<Vec<O>, SimError> {
    if items.len() > 1 && rayon::current_num_threads() > 1 {
        items.into_par_iter().with_min_len(1).map(f).collect()
    } else {
        items.into_iter().map(f).collect()
    }
}

/// A (T, n) array of `f(t, i)`.
fn grid<T>(steps: usize, n: usize, f: impl Fn(usize, usize) -> T) -> Array2<T> {
    Array2::from_shape_fn((steps, n), |(t, i)| f(t, i))
}

/// Splits a step's output buffers into one [`Rows`] per task (empty buffers give `None`).
fn split_rows<'a>(
    n: usize,
    features: &'a mut [f32],
    final_features: &'a mut [f32],
    frames: &'a mut [u8],
    final_frames: &'a mut [u8],
    flen: usize,
) -> Vec<Rows<'a>> {
    let mut ff = final_features.chunks_mut(FEATURE_DIM);
    let mut fr = frames.chunks_mut(flen.max(1));
    let mut ffr = final_frames.chunks_mut(flen.max(1));
    features
        .chunks_mut(FEATURE_DIM)
        .take(n)
        .map(|features| Rows {
            features,
            final_features: ff.next(),
            frame: fr.next(),
            final_frame: ffr.next(),
        })
        .collect()
}

/// The scalar outputs of a step, one (n,) array each.
fn set_slots<'a, 'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    slots: impl ExactSizeIterator<Item = &'a Slot> + Clone,
    same: bool,
) -> PyResult<()> {
    let col = |f: &dyn Fn(&Slot) -> bool| Array1::from_iter(slots.clone().map(f));
    d.set_item("rewards", Array1::from_iter(slots.clone().map(|s| s.reward)).into_pyarray(py))?;
    d.set_item("terminated", col(&|s| s.terminated).into_pyarray(py))?;
    d.set_item("truncated", col(&|s| s.truncated).into_pyarray(py))?;
    d.set_item("outcome", Array1::from_iter(slots.clone().map(|s| s.outcome)).into_pyarray(py))?;
    d.set_item(
        "steps",
        Array1::from_iter(slots.clone().map(|s| i64::from(s.steps))).into_pyarray(py),
    )?;
    d.set_item("autoreset", col(&|s| s.reset).into_pyarray(py))?;
    if same {
        d.set_item(
            "final_steps",
            Array1::from_iter(slots.clone().map(|s| i64::from(s.final_steps))).into_pyarray(py),
        )?;
    }
    Ok(())
}
