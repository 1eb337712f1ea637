//! Learning runs, Table 2 for one task, and how greedy shooting episodes end.

use super::*;

pub(crate) fn learn(task: TaskKind, a: &LearnRun) -> Result<()> {
    let mut cfg = RunConfig::default();
    cfg.learn = cfg.learn.with_episodes(a.episodes);
    // The task flags set the shooting task's ranges (as the other probes); `pass` keeps its own.
    cfg.shoot = a.task.shooting();
    cfg.learn.eval_trials = a.eval;
    a.learning.apply(&mut cfg.learn);
    a.search.apply(&mut cfg.search);
    cfg.validate()?;
    let seed = a.seed;
    let t = Instant::now();
    let (log, models) = explore_and_identify(&cfg, task, seed)?;
    println!("explore+identify {:.2}s steps {}", t.elapsed().as_secs_f64(), log.n_steps());
    for (o, id) in &models.models {
        println!(
            "{:?} l={} n={} logdet={:.3} dropped={:?} cc={:?}",
            o,
            id.model.lag(),
            id.model.order(),
            id.model.log_det_r(),
            id.model.dropped_outputs(),
            &id.model.canonical_correlations()[..id.model.order().min(8)]
        );
    }
    for state in StateKind::ALL {
        let t = Instant::now();
        let r = learn_with(&cfg, task, state, seed, &log, &models, None)?;
        println!(
            "{:?}: success {:.3} dim {} steps {} time {:.1}s curve {:?}",
            state,
            r.success_rate,
            r.input_dim,
            r.train.steps,
            t.elapsed().as_secs_f64(),
            r.train.curve.iter().map(|c| (c.1 * 100.0).round()).collect::<Vec<_>>()
        );
    }
    Ok(())
}

/// Table 2 for one task over `--seeds` seeds, with the learning flags.
pub(crate) fn table2_probe(a: &Table2Args) -> Result<()> {
    use cvasoccer_experiments::tables::{Table2Config, table2};
    let mut cfg = Table2Config { tasks: vec![a.task.into()], ..Table2Config::default() };
    cfg.seeds = a.seeds;
    cfg.first_seed = a.first_seed;
    let episodes = a.episodes.unwrap_or(cfg.run.learn.episodes);
    cfg.run.learn = cfg.run.learn.clone().with_episodes(episodes);
    a.learning.apply(&mut cfg.run.learn);
    cfg.run.shoot = a.task_ranges.shooting();
    a.search.apply(&mut cfg.run.search);
    let t = Instant::now();
    let r = table2(&cfg, None, None)?;
    for c in &r.cells {
        println!(
            "{:?} {:?}: {:.1} ± {:.1}  {:?}",
            c.task,
            c.state,
            c.mean * 100.0,
            c.std * 100.0,
            c.success.iter().map(|v| (v * 100.0).round()).collect::<Vec<_>>()
        );
        println!("    {}", outcome_line(&c.outcomes));
    }
    println!("{:.0} s", t.elapsed().as_secs_f64());
    Ok(())
}

/// The outcome fractions of `o` in % on one line.
pub(crate) fn outcome_line(o: &Outcomes) -> String {
    let parts: Vec<String> =
        o.fractions().iter().map(|(k, f)| format!("{k} {:.1}", 100.0 * f)).collect();
    parts.join(", ")
}

/// How greedy shooting episodes end: success, and the failures split by whether the shooter
/// ever touched the ball; for the learned policies of both state kinds and the scripted
/// image-x steering, on the same evaluation starts.
pub(crate) fn fails(a: &FailsArgs) -> Result<()> {
    let seed = a.seed;
    let mut run = RunConfig::default();
    let episodes = a.episodes.unwrap_or(run.learn.episodes);
    run.learn = run.learn.clone().with_episodes(episodes);
    set(&mut run.learn.eval_trials, a.trials);
    a.learning.apply(&mut run.learn);
    run.shoot = a.task.shooting();
    run.validate()?;
    let task = TaskKind::Shoot;
    let (log, models) = explore_and_identify(&run, task, seed)?;
    let tally = |name: &str, o: &Outcomes| {
        println!("{name:>8} ({} trials): {}", o.trials(), outcome_line(o))
    };
    for state in [StateKind::Current, StateKind::Cva] {
        if a.cells {
            let mut builder = StateBuilder::new(state, task, &models, run.learn.max_state_dims, 0)
                .coasting(run.learn.coast_steps)
                .holding(run.learn.hold_steps);
            let rows = builder.replay(&log)?;
            let (_, key) = fit_learner(&run.learn, task, &rows, &builder.blocks(), seed)?;
            println!("{state:?}: {} cells", key.map_or(0, |k| k.n_states()));
            continue;
        }
        // Table 2's run: the same training and the same evaluation episodes.
        let r = learn_with(&run, task, state, seed, &log, &models, None)?;
        tally(&format!("{state:?}"), &r.outcomes);
    }
    // The scripted image-x steering on the same evaluation starts.
    let mut env = Task::new(run.soccer.clone(), run.task(task), seed)?;
    let mut o = Outcomes::default();
    let first = evaluation_seed(seed);
    for i in 0..run.learn.eval_trials as u64 {
        env.reset(first.wrapping_add(i))?;
        let mut touched = false;
        let outcome = loop {
            let t = env.step(image_steer(&env, Action::Stop))?;
            touched |= t.events.ball_touched[env.learner()];
            if let Some(outcome) = t.outcome {
                break outcome;
            }
        };
        o.record(outcome, touched);
    }
    tally("image-x", &o);
    Ok(())
}
