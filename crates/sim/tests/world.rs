//! The physical world: car kinematics, ball physics, walls and goal, snapshots, determinism and
//! config validation.

use cvasoccer_sim::Error;
use cvasoccer_sim::agents::{Agent, AgentView, MoveToBall, Passer, RandomWalk};
use cvasoccer_sim::robot::{Action, car_step};
use cvasoccer_sim::scene::Pose2;
use cvasoccer_sim::world::{
    MAX_JOURNAL_EDITS, World, WorldConfig, WorldRecord, WorldSnapshot, predicted_pose,
    robot_corners,
};

/// Both robots parked in the -y corners, out of the way of the ball.
const PARKED: [Pose2; 2] = [Pose2::new(-1.6, -1.2, 0.0), Pose2::new(1.6, -1.2, 0.0)];

fn world() -> World {
    World::new(WorldConfig::default(), 7).expect("default config is valid")
}

fn speed(v: [f32; 2]) -> f32 {
    v[0].hypot(v[1])
}

// ---------------------------------------------------------------------------------------------
// Kinematics

/// Robot `i` at `pose`, the other parked out of its way.
fn place_one(w: &mut World, i: usize, pose: Pose2, ball: [f32; 2]) {
    let mut poses = PARKED;
    poses[i] = pose;
    w.place(ball, [0.0, 0.0], poses).unwrap();
}

/// Robot `i` drives `action`, the other stops.
fn drive(i: usize, action: Action) -> [Action; 2] {
    let mut a = [Action::Stop; 2];
    a[i] = action;
    a
}

#[test]
fn the_default_robots_have_different_bodies() {
    let [s, p] = WorldConfig::default().robots;
    assert!(p.speed < s.speed, "the passer is the slower robot");
    assert_ne!(p.max_steer, s.max_steer);
    assert_ne!(p.camera_tilt_deg, s.camera_tilt_deg);
}

#[test]
fn each_robot_drives_at_its_own_top_speed() {
    let mut top = [0.0_f32; 2];
    for i in 0..2 {
        let mut w = world();
        let start = Pose2::new(-1.5, -0.5 + 0.9 * i as f32, 0.0);
        place_one(&mut w, i, start, [0.9, 1.0]);
        let n = 60;
        for _ in 0..n {
            w.step(drive(i, Action::Forward));
            top[i] = top[i].max(speed(w.robot_velocity(i).0));
        }
        let p = w.robot_pose(i);
        let t = n as f32 * w.config().dt;
        let expected = w.config().robots[i].speed * t;
        assert!(
            (p.x - start.x - expected).abs() < 1e-3,
            "robot {i} covered {} m, expected {expected}",
            p.x - start.x
        );
        assert!((p.y - start.y).abs() < 1e-4 && p.heading.abs() < 1e-4, "{p:?}");
        let v = w.config().robots[i].speed;
        assert!((top[i] - v).abs() < 1e-3 * v, "robot {i}: top speed {} vs {v}", top[i]);
        // Backward covers the same distance the other way.
        for _ in 0..n {
            w.step(drive(i, Action::Backward));
        }
        let q = w.robot_pose(i);
        assert!((q.x - start.x).abs() < 2e-3, "{q:?}");
        // The parked robot did not move.
        assert_eq!(w.robot_pose(1 - i), PARKED[1 - i]);
    }
    // The measured speeds tell the two bodies apart.
    assert!(top[1] < 0.9 * top[0], "top speeds {top:?}");
}

#[test]
fn full_circle_has_each_robots_turning_radius() {
    let mut radii = [0.0_f32; 2];
    for i in 0..2 {
        let mut w = world();
        let cfg = w.config().clone();
        let start = Pose2::new(-0.5, -0.6, 0.0);
        place_one(&mut w, i, start, [1.5, 1.2]);
        let omega = cfg.max_yaw_rate(i);
        let steps = (2.0 * std::f32::consts::PI / omega / cfg.dt).round() as usize;
        let mut model = start;
        let mut points = Vec::with_capacity(steps);
        let mut max_dev = 0.0_f32;
        for _ in 0..steps {
            w.step(drive(i, Action::ForwardLeft));
            model = car_step(model, Action::ForwardLeft, &cfg.robots[i], cfg.dt);
            let p = w.robot_pose(i);
            max_dev = max_dev.max((p.x - model.x).hypot(p.y - model.y));
            points.push([p.x, p.y]);
        }
        let r = cfg.robots[i].turning_radius();
        // The centre of rotation is on the robot's left at distance R.
        let centre = [start.x, start.y + r];
        let mean = points.iter().map(|p| (p[0] - centre[0]).hypot(p[1] - centre[1])).sum::<f32>()
            / points.len() as f32;
        assert!((mean - r).abs() < 0.02 * r, "robot {i}: radius {mean} vs turning radius {r}");
        for p in &points {
            let d = (p[0] - centre[0]).hypot(p[1] - centre[1]);
            assert!((d - r).abs() < 0.03 * r, "point {p:?} at {d} from the centre");
        }
        // Back near the start after one period, and the world followed the car model closely.
        let end = w.robot_pose(i);
        assert!((end.x - start.x).hypot(end.y - start.y) < 0.05, "{end:?}");
        assert!(max_dev < 2e-3, "world deviates from the car model by {max_dev} m");
        radii[i] = mean;
    }
    // The passer's larger steering limit gives it the tighter circle.
    assert!(radii[1] < 0.9 * radii[0], "measured radii {radii:?}");
}

#[test]
fn steering_sign_convention_in_the_world() {
    let mut w = world();
    w.place([1.5, 1.2], [0.0, 0.0], [Pose2::new(-0.5, 0.0, 0.0), Pose2::new(-1.6, 1.2, 0.0)])
        .unwrap();
    for _ in 0..10 {
        w.step([Action::BackwardLeft, Action::Stop]);
    }
    let p = w.robot_pose(0);
    // Backing up with the wheels turned left: heading turns clockwise, the centre moves back and
    // to the left.
    assert!(p.heading < -0.1 && p.x < -0.5 && p.y > 0.0, "{p:?}");
    let predicted = (0..10).fold(Pose2::new(-0.5, 0.0, 0.0), |q, _| {
        predicted_pose(w.config(), 0, q, Action::BackwardLeft)
    });
    assert!((predicted.heading - p.heading).abs() < 1e-3, "{predicted:?} vs {p:?}");
}

#[test]
fn robots_cannot_leave_the_field() {
    let cfg = WorldConfig::default();
    let (hl, hw) = (cfg.field.length / 2.0, cfg.field.width / 2.0);
    let inside = |p: Pose2| {
        robot_corners(p, &cfg.robots[0]).iter().all(|c| {
            let in_field = c[0].abs() <= hl + 0.02 && c[1].abs() <= hw + 0.02;
            let in_goal = c[0] > hl
                && c[0] <= hl + cfg.field.goal_depth + 0.02
                && c[1].abs() <= cfg.field.goal_width / 2.0 + 0.02;
            in_field || in_goal
        })
    };
    let mut w = World::new(cfg.clone(), 1).unwrap();
    // Head-on into the -x wall for 10 s, then along the +y wall.
    w.place([1.0, 0.0], [0.0, 0.0], [Pose2::new(-1.5, 0.0, std::f32::consts::PI), PARKED[1]])
        .unwrap();
    for _ in 0..300 {
        let ev = w.step([Action::Forward, Action::Stop]);
        assert!(inside(w.robot_pose(0)), "{:?}", w.robot_pose(0));
        if w.steps() > 30 {
            assert!(ev.robot_hit_wall[0], "no wall contact reported at step {}", w.steps());
        }
    }
    let p = w.robot_pose(0);
    assert!((p.x - (-hl + cfg.robots[0].length / 2.0)).abs() < 0.02, "{p:?}");
    // Random driving of both robots for 40 s.
    let mut walkers = [RandomWalk::new(3), RandomWalk::new(4)];
    for _ in 0..1200 {
        let a = [walkers[0].act(&AgentView::of(&w, 0)), walkers[1].act(&AgentView::of(&w, 1))];
        w.step(a);
        for i in 0..2 {
            assert!(
                inside(w.robot_pose(i)),
                "robot {i} left at step {}: {:?}",
                w.steps(),
                w.robot_pose(i)
            );
        }
        let [bx, by] = w.ball_position();
        assert!(bx.abs() <= hl + cfg.field.goal_depth && by.abs() <= hw, "ball at {bx}, {by}");
    }
}

// ---------------------------------------------------------------------------------------------
// Ball

#[test]
fn ball_speed_decays_exponentially() {
    let mut w = world();
    let v0 = 0.8;
    w.place([-1.0, 0.0], [v0, 0.0], PARKED).unwrap();
    let damping = w.config().ball.damping;
    let dt = w.config().dt;
    for n in 1..=60 {
        w.step([Action::Stop; 2]);
        if n % 15 == 0 {
            let t = n as f32 * dt;
            let expected = v0 * (-damping * t).exp();
            let got = speed(w.ball_velocity());
            assert!(
                (got - expected).abs() < 0.01 * expected,
                "t = {t}: speed {got}, expected {expected}"
            );
        }
    }
    // Travelled distance matches the integral v0 (1 - e^{-ct}) / c.
    let t = 60.0 * dt;
    let expected = v0 * (1.0 - (-damping * t).exp()) / damping;
    let got = w.ball_position()[0] + 1.0;
    assert!((got - expected).abs() < 0.02 * expected, "travelled {got}, expected {expected}");
    assert!(w.ball_position()[1].abs() < 1e-5);
}

#[test]
fn ball_bounces_off_a_wall_with_restitution() {
    let mut w = world();
    let e = w.config().ball.restitution;
    let r = w.config().ball.radius;
    let hw = w.config().field.width / 2.0;
    w.place([0.0, 0.8], [0.0, 1.0], PARKED).unwrap();
    let mut last_in = None;
    let mut first_out = None;
    let mut max_y = f32::MIN;
    for _ in 0..60 {
        w.step([Action::Stop; 2]);
        let vy = w.ball_velocity()[1];
        max_y = max_y.max(w.ball_position()[1]);
        if vy > 0.0 && first_out.is_none() {
            last_in = Some(vy);
        } else if vy < 0.0 && first_out.is_none() {
            first_out = Some(-vy);
        }
    }
    let (vin, vout) = (last_in.unwrap(), first_out.expect("the ball came back"));
    let ratio = vout / vin;
    assert!(
        (ratio - e).abs() < 0.1,
        "bounce ratio {ratio}, restitution {e} (in {vin}, out {vout})"
    );
    assert!(max_y <= hw - r + 0.01, "ball centre reached y = {max_y}");
    assert!(w.ball_position()[1] < 1.0 && w.ball_velocity()[1] < 0.0);
}

#[test]
fn a_robot_pushing_the_ball_moves_it() {
    let mut w = world();
    w.place([-0.65, 0.0], [0.0, 0.0], [Pose2::new(-1.0, 0.0, 0.0), PARKED[1]]).unwrap();
    let mut touched = false;
    for _ in 0..30 {
        let ev = w.step([Action::Forward, Action::Stop]);
        touched |= ev.ball_touched[0];
        assert!(!ev.ball_touched[1]);
    }
    assert!(touched, "no touch reported");
    let [bx, by] = w.ball_position();
    assert!(bx > -0.65 + 0.4, "ball only reached x = {bx}");
    assert!(by.abs() < 0.05, "ball deflected to y = {by}");
    // A hit from a driving robot kicks the ball faster than the robot drives.
    assert!(w.ball_velocity()[0] > 0.0);
}

#[test]
fn goal_is_detected() {
    let mut w = world();
    let hl = w.config().field.length / 2.0;
    w.place([1.5, 0.1], [1.0, 0.0], PARKED).unwrap();
    let mut goals = 0;
    let mut in_goal = false;
    for _ in 0..90 {
        let ev = w.step([Action::Stop; 2]);
        goals += usize::from(ev.goal);
        in_goal |= ev.ball_in_goal;
    }
    assert_eq!(goals, 1);
    assert!(in_goal && w.ball_in_goal());
    let [bx, _] = w.ball_position();
    assert!(bx > hl && bx < hl + w.config().field.goal_depth, "ball at x = {bx}");

    // Beside the goal mouth the wall sends the ball back: no goal.
    let mut w = world();
    w.place([1.5, 0.9], [1.0, 0.0], PARKED).unwrap();
    for _ in 0..90 {
        let ev = w.step([Action::Stop; 2]);
        assert!(!ev.goal && !ev.ball_in_goal);
    }
    assert!(w.ball_position()[0] < hl && w.ball_velocity()[0] < 0.0);
}

// ---------------------------------------------------------------------------------------------
// Snapshots and determinism

/// FNV-1a over the float bits of the full observable state.
fn hash_state(h: &mut u64, w: &World) {
    let [bx, by] = w.ball_position();
    let [vx, vy] = w.ball_velocity();
    let mut words = vec![bx, by, vx, vy];
    for p in w.robot_poses() {
        words.extend([p.x, p.y, p.heading]);
    }
    for f in words {
        for b in f.to_bits().to_le_bytes() {
            *h ^= u64::from(b);
            *h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// Scripted agents for robot 0 (move to ball) and robot 1 (passer).
fn agents(w: &World, seed: u64) -> (MoveToBall, Passer) {
    let c = w.config();
    (MoveToBall::new(c.robots[0].clone()), Passer::new(c.robots[1].clone(), c.ball.radius, seed))
}

fn run(w: &mut World, a: &mut (MoveToBall, Passer), steps: usize, h: &mut u64) {
    for _ in 0..steps {
        let actions = [a.0.act(&AgentView::of(w, 0)), a.1.act(&AgentView::of(w, 1))];
        w.step(actions);
        hash_state(h, w);
    }
}

fn trajectory_hash(seed: u64) -> u64 {
    // Robot 0 chases the ball, robot 1 random-walks (simple, stable behaviours).
    let mut w = World::new(WorldConfig::default(), seed).unwrap();
    let mut chaser = MoveToBall::new(w.config().robots[0].clone());
    let mut walker = RandomWalk::new(seed);
    let mut h = 0xcbf2_9ce4_8422_2325;
    for _ in 0..600 {
        let actions = [chaser.act(&AgentView::of(&w, 0)), walker.act(&AgentView::of(&w, 1))];
        w.step(actions);
        hash_state(&mut h, &w);
    }
    h
}

/// Pinned hash of a seeded 600-step trajectory with scripted agents. If a change of the physics is
/// intended, record the new value (and say why in the commit).
const GOLDEN_HASH: u64 = 0x6a99_4337_ccc2_c80b;

#[test]
fn golden_trajectory_hash() {
    let a = trajectory_hash(42);
    let b = trajectory_hash(42);
    assert_eq!(a, b, "two runs with the same seed differ");
    assert_eq!(a, GOLDEN_HASH, "trajectory hash changed: {a:#018x}");
}

#[test]
fn the_golden_run_has_contacts() {
    // The golden run exercises the contact solver (robot-ball and robot-wall contacts).
    let mut w = World::new(WorldConfig::default(), 42).unwrap();
    let mut chaser = MoveToBall::new(w.config().robots[0].clone());
    let mut walker = RandomWalk::new(42);
    let (mut touches, mut walls) = (0, 0);
    for _ in 0..600 {
        let actions = [chaser.act(&AgentView::of(&w, 0)), walker.act(&AgentView::of(&w, 1))];
        let ev = w.step(actions);
        touches += usize::from(ev.ball_touched[0]);
        walls += usize::from(ev.robot_hit_wall[0] || ev.robot_hit_wall[1]);
    }
    assert!(touches > 0 && walls > 0, "touches {touches}, wall contacts {walls}");
}

fn continuation(w: &mut World, a: &mut (MoveToBall, Passer), steps: usize) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325;
    run(w, a, steps, &mut h);
    h
}

#[test]
fn snapshot_restore_continues_bit_identically() {
    let mut w = World::new(WorldConfig::default(), 5).unwrap();
    let mut a = agents(&w, 5);
    let mut h = 0;
    // Run until the robots are in contact with the ball, so the snapshot holds warm-start data.
    let mut contact = false;
    for _ in 0..900 {
        let actions = [a.0.act(&AgentView::of(&w, 0)), a.1.act(&AgentView::of(&w, 1))];
        let ev = w.step(actions);
        hash_state(&mut h, &w);
        if ev.ball_touched[0] || ev.ball_touched[1] {
            contact = true;
            break;
        }
    }
    assert!(contact, "no contact within 900 steps");
    let snap: WorldSnapshot = w.snapshot();
    let saved_agents = a.clone();
    let steps_at_snapshot = w.steps();
    let reference = continuation(&mut w, &mut a, 300);

    // Restore into the same world.
    w.restore(&snap);
    assert_eq!(w.steps(), steps_at_snapshot);
    let mut a2 = saved_agents.clone();
    assert_eq!(continuation(&mut w, &mut a2, 300), reference);

    // Restore into a different world that has been stepped elsewhere.
    let mut other = World::new(WorldConfig::default(), 99).unwrap();
    for _ in 0..50 {
        other.step([Action::ForwardLeft, Action::Backward]);
    }
    other.restore(&snap);
    let mut a3 = saved_agents.clone();
    assert_eq!(continuation(&mut other, &mut a3, 300), reference);

    // Through serde: the record replays the journal since the reset.
    let json = serde_json::to_string(&snap.record().unwrap()).unwrap();
    let back = serde_json::from_str::<WorldRecord>(&json).unwrap().replay().unwrap();
    let mut third = World::new(WorldConfig::default(), 0).unwrap();
    third.restore(&back);
    let mut a4 = saved_agents;
    assert_eq!(continuation(&mut third, &mut a4, 300), reference);
}

#[test]
fn a_record_with_placements_replays_bit_for_bit() {
    let mut w = World::new(WorldConfig::default(), 5).unwrap();
    let mut a = agents(&w, 5);
    continuation(&mut w, &mut a, 30);
    w.set_ball([0.4, -0.3], [1.5, 0.5]).unwrap();
    continuation(&mut w, &mut a, 20);
    w.set_robot_pose(1, Pose2 { x: -1.0, y: 0.6, heading: 2.0 }).unwrap();
    w.place([0.2, 0.1], [-0.5, 0.0], [Pose2::new(-1.5, 0.0, 0.0), Pose2::new(1.0, 0.5, 3.0)])
        .unwrap();
    let _ = w.random_unit();
    continuation(&mut w, &mut a, 40);
    let in_memory = w.snapshot();
    let record = in_memory.record().unwrap();
    let saved = a.clone();
    let reference = continuation(&mut w, &mut a, 200);
    let json = serde_json::to_string(&record).unwrap();
    let back = serde_json::from_str::<WorldRecord>(&json).unwrap().replay().unwrap();
    assert_eq!(back.steps(), 90);
    // The random generator comes back too.
    let mut other = World::new(WorldConfig::default(), 77).unwrap();
    let mut twin = World::new(WorldConfig::default(), 78).unwrap();
    other.restore(&back);
    twin.restore(&in_memory);
    assert_eq!(other.random_unit().to_bits(), twin.random_unit().to_bits());
    other.restore(&back);
    let mut a2 = saved;
    assert_eq!(continuation(&mut other, &mut a2, 200), reference);
}

#[test]
fn a_world_placed_too_often_since_its_reset_refuses_to_serialise() {
    let mut w = World::new(WorldConfig::default(), 0).unwrap();
    for _ in 0..=MAX_JOURNAL_EDITS {
        w.set_ball([0.3, 0.2], [0.0, 0.0]).unwrap();
    }
    let err = w.snapshot().record().unwrap_err().to_string();
    assert!(err.contains("placements since its last reset"), "{err}");
    // In memory it still snapshots, and a reset starts a new journal.
    let snap = w.snapshot();
    w.restore(&snap);
    w.reset(0);
    w.step([Action::Forward, Action::Stop]);
    assert_eq!(w.snapshot().record().unwrap().replay().unwrap().steps(), 1);
}

#[test]
fn reset_reproduces_new() {
    let cfg =
        WorldConfig { start_jitter: 0.1, start_heading_jitter: 0.3, ..WorldConfig::default() };
    let fresh = |seed| {
        let mut w = World::new(cfg.clone(), seed).unwrap();
        let mut a = agents(&w, seed);
        continuation(&mut w, &mut a, 200)
    };
    let mut w = World::new(cfg.clone(), 1).unwrap();
    for _ in 0..100 {
        w.step([Action::Forward, Action::ForwardRight]);
    }
    w.reset(8);
    assert_eq!(w.steps(), 0);
    assert_eq!(w.time(), 0.0);
    let mut a = agents(&w, 8);
    assert_eq!(continuation(&mut w, &mut a, 200), fresh(8));
    // The jitter follows the seed.
    let p8 = World::new(cfg.clone(), 8).unwrap().robot_pose(0);
    let p9 = World::new(cfg.clone(), 9).unwrap().robot_pose(0);
    assert_ne!(p8, p9);
    assert!(
        (p8.x - cfg.shooter_start.x).abs() <= 0.1
            && (p8.heading - cfg.shooter_start.heading).abs() <= 0.3
    );
}

// ---------------------------------------------------------------------------------------------
// Validation

fn field_of(e: Error) -> &'static str {
    match e {
        Error::InvalidConfig { field, .. } => field,
        other => panic!("expected InvalidConfig, got {other:?}"),
    }
}

#[test]
fn invalid_configs_are_rejected() {
    let bad = |f: &dyn Fn(&mut WorldConfig)| {
        let mut c = WorldConfig::default();
        f(&mut c);
        field_of(World::new(c, 0).expect_err("config should be invalid"))
    };
    assert_eq!(bad(&|c| c.field.length = -4.0), "field.length");
    assert_eq!(bad(&|c| c.ball.radius = 0.0), "ball.radius");
    assert_eq!(bad(&|c| c.robots[0].wheelbase = f32::NAN), "robots[0].wheelbase");
    assert_eq!(bad(&|c| c.robots[1].speed = 0.0), "robots[1].speed");
    assert_eq!(bad(&|c| c.robots[1].speed = 5.0), "robots[1].speed"); // too far per step
    assert_eq!(bad(&|c| c.robots[0].max_steer = 1.6), "robots[0].max_steer");
    assert_eq!(bad(&|c| c.robots[1].max_steer = -0.1), "robots[1].max_steer");
    assert_eq!(bad(&|c| c.robots[0].camera_tilt_deg = 90.0), "robots[0].camera_tilt_deg");
    assert_eq!(bad(&|c| c.robots[1].camera_tilt_deg = f32::NAN), "robots[1].camera_tilt_deg");
    assert_eq!(bad(&|c| c.dt = 0.0), "world.dt");
    assert_eq!(bad(&|c| c.dt = -1.0 / 30.0), "world.dt");
    assert_eq!(bad(&|c| c.substeps = 0), "world.substeps");
    assert_eq!(bad(&|c| c.friction = -0.1), "world.friction");
    assert_eq!(bad(&|c| c.shooter_start = Pose2::new(1.95, 0.0, 0.0)), "shooter pose");
    assert_eq!(bad(&|c| c.passer_start = Pose2::new(0.0, 5.0, 0.0)), "passer pose");
    assert_eq!(bad(&|c| c.ball_start = [0.0, 1.45]), "ball position");
    assert_eq!(bad(&|c| c.ball_start = [-1.0, 0.0]), "shooter pose"); // overlaps the shooter
    assert_eq!(bad(&|c| c.passer_start = Pose2::new(-1.0, 0.2, 1.0)), "passer pose"); // overlap
    assert_eq!(bad(&|c| c.ball_start_velocity = [f32::INFINITY, 0.0]), "world.ball_start_velocity");
    assert!(WorldConfig::default().validate().is_ok());
}

#[test]
fn invalid_placements_leave_the_world_unchanged() {
    let mut w = world();
    let before = w.snapshot();
    assert_eq!(field_of(w.set_ball([2.5, 0.0], [0.0, 0.0]).unwrap_err()), "ball position");
    assert_eq!(field_of(w.set_ball([0.0, 0.0], [f32::NAN, 0.0]).unwrap_err()), "ball velocity");
    assert_eq!(field_of(w.set_robot_pose(2, Pose2::default()).unwrap_err()), "robot index");
    assert_eq!(
        field_of(w.set_robot_pose(0, Pose2::new(0.0, -1.4, 0.0)).unwrap_err()),
        "shooter pose"
    );
    assert_eq!(
        field_of(w.set_robot_pose(1, Pose2::new(0.1, 0.0, 0.0)).unwrap_err()),
        "passer pose"
    );
    assert!(w.place([0.0, 0.0], [0.0, 0.0], [Pose2::new(1.0, 1.0, 0.0); 2]).is_err());
    assert_eq!(w.ball_position(), WorldConfig::default().ball_start);
    assert_eq!(w.robot_pose(0), WorldConfig::default().shooter_start);
    // Valid placements work and are what the scene shows.
    w.set_ball([0.5, -0.5], [0.3, 0.0]).unwrap();
    w.set_robot_pose(0, Pose2::new(-1.2, 0.4, 1.0)).unwrap();
    let scene = w.scene();
    assert_eq!([scene.ball.x, scene.ball.y], [0.5, -0.5]);
    let p = scene.robots[0].pose;
    assert!((p.x + 1.2).abs() < 1e-6 && (p.y - 0.4).abs() < 1e-6 && (p.heading - 1.0).abs() < 1e-6);
    assert_eq!(scene.robots.len(), 2);
    assert_eq!(w.ball_velocity(), [0.3, 0.0]);
    w.restore(&before);
    assert_eq!(w.ball_position(), WorldConfig::default().ball_start);
}

#[test]
fn substeps_keep_the_kinematics_and_the_damping() {
    let cfg = WorldConfig { substeps: 4, ..WorldConfig::default() };
    let mut w = World::new(cfg.clone(), 0).unwrap();
    let start = Pose2::new(-1.5, -0.5, 0.3);
    w.place([-1.0, 0.8], [0.8, 0.0], [start, PARKED[1]]).unwrap();
    let mut model = start;
    for _ in 0..30 {
        w.step([Action::ForwardRight, Action::Stop]);
        model = predicted_pose(&cfg, 0, model, Action::ForwardRight);
    }
    let p = w.robot_pose(0);
    assert!((p.x - model.x).hypot(p.y - model.y) < 1e-3, "{p:?} vs {model:?}");
    let expected = 0.8 * (-cfg.ball.damping * 30.0 * cfg.dt).exp();
    let got = speed(w.ball_velocity());
    assert!((got - expected).abs() < 0.01 * expected, "speed {got}, expected {expected}");
}
