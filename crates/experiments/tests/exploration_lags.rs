//! The goal's lag depends on how long the exploration holds its random actions.
//!
//! The goal is still: its image moves only with the observer's own actions. While an action is
//! held, the goal's last image displacement predicts the next one, which a second lag lets a
//! linear model use; when actions change at every step, one lag is nearly all there is.

use cvasoccer_core::order::{LagRule, SearchParams, identify};
use cvasoccer_experiments::{ExploreConfig, MIN_SEGMENT, Object, RunConfig, explore};
use cvasoccer_sim::task::{TaskConfig, TaskKind};

/// log|R̂| at l = 1 minus at l = 2 (per output, at each lag's best order) for the goal and the
/// ball, and the lags chosen by the experiments' rule.
fn second_lag_gain(hold: [u32; 2]) -> ([f64; 2], [usize; 2]) {
    let run = RunConfig::default();
    let explore_config = ExploreConfig { episodes: 40, hold };
    let log = explore(&run.soccer, &TaskConfig::of(TaskKind::Shoot), &explore_config, 11).unwrap();
    let search = SearchParams { max_lag: 3, lag_rule: LagRule::Parsimonious, ..run.search };
    let mut gains = [0.0; 2];
    let mut lags = [0; 2];
    for (k, object) in [Object::Goal, Object::Ball].into_iter().enumerate() {
        let data = log.io_data(object, MIN_SEGMENT).unwrap();
        let id = identify(&data, &search).unwrap();
        let best = |l: usize| {
            id.table
                .iter()
                .filter(|r| r.lag == l)
                .min_by(|a, b| a.criterion.total_cmp(&b.criterion))
                .unwrap()
                .log_det_r
        };
        gains[k] = (best(1) - best(2)) / id.model.n_outputs() as f64;
        lags[k] = id.search_lag;
    }
    (gains, lags)
}

#[test]
fn held_actions_give_the_goal_a_second_lag_and_short_ones_do_not() {
    let (short, short_lags) = second_lag_gain([1, 1]);
    let (long, long_lags) = second_lag_gain([6, 6]);
    // The goal gains about twice as much from a second lag when actions are held.
    assert!(long[0] > 1.5 * short[0], "goal gain per output: held 1 {short:?}, held 6 {long:?}");
    assert_eq!((short_lags[0], long_lags[0]), (1, 2), "goal lags (held 1, held 6)");
    // The ball rolls on its own: it takes the second lag either way.
    assert_eq!((short_lags[1], long_lags[1]), (2, 2), "ball lags (held 1, held 6)");
}
