//! The learner's state vectors: visibility flags, and the CVA estimators coasting through
//! observations that are missing.

use std::sync::OnceLock;

use cvasoccer_experiments::{
    ExplorationLog, FLAG_LOST, FLAG_PREDICTED, FLAG_SEEN, ObjectModels, RunConfig, StateBuilder,
    StateKind, explore_and_identify,
};
use cvasoccer_sim::task::TaskKind;

/// A default run's exploration of `episodes` episodes of `task` from `seed`, and its models.
fn explored(task: TaskKind, episodes: usize, seed: u64) -> (ExplorationLog, ObjectModels) {
    let mut cfg = RunConfig::default();
    cfg.explore.episodes = episodes;
    explore_and_identify(&cfg, task, seed).unwrap()
}

/// 40 shooting episodes from seed 3, explored once for the tests that share them.
fn shooting_40() -> &'static (ExplorationLog, ObjectModels) {
    static DATA: OnceLock<(ExplorationLog, ObjectModels)> = OnceLock::new();
    DATA.get_or_init(|| explored(TaskKind::Shoot, 40, 3))
}

fn norm(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt()
}

#[test]
fn coasting_predicts_the_goal_through_gaps_and_then_gives_up() {
    let (log, models) = shooting_40();
    let coast: u32 = 8;
    let mut full = StateBuilder::new(StateKind::Cva, TaskKind::Shoot, models, 4, 0);
    let mut gapped =
        StateBuilder::new(StateKind::Cva, TaskKind::Shoot, models, 4, 0).coasting(coast);
    let blocks = full.blocks();
    // The goal is the second object of the shooting task.
    let (start, len) = blocks[1];
    let flag = start + len - 1;
    let (gap_at, gap_len) = (15, 4);
    let (mut coast_err, mut hold_err, mut zero_err, mut gaps) = (0.0, 0.0, 0.0, 0);
    for episode in &log.episodes {
        // Runs of at least 30 steps with the goal in view get a gap of 4 blanked steps.
        let seen: Vec<bool> = episode.iter().map(|s| s.features.goal_visible).collect();
        let mut blank = vec![false; episode.len()];
        let mut run_start = 0;
        for t in 0..=episode.len() {
            if t == episode.len() || !seen[t] {
                if t - run_start >= 30 {
                    blank[run_start + gap_at..run_start + gap_at + gap_len].fill(true);
                }
                run_start = t + 1;
            }
        }
        full.reset();
        gapped.reset();
        let mut last_seen = vec![0.0; len - 1];
        for (t, step) in episode.iter().enumerate() {
            let truth = full.push(&step.u, &step.features).unwrap()[start..flag].to_vec();
            let mut f = step.features;
            if blank[t] {
                f.goal_visible = false;
            }
            let x = gapped.push(&step.u, &f).unwrap();
            if blank[t] {
                assert_eq!(x[flag], FLAG_PREDICTED, "a blanked step within {coast} steps coasts");
                coast_err += norm(&x[start..flag], &truth);
                hold_err += norm(&last_seen, &truth);
                zero_err += norm(&vec![0.0; truth.len()], &truth);
                gaps += 1;
            } else if f.goal_visible {
                assert_eq!(x[flag], FLAG_SEEN);
                last_seen.copy_from_slice(&x[start..flag]);
            }
        }
    }
    assert!(gaps >= 60, "only {gaps} blanked steps");
    // The coasted state stays near the state the estimator would have had with the
    // observations: far nearer than the zeros of a restart (the paper's reading), and nearer
    // than holding the last seen state, as the model moves the goal with the robot's own
    // actions. Most of the remaining distance is the innovation of the unseen (noisy)
    // observations, which nothing can predict.
    assert!(coast_err < 0.5 * zero_err, "coast {coast_err:.2} vs zeros {zero_err:.2}");
    assert!(coast_err < hold_err, "coast {coast_err:.2} vs hold {hold_err:.2}");

    // An episode whose first 20 steps all see the goal, then it is hidden for good: the
    // estimator (with a full past) coasts for `coast` steps, then the block is lost.
    let episode = log
        .episodes
        .iter()
        .find(|e| {
            e.len() >= 20 + coast as usize + 5 && e[..20].iter().all(|s| s.features.goal_visible)
        })
        .expect("an episode that starts facing the goal");
    gapped.reset();
    let (mut predicted, mut lost) = (0, 0);
    for (t, step) in episode.iter().enumerate() {
        let mut f = step.features;
        f.goal_visible &= t < 20;
        let x = gapped.push(&step.u, &f).unwrap().to_vec();
        if t < 20 {
            assert_eq!(x[flag], FLAG_SEEN);
        } else if t < 20 + coast as usize {
            assert_eq!(x[flag], FLAG_PREDICTED, "step {t}");
            assert!(x[start..flag].iter().any(|&v| v != 0.0));
            predicted += 1;
        } else {
            assert_eq!(x[flag], FLAG_LOST, "step {t}");
            assert!(x[start..flag].iter().all(|&v| v == 0.0));
            lost += 1;
        }
    }
    assert_eq!(predicted, coast);
    assert!(lost >= 5);
}

#[test]
fn without_coasting_and_for_the_baseline_an_object_out_of_view_is_lost_at_once() {
    let (log, models) = explored(TaskKind::Shoot, 20, 4);
    for kind in [StateKind::Cva, StateKind::Current] {
        let mut b = StateBuilder::new(kind, TaskKind::Shoot, &models, 4, 0)
            .coasting(if kind == StateKind::Current { 50 } else { 0 });
        let blocks = b.blocks();
        let mut flags = Vec::new();
        for episode in &log.episodes {
            b.reset();
            for step in episode {
                let x = b.push(&step.u, &step.features).unwrap();
                for &(s, l) in &blocks {
                    flags.push(x[s + l - 1]);
                }
            }
        }
        assert!(flags.iter().all(|&f| f == FLAG_SEEN || f == FLAG_LOST), "{kind:?}");
        assert!(flags.contains(&FLAG_LOST) && flags.contains(&FLAG_SEEN));
    }
}

#[test]
fn holding_keeps_the_last_seen_features_for_a_while() {
    let (log, models) = explored(TaskKind::Shoot, 20, 5);
    let hold = 5;
    let mut b = StateBuilder::new(StateKind::Current, TaskKind::Shoot, &models, 4, 0).holding(hold);
    let (start, len) = b.blocks()[1];
    let flag = start + len - 1;
    let (mut held, mut lost) = (0, 0);
    for episode in &log.episodes {
        b.reset();
        let mut last_seen: Option<Vec<f64>> = None;
        let mut unseen = 0;
        for step in episode {
            let x = b.push(&step.u, &step.features).unwrap().to_vec();
            if step.features.goal_visible {
                assert_eq!(x[flag], FLAG_SEEN);
                last_seen = Some(x[start..flag].to_vec());
                unseen = 0;
                continue;
            }
            unseen += 1;
            match &last_seen {
                Some(seen) if unseen <= hold => {
                    assert_eq!(x[flag], FLAG_PREDICTED);
                    assert_eq!(&x[start..flag], &seen[..]);
                    held += 1;
                }
                _ => {
                    assert_eq!(x[flag], FLAG_LOST);
                    assert!(x[start..flag].iter().all(|&v| v == 0.0));
                    last_seen = None;
                    lost += 1;
                }
            }
        }
    }
    assert!(held > 0 && lost > 0, "held {held}, lost {lost}");
}

#[test]
fn a_longer_hold_after_coasting_holds_the_last_seen_state() {
    let (log, models) = explored(TaskKind::Shoot, 20, 6);
    let (coast, hold) = (3, 7);
    let mut b = StateBuilder::new(StateKind::Cva, TaskKind::Shoot, &models, 4, 0)
        .coasting(coast)
        .holding(hold);
    let (start, len) = b.blocks()[1];
    let flag = start + len - 1;
    let episode = log
        .episodes
        .iter()
        .find(|e| e.len() >= 40 && e[..20].iter().all(|s| s.features.goal_visible))
        .expect("an episode that starts facing the goal");
    let mut last_seen = Vec::new();
    let mut coasted = Vec::new();
    for (t, step) in episode.iter().enumerate() {
        let mut f = step.features;
        f.goal_visible &= t < 20;
        let x = b.push(&step.u, &f).unwrap().to_vec();
        let block = x[start..flag].to_vec();
        match t {
            0..20 => last_seen = block,
            20..23 => {
                assert_eq!(x[flag], FLAG_PREDICTED);
                coasted.push(block);
            }
            23..27 => {
                // Held: the last block seen, not the last coasted one.
                assert_eq!(x[flag], FLAG_PREDICTED);
                assert_eq!(block, last_seen);
            }
            _ => {
                assert_eq!(x[flag], FLAG_LOST);
                assert!(block.iter().all(|&v| v == 0.0));
            }
        }
    }
    assert!(coasted.iter().all(|c| *c != last_seen));
}

#[test]
fn a_builder_from_models_given_by_hand_builds_the_same_vectors_and_checks_their_shape() {
    use cvasoccer_experiments::Object;
    use cvasoccer_sim::vision::Features;
    let (log, models) = explored(TaskKind::Pass, 20, 5);
    let given: Vec<(Object, &_)> = models.models.iter().map(|(o, id)| (*o, &id.model)).collect();
    let mut a = StateBuilder::new(StateKind::Cva, TaskKind::Pass, &models, 3, 0).coasting(10);
    let mut b = StateBuilder::cva_with(&given, 3).unwrap().coasting(10);
    assert_eq!(a.blocks(), b.blocks());
    let mut steps = 0;
    for episode in &log.episodes {
        a.reset();
        b.reset();
        for step in episode {
            // The features also survive the round trip through the flat array.
            let f = Features::from_array(&step.features.as_array());
            assert_eq!(f, step.features);
            assert_eq!(a.push(&step.u, &step.features).unwrap(), b.push(&step.u, &f).unwrap());
            steps += 1;
        }
    }
    assert!(steps > 500, "{steps}");
    // A ball model given for the robot: its 4 outputs are not the robot's 5.
    let ball = &models.models[0].1.model;
    let err =
        StateBuilder::cva_with(&[(Object::Ball, ball), (Object::Robot, ball)], 3).unwrap_err();
    assert!(
        err.to_string().contains("robot model must have 2 inputs and 5 outputs, has 2 and 4"),
        "{err}"
    );
}

fn ball_at(x: f32, visible: bool) -> cvasoccer_sim::vision::Features {
    let mut f = cvasoccer_sim::vision::Features::default();
    if visible {
        f.ball = [x, 2.0 * x, 3.0 * x, 4.0 * x];
        f.ball_visible = true;
    }
    f.goal = std::array::from_fn(|i| i as f32 + 0.5);
    f.goal_visible = true;
    f
}

#[test]
fn the_past_window_stacks_inputs_and_outputs_newest_first() {
    use cvasoccer_experiments::Object;
    let mut b = StateBuilder::window_with(&[(Object::Ball, 2)]).unwrap();
    assert_eq!(b.dim(), 2 * (2 + 4) + 1);
    assert_eq!(b.blocks(), vec![(0, 13)]);
    let x = b.push(&[1.0, -1.0], &ball_at(10.0, true)).unwrap().to_vec();
    // Just in view: the older half is unknown, zeros.
    assert_eq!(x, [1.0, -1.0, 10.0, 20.0, 30.0, 40.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, FLAG_SEEN]);
    let x = b.push(&[0.0, 1.0], &ball_at(11.0, true)).unwrap().to_vec();
    assert_eq!(x, [0.0, 1.0, 11.0, 22.0, 33.0, 44.0, 1.0, -1.0, 10.0, 20.0, 30.0, 40.0, FLAG_SEEN]);
    // Out of view: no memory, lost at once.
    let x = b.push(&[0.0, 0.0], &ball_at(0.0, false)).unwrap().to_vec();
    assert!(x[..12].iter().all(|&v| v == 0.0) && x[12] == FLAG_LOST);
    // Back in view: the window starts again.
    let x = b.push(&[1.0, 0.0], &ball_at(12.0, true)).unwrap().to_vec();
    assert_eq!(&x[6..12], &[0.0; 6]);
    assert_eq!(&x[..6], &[1.0, 0.0, 12.0, 24.0, 36.0, 48.0]);
    assert!(StateBuilder::window_with(&[(Object::Ball, 0)]).is_err());
}

#[test]
fn the_baselines_see_what_their_names_say() {
    use cvasoccer_experiments::Object;
    let objects = [Object::Ball, Object::Goal];
    // The paper's current features: the ball's 4 numbers, the goal's centre and area.
    let mut paper = StateBuilder::without_models(StateKind::Current, &objects, 0).unwrap();
    assert_eq!(paper.dim(), 4 + 1 + 3 + 1);
    let x = paper.push(&[0.0, 0.0], &ball_at(5.0, true)).unwrap().to_vec();
    assert_eq!(&x[5..8], &[8.5, 9.5, 10.5]);
    // All of them: the goal's 11.
    let mut full = StateBuilder::without_models(StateKind::CurrentFull, &objects, 0).unwrap();
    assert_eq!(full.dim(), 4 + 1 + 11 + 1);
    let x = full.push(&[0.0, 0.0], &ball_at(5.0, true)).unwrap().to_vec();
    assert_eq!(x[5], 0.5);
    assert_eq!(x[15], 10.5);
    // Last seen: the ball's last features for 3 steps out of view, then lost.
    let mut memory = StateBuilder::without_models(StateKind::Memory, &objects, 3).unwrap();
    memory.push(&[0.0, 0.0], &ball_at(5.0, true)).unwrap();
    for k in 1..=4 {
        let x = memory.push(&[0.0, 0.0], &ball_at(0.0, false)).unwrap().to_vec();
        if k <= 3 {
            assert_eq!(&x[..5], &[5.0, 10.0, 15.0, 20.0, FLAG_PREDICTED], "step {k}");
        } else {
            assert_eq!(&x[..5], &[0.0, 0.0, 0.0, 0.0, FLAG_LOST]);
        }
    }
    assert!(StateBuilder::without_models(StateKind::Cva, &objects, 0).is_none());
}

#[test]
fn an_object_may_keep_its_own_number_of_cva_states() {
    use cvasoccer_experiments::ObjectStateDims;
    let (log, models) = explored(TaskKind::Pass, 20, 5);
    let orders: Vec<usize> = models.models.iter().map(|(_, id)| id.model.order()).collect();
    assert!(orders.iter().all(|&n| n >= 3), "orders {orders:?}");
    let mut common = StateBuilder::new(StateKind::Cva, TaskKind::Pass, &models, 3, 0);
    let dims = ObjectStateDims { ball: Some(1), ..ObjectStateDims::default() };
    let mut own =
        StateBuilder::new(StateKind::Cva, TaskKind::Pass, &models, 3, 0).with_object_dims(dims);
    // The ball keeps 1 state, the robot the common 3; each block ends with its flag.
    assert_eq!(own.blocks(), vec![(0, 2), (2, 4)]);
    assert_eq!(common.blocks(), vec![(0, 4), (4, 4)]);
    for step in &log.episodes[0] {
        let a = common.push(&step.u, &step.features).unwrap().to_vec();
        let b = own.push(&step.u, &step.features).unwrap().to_vec();
        // The ball's leading state and everything of the robot are the same numbers.
        assert_eq!(b[0], a[0]);
        assert_eq!(b[1], a[3]);
        assert_eq!(&b[2..], &a[4..]);
    }
    // A count of 0 is refused by the run's checks, naming the object.
    let mut cfg = RunConfig::default();
    cfg.learn.state_dims.goal = Some(0);
    let err = cfg.validate().unwrap_err().to_string();
    assert!(err.contains("learn.state_dims") && err.contains("goal"), "{err}");
}

/// CVA estimators measuring only every third frame (the decision frames), with the gain of that
/// rhythm, stay closer to the every-frame states at the measured frames than the same
/// estimators with the every-frame gain K; the flags are the measured frames' own, held between
/// them; while an estimator starts, every frame is measured; replaying the log gives one row per
/// measured frame.
#[test]
fn estimators_measuring_the_decision_frames_follow_the_every_frame_states() {
    let (log, models) = shooting_40();
    let new = || StateBuilder::new(StateKind::Cva, TaskKind::Shoot, models, 4, 0).coasting(60);
    let mut every = new();
    let mut rhythm = new().measuring_at_decisions(3).unwrap();
    let mut plain = new();
    assert!(every.measures_every_step() && !rhythm.measures_every_step());
    let blocks = every.blocks();
    let flags: Vec<usize> = blocks.iter().map(|&(s, l)| s + l - 1).collect();
    let (mut rhythm_err, mut plain_err, mut compared, mut measured, mut started) =
        (0.0, 0.0, 0, 0, 0);
    for episode in &log.episodes {
        every.reset();
        rhythm.reset();
        plain.reset();
        for (t, step) in episode.iter().enumerate() {
            let truth = every.push(&step.u, &step.features).unwrap().to_vec();
            let starting = rhythm.starting();
            if t % 3 == 0 || starting {
                started += usize::from(t % 3 != 0);
                measured += 1;
                let x = rhythm.push(&step.u, &step.features).unwrap().to_vec();
                let y = plain.push(&step.u, &step.features).unwrap().to_vec();
                for &f in &flags {
                    assert_eq!(x[f] == FLAG_SEEN, truth[f] == FLAG_SEEN, "a measured frame's flag");
                }
                if t % 3 == 0 && t >= 30 {
                    for &(s, l) in &blocks {
                        if truth[s + l - 1] == FLAG_SEEN {
                            rhythm_err += norm(&x[s..s + l - 1], &truth[s..s + l - 1]);
                            plain_err += norm(&y[s..s + l - 1], &truth[s..s + l - 1]);
                            compared += 1;
                        }
                    }
                }
            } else {
                let before: Vec<f64> = flags.iter().map(|&f| rhythm.last()[f]).collect();
                rhythm.skip(&step.u).unwrap();
                plain.skip(&step.u).unwrap();
                let after: Vec<f64> = flags.iter().map(|&f| rhythm.last()[f]).collect();
                assert_eq!(before, after, "a skipped frame keeps the flags");
            }
        }
    }
    let (r, p) = (rhythm_err / compared as f64, plain_err / compared as f64);
    println!(
        "{compared} blocks: distance to the every-frame states, rhythm's gain {r:.4}, K {p:.4}; {started} start frames measured"
    );
    assert!(compared > 1000, "{compared} blocks compared");
    assert!(started > 0, "no estimator start was measured frame by frame");
    assert!(r < 0.8 * p, "the rhythm's gain {r:.4} against K's {p:.4}");
    let rows = new().measuring_at_decisions(3).unwrap().replay(log).unwrap();
    assert_eq!(rows.len(), measured, "one replayed row per measured frame");
}

/// Measuring the decision frames, an object held after its coasting ended keeps its held block
/// through the skipped frames, and its restarted estimator is not moved by them: when the
/// object comes back, its estimator starts as a fresh one does.
#[test]
fn skipped_frames_keep_a_held_block_and_a_restarted_estimator() {
    let (log, models) = shooting_40();
    let new = || {
        StateBuilder::new(StateKind::Cva, TaskKind::Shoot, models, 4, 0)
            .coasting(2)
            .holding(100)
            .measuring_at_decisions(3)
            .unwrap()
    };
    let (start, len) = new().blocks()[1];
    let flag = start + len - 1;
    let (mut held_skips, mut restarts) = (0, 0);
    // An episode whose goal is in view for its first 60 steps.
    for episode in log.episodes.iter().filter(|e| e.len() > 100) {
        if !episode[..60].iter().all(|s| s.features.goal_visible) {
            continue;
        }
        let mut b = new();
        let mut held: Option<Vec<f64>> = None;
        for (t, step) in episode.iter().enumerate().take(100) {
            let mut f = step.features;
            // The goal hidden for steps 30..60, then back.
            f.goal_visible = f.goal_visible && !(30..60).contains(&t);
            if t % 3 == 0 || b.starting() {
                let x = b.push(&step.u, &f).unwrap().to_vec();
                if t == 60 {
                    // Back in view: as a fresh estimator starting at this step would be.
                    let mut fresh = new();
                    let y = fresh.push(&step.u, &f).unwrap();
                    assert_eq!(x[start..=flag], y[start..=flag], "the goal restarts at t = 60");
                    restarts += 1;
                }
                if (36..60).contains(&t) {
                    assert_eq!(x[flag], FLAG_PREDICTED, "held at t = {t}");
                    held = Some(x[start..flag].to_vec());
                }
            } else {
                b.skip(&step.u).unwrap();
                if let Some(h) = held.as_ref().filter(|_| (36..60).contains(&t)) {
                    assert_eq!(&b.last()[start..flag], &h[..], "a skip moved the held block");
                    held_skips += 1;
                }
            }
        }
    }
    assert!(restarts > 0 && held_skips > 10, "{restarts} restarts, {held_skips} held skips");
}

/// Memory measuring the decision frames holds the last block seen at one, its hold counted in
/// steps: at the decision frames its vectors are those of an every-frame memory shown each
/// decision frame's features until the next (so the frames between matter not at all), the
/// hold running out between two decision frames included.
#[test]
fn memory_at_the_decision_frames_holds_what_it_saw_at_them() {
    let (log, models) = shooting_40();
    // A hold of 7 steps runs out between two decision frames.
    let new = || StateBuilder::new(StateKind::Memory, TaskKind::Shoot, models, 4, 7);
    let mut every = new();
    let mut rhythm = new().measuring_at_decisions(3).unwrap();
    assert!(every.measures_every_step() && !rhythm.measures_every_step());
    let flags: Vec<usize> = every.blocks().iter().map(|&(s, l)| s + l - 1).collect();
    let (mut measured, mut held, mut lost, mut differs) = (0, 0, 0, 0);
    for episode in &log.episodes {
        every.reset();
        rhythm.reset();
        let mut shown = episode[0].features;
        for (t, step) in episode.iter().enumerate() {
            if t % 3 == 0 {
                shown = step.features;
            }
            let x = every.push(&step.u, &shown).unwrap().to_vec();
            assert!(!rhythm.starting(), "memory has no estimator to start");
            if !rhythm.measures(t % 3 == 0) {
                rhythm.skip(&step.u).unwrap();
                differs += usize::from(step.features != shown);
                continue;
            }
            measured += 1;
            let y = rhythm.push(&step.u, &step.features).unwrap();
            assert_eq!(&x[..], y, "step {t}: memory at the decision frames");
            held += flags.iter().filter(|&&f| y[f] == FLAG_PREDICTED).count();
            lost += flags.iter().filter(|&&f| y[f] == FLAG_LOST).count();
        }
    }
    println!(
        "{measured} measured frames: {held} blocks held, {lost} lost; {differs} skipped frames differ"
    );
    assert!(held > 100 && lost > 100 && differs > 1000, "{held} held, {lost} lost, {differs}");
    let rows = new().measuring_at_decisions(3).unwrap().replay(log).unwrap();
    assert_eq!(rows.len(), measured, "one replayed row per measured frame");
    // Without a hold the current features ignore the rhythm: every logged step is replayed.
    let current = StateBuilder::new(StateKind::Current, TaskKind::Shoot, models, 4, 0);
    let rows = current.measuring_at_decisions(3).unwrap().replay(log).unwrap();
    assert_eq!(rows.len(), log.n_steps());
}
