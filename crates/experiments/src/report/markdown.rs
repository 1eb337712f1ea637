//! REPORT.md: the tables beside the paper's and the explanations, filled from the run.

use super::*;

/// The Markdown of Fig. 6.
#[must_use]
pub fn fig6_markdown(f: &Fig6, c: &Fig6Config) -> String {
    let o = f.outcomes.fractions();
    let ended =
        o.iter().map(|(k, v)| format!("{k} {:.1} %", 100.0 * v)).collect::<Vec<_>>().join(", ");
    format!(
        "Both learners on {} (seed {}), together: the passer's (trained on passing) pushes the \
         resting ball, the shooter's (trained on shooting a ball kicked by the scripted passer) \
         shoots it. Over {} joint episodes the passer pushed the ball in {:.1} %, the shooter \
         touched it after that in {:.1} %, and it went into the goal in **{:.1} %** (from the \
         passer's push alone, the shooter not touching it, in {:.1} %; by the shooter with a ball \
         the passer never touched, in {:.1} %). Alone, in \
         their own tasks, the shooter scores {:.1} % and the passer passes {:.1} %. How the \
         joint episodes ended: {ended}. `fig6.gif` animates episode seed {} ({} steps): the top \
         view, with the shooter's camera above the passer's.\n",
        f.state.label(),
        c.seed,
        f.trials,
        f.passed,
        f.received,
        f.success,
        f.passer_scored,
        f.shooter_alone_scored,
        f.alone[0],
        f.alone[1],
        f.animated_seed,
        f.animated_steps
    ) + &fig6_pairs_markdown(f)
}

/// With more than one pair of learners, their joint success: mean ± std and per seed.
fn fig6_pairs_markdown(f: &Fig6) -> String {
    let (Some(first), Some(last)) = (f.pairs.first(), f.pairs.last()) else {
        return String::new();
    };
    if f.pairs.len() < 2 {
        return String::new();
    }
    let (mean, std) = f.success_spread();
    let per_seed =
        f.pairs.iter().map(|p| format!("{:.1}", p.success)).collect::<Vec<_>>().join(", ");
    let alone = |r: usize| f.pairs.iter().map(|p| p.alone[r]).sum::<f64>() / f.pairs.len() as f64;
    format!(
        "\nOver the {} pairs of seeds {}–{}: the joint success is **{mean:.1} ± {std:.1} %** (mean ± \
         std; per seed {per_seed}), the shooters alone {:.1} % and the passers alone {:.1} % on \
         average.\n",
        f.pairs.len(),
        first.seed,
        last.seed,
        alone(0),
        alone(1),
    )
}

/// The Markdown of the learners' speed curves: success (%) per grid point, one column per
/// learner.
#[must_use]
pub fn speed_curves_markdown(s: &SpeedCurves) -> String {
    let mut md = String::from("| kick speed (m/s) | ball hidden (steps) |");
    for c in &s.curves {
        let _ = write!(md, " {} |", c.state.name());
    }
    md.push_str("\n|---|---|");
    md.push_str(&"---|".repeat(s.curves.len()));
    md.push('\n');
    for (i, (gap, v)) in s.points.iter().enumerate() {
        let hidden = if gap[1] == [0, 0] {
            "—".to_owned()
        } else {
            format!("{}–{} from step {}–{}", gap[1][0], gap[1][1], gap[0][0], gap[0][1])
        };
        let _ = write!(md, "| {v:.2} | {hidden} |");
        for c in &s.curves {
            let _ = write!(md, " {:.1} |", c.success[i]);
        }
        md.push('\n');
    }
    md
}

/// The Markdown of the diagnostic: success (%) per kick speed, one column per policy and gap;
/// with more than one kick direction, each row led by its direction.
#[must_use]
pub fn diagnostic_markdown(d: &Diagnostic) -> String {
    let several = super::files::distinct_directions(d).len() > 1;
    let mut s = format!(
        "**Scripted shooters, success (%) over {} episodes per point (episode seeds from {})**\n\n",
        d.config.trials, d.config.first_seed
    );
    s.push_str(if several { "| kick angle (rad) |" } else { "|" });
    s.push_str(" kick speed (m/s) | visibility gap (start, length; steps) |");
    for p in &d.policies {
        let _ = write!(s, " {} |", p.name());
    }
    s.push_str(if several { "\n|---|---|---|" } else { "\n|---|---|" });
    s.push_str(&"---|".repeat(d.policies.len()));
    s.push('\n');
    for q in &d.points {
        let [[a, b], [c, e]] = q.gap;
        let gap =
            if [c, e] == [0, 0] { "none".to_owned() } else { format!("{a}–{b}, {c}–{e}") };
        if several {
            let [lo, hi] = q.kick_angle.unwrap_or_default();
            let _ = write!(s, "| {lo:.2}–{hi:.2} ");
        }
        let _ = write!(s, "| {:.2} ± {:.2} | {gap} |", q.speed, d.config.spread);
        for v in &q.success {
            let _ = write!(s, " {v:.1} |");
        }
        s.push('\n');
    }
    s
}

pub(crate) fn model_table(title: &str, rows: &[ModelRow], paper: &[PaperRow]) -> String {
    let mut s = format!("**{title}**\n\n");
    s.push_str("| agent | l | n | log\\|R̂\\| (standardised) | log\\|R̂\\| (pixels) | AIC | l at min AIC | paper l | paper n | paper log\\|R\\| | paper AIC |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (i, r) in rows.iter().enumerate() {
        let p = paper.get(i);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.3} | {:.3} | {:.0} | {} | {} | {} | {} | {} |",
            r.agent,
            r.lag,
            r.order,
            r.log_det_r,
            r.log_det_r_pixels,
            r.aic,
            r.min_criterion_lag,
            p.map_or("–".into(), |p| p.lag.to_string()),
            p.map_or("–".into(), |p| p.order.to_string()),
            p.map_or("–".into(), |p| format!("{:.3}", p.log_det_r)),
            p.map_or("–".into(), |p| format!("{:.0}", p.aic)),
        );
    }
    s
}

/// The spread over seeds of a table's rows: the chosen lags counted, the orders' min / median /
/// max and how many sit at the search's order cap, log|R̂| as mean ± std.
pub(crate) fn spread_table(
    title: &str,
    seeds: &[u64],
    rows: &[RowSpread],
    paper: &[PaperRow],
) -> String {
    type R = RowSpread;
    let mut s = format!(
        "**{title}, over {} seeds ({}–{})**\n\n",
        seeds.len(),
        seeds.first().copied().unwrap_or(0),
        seeds.last().copied().unwrap_or(0)
    );
    s.push_str("| agent | l (value×seeds) | n min / median / max | n at the order cap | log\\|R̂\\| (standardised) | log\\|R̂\\| (pixels) | AIC | paper l | paper n |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|\n");
    let counts = |v: &[usize]| {
        R::counts(v).iter().map(|(x, c)| format!("{x}×{c}")).collect::<Vec<_>>().join(", ")
    };
    for (i, r) in rows.iter().enumerate() {
        let p = paper.get(i);
        let (lo, med, hi) = R::min_median_max(&r.orders).unwrap_or((0, 0, 0));
        let cap = match R::min_median_max(&r.order_caps) {
            Some((a, _, b)) if a == b => format!("{} (cap {a})", r.at_cap),
            Some((a, _, b)) => format!("{} (cap {a}–{b})", r.at_cap),
            None => "–".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {lo} / {med} / {hi} | {cap} | {:.3} ± {:.3} | {:.3} ± {:.3} | {:.0} ± {:.0} | {} | {} |",
            r.agent,
            counts(&r.lags),
            r.log_det_r.mean,
            r.log_det_r.std,
            r.log_det_r_pixels.mean,
            r.log_det_r_pixels.std,
            r.aic.mean,
            r.aic.std,
            p.map_or("–".into(), |p| p.lag.to_string()),
            p.map_or("–".into(), |p| p.order.to_string()),
        );
    }
    let capped: usize = rows.iter().map(|r| r.at_cap).sum();
    if capped > 0 {
        let _ = writeln!(
            s,
            "\n{capped} of the chosen orders above sit at the search's order cap (the largest order \
             tried at the chosen lag): the criterion may keep falling beyond it \
             (`search.max_order`)."
        );
    } else {
        s.push_str("\nNo chosen order sits at the search's order cap.\n");
    }
    s
}

/// The Markdown of Table 1.
#[must_use]
pub fn table1_markdown(t: &Table1) -> String {
    let mut s = model_table(
        &format!(
            "Table 1: estimated dimensions (simulation), seed {}",
            t.seeds.first().copied().unwrap_or(0)
        ),
        &t.rows,
        &t.paper,
    );
    if !t.spread.is_empty() {
        s.push('\n');
        s.push_str(&spread_table("Table 1", &t.seeds, &t.spread, &t.paper));
    }
    if let (Some([lo, hi]), false) = (t.short_hold, t.short_hold_rows.is_empty()) {
        let title = format!(
            "The same, from explorations whose random actions are held {lo}–{hi} steps \
             (`table1.short_hold`), first seed only"
        );
        s.push('\n');
        s.push_str(&model_table(&title, &t.short_hold_rows, &t.paper));
    }
    s
}

/// The Markdown of Table 2.
#[must_use]
pub fn table2_markdown(t: &Table2) -> String {
    let mut s = format!(
        "**Table 2: success rates (%) of the greedy policy, mean ± std over seeds {}–{} ({} \
         seeds of the protocol)**\n\n",
        t.seeds[0], t.seeds[1], t.seed_role
    );
    s.push_str("| task | current features (ours) | CVA states (ours) | paper current | paper CVA | seeds | s per run (current / CVA) |\n|---|---|---|---|---|---|---|\n");
    for &(task, pc, pv) in &t.paper {
        let (Some(c), Some(v)) = (t.cell(task, StateKind::Current), t.cell(task, StateKind::Cva))
        else {
            continue;
        };
        let _ = writeln!(
            s,
            "| {} | {:.1} ± {:.1} | {:.1} ± {:.1} | {pc} | {pv} | {} | {:.1} / {:.1} |",
            task.name(),
            100.0 * c.mean,
            100.0 * c.std,
            100.0 * v.mean,
            100.0 * v.std,
            c.success.len(),
            c.seconds,
            v.seconds
        );
    }
    s.push_str(&kinds_markdown(t));
    s.push_str(&outcomes_markdown(t));
    s
}

/// Every state kind run, one row each, with the per-seed success rates (seed by seed, in seed
/// order, so the kinds pair up by column): the baselines beside the paper's two kinds.
pub(crate) fn kinds_markdown(t: &Table2) -> String {
    let kinds: Vec<StateKind> = StateKind::WITH_TRUTH
        .into_iter()
        .filter(|&k| t.cells.iter().any(|c| c.state == k))
        .collect();
    let mut s = String::from("\n| task | state | success (%) | per seed |\n|---|---|---|---|\n");
    for task in TaskKind::ALL {
        for &k in &kinds {
            if let Some(c) = t.cell(task, k) {
                let per: Vec<String> =
                    c.success.iter().map(|v| format!("{:.0}", 100.0 * v)).collect();
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.1} ± {:.1} | {} |",
                    task.name(),
                    k.label(),
                    100.0 * c.mean,
                    100.0 * c.std,
                    per.join(" ")
                );
            }
        }
    }
    s
}

/// How the evaluation episodes ended, per task and state kind (% of all trials over the seeds).
pub(crate) fn outcomes_markdown(t: &Table2) -> String {
    let cells: Vec<&Table2Cell> = t.cells.iter().filter(|c| c.outcomes.trials() > 0).collect();
    if cells.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "\n**How the evaluation episodes ended (% of all trials over the seeds; \"touched\": the \
         learner touched the ball)**\n\n| task | state |",
    );
    let names = Outcomes::default().fractions().map(|(name, _)| name);
    for name in names {
        let _ = write!(s, " {name} |");
    }
    s.push_str("\n|---|---|");
    s.push_str(&"---|".repeat(names.len()));
    s.push('\n');
    for c in cells {
        let _ = write!(s, "| {} | {} |", c.task.name(), c.state.label());
        for (_, f) in c.outcomes.fractions() {
            let _ = write!(s, " {:.1} |", 100.0 * f);
        }
        s.push('\n');
    }
    s
}

/// The Markdown of Table 3 and the swap.
#[must_use]
pub fn table3_markdown(t: &Table3) -> String {
    let first = t.seeds.first().copied().unwrap_or(0);
    let mut s = model_table(
        &format!("Table 3 (real noise mode), from the shooter, seed {first}"),
        &t.shooter,
        &t.paper_shooter,
    );
    s.push('\n');
    s.push_str(&model_table(
        &format!("Table 3 (real noise mode), from the passer, seed {first}"),
        &t.passer,
        &t.paper_passer,
    ));
    if !t.shooter_spread.is_empty() {
        s.push('\n');
        s.push_str(&spread_table(
            "Table 3 from the shooter",
            &t.seeds,
            &t.shooter_spread,
            &t.paper_shooter,
        ));
        s.push('\n');
        s.push_str(&spread_table(
            "Table 3 from the passer",
            &t.seeds,
            &t.passer_spread,
            &t.paper_passer,
        ));
    }
    if !t.swap_spread.is_empty() {
        let _ = write!(
            s,
            "\n**Model swap over {} seeds: one-step prediction error of each robot's model on each \
             robot's observations (mean ± std)**\n\n",
            t.seeds.len()
        );
        s.push_str("| object | model of | data of | MSE (pixels²) | log det (pixels) | seeds where worse than the data owner's own model |\n|---|---|---|---|---|---|\n");
        for r in &t.swap_spread {
            let worse = if r.model_of == r.data_of {
                "(own model)".to_owned()
            } else {
                format!("{} / {}", r.worse_than_own, r.compared)
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.2} ± {:.2} | {:.2} ± {:.2} | {worse} |",
                r.object,
                r.model_of,
                r.data_of,
                r.mse.mean,
                r.mse.std,
                r.log_det.mean,
                r.log_det.std
            );
        }
    }
    s.push_str("\n**Model swap, first seed: one-step prediction error of each robot's model on each robot's observations**\n\n");
    s.push_str("| object | model of | data of | MSE (pixels², summed over channels; dominated by the areas) | log det of the error covariance (pixels) |\n|---|---|---|---|---|\n");
    for r in &t.swap {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} | {:.2} |",
            r.object, r.model_of, r.data_of, r.mse, r.log_det
        );
    }
    s
}

pub(crate) fn markdown(r: &Report) -> String {
    let mut s = String::from("# cvasoccer: results beside the paper's\n\n");
    s.push_str("Uchibe, Asada & Hosoda (ICCV 1998), *State Space Construction for Behavior Acquisition in Multi Agent Environments with Vision and Action*. Every number below is in `results.json`; the settings are in `config.json`.\n\n");
    let _ = writeln!(
        s,
        "Wall time: {}.\n",
        r.seconds.iter().map(|(k, v)| format!("{k} {v:.1} s")).collect::<Vec<_>>().join(", ")
    );
    s.push_str("## The task diagnostic\n\n");
    s.push_str(&diagnostic_markdown(&r.diagnostic));
    s.push_str(&diagnostic_notes(
        f64::from(r.config.diagnostic.soccer.world.dt),
        super::files::distinct_directions(&r.diagnostic).len(),
    ));
    if let Some(sc) = &r.speed_curves {
        let c = &sc.config;
        let task = &c.run.shoot;
        let _ = write!(
            s,
            "\n### The learners on the same grid\n\nOne shooting learner per state kind, run seed {} \
             ({} seed), trained with kicks of {}–{} m/s and the ball hidden for {}–{} steps from \
             step {}–{}{}, then scored greedily at every point of the grid above over {} episodes \
             each (`speed_learners.csv`, `diagnostic_learners.png`, which draws the reactive and \
             oracle shooters beside them). One seed per kind: a single run's spread is that of \
             Table 2's seeds.\n\n",
            c.seed,
            r.config.table2.protocol.role(c.seed, 1),
            task.kick_speed[0],
            task.kick_speed[1],
            task.gap_length[0],
            task.gap_length[1],
            task.gap_start[0],
            task.gap_start[1],
            if task.gap_after_kick { " after the kick" } else { "" },
            c.trials
        );
        s.push_str(&speed_curves_markdown(sc));
        s.push('\n');
    }
    s.push_str("## Table 1\n\n");
    s.push_str(&table1_markdown(&r.table1));
    s.push_str(TABLE1_NOTES);
    s.push_str("\nSearch curves (criterion against the order n, one line per lag l): ");
    s.push_str(
        &r.table1
            .search
            .iter()
            .map(|(a, _)| format!("`search_{}.png`", a.replace(' ', "_")))
            .collect::<Vec<_>>()
            .join(", "),
    );
    s.push_str("\n\n## Table 2\n\n");
    s.push_str(&table2_markdown(&r.table2));
    s.push_str(&table2_settings(&r.config.table2.run));
    if let Some(t) = &r.table2_anticipation {
        let c =
            r.config.anticipation.as_ref().map_or_else(RunConfig::anticipation, |a| a.run.clone());
        let _ = write!(
            s,
            "\n### In the anticipation setting\n\nThe same learners, with kicks of {}–{} m/s and the ball hidden from the learner for {}–{} steps from step {}–{} of each episode (see the task diagnostic above; `TaskConfig::anticipation`).\n\n",
            c.shoot.kick_speed[0],
            c.shoot.kick_speed[1],
            c.shoot.gap_length[0],
            c.shoot.gap_length[1],
            c.shoot.gap_start[0],
            c.shoot.gap_start[1]
        );
        s.push_str(&table2_markdown(t));
        s.push_str(
            "\nLearning curves: `learning_anticipation_shoot.png`, `learning_anticipation_pass.png`.\n",
        );
    }
    if let Some(t) = &r.table2_paper {
        s.push_str("\n### With the paper's recipe\n\nThe paper's lag rule, the literal CVA, the window estimator, one-step Watkins Q-learning (λ = 0, traces cut), all n* states and no coasting (`RunConfig::paper`, `configs/paper.json`).\n\n");
        s.push_str(&table2_markdown(t));
    }
    s.push_str(TABLE2_NOTES);
    s.push_str("\nLearning curves (success rate of the exploring policy per block of training episodes, mean over seeds): `learning_shoot.png`, `learning_pass.png`.\n\n");
    s.push_str("## Table 3\n\n");
    s.push_str(&table3_markdown(&r.table3));
    s.push_str(&bodies_markdown(&r.config.table3.run.soccer.world.robots));
    s.push_str(TABLE3_NOTES);
    s.push_str("\n## Fig. 6\n\n");
    s.push_str(&fig6_markdown(&r.fig6, &r.config.fig6));
    s.push_str("\n## Fig. 5\n\n");
    let _ = writeln!(
        s,
        "One-step prediction errors on fresh data (real noise mode), {} steps: RMS {:.2} px for the ball's y (`fig5_ball_y.png`, y axis −10…10 px), {:.2} px for the goal's top-left corner y (`fig5_goal_corner_y.png`, −6…14 px as in the paper). Traces in `fig5.csv`.",
        r.fig5.ball_y.len(),
        r.fig5.rms[0],
        r.fig5.rms[1]
    );
    s
}

pub(crate) const TABLE1_NOTES: &str = "
Where ours differs and why:
- Scale. Our search runs on standardised outputs (each channel divided by its standard
  deviation), so \"log|R̂| < 0\" means \"prediction error smaller than the signal\" whatever the
  units. The pixel column is the same residual in image units (areas in pixels²), where the area
  channels dominate the determinant.
- Collinear features. The ball's 4, the goal's 11 and the robot's 5 numbers are generated by 2–3
  degrees of freedom, so the standardised R̂ is nearly singular and its log det strongly
  negative; the feature noise of the task (`TaskConfig::feature_noise`) keeps it well
  conditioned without removing the collinearity.
- Orders. With thousands of samples AIC's penalty is small beside N·Δlog|R̂|, so the order grows
  until the linear model captures much of the camera's nonlinear projection.
- Lags. The column \"l at min AIC\" is AIC's own choice on a common sample
  (`LagRule::CommonSample`); the experiments take the smallest lag whose log|R̂| is within
  `lag_tolerance` nats per output of the best lag's (`LagRule::Parsimonious`). The measurements
  behind this choice are in `docs/experiments.md`.
- Compare the random-walk and move-to-the-ball rows for the paper's pattern (a purposeful robot
  is better predicted than a random one); where the numbers do not show it, it did not hold in
  this run.
";

/// The learner's settings in words, from the configuration the run used.
pub(crate) fn table2_settings(run: &RunConfig) -> String {
    let l = &run.learn;
    let q = &l.q;
    let mut s = String::from("\nSettings (all in `config.json`): ");
    let _ = write!(
        s,
        "the learner decides every `action_repeat` = {} camera frames and holds its action in \
         between. {}, which {} the eligibility traces over exploratory actions (`cut_traces` {}): \
         α {}{}, γ {}, λ {}, ε {} → {} over {} episodes, initial value {}, {} training episodes. \
         The evaluation {}. ",
        l.action_repeat,
        match (q.sarsa, q.cut_traces) {
            (true, _) => "Sarsa(λ) (`sarsa` true: it bootstraps on the action it takes next)",
            (false, true) => "Watkins' Q(λ)",
            (false, false) => "Peng's Q(λ)",
        },
        if q.cuts_traces() { "cuts" } else { "keeps" },
        q.cuts_traces(),
        q.alpha,
        q.alpha_end.map_or(String::new(), |end| format!(
            " falling linearly to {end} over {} episodes",
            q.alpha_decay_episodes
        )),
        q.gamma,
        q.lambda,
        q.epsilon_start,
        q.epsilon_end,
        q.epsilon_decay_episodes,
        q.initial_q,
        l.episodes,
        if l.eval_epsilon > 0.0 {
            format!("takes a random action with probability {}", l.eval_epsilon)
        } else {
            "is greedy (`eval_epsilon` 0)".into()
        },
    );
    if l.selection(0).is_some() {
        let _ = write!(
            s,
            "It evaluates the best of the policies checked every `select_every` = {} episodes \
             from episode {} on and at the end, each scored on {} validation episodes. ",
            l.select_every, l.select_from, l.select_trials
        );
    } else {
        s.push_str("It evaluates the policy at the end of the training (`select_every` 0). ");
    }
    let kinds: Vec<StateKind> = StateKind::WITH_TRUTH
        .into_iter()
        .filter(|k| l.for_state(*k).quantizer != l.quantizer)
        .collect();
    for (task, name) in [(TaskKind::Shoot, "Shooting"), (TaskKind::Pass, "Passing")] {
        if kinds.is_empty() {
            let _ = write!(
                s,
                "{name} quantiser: {}. ",
                quantizer_words(l.quantizer.for_task(task), task)
            );
        } else {
            let each: Vec<String> = StateKind::WITH_TRUTH
                .into_iter()
                .map(|k| {
                    let q = l.for_state(k).quantizer;
                    format!("{} {}", k.name(), quantizer_words(q.for_task(task), task))
                })
                .collect();
            let _ = write!(s, "{name} quantisers, per state kind: {}. ", each.join("; "));
        }
    }
    let names = |task: TaskKind| {
        Object::observed_in(task).iter().map(|o| o.name()).collect::<Vec<_>>().join(", ")
    };
    let own: Vec<String> = [Object::Ball, Object::Goal, Object::Robot]
        .into_iter()
        .filter_map(|o| l.state_dims.of(o).map(|d| format!("the {} {d}", o.name())))
        .collect();
    let own = if own.is_empty() { String::new() } else { format!(" ({})", own.join(", ")) };
    let _ = write!(
        s,
        "Objects: {} when shooting, {} when passing. CVA: the leading {} canonical states of \
         each object's model{own} plus a visibility flag; baseline: each object's current \
         features (the goal by its centre and area), with visibility flags. ",
        names(TaskKind::Shoot),
        names(TaskKind::Pass),
        l.max_state_dims
    );
    if l.coast_steps > 0 {
        let _ = write!(
            s,
            "Out of view, each CVA estimator coasts for up to `coast_steps` = {} steps ({:.1} s) \
             on its model's time update (the Kalman predictor without the measurement update; \
             the window estimator on its own predicted outputs), with the flag ½; then the \
             object is lost (zeros, flag 0). ",
            l.coast_steps,
            f64::from(l.coast_steps) / 30.0
        );
    } else {
        s.push_str("Out of view, an object is lost at once (zeros, flag 0; the paper's reading). ");
    }
    if l.estimator_frames == crate::EstimatorFrames::Decisions && !l.hold_until_state_changes {
        let _ = write!(
            s,
            "The CVA estimators measure the frames the learner decides at (one in {}, and each \
             frame while an estimator starts: `estimator_frames` \"decisions\"), the images the \
             current features see, with the Kalman gain of that rhythm; between them the time \
             update alone; memory holds the last block seen at those frames. ",
            l.action_repeat
        );
    } else {
        s.push_str("The CVA estimators and memory measure every camera frame. ");
    }
    if l.hold_steps > 0 {
        let _ = write!(
            s,
            "An object's last seen block is held (flag ½) for up to `hold_steps` = {} steps. ",
            l.hold_steps
        );
    } else {
        s.push_str("The baseline has no model: an object out of view is lost at once. ");
    }
    s.push('\n');
    s
}

/// A quantiser of task `task` in words.
pub(crate) fn quantizer_words(q: &QuantizerKind, task: TaskKind) -> String {
    match q {
        QuantizerKind::ObjectBins(c) => {
            let per: Vec<String> = Object::observed_in(task)
                .iter()
                .zip(c.bins.iter().zip(&c.dims))
                .map(|(o, (&b, &d))| match d {
                    0 => format!("{}: in view or not", o.name()),
                    1 => format!("{}: {b} quantile bins on its leading state", o.name()),
                    _ => {
                        format!("{}: {b} quantile bins on each of its {d} leading states", o.name())
                    }
                })
                .collect();
            format!(
                "per-object bins ({}; the baseline's leading states are its first features), plus \
                 an out-of-view cell per object and, with coasting, cells for predicted states",
                per.join("; ")
            )
        }
        QuantizerKind::Tiles(c) => format!(
            "tile coding with a linear Q function ({} tilings of {} tiles per dimension over {}, \
             at most {} weights per action: grids with more tiles are hashed into them)",
            c.n_tilings,
            c.tiles_per_dim,
            c.leading_dims
                .map_or("the whole vector".to_string(), |d| format!("the leading {d} dimensions")),
            c.memory_size
        ),
        QuantizerKind::Bins(c) => format!("{} quantile bins per dimension", c.bins_per_dim),
        QuantizerKind::KMeans(c) => format!("k-means with {} codewords", c.k),
        QuantizerKind::PerObject(c) => {
            format!("per-object k-means codebooks of {:?} codewords", c.k)
        }
        QuantizerKind::ByTask { .. } => "per task (see `config.json`)".into(),
    }
}

/// The diagnostic's explanation, with the memory shooter's horizon at world step `dt`.
pub(crate) fn diagnostic_notes(dt: f64, directions: usize) -> String {
    let memory_s = f64::from(crate::diagnostic::MEMORY_STEPS) * dt;
    let draws = if directions > 1 {
        "`diagnostic.png` draws the first kick direction's rows, `diagnostic_kick<k>.png` the \
         k-th's (the kick angle: between the shooter's heading and the direction from the point \
         where the ball crosses its path to the passer)."
    } else {
        "`diagnostic.png` draws the table."
    };
    format!(
        "
Before any learner runs: scripted shooters on the shooting task (the passer runs up and kicks),
one steering by the ball's current image x and standing still while it sees no ball
(reactive), one that keeps steering by the last seen image x for up to {MEMORY_STEPS} steps
({memory_s:.1} s; memory), and one that knows the ball's true position and velocity and steers
for a point just behind its predicted position on its line to the goal (oracle). A setting in which the reactive shooter
fails and the oracle does not needs the ball's motion, which the current image lacks; the rows
with a visibility gap (the ball hidden from the shooter for a stretch of steps while it rolls)
are such a setting. {draws}

",
        MEMORY_STEPS = crate::diagnostic::MEMORY_STEPS
    )
}

pub(crate) const TABLE2_NOTES: &str = "
The outcome table above shows where the episodes are lost. The ablations behind the defaults
(training length, quantiser resolution, decision interval, λ, Sarsa against Q-learning, states
per object, coasting) are in `docs/experiments.md`, each with the settings that regenerate it.
";

/// The two robots' bodies in words, from the configuration the run used.
pub(crate) fn bodies_markdown(robots: &[cvasoccer_sim::config::RobotConfig]) -> String {
    let mut s = String::from(
        "\nThe two robots' bodies (`world.robots` in `config.json`), which the swap puts to the \
         test: ",
    );
    let parts: Vec<String> = robots
        .iter()
        .zip(["shooter", "passer"])
        .map(|(r, name)| {
            format!(
                "{name} {} m/s, steering limit {} rad (turning radius {:.3} m), camera tilt {}°",
                r.speed,
                r.max_steer,
                r.turning_radius(),
                r.camera_tilt_deg
            )
        })
        .collect();
    s.push_str(&parts.join("; "));
    s.push_str(".\n");
    s
}

pub(crate) const TABLE3_NOTES: &str = "
Both robots move (the shooter with held random actions, the passer with its scripted pass
behaviour) and both cameras render in the real noise mode (pixel noise, colour jitter, vibration,
ball eccentricity) on top of the task's feature noise. A model is specific to the robot that
identified it: its inputs are that robot's own motor commands. Compare each model's log det on
the other robot's data with the owner's own: the swap is worse when it is larger. The summed MSE
is dominated by the area channels, whose spread differs between the two robots' views, so it
compares data sets as much as models; the log det is the paper's measure. The lags are chosen
by the experiments' rule (`LagRule::Parsimonious`, see Table 1's notes); the paper found longer
lags in the real mode than in simulation (ball 4, other robot 5): compare our l column with
Table 1's.
";
