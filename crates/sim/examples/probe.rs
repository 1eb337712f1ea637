//! Quick probes of the tasks and the learning pipeline, for tuning and diagnosis.
//!
//! ```text
//! cargo run --release -p cvasoccer-sim --example probe -- shoot 3000   # or pass; episodes
//! cargo run --release -p cvasoccer-sim --example probe -- ceiling      # scripted-policy ceilings
//! cargo run --release -p cvasoccer-sim --example probe -- ident        # identification variants
//! cargo run --release -p cvasoccer-sim --example probe -- rewrite DIR  # report from results.json
//! ```
//! Learning settings come from environment variables: K (k-means codewords, 0 for tiles), KB/KG
//! (per-object codewords), BINS/LEAD (quantile bins on the leading dims), ALPHA, LAMBDA, GAMMA, Q0, EPS, DIMS, REP (action repeat), HOLD,
//! MAXHOLD, MAXLAG, EVAL, SEED; the ceiling probe takes N, KA0/KA1, KS0/KS1, CA0/CA1, WEAK.
use cvasoccer_sim::agents::*;
use cvasoccer_sim::experiment::*;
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
        Some("ident") => ident(),
        Some("rewrite") => {
            // Rewrites the report files of a finished reproduction from its results.json.
            let dir = std::path::PathBuf::from(args.get(2).map_or("results", String::as_str));
            let text = std::fs::read_to_string(dir.join("results.json")).unwrap();
            let report: cvasoccer_sim::experiment::report::Report =
                serde_json::from_str(&text).unwrap();
            cvasoccer_sim::experiment::report::write_report(&report, &dir).unwrap();
        }
        _ => learn(&args),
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
    cfg.learn.episodes = episodes;
    cfg.learn.eval_trials = envf("EVAL", 300.0) as usize;
    cfg.learn.q.alpha = envf("ALPHA", cfg.learn.q.alpha);
    cfg.learn.q.lambda = envf("LAMBDA", cfg.learn.q.lambda);
    cfg.learn.q.gamma = envf("GAMMA", cfg.learn.q.gamma);
    cfg.learn.q.initial_q = envf("Q0", cfg.learn.q.initial_q);
    cfg.learn.q.epsilon_start = envf("EPS", cfg.learn.q.epsilon_start);
    cfg.learn.q.epsilon_decay_episodes = (episodes as f64 * 0.7) as usize;
    cfg.learn.action_repeat = envf("REP", cfg.learn.action_repeat as f64) as u32;
    cfg.learn.max_state_dims = envf("DIMS", cfg.learn.max_state_dims as f64) as usize;
    let k = envf("K", 200.0) as usize;
    let kb = envf("KB", 0.0) as usize;
    let bins = envf("BINS", 0.0) as usize;
    if bins > 0 {
        let lead = envf("LEAD", 0.0) as usize;
        cfg.learn.quantizer = QuantizerKind::Bins(cvasoccer_core::rl::BinConfig {
            bins_per_dim: bins,
            leading_dims: (lead > 0).then_some(lead),
        });
    } else if kb > 0 {
        cfg.learn.quantizer =
            QuantizerKind::PerObject(cvasoccer_sim::experiment::quantize::ObjectKMeansConfig {
                k: vec![kb, envf("KG", 5.0) as usize],
                max_iter: 50,
            });
    } else if k > 0 {
        cfg.learn.quantizer = QuantizerKind::KMeans(cvasoccer_core::rl::KMeansConfig {
            k,
            max_iter: 50,
            leading_dims: None,
        });
    } else {
        cfg.learn.quantizer = QuantizerKind::Tiles(cvasoccer_core::rl::TileConfig::default());
    }
    cfg.search.max_lag = envf("MAXLAG", cfg.search.max_lag as f64) as usize;
    cfg.learn.hold_until_state_changes = envf("HOLD", 1.0) > 0.0;
    cfg.learn.max_hold = envf("MAXHOLD", cfg.learn.max_hold as f64) as u32;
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
        let robot = env.soccer().config().world.robot.clone();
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
                let f = e.features();
                if !f.ball_visible {
                    return if wait { Action::Stop } else { Action::Forward };
                }
                let cx = f.ball[0];
                if cx < 65.0 {
                    Action::ForwardLeft
                } else if cx > 95.0 {
                    Action::ForwardRight
                } else {
                    Action::Forward
                }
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
