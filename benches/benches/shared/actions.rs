//! Action scripts shared by the world benchmarks (included with `#[path]`).

use cvasoccer_sim::robot::Action;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Held random actions for both robots: each robot draws an action from
/// `Action::ALL[first..]` and holds it for a number of steps drawn from `hold`; `len` steps,
/// seeded.
pub fn held_random_actions(
    len: usize,
    seed: u64,
    first: usize,
    hold: std::ops::RangeInclusive<u32>,
) -> Vec<[Action; 2]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut current = [Action::Forward; 2];
    let mut left = [0u32; 2];
    (0..len)
        .map(|_| {
            for i in 0..2 {
                if left[i] == 0 {
                    current[i] = Action::ALL[rng.random_range(first..Action::COUNT)];
                    left[i] = rng.random_range(hold.clone());
                }
                left[i] -= 1;
            }
            current
        })
        .collect()
}
