//! A learning run is a function of its seed: the same seed gives the same result bit for bit,
//! whatever the number of threads, and settings are checked before anything runs.

use cvasoccer_core::rl::KMeansConfig;
use cvasoccer_experiments::tables::{
    AgentExploreConfig, OtherBehaviour, Table1Config, Table2Config, explore_other, table1, table2,
};
use cvasoccer_experiments::{
    Decisions, Looks, Object, QuantizerKind, RunConfig, Selection, StateBuilder, StateKind,
    TruthView, TruthViews, evaluate, explore_and_identify, fit_learner, learn_with, run, train,
};
use cvasoccer_sim::task::TaskKind;

fn tiny() -> RunConfig {
    let mut c = RunConfig::default();
    c.explore.episodes = 20;
    c.learn.episodes = 40;
    c.learn.eval_trials = 10;
    c.learn.curve_points = 4;
    c.learn.quantizer =
        QuantizerKind::KMeans(KMeansConfig { k: 30, max_iter: 10, leading_dims: None });
    c
}

#[test]
fn the_default_quantiser_is_chosen_per_task() {
    let q = QuantizerKind::default();
    assert_eq!(q.name(), "by_task");
    assert_eq!(q.for_task(TaskKind::Shoot).name(), "tiles");
    assert_eq!(q.for_task(TaskKind::Pass).name(), "tiles");
    let mut cfg = tiny();
    cfg.learn.quantizer = QuantizerKind::ByTask {
        shoot: Box::new(QuantizerKind::ByTask {
            shoot: Box::new(q.clone()),
            pass: Box::new(q.clone()),
        }),
        pass: Box::new(q),
    };
    // A nested per-task scheme resolves through to the scheme of the task.
    assert_eq!(cfg.learn.quantizer.for_task(TaskKind::Shoot).name(), "tiles");
    let r = run(&cfg, TaskKind::Shoot, StateKind::Current, 2, None).unwrap();
    assert_eq!(r.train.episodes, 40);
}

#[test]
fn same_seed_same_run() {
    let cfg = tiny();
    let (log, models) = explore_and_identify(&cfg, TaskKind::Shoot, 5).unwrap();
    let a = learn_with(&cfg, TaskKind::Shoot, StateKind::Cva, 5, &log, &models, None).unwrap();
    let b = learn_with(&cfg, TaskKind::Shoot, StateKind::Cva, 5, &log, &models, None).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.train.episodes, 40);
    assert_eq!(a.train.curve.len(), 4);
    assert!(!a.models.is_empty());
    // Every evaluation trial ends one way, and the successes are the success rate.
    assert_eq!(a.outcomes.trials(), 10);
    assert_eq!(a.outcomes.success as f64 / 10.0, a.success_rate);
    let c = learn_with(&cfg, TaskKind::Shoot, StateKind::Current, 5, &log, &models, None).unwrap();
    assert!(c.models.is_empty());
    assert_ne!(a.train.steps, 0);
}

#[test]
fn table2_does_not_depend_on_the_thread_count() {
    let mut cfg = Table2Config {
        run: tiny(),
        seeds: 2,
        tasks: vec![TaskKind::Pass],
        ..Table2Config::default()
    };
    cfg.run.learn.episodes = 20;
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let a = one.install(|| table2(&cfg, None, None)).unwrap();
    let b = two.install(|| table2(&cfg, None, None)).unwrap();
    assert_eq!(a.runs, b.runs);
    assert_eq!(a.cells.len(), 2);
    for c in &a.cells {
        assert_eq!(c.success.len(), 2);
        assert!(c.mean >= 0.0 && c.mean <= 1.0 && c.std >= 0.0);
        // The cell's outcomes are the seeds' trials, and its successes their success rates.
        assert_eq!(c.outcomes.trials(), 2 * 10);
        let rate: f64 = c.success.iter().sum::<f64>() / 2.0;
        assert!((c.outcomes.success_rate() - rate).abs() < 1e-12);
    }
}

#[test]
fn bad_settings_fail_before_running() {
    let mut cfg = tiny();
    cfg.learn.eval_trials = 0;
    assert!(run(&cfg, TaskKind::Shoot, StateKind::Cva, 1, None).is_err());
    let mut cfg = tiny();
    cfg.explore.episodes = 0;
    assert!(run(&cfg, TaskKind::Shoot, StateKind::Cva, 1, None).is_err());
    let mut cfg = tiny();
    cfg.learn.q.alpha = 2.0;
    assert!(run(&cfg, TaskKind::Pass, StateKind::Current, 1, None).is_err());
    let mut cfg = tiny();
    cfg.pass.kick_speed = [2.0, 1.0];
    let e = run(&cfg, TaskKind::Shoot, StateKind::Cva, 1, None).unwrap_err();
    assert!(e.to_string().contains("task.kick_speed"), "{e}");
    // Action holds must be [lo, hi] with 1 <= lo <= hi (they used to be sorted and clamped).
    for hold in [[0, 3], [4, 2]] {
        let mut cfg = tiny();
        cfg.explore.hold = hold;
        let e = run(&cfg, TaskKind::Shoot, StateKind::Cva, 1, None).unwrap_err();
        assert!(e.to_string().contains("explore.hold"), "{e}");
        let t1 = Table1Config { short_hold: Some(hold), ..Table1Config::default() };
        let e = table1(&t1, 1, None).unwrap_err();
        assert!(e.to_string().contains("table1.short_hold"), "{e}");
        let agents = AgentExploreConfig { hold, ..AgentExploreConfig::default() };
        let soccer = cvasoccer_sim::perception::SoccerConfig::default();
        let e = explore_other(&soccer, OtherBehaviour::RandomWalk, &agents, 1, None).unwrap_err();
        assert!(e.to_string().contains("agents.hold"), "{e}");
    }
    // The task settings reach the episodes: a run's kind is the one asked for, and the time
    // limit bounds the training steps.
    let mut cfg = tiny();
    assert_eq!(cfg.task(TaskKind::Pass).kind, TaskKind::Pass);
    assert_eq!(cfg.task(TaskKind::Shoot), cvasoccer_sim::task::TaskConfig::default());
    cfg.shoot.max_steps = 5;
    let e = run(&cfg, TaskKind::Shoot, StateKind::Current, 1, None).unwrap_err();
    assert!(e.to_string().contains("never in view for 12 consecutive steps"), "{e}");
    // With 30-step episodes the shooter sees too little of the passer to identify it, and the
    // error says which object.
    cfg.shoot.max_steps = 30;
    let e = run(&cfg, TaskKind::Shoot, StateKind::Current, 1, None).unwrap_err();
    assert!(e.to_string().contains("identifying the robot's model"), "{e}");
    cfg.pass.max_steps = 40;
    let r = run(&cfg, TaskKind::Pass, StateKind::Current, 1, None).unwrap();
    assert!(r.train.steps <= 40 * 40, "{} steps", r.train.steps);
    let mut cfg = tiny();
    cfg.learn.episodes = 0;
    let e = run(&cfg, TaskKind::Shoot, StateKind::Cva, 1, None).unwrap_err();
    assert!(e.to_string().contains("learn.episodes"), "{e}");
    let mut cfg = tiny();
    (cfg.learn.select_every, cfg.learn.select_trials) = (10, 0);
    let e = run(&cfg, TaskKind::Shoot, StateKind::Cva, 1, None).unwrap_err();
    assert!(e.to_string().contains("learn.select_trials"), "{e}");
    let mut cfg = tiny();
    cfg.learn.eval_epsilon = 1.5;
    let e = run(&cfg, TaskKind::Shoot, StateKind::Cva, 1, None).unwrap_err();
    assert!(e.to_string().contains("learn.eval_epsilon"), "{e}");
    let cfg = Table2Config { seeds: 0, ..Table2Config::default() };
    assert!(table2(&cfg, None, None).is_err());
}

#[test]
fn a_raised_cancel_flag_stops_a_run() {
    let flag = std::sync::atomic::AtomicBool::new(true);
    let cfg = tiny();
    let (log, models) = explore_and_identify(&cfg, TaskKind::Shoot, 2).unwrap();
    let r = learn_with(&cfg, TaskKind::Shoot, StateKind::Cva, 2, &log, &models, Some(&flag));
    assert_eq!(r.unwrap_err(), cvasoccer_sim::Error::Cancelled);
}

#[test]
fn fewer_episodes_shrink_the_decay_schedules_in_proportion() {
    use cvasoccer_experiments::LearnConfig;
    let d = LearnConfig::default();
    assert_eq!(
        (d.episodes, d.q.epsilon_decay_episodes, d.q.alpha_decay_episodes),
        (4500, 3150, 4500)
    );
    let q = d.clone().with_episodes(1500);
    assert_eq!(q.episodes, 1500);
    assert_eq!((q.q.epsilon_decay_episodes, q.q.alpha_decay_episodes), (1050, 1500));
    assert_eq!(q.q.temperature_decay_episodes, d.q.temperature_decay_episodes / 3);
    // ε still ends at 70 % of the training, α at its end.
    assert_eq!(q.q.epsilon(1049), d.q.epsilon(3147));
    assert_eq!(q.q.alpha(1500), d.q.alpha(4500));
}

/// Policy selection scores the greedy policy at every check without changing the training, and
/// leaves the learner holding the values of the best check (the later one on a tie).
#[test]
fn selection_keeps_the_best_checked_policy() {
    use cvasoccer_sim::task::Task;
    let cfg = tiny();
    let task = TaskKind::Shoot;
    let (log, models) = explore_and_identify(&cfg, task, 3).unwrap();
    let mut builder = StateBuilder::new(StateKind::Current, task, &models, 4, 0);
    let rows = builder.replay(&log).unwrap();
    let blocks = builder.blocks();
    let fit = || fit_learner(&cfg.learn, task, &rows, &blocks, 3).unwrap().0;
    let mut env = Task::new(cfg.soccer.clone(), cfg.task(task), 3).unwrap();
    let decisions = Decisions::every(cfg.learn.action_repeat);
    let sel = Selection { every: 10, from: 10, trials: 12, seed: 77, epsilon: 0.0 };
    let mut go =
        |learner: &mut dyn cvasoccer_core::rl::Learner, select: Option<&Selection>, seed: u64| {
            train(&mut env, &mut builder, learner, &decisions, 40, 4, seed, select, None).unwrap()
        };
    // Training seeds until one whose best check comes before the end (most do).
    let mut restored = 0;
    for seed in 100..110 {
        let (mut plain, mut picky) = (fit(), fit());
        let a = go(plain.as_mut(), None, seed);
        let b = go(picky.as_mut(), Some(&sel), seed);
        // The same training, bit for bit.
        assert_eq!((&a.curve, a.steps), (&b.curve, b.steps));
        assert!(a.checks.is_empty() && a.kept == 40);
        let at: Vec<usize> = b.checks.iter().map(|c| c.0).collect();
        assert_eq!(at, [10, 20, 30, 40]);
        let best = b.checks.iter().map(|c| c.1).fold(f64::NEG_INFINITY, f64::max);
        let kept = b.checks.iter().rev().find(|c| c.1 == best).unwrap().0;
        assert_eq!(b.kept, kept, "{:?}", b.checks);
        // The learner holds the kept values: scoring it again on the validation episodes gives
        // the best score; they are the final ones only if the last check was kept.
        let mut env2 = Task::new(cfg.soccer.clone(), cfg.task(task), 3).unwrap();
        let mut b2 = StateBuilder::new(StateKind::Current, task, &models, 4, 0);
        let again =
            evaluate(&mut env2, &mut b2, picky.as_mut(), &decisions, 12, 0.0, 77, None).unwrap();
        assert_eq!(again.trials(), 12);
        assert_eq!(again.success_rate(), best);
        assert_eq!(kept == 40, picky.values() == plain.values(), "{:?}", b.checks);
        // A first check at the end has nothing to choose from: no selection.
        let mut late = fit();
        let c = go(late.as_mut(), Some(&Selection { from: 40, ..sel }), seed);
        assert!(c.checks.is_empty() && c.kept == 40);
        assert_eq!(late.values(), plain.values());
        if kept < 40 {
            restored += 1;
            if restored == 2 {
                return;
            }
        }
    }
    panic!("fewer than 2 of 10 seeds kept an earlier check ({restored})");
}

/// A learner whose vector needs only the steps it decides at looks only then (its camera renders
/// a third of the frames at `action_repeat` 3), and learns and scores bit for bit what the same
/// learner looking at every step does; a builder with memory looks at every step, unless it
/// measures only the decision frames (CVA's estimators, memory's held block; the raw window
/// stacks consecutive frames and looks at every one).
#[test]
fn looking_only_when_the_vector_is_used_changes_nothing() {
    use cvasoccer_sim::task::Task;
    let mut cfg = tiny();
    cfg.learn.quantizer = QuantizerKind::default();
    cfg.soccer.camera.noise = cvasoccer_sim::camera::NoiseMode::Sim;
    let views = |v| {
        StateBuilder::without_models(StateKind::Truth, Object::observed_in(TaskKind::Shoot), 0)
            .unwrap()
            .viewing_truth(TruthViews::all(v))
    };
    for task in TaskKind::ALL {
        let (log, models) = explore_and_identify(&cfg, task, 5).unwrap();
        let kinds = [
            (StateBuilder::new(StateKind::Current, task, &models, 4, 0), Looks::WhenUsed),
            (StateBuilder::new(StateKind::CurrentFull, task, &models, 4, 0), Looks::WhenUsed),
            (StateBuilder::new(StateKind::Memory, task, &models, 4, 30), Looks::EveryStep),
            (
                StateBuilder::new(StateKind::Memory, task, &models, 4, 30)
                    .measuring_at_decisions(cfg.learn.action_repeat)
                    .unwrap(),
                Looks::WhenUsed,
            ),
            (
                StateBuilder::new(StateKind::Window, task, &models, 4, 0)
                    .measuring_at_decisions(cfg.learn.action_repeat)
                    .unwrap(),
                Looks::EveryStep,
            ),
            (StateBuilder::new(StateKind::Cva, task, &models, 4, 0), Looks::EveryStep),
            (
                StateBuilder::new(StateKind::Cva, task, &models, 4, 0)
                    .coasting(60)
                    .measuring_at_decisions(cfg.learn.action_repeat)
                    .unwrap(),
                Looks::WhenUsed,
            ),
            (StateBuilder::new(StateKind::Truth, task, &models, 4, 0), Looks::Never),
        ];
        for (builder, looks) in kinds {
            assert_eq!(builder.looks(), looks, "{:?}", builder.kind());
            assert_eq!(builder.clone().looking_every_step().looks(), Looks::EveryStep);
            if looks == Looks::EveryStep {
                continue;
            }
            let rows = builder.clone().replay(&log).unwrap();
            let blocks = builder.blocks();
            let decisions = Decisions::every(cfg.learn.action_repeat);
            let go = |mut b: StateBuilder| {
                let mut env = Task::new(cfg.soccer.clone(), cfg.task(task), 9).unwrap();
                let mut learner = fit_learner(&cfg.learn, task, &rows, &blocks, 9).unwrap().0;
                let t = train(&mut env, &mut b, learner.as_mut(), &decisions, 30, 3, 9, None, None)
                    .unwrap();
                let e = evaluate(&mut env, &mut b, learner.as_mut(), &decisions, 10, 0.0, 11, None)
                    .unwrap();
                (t.curve, t.steps, learner.values().to_vec(), e.success, e.trials())
            };
            let lazy = go(builder.clone());
            let eager = go(builder.looking_every_step());
            assert!(lazy == eager, "{task:?} {:?}: looking less changed the run", looks);
            assert!(lazy.1 > 30 * 3, "{task:?}: {} steps", lazy.1);
        }
    }
    // The views of the truth: seen-only is a function of the step, held needs the steps between.
    assert_eq!(views(TruthView::InView).looks(), Looks::WhenUsed);
    assert_eq!(views(TruthView::Held).looks(), Looks::EveryStep);
    assert_eq!(views(TruthView::Always).looks(), Looks::Never);
}

/// Runs of consecutive seeds draw their episodes from blocks far apart: no two runs' (or one
/// run's two streams') explorations, trainings or evaluations share an episode start.
#[test]
fn runs_of_different_seeds_share_no_episode() {
    use cvasoccer_experiments::{episode_block, evaluation_seed, exploration_seed};
    const LONGEST: u64 = 1 << 24;
    let mut starts: Vec<(u64, (u64, u64))> = Vec::new();
    for seed in (0..200).chain(900_000..900_020).chain([u64::MAX]) {
        for stream in 0..8u64 {
            starts.push((episode_block(seed, stream << 40), (seed, stream)));
        }
        assert_eq!(exploration_seed(seed), episode_block(seed, 1 << 40));
        assert_eq!(evaluation_seed(seed), episode_block(seed, 3 << 40));
    }
    starts.sort_unstable();
    for w in starts.windows(2) {
        let gap = w[1].0 - w[0].0;
        assert!(gap >= LONGEST, "blocks of {:?} and {:?} are {gap} apart", w[0].1, w[1].1);
    }
    // The last block does not wrap round onto the first.
    let (first, last) = (starts[0].0, starts[starts.len() - 1].0);
    assert!(first.wrapping_sub(last) >= LONGEST);
}
