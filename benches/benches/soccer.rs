//! A whole world step as the robots live it: physics, then both robots' cameras render and their
//! vision extracts the features (the Python `World.step` path), and a learner's step (physics and
//! one camera).

use std::hint::black_box;

#[path = "shared/actions.rs"]
mod actions;
use actions::held_random_actions;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use cvasoccer_sim::perception::{Soccer, SoccerConfig, Viewers};

fn bench_soccer(c: &mut Criterion) {
    let mut group = c.benchmark_group("soccer_step");
    group.throughput(Throughput::Elements(1));
    let script = held_random_actions(600, 2, 0, 3..=15);
    for (name, viewers) in [("both_cameras", Viewers::All), ("learner_camera", Viewers::Only(0))] {
        let mut soccer = Soccer::new(SoccerConfig::default(), 0).expect("default config is valid");
        let mut k = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                if k == script.len() {
                    soccer.reset(0).expect("reset");
                    k = 0;
                }
                let events = soccer.step(script[k], viewers).expect("step");
                k += 1;
                black_box((events, soccer.features(0).map(|f| f.ball[0])))
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench_soccer);
criterion_main!(benches);
