//! The report's files besides REPORT.md: CSV traces, PNG line plots and the GIF.

use super::*;

/// Writes `fig5.csv`, `fig5_ball_y.png` and `fig5_goal_corner_y.png`.
pub fn write_fig5(f: &Fig5, out: &Path) -> Result<()> {
    let mut csv = String::from("step,ball_y_error_px,goal_top_left_y_error_px\n");
    let n = f.ball_y.len().max(f.goal_corner_y.len());
    for t in 0..n {
        let a = f.ball_y.get(t).map_or(String::new(), |v| format!("{v:.4}"));
        let b = f.goal_corner_y.get(t).map_or(String::new(), |v| format!("{v:.4}"));
        let _ = writeln!(csv, "{t},{a},{b}");
    }
    write_text(&out.join("fig5.csv"), &csv)?;
    let pts = |v: &[f64]| v.iter().enumerate().map(|(t, &e)| (t as f64, e)).collect::<Vec<_>>();
    LinePlot::new(640, 240)
        .title("Fig. 5: one-step prediction error of the ball's y")
        .labels("step (1/30 s)", "error (px)")
        .with("", pts(&f.ball_y), PLOT_COLOURS[0])
        .y_range(-10.0, 10.0)
        .write(&out.join("fig5_ball_y.png"))?;
    LinePlot::new(640, 240)
        .title("Fig. 5: one-step prediction error of the goal's top-left corner y")
        .labels("step (1/30 s)", "error (px)")
        .with("", pts(&f.goal_corner_y), PLOT_COLOURS[1])
        .y_range(-6.0, 14.0)
        .write(&out.join("fig5_goal_corner_y.png"))
}

/// A CSV of the diagnostic's grid: one row per (kick direction, gap, kick speed) point, one
/// success column (%) per name; the direction (rad) leads each row when `directions` says so.
pub(crate) fn grid_csv<'a>(
    names: impl Iterator<Item = &'a str>,
    directions: bool,
    rows: impl Iterator<Item = (Option<[f32; 2]>, [[u32; 2]; 2], f32, Vec<f64>)>,
) -> String {
    let mut csv = String::from(if directions { "kick_angle_lo,kick_angle_hi," } else { "" });
    csv.push_str("kick_speed_m_s,gap_start_lo,gap_start_hi,gap_length_lo,gap_length_hi");
    for name in names {
        let _ = write!(csv, ",{name}_success_pct");
    }
    csv.push('\n');
    for (angle, [[a, b], [c, e]], v, success) in rows {
        if directions {
            let [lo, hi] = angle.unwrap_or_default();
            let _ = write!(csv, "{lo:.3},{hi:.3},");
        }
        let _ = write!(csv, "{v:.3},{a},{b},{c},{e}");
        for x in success {
            let _ = write!(csv, ",{x:.2}");
        }
        csv.push('\n');
    }
    csv
}

/// The values of a grid axis (its gaps, its kick directions), each once, in the order they first
/// come.
pub(crate) fn distinct<T: PartialEq>(values: impl Iterator<Item = T>) -> Vec<T> {
    let mut all = Vec::new();
    for v in values {
        if !all.contains(&v) {
            all.push(v);
        }
    }
    all
}

/// The kick directions of a diagnostic's points ([`distinct`]); empty for results without the
/// direction axis.
pub(crate) fn distinct_directions(d: &Diagnostic) -> Vec<[f32; 2]> {
    distinct(d.points.iter().filter_map(|q| q.kick_angle))
}

/// Writes `diagnostic.csv` (one row per grid point, one column per scripted shooter) and
/// `diagnostic.png` (success against kick speed); with more than one kick direction, the first
/// direction's in `diagnostic.png` and the k-th's in `diagnostic_kick<k>.png` (k from 2).
pub fn write_diagnostic(d: &Diagnostic, out: &Path) -> Result<()> {
    let directions = distinct_directions(d);
    let several = directions.len() > 1;
    let csv = grid_csv(
        d.policies.iter().map(|p| p.name()),
        several,
        d.points.iter().map(|q| (q.kick_angle, q.gap, q.speed, q.success.clone())),
    );
    write_text(&out.join("diagnostic.csv"), &csv)?;
    if !several {
        return diagnostic_plot(d, None, &out.join("diagnostic.png"));
    }
    for (k, a) in directions.iter().enumerate() {
        let name = if k == 0 {
            "diagnostic.png".to_owned()
        } else {
            format!("diagnostic_kick{}.png", k + 1)
        };
        diagnostic_plot(d, Some(*a), &out.join(name))?;
    }
    Ok(())
}

/// Success against kick speed of every scripted shooter under each gap, for the points of kick
/// direction `direction` (all points if `None`).
fn diagnostic_plot(d: &Diagnostic, direction: Option<[f32; 2]>, path: &Path) -> Result<()> {
    let title = match direction {
        None => "Scripted shooters against the kick speed".to_owned(),
        Some([lo, hi]) => {
            format!("Scripted shooters against the kick speed, kicks at {lo:.2}-{hi:.2} rad")
        }
    };
    let mut plot = LinePlot::new(640, 360)
        .title(&title)
        .labels("kick speed (m/s)", "success (%)")
        .y_range(0.0, 100.0);
    let here: Vec<&DiagnosticPoint> =
        d.points.iter().filter(|q| direction.is_none() || q.kick_angle == direction).collect();
    let gaps = distinct(here.iter().map(|q| q.gap));
    // Identical curves (the oracle does not look at the image, so a gap leaves it alone; the
    // memory shooter is the reactive one while the ball stays in view) are drawn once, under
    // one label naming them all.
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for gap in &gaps {
        let tag = if gap[1] == [0, 0] {
            String::new()
        } else {
            format!(", hidden {}-{} steps", gap[1][0], gap[1][1])
        };
        for (j, p) in d.policies.iter().enumerate() {
            let pts: Vec<(f64, f64)> = here
                .iter()
                .filter(|q| q.gap == *gap)
                .map(|q| (f64::from(q.speed), q.success[j]))
                .collect();
            let name = format!("{}{tag}", p.name());
            match series.iter_mut().find(|(_, q)| *q == pts) {
                Some((label, _)) => *label = format!("{label} = {name}"),
                None => series.push((name, pts)),
            }
        }
    }
    for ((label, pts), colour) in series.into_iter().zip(PLOT_COLOURS.iter().cycle()) {
        plot = plot.with(label, pts, *colour);
    }
    plot.write(path)
}

/// Writes `frames` as an animated GIF at 15 frames/s (each frame's own palette), looping.
pub fn write_gif(frames: &[Frame], path: &Path) -> Result<()> {
    let Some(first) = frames.first() else {
        return Err(Error::InvalidConfig { field: "frames", reason: "no frames to write".into() });
    };
    let size = |v: usize| {
        u16::try_from(v).map_err(|_| Error::InvalidConfig {
            field: "frames",
            reason: format!("a frame side of {v} pixels is too large for a GIF"),
        })
    };
    let (w, h) = (size(first.width)?, size(first.height)?);
    let tmp = path.with_extension("gif.part");
    let write = || -> std::result::Result<(), String> {
        let file = std::fs::File::create(&tmp).map_err(|e| e.to_string())?;
        let mut enc = gif::Encoder::new(std::io::BufWriter::new(file), w, h, &[])
            .map_err(|e| e.to_string())?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(|e| e.to_string())?;
        for f in frames {
            if (f.width, f.height) != (first.width, first.height) {
                return Err("frames of different sizes".into());
            }
            let mut g = gif::Frame::from_rgb_speed(w, h, &f.rgb, 10);
            g.delay = 7;
            enc.write_frame(&g).map_err(|e| e.to_string())?;
        }
        Ok(())
    };
    write().map_err(|message| Error::Io { path: path.display().to_string(), message })?;
    std::fs::rename(&tmp, path).map_err(|e| io_err(path, e))
}

/// Writes `speed_learners.csv` (one row per grid point, one column per learner) and
/// `diagnostic_learners.png`: the learners' success against the kick speed, under each gap of
/// the grid, with the reactive shooter and the oracle of `d` (the same grid) for reference.
pub fn write_speed_curves(s: &SpeedCurves, d: &Diagnostic, out: &Path) -> Result<()> {
    let csv = grid_csv(
        s.curves.iter().map(|c| c.state.name()),
        false,
        s.points
            .iter()
            .enumerate()
            .map(|(i, &(gap, v))| (None, gap, v, s.curves.iter().map(|c| c.success[i]).collect())),
    );
    write_text(&out.join("speed_learners.csv"), &csv)?;
    let mut plot = LinePlot::new(640, 360)
        .title("Learners against the kick speed")
        .labels("kick speed (m/s)", "success (%)")
        .y_range(0.0, 100.0);
    let gaps = distinct(s.points.iter().map(|&(g, _)| g));
    // The scripted shooters in the direction the learners play.
    let own = d.config.own_direction();
    let mut colours = PLOT_COLOURS.iter().cycle();
    for gap in &gaps {
        let tag = if gap[1] == [0, 0] {
            String::new()
        } else {
            format!(", hidden {}-{}", gap[1][0], gap[1][1])
        };
        let at = |f: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
            s.points
                .iter()
                .enumerate()
                .filter(|(_, (g, _))| g == gap)
                .map(|(i, (_, v))| (f64::from(*v), f(i)))
                .collect()
        };
        for c in &s.curves {
            let pts = at(&|i| c.success[i]);
            plot = plot.with(
                format!("{}{tag}", c.state.name()),
                pts,
                *colours.next().unwrap_or(&PLOT_COLOURS[0]),
            );
        }
        for p in [crate::Scripted::Reactive, crate::Scripted::Oracle] {
            let pts: Vec<(f64, f64)> = d
                .points
                .iter()
                .enumerate()
                .filter(|(_, q)| q.gap == *gap && q.kick_angle.is_none_or(|a| a == own))
                .filter_map(|(i, q)| Some((f64::from(q.speed), d.success(i, p)?)))
                .collect();
            if !pts.is_empty() {
                plot = plot.with(
                    format!("{} (scripted){tag}", p.name()),
                    pts,
                    *colours.next().unwrap_or(&PLOT_COLOURS[0]),
                );
            }
        }
    }
    plot.write(&out.join("diagnostic_learners.png"))
}

/// Writes `learning_<task>.png`: mean success per block of training episodes, one line per state
/// kind.
pub fn write_learning_curves(t: &Table2, out: &Path) -> Result<()> {
    write_learning_curves_named(t, out, "learning", "")
}

/// [`write_learning_curves`] into `<prefix>_<task>.png`, `what` added to the titles.
pub fn write_learning_curves_named(t: &Table2, out: &Path, prefix: &str, what: &str) -> Result<()> {
    for task in TaskKind::ALL {
        let mut plot = LinePlot::new(480, 300)
            .title(format!("Learning: {}{what}", task.name()))
            .labels("training episode", "success rate")
            .y_range(0.0, 1.0);
        let mut any = false;
        for (state, colour) in StateKind::WITH_TRUTH.into_iter().zip(PLOT_COLOURS) {
            if let Some(c) = t.cell(task, state) {
                let curve = c.curve.iter().map(|&(e, s)| (e as f64, s)).collect();
                plot = plot.with(state.label(), curve, colour);
                any = true;
            }
        }
        if any {
            plot.write(&out.join(format!("{prefix}_{}.png", task.name())))?;
        }
    }
    Ok(())
}

/// Writes `search_<agent>.png`: the criterion (named `criterion` on the y axis) against the
/// order, one line per lag.
pub fn write_search_curves(t: &Table1, criterion: &str, out: &Path) -> Result<()> {
    for (agent, rows) in &t.search {
        let mut plot = LinePlot::new(480, 300)
            .title(format!("Lag and order search: {agent}"))
            .labels("state dimension n", criterion);
        let max_lag = rows.iter().map(|r| r.0).max().unwrap_or(0);
        for lag in 1..=max_lag {
            let pts: Vec<(f64, f64)> =
                rows.iter().filter(|r| r.0 == lag).map(|r| (r.1 as f64, r.3)).collect();
            plot =
                plot.with(format!("l = {lag}"), pts, PLOT_COLOURS[(lag - 1) % PLOT_COLOURS.len()]);
        }
        plot.write(&out.join(format!("search_{}.png", agent.replace(' ', "_"))))?;
    }
    Ok(())
}
