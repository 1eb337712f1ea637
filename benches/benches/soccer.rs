//! A whole world step as the robots live it: physics, then both robots' cameras render and their
//! vision extracts the features (the Python `World.step` path), and a learner's step (physics and
//! one camera).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use cvasoccer_sim::perception::{Soccer, SoccerConfig, Viewers};
use cvasoccer_sim::robot::Action;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Held random driving actions for both robots, reset every `len` steps.
fn actions(len: usize) -> Vec<[Action; 2]> {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut current = [Action::Forward; 2];
    let mut left = [0u32; 2];
    (0..len)
        .map(|_| {
            for i in 0..2 {
                if left[i] == 0 {
                    current[i] = Action::ALL[rng.random_range(0..Action::COUNT)];
                    left[i] = rng.random_range(3..=15);
                }
                left[i] -= 1;
            }
            current
        })
        .collect()
}

fn bench_soccer(c: &mut Criterion) {
    let mut group = c.benchmark_group("soccer_step");
    group.throughput(Throughput::Elements(1));
    let script = actions(600);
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
