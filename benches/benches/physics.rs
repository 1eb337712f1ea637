//! World stepping throughput: steps per second of the rapier2d soccer world with both robots
//! driving and the ball in play.

use std::hint::black_box;

#[path = "shared/actions.rs"]
mod actions;
use actions::held_random_actions;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use cvasoccer_sim::agents::{Agent, AgentView, MoveToBall};
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::world::{World, WorldConfig};

/// A fixed, seeded sequence of action pairs: each robot holds a random driving action (never
/// Stop) for 5-30 steps.
fn driving_actions(len: usize) -> Vec<[Action; 2]> {
    held_random_actions(len, 1, 1, 5..=30)
}

fn bench_world_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("world");
    group.throughput(Throughput::Elements(1));

    // Both robots random-walk (never stopping); the world is reset every 3000 steps (100 s).
    let actions = driving_actions(3000);
    let mut world = World::new(WorldConfig::default(), 0).expect("default config is valid");
    let mut k = 0;
    group.bench_function("step_random_driving", |b| {
        b.iter(|| {
            if k == actions.len() {
                world.reset(0);
                k = 0;
            }
            let ev = world.step(black_box(actions[k]));
            k += 1;
            black_box(ev)
        });
    });

    // Robot 0 chases the ball (frequent robot-ball contacts), robot 1 drives in circles.
    let mut world = World::new(WorldConfig::default(), 0).expect("default config is valid");
    let mut chaser = MoveToBall::new(world.config().robots[0].clone());
    let mut n = 0;
    group.bench_function("step_chasing_ball", |b| {
        b.iter(|| {
            if n == 3000 {
                world.reset(0);
                n = 0;
            }
            let a = chaser.act(&AgentView::of(&world, 0));
            n += 1;
            black_box(world.step([a, Action::ForwardLeft]))
        });
    });
    group.finish();
}

criterion_group!(benches, bench_world_step);
criterion_main!(benches);
