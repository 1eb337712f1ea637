//! Mutated world, camera, vision and task configs (numbers scaled, negated or nudged, wrong types,
//! extremes) never panic: each is refused with an error naming a setting, or builds a task whose
//! episodes step with finite features and every body inside the walls.

mod common;

use cvasoccer_sim::config::from_json_checked;
use cvasoccer_sim::perception::SoccerConfig;
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::{Task, TaskConfig, TaskKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

#[test]
fn mutated_configs_are_refused_or_step_inside_the_field() {
    let base = json!({
        "soccer": serde_json::to_value(SoccerConfig::default()).unwrap(),
        "shoot": serde_json::to_value(TaskConfig::of(TaskKind::Shoot)).unwrap(),
        "pass": serde_json::to_value(TaskConfig::of(TaskKind::Pass)).unwrap(),
    });
    let all = common::pointers(&base);
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    let cases = common::cases(10_000);
    let (mut built, mut refused) = (0, 0);
    for case in 0..cases {
        let v = common::mutated(&base, &all, &mut rng);
        let kind = if case % 2 == 0 { "shoot" } else { "pass" };
        let soccer = from_json_checked::<SoccerConfig>(&v["soccer"].to_string());
        let task = from_json_checked::<TaskConfig>(&v[kind].to_string());
        let (Ok(soccer), Ok(task)) = (soccer, task) else {
            refused += 1;
            continue;
        };
        let field = soccer.world.field.clone();
        let mut env = match Task::new(soccer, task, case as u64) {
            Ok(env) => env,
            Err(e) => {
                assert!(
                    e.to_string().contains('`'),
                    "case {case}: an error naming no setting: {e}"
                );
                refused += 1;
                continue;
            }
        };
        built += 1;
        for t in 0..12 {
            if env.is_done() {
                break;
            }
            let action = Action::ALL[rng.random_range(0..Action::COUNT)];
            env.step(action).unwrap_or_else(|e| panic!("case {case}, step {t}: {e}"));
            assert!(env.features().as_array().iter().all(|x| x.is_finite()), "case {case}");
            let world = env.soccer().world();
            let [bx, by] = world.ball_position();
            let poses = world.robot_poses();
            for (x, y) in [(bx, by), (poses[0].x, poses[0].y), (poses[1].x, poses[1].y)] {
                assert!(
                    x.is_finite() && y.is_finite() && field.outside(x, y) <= 0.0,
                    "case {case}"
                );
            }
        }
    }
    eprintln!("{cases} mutated configs: {built} built and stepped, {refused} refused");
    // Both outcomes occur often: the mutations reach past the parser.
    assert!(built > cases / 10 && refused > cases / 10, "{built} built, {refused} refused");
}
