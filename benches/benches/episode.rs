//! Learning-loop throughput (environment steps per second): one step of the shooting task
//! (physics, the learner's camera, vision and feature noise), the same with the CVA state
//! estimate and an update of the experiments' default learner (Sarsa(λ): the next action is
//! chosen before the update), and a whole greedy evaluation episode.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use cvasoccer_experiments::{
    LearnConfig, RunConfig, StateBuilder, StateKind, explore_and_identify, make_learner,
};
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::{Task, TaskConfig, TaskKind};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const STEPS: u64 = 200;

fn bench(c: &mut Criterion) {
    let mut cfg = RunConfig::default();
    cfg.explore.episodes = 40;
    let (log, models) = explore_and_identify(&cfg, TaskKind::Shoot, 1).expect("identify");
    let mut group = c.benchmark_group("episode");
    group.throughput(Throughput::Elements(STEPS));

    let mut env = Task::new(cfg.soccer.clone(), TaskConfig::of(TaskKind::Shoot), 1).expect("task");
    group.bench_function("task_step", |b| {
        let mut seed = 0;
        b.iter(|| {
            env.reset(seed).expect("reset");
            seed += 1;
            for k in 0..STEPS {
                let a = Action::ALL[(k as usize / 4) % Action::COUNT];
                if env.step(a).expect("step").done() {
                    env.reset(seed).expect("reset");
                    seed += 1;
                }
            }
            black_box(env.features().ball[0])
        });
    });

    // The default learner on both state kinds, and the paper's Q-learning on the CVA states.
    for (state, sarsa) in
        [(StateKind::Current, true), (StateKind::Cva, true), (StateKind::Cva, false)]
    {
        let mut learn = LearnConfig::default();
        learn.q.sarsa = sarsa;
        let mut builder =
            StateBuilder::new(state, TaskKind::Shoot, &models, learn.max_state_dims, 0)
                .coasting(learn.coast_steps)
                .holding(learn.hold_steps);
        let rows = builder.replay(&log).expect("replay");
        let mut learner =
            make_learner(&learn, TaskKind::Shoot, &rows, &builder.blocks(), 1).expect("learner");
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let name = if sarsa { state.name().to_string() } else { format!("{}_q", state.name()) };
        group.bench_function(format!("learning_step_{name}"), |b| {
            let mut seed = 1000;
            b.iter(|| {
                env.reset(seed).expect("reset");
                seed += 1;
                builder.reset();
                let mut x = builder.push(&[0.0, 0.0], env.features()).expect("push").to_vec();
                let mut a = learner.act(&x, &mut rng).expect("act");
                for _ in 0..STEPS {
                    let action = Action::ALL[a];
                    let t = env.step(action).expect("step");
                    let mut next = builder.push(&action.input(), env.features()).expect("push");
                    // As in training: Sarsa chooses the next action before its update,
                    // Q-learning after.
                    a = if sarsa {
                        let b = learner.act(next, &mut rng).expect("act");
                        let bootstrap = (!t.done()).then_some((next, b));
                        learner.update_sarsa(&x, a, t.reward, bootstrap).expect("update");
                        b
                    } else {
                        let bootstrap = (!t.done()).then_some(next);
                        learner.update(&x, a, t.reward, bootstrap).expect("update");
                        learner.act(next, &mut rng).expect("act")
                    };
                    if t.done() {
                        learner.end_episode();
                        env.reset(seed).expect("reset");
                        seed += 1;
                        builder.reset();
                        next = builder.push(&[0.0, 0.0], env.features()).expect("push");
                        a = learner.act(next, &mut rng).expect("act");
                    }
                    x.clear();
                    x.extend_from_slice(next);
                }
                black_box(x[0])
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
