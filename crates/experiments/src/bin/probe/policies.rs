//! Scripted-policy ceilings and tabular learners on hand-made states.

use super::*;

pub(crate) fn run_policy(
    env: &mut Task,
    seed: u64,
    mut policy: impl FnMut(&Task, u32) -> Action,
) -> Result<Outcome> {
    env.reset(seed)?;
    loop {
        let a = policy(env, env.steps());
        if let Some(o) = env.step(a)?.outcome {
            return Ok(o);
        }
    }
}

/// 1 if `policy` scores from start `seed`, else 0.
pub(crate) fn score(
    env: &mut Task,
    seed: u64,
    policy: impl FnMut(&Task, u32) -> Action,
) -> Result<usize> {
    Ok(usize::from(run_policy(env, seed, policy)? == Outcome::Success))
}

/// Drives at the ball by its current image x (forward, turning when it is off centre by more
/// than 15 px); `out_of_view` while the ball is not seen.
pub(crate) fn image_steer(e: &Task, out_of_view: Action) -> Action {
    let f = e.features();
    if !f.ball_visible {
        return out_of_view;
    }
    let cx = f.ball[0];
    if cx < 65.0 {
        Action::ForwardLeft
    } else if cx > 95.0 {
        Action::ForwardRight
    } else {
        Action::Forward
    }
}

pub(crate) fn ceiling(a: &CeilingArgs) -> Result<()> {
    let n = a.n;
    let kind = TaskKind::Shoot;
    let mut tc = a.task.shooting();
    tc.weak_kick_fraction = a.task.weak.unwrap_or(0.0);
    let mut env = Task::new(SoccerConfig::default(), tc, 0)?;
    let robot = env.soccer().config().world.robots[env.learner()].clone();
    let mut agent = MoveToBall::new(robot);
    let mut rw = RandomActions::new(3);
    let (mut mtb, mut rnd, mut fwd, mut stop, mut best_wait) = (0, 0, 0, 0, 0);
    let mut vis = (0usize, 0usize);
    let (mut img_wait, mut img_go) = (0, 0);
    for i in 0..n {
        let s = 1000 + i;
        mtb +=
            score(&mut env, s, |e, _| agent.act(&AgentView::of(e.soccer().world(), e.learner())))?;
        rnd += score(&mut env, s, |e, _| rw.act(&AgentView::of(e.soccer().world(), e.learner())))?;
        fwd += score(&mut env, s, |_, _| Action::Forward)?;
        stop += score(&mut env, s, |e, _| {
            vis.0 += 1;
            vis.1 += usize::from(e.features().ball_visible);
            Action::Stop
        })?;
        let mut any = false;
        for k in (0..60).step_by(3) {
            if score(&mut env, s, |_, t| if t < k { Action::Stop } else { Action::Forward })? > 0 {
                any = true;
                break;
            }
        }
        best_wait += usize::from(any);
        let img = |e: &Task, wait: bool| {
            image_steer(e, if wait { Action::Stop } else { Action::Forward })
        };
        img_wait += score(&mut env, s, |e, _| img(e, true))?;
        img_go += score(&mut env, s, |e, _| img(e, false))?;
        env.reset(s)?;
        vis.0 += 1;
        vis.1 += usize::from(env.features().ball_visible);
    }
    println!(
        "{kind:?} n={n}: move-to-ball {mtb} random {rnd} forward {fwd} stop {stop} best-wait-then-forward {best_wait} image-steer(wait) {img_wait} image-steer(go) {img_go}  ball visible at start {:.2}",
        vis.1 as f64 / vis.0 as f64
    );
    Ok(())
}

/// Ceilings of launch-timing policies: position-only thresholds vs velocity-aware timing.
pub(crate) fn ceiling2(a: &CeilingArgs) -> Result<()> {
    let n = a.n;
    let mut env = Task::new(SoccerConfig::default(), a.task.shooting(), 0)?;
    let steer = |e: &Task| image_steer(e, Action::Forward);
    let count = |env: &mut Task, p: &mut dyn FnMut(&Task, &mut bool) -> Action| -> Result<usize> {
        let mut wins = 0;
        for i in 0..n {
            let mut launched = false;
            wins += score(env, 1000 + i, |e, _| p(e, &mut launched))?;
        }
        Ok(wins)
    };
    let fwd = count(&mut env, &mut |_, _| Action::Forward)?;
    let pursuit = count(&mut env, &mut |e, _| steer(e))?;
    let wait_pursuit = count(&mut env, &mut |e, _| {
        if e.features().ball_visible { steer(e) } else { Action::Stop }
    })?;
    let mut pos_best = (0, 0.0);
    for t in [5.0f32, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 80.0] {
        let s = count(&mut env, &mut |e, l| {
            let f = e.features();
            if !*l && f.ball_visible && (f.ball[0] - 80.0).abs() < t {
                *l = true;
            }
            if *l { steer(e) } else { Action::Stop }
        })?;
        if s > pos_best.0 {
            pos_best = (s, t);
        }
    }
    let mut vel_best = (0, 0.0);
    for tau in [-0.3f32, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.5] {
        let s = count(&mut env, &mut |e, l| {
            let w = e.soccer().world();
            let p = w.robot_pose(e.learner());
            let [bx, by] = w.ball_position();
            let [vx, vy] = w.ball_velocity();
            let (c, sn) = (p.heading.cos(), p.heading.sin());
            let ys = -(bx - p.x) * sn + (by - p.y) * c;
            let vys = -vx * sn + vy * c;
            let xs = (bx - p.x) * c + (by - p.y) * sn;
            let vxs = vx * c + vy * sn;
            let tcross = if ys * vys < 0.0 {
                -ys / vys
            } else if ys.abs() < 0.1 {
                0.0
            } else {
                f32::INFINITY
            };
            let reach = ((xs + vxs * tcross.min(5.0)) - 0.3).max(0.0) / 0.5;
            let still = vx.hypot(vy) < 0.05;
            if !*l && (tcross <= reach + tau || still) {
                *l = true;
            }
            if *l { steer(e) } else { Action::Stop }
        })?;
        if s > vel_best.0 {
            vel_best = (s, tau);
        }
    }
    println!(
        "n={n} forward {fwd} pursuit {pursuit} wait+pursuit {wait_pursuit} position-launch {} (T={}) velocity-launch {} (tau={})",
        pos_best.0, pos_best.1, vel_best.0, vel_best.1
    );
    Ok(())
}

/// Tabular Q on hand-made states (ground truth or chosen image features), to separate what the
/// learner can do from what the state carries. Its episode loop is its own: the library's
/// ([`train`], [`evaluate`]) builds the learner's input with a [`StateBuilder`] from the
/// camera's features, and these states are read from the world.
pub(crate) fn oracle(a: &OracleArgs) -> Result<()> {
    use cvasoccer_core::rl::{
        BinQuantizer, KMeansQuantizer, Learner, TabularQ, argmax_with_random_ties,
    };
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    let which = a.state;
    let episodes = a.episodes as usize;
    let rep = a.repeat;
    let k = a.k;
    let last = std::cell::Cell::new((0.0f32, false, 0u32));
    let goal_bins = a.goal;
    let indexed = matches!(which, OracleState::Imgx | OracleState::Imgxv);
    let with_velocity = which == OracleState::Imgxv;
    let n_index: usize = (if with_velocity { 21 } else { 6 }) * if goal_bins { 3 } else { 1 };
    let state = |e: &Task| -> Vec<f64> {
        if indexed {
            let f = e.features();
            let (pcx, pvis, pt) = last.get();
            let t = e.steps();
            let bin5 = |cx: f32| ((cx / 32.0).floor().clamp(0.0, 4.0)) as usize;
            let mut idx = if !f.ball_visible {
                0
            } else if with_velocity && pvis && t > pt {
                let d = (f.ball[0] - pcx) / (t - pt) as f32;
                let b3 = if d < -1.5 {
                    0
                } else if d > 1.5 {
                    2
                } else {
                    1
                };
                1 + bin5(f.ball[0]) * 3 + b3
            } else if with_velocity {
                16 + bin5(f.ball[0])
            } else {
                1 + bin5(f.ball[0])
            };
            if t == 0 || t > pt {
                last.set((f.ball[0], f.ball_visible, t));
            }
            if goal_bins {
                let g = if !f.goal_visible {
                    1
                } else if f.goal[8] < 60.0 {
                    0
                } else if f.goal[8] > 100.0 {
                    2
                } else {
                    1
                };
                idx = idx * 3 + g;
            }
            return vec![idx as f64];
        }
        let w = e.soccer().world();
        let p = w.robot_pose(e.learner());
        let (c, s) = (p.heading.cos(), p.heading.sin());
        let rel = |x: f32, y: f32| ((x - p.x) * c + (y - p.y) * s, -(x - p.x) * s + (y - p.y) * c);
        let [bx, by] = w.ball_position();
        let [vx, vy] = w.ball_velocity();
        let (xs, ys) = rel(bx, by);
        let (vxs, vys) = (vx * c + vy * s, -vx * s + vy * c);
        let (gx, gy) = rel(2.0, 0.0);
        let f = e.features();
        let v = match which {
            OracleState::Gt => vec![xs, ys, vxs, vys, gy.atan2(gx)],
            OracleState::Gtpos => vec![xs, ys, gy.atan2(gx)],
            OracleState::Img1 => vec![f.ball[0], f32::from(u8::from(f.ball_visible))],
            OracleState::Img | OracleState::Imgx | OracleState::Imgxv => {
                vec![f.ball[0], f.ball[1], f32::from(u8::from(f.ball_visible)), f.goal[8]]
            }
        };
        v.into_iter().map(f64::from).collect()
    };
    let mut env = Task::new(SoccerConfig::default(), a.task.shooting(), 0)?;
    // Fitting rows from random exploration.
    let mut rw = RandomWalk::with_hold(5, 2, 8);
    let mut rows = Vec::new();
    for i in 0..150 {
        env.reset(900_000 + i)?;
        loop {
            rows.push(state(&env));
            let a = rw.act(&AgentView::of(env.soccer().world(), env.learner()));
            if env.step(a)?.done() {
                break;
            }
        }
    }
    if indexed {
        rows = (0..n_index).map(|i| vec![i as f64]).collect();
    }
    let bins = if indexed { n_index } else { a.bins };
    let seed = a.seed;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut q = LearnConfig::default().q;
    q.epsilon_decay_episodes = episodes * 7 / 10;
    set(&mut q.alpha, a.alpha);
    set(&mut q.lambda, a.lambda);
    set(&mut q.cut_traces, a.cut_traces);
    let mut learner: Box<dyn Learner> = if k > 0 {
        let qz = KMeansQuantizer::fit_rows(
            &KMeansConfig { k, max_iter: 50, leading_dims: None },
            &rows,
            &mut rng,
        )?;
        Box::new(TabularQ::new(qz, Action::COUNT, q)?)
    } else {
        let qz =
            BinQuantizer::fit_rows(&BinConfig { bins_per_dim: bins, leading_dims: None }, &rows)?;
        Box::new(TabularQ::new(qz, Action::COUNT, q)?)
    };
    let run = |env: &mut Task,
               learner: &mut Box<dyn Learner>,
               seed: u64,
               learn: bool,
               rng: &mut ChaCha8Rng|
     -> Result<bool> {
        env.reset(seed)?;
        let mut x = state(env);
        let mut chosen: Option<usize> = None;
        loop {
            let a = if let Some(a) = chosen.take() {
                a
            } else if learn {
                learner.act(&x, rng)?
            } else {
                let qv = learner.q_values(&x)?;
                let best = qv.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                argmax_with_random_ties(&qv, best, rng)
            };
            let action = Action::from_index(a).unwrap_or(Action::Stop);
            let mut r = 0.0;
            let mut out = None;
            for _ in 0..rep {
                let t = env.step(action)?;
                r += t.reward;
                if t.outcome.is_some() {
                    out = t.outcome;
                    break;
                }
            }
            let xn = state(env);
            if learn {
                let term = out.is_some_and(|o| o != Outcome::Timeout);
                let b = learner.learn_step(&x, a, r, (!term).then_some(xn.as_slice()), rng)?;
                chosen = b.filter(|_| out.is_none());
            }
            if let Some(o) = out {
                if learn {
                    learner.end_episode();
                }
                return Ok(o == Outcome::Success);
            }
            x = xn;
        }
    };
    let mut curve = Vec::new();
    let mut wins = 0;
    let block = episodes / 10;
    for e in 0..episodes {
        wins += usize::from(run(
            &mut env,
            &mut learner,
            (seed << 20 | 1 << 41) + e as u64,
            true,
            &mut rng,
        )?);
        if (e + 1) % block == 0 {
            curve.push(wins * 1000 / episodes);
            wins = 0;
        }
    }
    let mut ev = 0;
    for i in 0..300 {
        ev += usize::from(run(&mut env, &mut learner, 3 << 40 | i, false, &mut rng)?);
    }
    let name = which.to_possible_value().map_or_else(String::new, |v| v.get_name().to_owned());
    println!("{name} bins {bins} k {k}: greedy {:.3} curve {curve:?}", ev as f64 / 300.0);
    if indexed {
        for i in 0..n_index {
            let qv = learner.q_values(&[i as f64])?;
            let best = (0..qv.len()).max_by(|&a, &b| qv[a].total_cmp(&qv[b])).unwrap_or(0);
            println!(
                "  state {i}: {:?}  q {:?}",
                Action::from_index(best).unwrap_or(Action::Stop),
                qv.iter().map(|v| (v * 1000.0).round() / 1000.0).collect::<Vec<_>>()
            );
        }
    }
    Ok(())
}
