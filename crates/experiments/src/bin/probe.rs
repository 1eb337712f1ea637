//! Quick probes of the tasks and the learning pipeline, for tuning and diagnosis.
//!
//! ```text
//! cargo run --release -p cvasoccer-experiments --example probe -- shoot 3000   # or pass; episodes
//! cargo run --release -p cvasoccer-experiments --example probe -- ceiling      # scripted-policy ceilings
//! cargo run --release -p cvasoccer-experiments --example probe -- ceiling2     # image steering vs launch timing
//! cargo run --release -p cvasoccer-experiments --example probe -- oracle       # tabular Q on hand-made states
//! cargo run --release -p cvasoccer-experiments --example probe -- fails        # how greedy shooting episodes end
//! cargo run --release -p cvasoccer-experiments --example probe -- ident        # identification variants
//! cargo run --release -p cvasoccer-experiments --example probe -- rewrite DIR  # report from results.json
//! ```
//! Learning settings come from environment variables (unset: the defaults): K (k-means
//! codewords), TILES=1 (tile coding), AEND (final learning rate, 0: constant), KB/KG
//! (per-object codewords), BINS/LEAD (quantile bins on the leading dims), ALPHA, LAMBDA, GAMMA, Q0, EPS, DIMS, REP (action repeat), HOLD,
//! MAXHOLD, MAXLAG, LAGTOL, AICLAG=1, EVAL, SEED, CUT (0: keep traces over exploration), EVEPS (evaluation ε),
//! SARSA=1 (Sarsa(λ) instead of Q-learning), SEL/SELFROM/SELN (policy selection: every, from, validation trials; SEL=0 turns it off),
//! OB/OD (per-object bins and leading dims, comma-separated); the ceiling probes take N,
//! KA0/KA1, KS0/KS1, CA0/CA1, WEAK (and ceiling2 PD0/PD1, WS0/WS1, SD0/SD1, MAXSTEPS); the
//! oracle probe takes STATE (gt, gtpos, img1, img, imgx, imgxv), BINS, K, EPIS, REP, ALPHA,
//! LAMBDA, CUT; the fails probe SEED, N (evaluation trials), EPIS, CELLS=1 (only count the
//! quantiser's cells); the ident probe MAXLAG (the best criterion at
//! every lag up to it, instead of the noise and criterion variants).
use cvasoccer_experiments::*;
use cvasoccer_sim::agents::*;
use cvasoccer_sim::perception::SoccerConfig;
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::*;
use std::time::Instant;

fn envf(k: &str, d: f64) -> f64 {
    std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some("ceiling") => ceiling(),
        Some("ceiling2") => ceiling2(),
        Some("oracle") => oracle(),
        Some("table2") => table2_probe(&args),
        Some("fails") => fails(),
        Some("ident") => ident(),
        Some("rewrite") => {
            // Rewrites the report files of a finished reproduction from its results.json.
            let dir = std::path::PathBuf::from(args.get(2).map_or("results", String::as_str));
            let text = std::fs::read_to_string(dir.join("results.json")).unwrap();
            let report: cvasoccer_experiments::report::Report =
                serde_json::from_str(&text).unwrap();
            cvasoccer_experiments::report::write_report(&report, &dir).unwrap();
        }
        _ => learn(&args),
    }
}

/// The search settings of the environment variables over `s` (unset: left as they are):
/// MAXLAG, LAGTOL (the parsimonious rule's tolerance), AICLAG=1 (AIC's lag: `CommonSample`).
fn search_from_env(s: &mut cvasoccer_core::order::SearchParams) {
    s.max_lag = envf("MAXLAG", s.max_lag as f64) as usize;
    s.lag_tolerance = envf("LAGTOL", s.lag_tolerance);
    if std::env::var("AICLAG").is_ok() {
        s.lag_rule = cvasoccer_core::order::LagRule::CommonSample;
    }
}

/// The learning settings of the environment variables over `l` (unset: left as they are).
fn learning_from_env(l: &mut LearnConfig) {
    l.q.alpha = envf("ALPHA", l.q.alpha);
    let aend = envf("AEND", l.q.alpha_end.unwrap_or(-1.0));
    l.q.alpha_end = (aend > 0.0).then_some(aend);
    l.q.lambda = envf("LAMBDA", l.q.lambda);
    l.q.gamma = envf("GAMMA", l.q.gamma);
    l.q.cut_traces = envf("CUT", f64::from(u8::from(l.q.cut_traces))) > 0.0;
    l.q.sarsa = envf("SARSA", f64::from(u8::from(l.q.sarsa))) > 0.0;
    l.q.initial_q = envf("Q0", l.q.initial_q);
    l.q.epsilon_start = envf("EPS", l.q.epsilon_start);
    l.eval_epsilon = envf("EVEPS", l.eval_epsilon);
    l.action_repeat = envf("REP", f64::from(l.action_repeat)) as u32;
    l.max_state_dims = envf("DIMS", l.max_state_dims as f64) as usize;
    l.hold_until_state_changes =
        envf("HOLD", f64::from(u8::from(l.hold_until_state_changes))) > 0.0;
    l.max_hold = envf("MAXHOLD", f64::from(l.max_hold)) as u32;
    l.coast_steps = envf("COAST", f64::from(l.coast_steps)) as u32;
    l.hold_steps = envf("HOLDLAST", f64::from(l.hold_steps)) as u32;
    l.select_every = envf("SEL", l.select_every as f64) as usize;
    l.select_from = envf("SELFROM", l.select_from as f64) as usize;
    l.select_trials = envf("SELN", l.select_trials as f64) as usize;
    let k = envf("K", 0.0) as usize;
    let kb = envf("KB", 0.0) as usize;
    let bins = envf("BINS", 0.0) as usize;
    let ob: Vec<usize> = std::env::var("OB")
        .ok()
        .map(|v| v.split(',').map(|x| x.parse().unwrap()).collect())
        .unwrap_or_default();
    if !ob.is_empty() {
        let od: Vec<usize> =
            std::env::var("OD").unwrap().split(',').map(|x| x.parse().unwrap()).collect();
        l.quantizer = QuantizerKind::ObjectBins(cvasoccer_core::rl::objects::ObjectBinsConfig {
            bins: ob,
            dims: od,
        });
    } else if bins > 0 {
        let lead = envf("LEAD", 0.0) as usize;
        l.quantizer = QuantizerKind::Bins(cvasoccer_core::rl::BinConfig {
            bins_per_dim: bins,
            leading_dims: (lead > 0).then_some(lead),
        });
    } else if kb > 0 {
        l.quantizer = QuantizerKind::PerObject(cvasoccer_core::rl::objects::ObjectKMeansConfig {
            k: vec![kb, envf("KG", 5.0) as usize],
            max_iter: 50,
        });
    } else if k > 0 {
        l.quantizer = QuantizerKind::KMeans(cvasoccer_core::rl::KMeansConfig {
            k,
            max_iter: 50,
            leading_dims: None,
        });
    } else if envf("TILES", 0.0) > 0.0 {
        let d = cvasoccer_core::rl::TileConfig::default();
        l.quantizer = QuantizerKind::Tiles(cvasoccer_core::rl::TileConfig {
            n_tilings: envf("NT", d.n_tilings as f64) as usize,
            tiles_per_dim: envf("TPD", d.tiles_per_dim as f64) as usize,
            ..d
        });
    }
}

fn learn(args: &[String]) {
    let task = if args.get(1).map(|s| s.as_str()) == Some("pass") {
        TaskKind::Pass
    } else {
        TaskKind::Shoot
    };
    let episodes: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let mut cfg = RunConfig::default();
    cfg.learn = cfg.learn.with_episodes(episodes);
    cfg.shoot = task_from_env();
    cfg.learn.eval_trials = envf("EVAL", 300.0) as usize;
    learning_from_env(&mut cfg.learn);
    search_from_env(&mut cfg.search);
    let seed = envf("SEED", 1.0) as u64;
    let t = Instant::now();
    let (log, models) = explore_and_identify(&cfg, task, seed).unwrap();
    println!("explore+identify {:.2}s steps {}", t.elapsed().as_secs_f64(), log.n_steps());
    for (o, id) in &models.models {
        println!(
            "{:?} l={} n={} logdet={:.3} dropped={:?} cc={:?}",
            o,
            id.model.lag(),
            id.model.order(),
            id.model.log_det_r(),
            id.model.dropped_outputs(),
            &id.model.canonical_correlations()[..id.model.order().min(8)]
        );
    }
    for state in StateKind::ALL {
        let t = Instant::now();
        let r = learn_with(&cfg, task, state, seed, &log, &models, None).unwrap();
        println!(
            "{:?}: success {:.3} dim {} steps {} time {:.1}s curve {:?}",
            state,
            r.success_rate,
            r.input_dim,
            r.train.steps,
            t.elapsed().as_secs_f64(),
            r.train.curve.iter().map(|c| (c.1 * 100.0).round()).collect::<Vec<_>>()
        );
    }
}

fn run_policy(env: &mut Task, seed: u64, mut policy: impl FnMut(&Task, u32) -> Action) -> Outcome {
    env.reset(seed).unwrap();
    loop {
        let a = policy(env, env.steps());
        let t = env.step(a).unwrap();
        if let Some(o) = t.outcome {
            return o;
        }
    }
}

/// Drives at the ball by its current image x (forward, turning when it is off centre by more
/// than 15 px); `out_of_view` while the ball is not seen.
fn image_steer(e: &Task, out_of_view: Action) -> Action {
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

fn ceiling() {
    let n = envf("N", 100.0) as u64;
    for kind in [TaskKind::Shoot] {
        let mut tc = TaskConfig::of(kind);
        tc.kick_angle = [
            envf("KA0", tc.kick_angle[0] as f64) as f32,
            envf("KA1", tc.kick_angle[1] as f64) as f32,
        ];
        tc.kick_speed = [
            envf("KS0", tc.kick_speed[0] as f64) as f32,
            envf("KS1", tc.kick_speed[1] as f64) as f32,
        ];
        tc.cross_ahead = [
            envf("CA0", tc.cross_ahead[0] as f64) as f32,
            envf("CA1", tc.cross_ahead[1] as f64) as f32,
        ];
        tc.weak_kick_fraction = envf("WEAK", 0.0) as f32;
        let mut env = Task::new(SoccerConfig::default(), tc, 0).unwrap();
        let robot = env.soccer().config().world.robots[env.learner()].clone();
        let mut agent = MoveToBall::new(robot.clone());
        let mut rw = RandomActions::new(3);
        let (mut mtb, mut rnd, mut fwd, mut stop, mut best_wait) = (0, 0, 0, 0, 0);
        let mut vis = (0usize, 0usize);
        let (mut img_wait, mut img_go) = (0, 0);
        for i in 0..n {
            let s = 1000 + i;
            mtb += usize::from(
                run_policy(&mut env, s, |e, _| {
                    agent.act(&AgentView::of(e.soccer().world(), e.learner()))
                }) == Outcome::Success,
            );
            rnd += usize::from(
                run_policy(&mut env, s, |e, _| {
                    rw.act(&AgentView::of(e.soccer().world(), e.learner()))
                }) == Outcome::Success,
            );
            fwd += usize::from(run_policy(&mut env, s, |_, _| Action::Forward) == Outcome::Success);
            stop += usize::from(
                run_policy(&mut env, s, |e, _| {
                    vis.0 += 1;
                    vis.1 += usize::from(e.features().ball_visible);
                    Action::Stop
                }) == Outcome::Success,
            );
            let mut any = false;
            for k in (0..60).step_by(3) {
                if run_policy(
                    &mut env,
                    s,
                    |_, t| if t < k { Action::Stop } else { Action::Forward },
                ) == Outcome::Success
                {
                    any = true;
                    break;
                }
            }
            best_wait += usize::from(any);
            let img = |e: &Task, wait: bool| {
                image_steer(e, if wait { Action::Stop } else { Action::Forward })
            };
            img_wait +=
                usize::from(run_policy(&mut env, s, |e, _| img(e, true)) == Outcome::Success);
            img_go +=
                usize::from(run_policy(&mut env, s, |e, _| img(e, false)) == Outcome::Success);
            env.reset(s).unwrap();
            vis.0 += 1;
            vis.1 += usize::from(env.features().ball_visible);
        }
        println!(
            "{kind:?} n={n}: move-to-ball {mtb} random {rnd} forward {fwd} stop {stop} best-wait-then-forward {best_wait} image-steer(wait) {img_wait} image-steer(go) {img_go}  ball visible at start {:.2}",
            vis.1 as f64 / vis.0 as f64
        );
    }
}

fn ident() {
    use cvasoccer_core::order::{Criterion, LagRule, ParamCount};
    use cvasoccer_sim::camera::NoiseMode;
    if let Ok(v) = std::env::var("MAXLAG") {
        // The best criterion at each lag on the common sample, for the Table 1 objects.
        let mut cfg = RunConfig::default();
        cfg.search.max_lag = v.parse().unwrap();
        let mut tc = TaskConfig::of(TaskKind::Shoot);
        tc.feature_noise = envf("FNOISE", f64::from(tc.feature_noise)) as f32;
        cfg.search.lag_rule = if std::env::var("AICLAG").is_ok() {
            LagRule::CommonSample
        } else {
            LagRule::Parsimonious
        };
        cfg.search.lag_tolerance = envf("LAGTOL", cfg.search.lag_tolerance);
        let seed = envf("SEED", 7.0) as u64;
        let hold = &mut cfg.explore.hold;
        *hold =
            [envf("HOLD0", f64::from(hold[0])) as u32, envf("HOLD1", f64::from(hold[1])) as u32];
        let log = explore(&cfg.soccer, &tc, &cfg.explore, seed).unwrap();
        let m = identify_objects(&log, &[Object::Ball, Object::Goal], &cfg.search).unwrap();
        for (o, id) in &m.models {
            let per_lag: Vec<String> = (1..=cfg.search.max_lag)
                .filter_map(|l| {
                    let rows = id.table.iter().filter(|r| r.lag == l);
                    let best = rows.min_by(|a, b| a.criterion.total_cmp(&b.criterion))?;
                    Some(format!(
                        "l{l}: n{} ld {:.3} aic {:.0}",
                        best.order, best.log_det_r, best.criterion
                    ))
                })
                .collect();
            println!(
                "{} chosen l={} n={} (N_eff {})\n  {}",
                o.name(),
                id.model.lag(),
                id.model.order(),
                id.table.first().map_or(0, |r| r.n_eff),
                per_lag.join("\n  ")
            );
        }
        return;
    }
    for fnoise in [0.5f32, 1.0, 2.0] {
        for noise in [NoiseMode::Sim] {
            let mut cfg = RunConfig::default();
            cfg.soccer.camera.noise = noise;
            let mut tc = TaskConfig::of(TaskKind::Shoot);
            tc.feature_noise = fnoise;
            let log = explore(&cfg.soccer, &tc, &cfg.explore, 7).unwrap();
            for rule in [LagRule::CommonSample] {
                for crit in [Criterion::Aic] {
                    for pc in [ParamCount::Larimore, ParamCount::Full] {
                        let mut s = cfg.search.clone();
                        s.lag_rule = rule;
                        s.criterion = crit;
                        s.param_count = pc;
                        let m = identify_objects(&log, &[Object::Ball, Object::Goal], &s).unwrap();
                        let txt: Vec<String> = m
                            .models
                            .iter()
                            .map(|(o, id)| {
                                format!(
                                    "{} l={} n={} ld={:.2}",
                                    o.name(),
                                    id.model.lag(),
                                    id.model.order(),
                                    id.model.log_det_r()
                                )
                            })
                            .collect();
                        println!(
                            "{fnoise} {noise:?} {rule:?} {crit:?} {pc:?}: {}",
                            txt.join(" | ")
                        );
                    }
                }
            }
        }
    }
}

/// Ceilings of launch-timing policies: position-only thresholds vs velocity-aware timing.
fn ceiling2() {
    let n = envf("N", 100.0) as u64;
    let tc = task_from_env();
    let mut env = Task::new(SoccerConfig::default(), tc, 0).unwrap();
    let steer = |e: &Task| image_steer(e, Action::Forward);
    let count = |env: &mut Task, p: &mut dyn FnMut(&Task, &mut bool) -> Action| {
        (0..n)
            .filter(|i| {
                let mut launched = false;
                run_policy(env, 1000 + i, |e, _| p(e, &mut launched)) == Outcome::Success
            })
            .count()
    };
    let fwd = count(&mut env, &mut |_, _| Action::Forward);
    let pursuit = count(&mut env, &mut |e, _| steer(e));
    let wait_pursuit = count(&mut env, &mut |e, _| {
        if e.features().ball_visible { steer(e) } else { Action::Stop }
    });
    let mut pos_best = (0, 0.0);
    for t in [5.0f32, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 80.0] {
        let s = count(&mut env, &mut |e, l| {
            let f = e.features();
            if !*l && f.ball_visible && (f.ball[0] - 80.0).abs() < t {
                *l = true;
            }
            if *l { steer(e) } else { Action::Stop }
        });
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
        });
        if s > vel_best.0 {
            vel_best = (s, tau);
        }
    }
    println!(
        "n={n} forward {fwd} pursuit {pursuit} wait+pursuit {wait_pursuit} position-launch {} (T={}) velocity-launch {} (tau={})",
        pos_best.0, pos_best.1, vel_best.0, vel_best.1
    );
}

/// Tabular Q on hand-made states (ground truth or chosen image features), to separate what the
/// learner can do from what the state carries.
fn oracle() {
    use cvasoccer_core::rl::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    let which = std::env::var("STATE").unwrap_or_else(|_| "gt".into());
    let episodes = envf("EPIS", 3000.0) as usize;
    let rep = envf("REP", 6.0) as u32;
    let bins = envf("BINS", 5.0) as usize;
    let k = envf("K", 0.0) as usize;
    let last = std::cell::Cell::new((0.0f32, false, 0u32));
    let goal_bins = envf("GOAL", 0.0) > 0.0;
    let indexed = which.starts_with("imgx");
    let n_index: usize = (if which == "imgxv" { 21 } else { 6 }) * if goal_bins { 3 } else { 1 };
    let state = |e: &Task| -> Vec<f64> {
        if indexed {
            let f = e.features();
            let (pcx, pvis, pt) = last.get();
            let t = e.steps();
            let bin5 = |cx: f32| ((cx / 32.0).floor().clamp(0.0, 4.0)) as usize;
            let mut idx = if !f.ball_visible {
                0
            } else if which == "imgxv" && pvis && t > pt {
                let d = (f.ball[0] - pcx) / (t - pt) as f32;
                let b3 = if d < -1.5 {
                    0
                } else if d > 1.5 {
                    2
                } else {
                    1
                };
                1 + bin5(f.ball[0]) * 3 + b3
            } else if which == "imgxv" {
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
        let v = match which.as_str() {
            "gt" => vec![xs, ys, vxs, vys, gy.atan2(gx)],
            "gtpos" => vec![xs, ys, gy.atan2(gx)],
            "img1" => vec![f.ball[0], f32::from(u8::from(f.ball_visible))],
            "img" => vec![f.ball[0], f.ball[1], f32::from(u8::from(f.ball_visible)), f.goal[8]],
            _ => panic!("STATE"),
        };
        v.into_iter().map(f64::from).collect()
    };
    let tc = task_from_env();
    let mut env = Task::new(SoccerConfig::default(), tc, 0).unwrap();
    // Fitting rows from random exploration.
    let mut rw = RandomWalk::with_hold(5, 2, 8);
    let mut rows = Vec::new();
    for i in 0..150 {
        env.reset(900_000 + i).unwrap();
        loop {
            rows.push(state(&env));
            let a = rw.act(&AgentView::of(env.soccer().world(), env.learner()));
            if env.step(a).unwrap().done() {
                break;
            }
        }
    }
    if indexed {
        rows = (0..n_index).map(|i| vec![i as f64]).collect();
    }
    let bins = if indexed { n_index } else { bins };
    let seed = envf("SEED", 1.0) as u64;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut q = LearnConfig::default().q;
    q.epsilon_decay_episodes = episodes * 7 / 10;
    q.alpha = envf("ALPHA", q.alpha);
    q.lambda = envf("LAMBDA", q.lambda);
    q.cut_traces = envf("CUT", f64::from(u8::from(q.cut_traces))) > 0.0;
    let mut learner: Box<dyn Learner> = if k > 0 {
        let qz = KMeansQuantizer::fit_rows(
            &KMeansConfig { k, max_iter: 50, leading_dims: None },
            &rows,
            &mut rng,
        )
        .unwrap();
        Box::new(TabularQ::new(qz, 7, q).unwrap())
    } else {
        let qz =
            BinQuantizer::fit_rows(&BinConfig { bins_per_dim: bins, leading_dims: None }, &rows)
                .unwrap();
        Box::new(TabularQ::new(qz, 7, q).unwrap())
    };
    let run = |env: &mut Task,
               learner: &mut Box<dyn Learner>,
               seed: u64,
               learn: bool,
               rng: &mut ChaCha8Rng| {
        env.reset(seed).unwrap();
        let mut x = state(env);
        let sarsa = learn && learner.q_config().sarsa;
        let mut chosen: Option<usize> = None;
        loop {
            let a = if let Some(a) = chosen.take() {
                a
            } else if learn {
                learner.act(&x, rng).unwrap()
            } else {
                let qv = learner.q_values(&x).unwrap();
                let best = qv.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                argmax_with_random_ties(&qv, best, rng)
            };
            let action = Action::from_index(a).unwrap();
            let mut r = 0.0;
            let mut out = None;
            for _ in 0..rep {
                let t = env.step(action).unwrap();
                r += t.reward;
                if t.outcome.is_some() {
                    out = t.outcome;
                    break;
                }
            }
            let xn = state(env);
            if learn {
                let term = out.is_some_and(|o| o != Outcome::Timeout);
                if sarsa {
                    let b = if term { None } else { Some(learner.act(&xn, rng).unwrap()) };
                    learner.update_sarsa(&x, a, r, b.map(|b| (xn.as_slice(), b))).unwrap();
                    chosen = b.filter(|_| out.is_none());
                } else {
                    learner.update(&x, a, r, if term { None } else { Some(&xn) }).unwrap();
                }
            }
            if let Some(o) = out {
                if learn {
                    learner.end_episode();
                }
                return o == Outcome::Success;
            }
            x = xn;
        }
    };
    let mut curve = Vec::new();
    let mut wins = 0;
    for e in 0..episodes {
        wins += usize::from(run(
            &mut env,
            &mut learner,
            (seed << 20 | 1 << 41) + e as u64,
            true,
            &mut rng,
        ));
        if (e + 1) % (episodes / 10) == 0 {
            curve.push(wins * 1000 / episodes);
            wins = 0;
        }
    }
    let ev =
        (0..300).filter(|&i| run(&mut env, &mut learner, 3 << 40 | i, false, &mut rng)).count();
    println!("{which} bins {bins} k {k}: greedy {:.3} curve {curve:?}", ev as f64 / 300.0);
    if indexed {
        for i in 0..n_index {
            let qv = learner.q_values(&[i as f64]).unwrap();
            let best = (0..qv.len()).max_by(|&a, &b| qv[a].total_cmp(&qv[b])).unwrap();
            println!(
                "  state {i}: {:?}  q {:?}",
                Action::from_index(best).unwrap(),
                qv.iter().map(|v| (v * 1000.0).round() / 1000.0).collect::<Vec<_>>()
            );
        }
    }
}

/// The shooting task with the ranges overridden from the environment (KA0/KA1 kick angle, KS0/KS1
/// kick speed, CA0/CA1 crossing point ahead, PD0/PD1 passer distance, WS0/WS1 weak-kick shortfall,
/// SD0/SD1 shooter distance, WEAK weak-kick fraction, MAXSTEPS).
fn task_from_env() -> TaskConfig {
    let mut tc = TaskConfig::of(TaskKind::Shoot);
    let r2 = |a: &str, b: &str, d: [f32; 2]| {
        [envf(a, f64::from(d[0])) as f32, envf(b, f64::from(d[1])) as f32]
    };
    tc.kick_angle = r2("KA0", "KA1", tc.kick_angle);
    tc.kick_speed = r2("KS0", "KS1", tc.kick_speed);
    tc.cross_ahead = r2("CA0", "CA1", tc.cross_ahead);
    tc.passer_distance = r2("PD0", "PD1", tc.passer_distance);
    tc.weak_kick_short = r2("WS0", "WS1", tc.weak_kick_short);
    tc.shooter_distance = r2("SD0", "SD1", tc.shooter_distance);
    tc.max_steps = envf("MAXSTEPS", f64::from(tc.max_steps)) as u32;
    tc.weak_kick_fraction = envf("WEAK", f64::from(tc.weak_kick_fraction)) as f32;
    tc
}

/// Table 2 for one task over SEEDS seeds, with the learning settings of the environment.
fn table2_probe(args: &[String]) {
    use cvasoccer_experiments::tables::{Table2Config, table2};
    let task = if args.get(2).map(String::as_str) == Some("pass") {
        TaskKind::Pass
    } else {
        TaskKind::Shoot
    };
    let mut cfg = Table2Config { tasks: vec![task], ..Table2Config::default() };
    cfg.seeds = envf("SEEDS", 10.0) as usize;
    cfg.first_seed = envf("FIRST", 1.0) as u64;
    let episodes = envf("EPIS", cfg.run.learn.episodes as f64) as usize;
    cfg.run.learn = cfg.run.learn.clone().with_episodes(episodes);
    learning_from_env(&mut cfg.run.learn);
    cfg.run.shoot = task_from_env();
    search_from_env(&mut cfg.run.search);
    let t = Instant::now();
    let r = table2(&cfg, None, None).unwrap();
    for c in &r.cells {
        println!(
            "{:?} {:?}: {:.1} ± {:.1}  {:?}",
            c.task,
            c.state,
            c.mean * 100.0,
            c.std * 100.0,
            c.success.iter().map(|v| (v * 100.0).round()).collect::<Vec<_>>()
        );
        println!("    {}", outcome_line(&c.outcomes));
    }
    println!("{:.0} s", t.elapsed().as_secs_f64());
}

/// The outcome fractions of `o` in % on one line.
fn outcome_line(o: &Outcomes) -> String {
    let parts: Vec<String> =
        o.fractions().iter().map(|(k, f)| format!("{k} {:.1}", 100.0 * f)).collect();
    parts.join(", ")
}

/// How greedy shooting episodes end: success, and the failures split by whether the shooter
/// ever touched the ball; for the learned policies of both state kinds and the scripted
/// image-x steering, on the same evaluation starts.
fn fails() {
    let seed = envf("SEED", 1.0) as u64;
    let mut run = RunConfig::default();
    run.learn = run.learn.clone().with_episodes(envf("EPIS", run.learn.episodes as f64) as usize);
    run.learn.eval_trials = envf("N", run.learn.eval_trials as f64) as usize;
    learning_from_env(&mut run.learn);
    run.shoot = task_from_env();
    let task = TaskKind::Shoot;
    let (log, models) = explore_and_identify(&run, task, seed).unwrap();
    let tally = |name: &str, o: &Outcomes| {
        println!("{name:>8} ({} trials): {}", o.trials(), outcome_line(o))
    };
    for state in [StateKind::Current, StateKind::Cva] {
        if std::env::var("CELLS").is_ok() {
            let mut builder = StateBuilder::new(state, task, &models, run.learn.max_state_dims, 0)
                .coasting(run.learn.coast_steps)
                .holding(run.learn.hold_steps);
            let rows = builder.replay(&log).unwrap();
            let (_, key) = fit_learner(&run.learn, task, &rows, &builder.blocks(), seed).unwrap();
            println!("{state:?}: {} cells", key.map_or(0, |k| k.n_states()));
            continue;
        }
        // Table 2's run: the same training and the same evaluation episodes.
        let r = learn_with(&run, task, state, seed, &log, &models, None).unwrap();
        tally(&format!("{state:?}"), &r.outcomes);
    }
    // The scripted image-x steering on the same evaluation starts.
    let mut env = Task::new(run.soccer.clone(), run.task(task), seed).unwrap();
    let mut o = Outcomes::default();
    let first = evaluation_seed(seed);
    for i in 0..run.learn.eval_trials as u64 {
        env.reset(first.wrapping_add(i)).unwrap();
        let mut touched = false;
        let outcome = loop {
            let t = env.step(image_steer(&env, Action::Stop)).unwrap();
            touched |= t.events.ball_touched[env.learner()];
            if let Some(outcome) = t.outcome {
                break outcome;
            }
        };
        o.record(outcome, touched);
    }
    tally("image-x", &o);
}
