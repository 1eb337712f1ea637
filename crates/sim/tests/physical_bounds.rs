//! Every accepted config keeps the bodies inside the walls (field and goal box): the extremes of the bounds are
//! stepped with random held actions, and values just past them are refused naming the field.

use cvasoccer_sim::config::{MAX_BALL_SPEED, MAX_MASS, MIN_MASS};
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::world::{MAX_DT, MAX_SUBSTEPS, World, WorldConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The fastest speed `c` accepts for robot `i` (the travel bound of `WorldConfig::validate`).
fn fastest(c: &WorldConfig, i: usize) -> f32 {
    let r = &c.robots[i];
    let limit = 0.5 * (0.5 * r.width.min(r.length)).min(c.field.wall_thickness);
    0.999 * limit * c.substeps as f32 / c.dt
}

/// Steps `steps` times with random actions (changed now and then); returns the largest distance
/// any body centre got outside the walled area (negative: always inside).
fn worst_escape(config: WorldConfig, steps: usize, seed: u64) -> f32 {
    let mut world = World::new(config.clone(), seed).expect("valid config");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let hl = 0.5 * config.field.length;
    let mut actions = [Action::Forward; 2];
    let mut worst = f32::NEG_INFINITY;
    for t in 0..steps {
        if t % 5 == 0 && rng.random_bool(0.3) {
            actions[rng.random_range(0..2)] = Action::ALL[rng.random_range(0..Action::COUNT)];
        }
        world.step(actions);
        let outside = |x: f32, y: f32| config.field.outside(x, y);
        let [bx, by] = world.ball_position();
        assert!(bx.is_finite() && by.is_finite(), "step {t}: ball at ({bx}, {by})");
        worst = worst.max(outside(bx, by));
        for i in 0..2 {
            let p = world.robot_pose(i);
            assert!(p.x.is_finite() && p.y.is_finite(), "step {t}: robot {i} at {p:?}");
            worst = worst.max(outside(p.x, p.y));
        }
        if bx > hl {
            // A goal: start again from the nominal placement.
            world.reset(seed + t as u64);
        }
    }
    worst
}

#[test]
fn bodies_stay_in_the_field_at_the_extremes_of_every_bound() {
    let mut cases = Vec::new();
    for (dt, substeps) in [(MAX_DT, 1), (MAX_DT, MAX_SUBSTEPS), (1.0 / 30.0, 1)] {
        for (ball_mass, robot_mass) in [(MIN_MASS, MAX_MASS), (MAX_MASS, MIN_MASS)] {
            let mut c = WorldConfig { dt, substeps, ..WorldConfig::default() };
            c.ball.restitution = 1.0;
            c.ball.damping = 0.0;
            c.ball_angular_damping = 0.0;
            c.friction = 0.0;
            c.ball.mass = ball_mass;
            for i in 0..2 {
                c.robots[i].mass = robot_mass;
                c.robots[i].speed = fastest(&c, i);
            }
            c.ball_start_velocity = [0.8 * MAX_BALL_SPEED, 0.6 * MAX_BALL_SPEED];
            cases.push(c);
        }
    }
    for (i, c) in cases.into_iter().enumerate() {
        let steps = if c.substeps > 1 { 400 } else { 2500 };
        let worst = worst_escape(c.clone(), steps, 7 + i as u64);
        assert!(
            worst < 0.0,
            "case {i} (dt {}, substeps {}): a body {worst} m outside",
            c.dt,
            c.substeps
        );
    }
}

#[test]
fn values_past_the_bounds_are_refused_naming_the_field() {
    let base = WorldConfig::default();
    let mut cases: Vec<(WorldConfig, &str)> = Vec::new();
    let mut c = base.clone();
    c.dt = MAX_DT * 1.01;
    cases.push((c, "world.dt"));
    let mut c = base.clone();
    c.ball.restitution = 1.01;
    cases.push((c, "ball.restitution"));
    let mut c = base.clone();
    c.ball_start_velocity = [MAX_BALL_SPEED, 0.1];
    cases.push((c, "world.ball_start_velocity"));
    let mut c = base.clone();
    c.robots[0].speed = fastest(&base, 0) * 1.01 / 0.999;
    cases.push((c, "robots[0].speed"));
    let mut c = base.clone();
    c.robots[1].speed = fastest(&base, 1) * 1.01 / 0.999;
    cases.push((c, "robots[1].speed"));
    let mut c = base.clone();
    c.ball.mass = MAX_MASS * 2.0;
    cases.push((c, "ball.mass"));
    let mut c = base.clone();
    c.robots[1].mass = MIN_MASS / 2.0;
    cases.push((c, "robots[1].mass"));
    let mut c = base.clone();
    c.field.length = 1e6;
    cases.push((c, "field.length"));
    for (c, field) in cases {
        let err = c.validate().expect_err(field).to_string();
        assert!(err.contains(field), "{field}: {err}");
    }
    // The same bound holds when the ball is placed by hand.
    let mut world = World::new(base, 0).expect("valid config");
    let err = world.set_ball([0.0, 0.0], [0.0, MAX_BALL_SPEED * 1.1]).expect_err("too fast");
    assert!(err.to_string().contains("ball velocity"), "{err}");
}
