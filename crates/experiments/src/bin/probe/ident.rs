//! Identification variants on one exploration log.

use super::*;

pub(crate) fn ident(a: &IdentArgs) -> Result<()> {
    use cvasoccer_core::order::{Criterion, ParamCount};
    use cvasoccer_sim::camera::NoiseMode;
    if let Some(max_lag) = a.max_lag {
        // The best criterion at each lag on the common sample, for the Table 1 objects.
        let mut cfg = RunConfig::default();
        cfg.search.max_lag = max_lag;
        let mut tc = TaskConfig::of(TaskKind::Shoot);
        set(&mut tc.feature_noise, a.feature_noise);
        cfg.search.lag_rule = if a.aic_lag { LagRule::CommonSample } else { LagRule::Parsimonious };
        set(&mut cfg.search.lag_tolerance, a.lag_tolerance);
        set(&mut cfg.explore.hold, a.explore_hold);
        cfg.validate()?;
        let log = explore(&cfg.soccer, &tc, &cfg.explore, a.seed)?;
        let m = identify_objects(&log, &[Object::Ball, Object::Goal], &cfg.search)?;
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
        return Ok(());
    }
    for fnoise in [0.5f32, 1.0, 2.0] {
        for noise in [NoiseMode::Sim] {
            let mut cfg = RunConfig::default();
            cfg.soccer.camera.noise = noise;
            let mut tc = TaskConfig::of(TaskKind::Shoot);
            tc.feature_noise = fnoise;
            let log = explore(&cfg.soccer, &tc, &cfg.explore, a.seed)?;
            for rule in [LagRule::CommonSample] {
                for crit in [Criterion::Aic] {
                    for pc in [ParamCount::Larimore, ParamCount::Full] {
                        let mut s = cfg.search.clone();
                        s.lag_rule = rule;
                        s.criterion = crit;
                        s.param_count = pc;
                        let m = identify_objects(&log, &[Object::Ball, Object::Goal], &s)?;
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
    Ok(())
}
