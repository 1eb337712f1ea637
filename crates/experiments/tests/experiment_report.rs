//! Smoke test of the whole reproduction at a tiny size: every part runs, the report files are
//! written and `results.json` has the documented structure.

use cvasoccer_core::rl::BinConfig;
use cvasoccer_experiments::cli::CliArgs;
use cvasoccer_experiments::plot::LinePlot;
use cvasoccer_experiments::report::{ReproduceConfig, reproduce, write_text};
use cvasoccer_experiments::tables::mean_std;
use cvasoccer_experiments::{QuantizerKind, StateKind};

fn tiny() -> ReproduceConfig {
    let mut c = ReproduceConfig::tiny();
    c.table2.run.learn.episodes = 100;
    c.table2.run.learn.eval_trials = 20;
    c.fig6.seeds = 2;
    c
}

#[test]
fn tiny_reproduction_writes_a_complete_report() {
    let dir = std::env::temp_dir().join(format!("cvasoccer_report_{}", std::process::id()));
    let report = reproduce(&tiny(), &dir, false, None).expect("reproduce");
    for file in [
        "REPORT.md",
        "results.json",
        "config.json",
        "fig5.csv",
        "fig5_ball_y.png",
        "fig5_goal_corner_y.png",
        "learning_shoot.png",
        "learning_pass.png",
        "search_ball.png",
        "search_goal.png",
        "diagnostic.csv",
        "diagnostic.png",
        "diagnostic_kick2.png",
        "diagnostic_kick3.png",
        "fig6.gif",
        "learning_anticipation_shoot.png",
        "speed_learners.csv",
        "diagnostic_learners.png",
    ] {
        let meta = std::fs::metadata(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(meta.len() > 0, "{file} is empty");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    for key in [
        "config",
        "table1",
        "table2_summary",
        "table2",
        "table2_anticipation",
        "table3",
        "fig5",
        "fig6",
        "diagnostic",
        "speed_curves",
        "seconds",
    ] {
        assert!(json.get(key).is_some(), "results.json lacks {key}");
    }
    for task in ["shoot", "pass"] {
        for state in ["current", "cva"] {
            let cell = &json["table2_summary"][task][state];
            let mean = cell["mean"].as_f64().unwrap_or(f64::NAN);
            let std = cell["std"].as_f64().unwrap_or(f64::NAN);
            assert!((0.0..=1.0).contains(&mean), "{task}/{state} mean {mean}");
            assert!(std >= 0.0, "{task}/{state} std {std}");
            assert_eq!(cell["seeds"].as_u64(), Some(1));
        }
    }
    assert_eq!(json["table2_summary"]["shoot"]["cva"]["paper"].as_f64(), Some(0.785));
    // Table 1: four rows with valid lags and orders, finite log|R̂|.
    assert_eq!(report.table1.rows.len(), 4);
    for r in &report.table1.rows {
        assert!(r.lag >= 1 && r.order >= 1 && r.log_det_r.is_finite(), "{r:?}");
    }
    // ...and the same agents again from the explorations with short holds.
    assert_eq!(report.table1.short_hold, Some([1, 3]));
    let agents = |rows: &[cvasoccer_experiments::tables::ModelRow]| -> Vec<String> {
        rows.iter().map(|r| r.agent.clone()).collect()
    };
    assert_eq!(agents(&report.table1.short_hold_rows), agents(&report.table1.rows));
    assert!(report.table1.short_hold_rows.iter().all(|r| r.lag >= 1 && r.log_det_r.is_finite()));
    assert_ne!(report.table1.short_hold_rows, report.table1.rows);
    // Table 3: three rows from the shooter, two from the passer, and the swap on both objects.
    assert_eq!(report.table3.shooter.len(), 3);
    assert_eq!(report.table3.passer.len(), 2);
    assert_eq!(report.table3.swap.len(), 8);
    assert!(report.table3.swap.iter().all(|r| r.mse.is_finite() && r.mse > 0.0));
    // Both tables over the configured seeds: every row's lags and orders, one per seed.
    let seed = tiny().seed;
    assert_eq!(report.table1.seeds, vec![seed, seed + 1]);
    assert_eq!(report.table3.seeds, vec![seed, seed + 1]);
    assert_eq!(agents(&report.table1.rows), {
        report.table1.spread.iter().map(|r| r.agent.clone()).collect::<Vec<_>>()
    });
    for r in report.table1.spread.iter().chain(&report.table3.shooter_spread) {
        assert_eq!((r.lags.len(), r.orders.len()), (2, 2), "{r:?}");
        assert!(r.order_caps.iter().zip(&r.orders).all(|(c, n)| n <= c), "{r:?}");
        assert_eq!(r.log_det_r.n, 2);
    }
    assert_eq!(report.table1.spread[0].lags[0], report.table1.rows[0].lag);
    assert_eq!((report.table3.shooter_spread.len(), report.table3.passer_spread.len()), (3, 2));
    assert_eq!(report.table3.swap_spread.len(), 8);
    for r in &report.table3.swap_spread {
        let own = r.model_of == r.data_of;
        assert!(r.compared == 2 && (!own || r.worse_than_own == 0), "{r:?}");
    }
    assert_eq!(report.fig6.pairs.iter().map(|p| p.seed).collect::<Vec<_>>(), [1, 2]);
    // Fig. 5 traces are full length and of pixel size.
    assert_eq!(report.fig5.ball_y.len(), 100);
    assert!(report.fig5.rms.iter().all(|r| r.is_finite() && *r > 0.0 && *r < 50.0));
    // The learners learned on vectors of the documented sizes: CVA states plus one flag per object.
    for run in &report.table2.runs {
        assert!(run.input_dim >= 4, "{run:?}");
        assert!(!run.train.curve.is_empty());
    }
    let md = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    for heading in [
        "## Table 1",
        "## Table 2",
        "## Table 3",
        "## Fig. 5",
        "## Fig. 6",
        "## The task diagnostic",
        "### In the anticipation setting",
        "report seeds of the protocol",
        "78.5",
        "53.2",
        "over 2 seeds",
        "Model swap over 2 seeds",
        "camera tilt -30°",
        "Over the 2 pairs of seeds 1–2: the joint success is",
    ] {
        assert!(md.contains(heading), "REPORT.md lacks {heading}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_arguments_are_parsed_and_bad_ones_rejected() {
    let args = |v: &[&str]| CliArgs::parse(v.iter().map(|s| (*s).to_owned()));
    let a = args(&["--quick", "--out", "x", "--seeds", "3", "--threads", "2"]).unwrap();
    assert!(a.quick);
    assert_eq!(a.out, std::path::PathBuf::from("x"));
    assert_eq!(a.seeds, Some(3));
    assert_eq!(a.threads, Some(2));
    let c = a.config().unwrap();
    assert_eq!(c.table2.seeds, 3);
    assert_eq!(c.anticipation.as_ref().map(|t| t.seeds), Some(3), "--seeds sets every Table 2");
    // The defaults run the report seeds of the protocol, 1–20.
    let d = args(&[]).unwrap().config().unwrap();
    assert_eq!((d.table2.first_seed, d.table2.seeds), (1, 20));
    assert_eq!(d.table2.protocol.report, [1, 20]);
    let p = args(&["--protocol"]).unwrap().config().unwrap();
    assert_eq!(p.table2.states, StateKind::WITH_TRUTH.to_vec(), "every kind and the truth");
    assert!(p.paper.is_some() && p.anticipation.as_ref().is_some_and(|a| a.states.len() == 6));
    assert!(args(&["--protocol", "--quick"]).is_err());
    assert!(args(&["--seeds"]).is_err());
    assert!(args(&["--config"]).is_err());
    assert!(args(&["--quick", "--config", "c.json"]).is_err());
    assert!(args(&["--seeds", "0"]).is_err());
    assert!(args(&["--threads", "two"]).is_err());
    assert!(args(&["--bogus"]).is_err());
}

#[test]
fn settings_are_read_from_a_config_file() {
    let dir = std::env::temp_dir().join(format!("cvasoccer-config-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let args = |v: &[&str]| CliArgs::parse(v.iter().map(|s| (*s).to_owned())).unwrap();
    let file = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path.display().to_string()
    };
    // A run's config.json gives back the same settings.
    let quick = ReproduceConfig::quick();
    let full = file("full.json", &serde_json::to_string_pretty(&quick).unwrap());
    assert_eq!(args(&["--config", &full]).config().unwrap(), quick);
    // A part of one: the rest takes the defaults, and --seeds still applies.
    let part = file("part.json", r#"{"seed": 9, "table1": {"agents": {"hold": [1, 1]}}}"#);
    let c = args(&["--config", &part, "--seeds", "4"]).config().unwrap();
    let mut expected = ReproduceConfig { seed: 9, ..ReproduceConfig::default() };
    expected.table1.agents.hold = [1, 1];
    expected.table2.seeds = 4;
    if let Some(a) = &mut expected.anticipation {
        a.seeds = 4;
    }
    assert_eq!(c, expected);
    // A nested part keeps the defaults of its place: the experiments' learner settings, not
    // the bare QConfig defaults; an enum setting given as another variant replaces it whole.
    let q = file(
        "q.json",
        r#"{"table2": {"run": {"learn": {"q": {"lambda": 1.0},
            "quantizer": {"ByTask": {"pass": {"Bins": {"bins_per_dim": 3}}}}}}}}"#,
    );
    let c = args(&["--config", &q]).config().unwrap();
    let mut expected = ReproduceConfig::default();
    expected.table2.run.learn.q.lambda = 1.0;
    let QuantizerKind::ByTask { pass, .. } = &mut expected.table2.run.learn.quantizer else {
        panic!("the default quantizer is per task");
    };
    **pass = QuantizerKind::Bins(BinConfig { bins_per_dim: 3, ..BinConfig::default() });
    assert_eq!(c, expected);
    assert!(c.table2.run.learn.q.sarsa && c.table2.run.learn.q.alpha_end == Some(0.01));
    // A misspelt key is named, not ignored; bad JSON and a missing file are errors too.
    let typo = file("typo.json", r#"{"table1": {"agents": {"hodl": [1, 1]}}}"#);
    let err = args(&["--config", &typo]).config().unwrap_err().to_string();
    assert!(err.contains("table1.agents.hodl"), "{err}");
    let bad = file("bad.json", r#"{"seed": "one"}"#);
    let err = args(&["--config", &bad]).config().unwrap_err().to_string();
    assert!(err.contains("bad.json") && err.contains("seed: invalid type"), "{err}");
    let broken = file("broken.json", "{\"seed\": 1,\n\"table2\": }");
    let err = args(&["--config", &broken]).config().unwrap_err().to_string();
    assert!(err.contains("broken.json") && err.contains("line 2"), "{err}");
    let missing = dir.join("missing.json").display().to_string();
    assert!(args(&["--config", &missing]).config().is_err());
    // The binaries save what they ran with, last, and that file runs the same settings again.
    let out = dir.join("out").display().to_string();
    let a = args(&["--quick", "--out", &out]);
    a.prepare().unwrap();
    let saved_path = dir.join("out").join("config.json");
    std::fs::write(&saved_path, "{\"seed\": 99}").unwrap();
    let started = a.start().unwrap();
    // A run in progress (or one that failed) leaves no config.json claiming the directory.
    assert!(!saved_path.exists());
    a.finish(&started).unwrap();
    let again = saved_path.display().to_string();
    assert_eq!(args(&["--config", &again]).config().unwrap(), started);
    // A bad value is refused before the old config.json is touched.
    let bad = file("zero.json", r#"{"fig5": {"steps": 0}}"#);
    let err = args(&["--config", &bad, "--out", &out]).start().unwrap_err().to_string();
    assert!(err.contains("fig5.steps"), "{err}");
    assert!(saved_path.exists());
    // No temporary file is left behind.
    let names: Vec<String> = std::fs::read_dir(dir.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["config.json"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn degenerate_and_oversized_settings_are_refused_naming_the_field() {
    let cases = [
        (r#"{"fig5": {"steps": 0}}"#, "fig5.steps"),
        (r#"{"table2": {"tasks": []}}"#, "table2.tasks"),
        (r#"{"table2": {"tasks": ["Shoot", "Shoot"]}}"#, "table2.tasks"),
        (r#"{"table2": {"seeds": 0}}"#, "table2.seeds"),
        (r#"{"table1": {"agents": {"feature_noise": -1.0}}}"#, "table1.agents"),
        (r#"{"table3": {"feature_noise": -0.5}}"#, "table3.feature_noise"),
        (r#"{"table3": {"episodes": 0}}"#, "table3"),
        (r#"{"table1": {"agents": {"episodes": 1000000, "steps": 1000000}}}"#, "table1.agents"),
        (r#"{"table1": {"run": {"explore": {"episodes": 1000000000000}}}}"#, "explore.episodes"),
    ];
    for (json, field) in cases {
        let config = ReproduceConfig::from_json(json).expect("parses");
        let err = config.validate().expect_err(json).to_string();
        assert!(err.contains(field), "{json}: {err}");
    }
    ReproduceConfig::default().validate().expect("the defaults are valid");
    ReproduceConfig::quick().validate().expect("the quick settings are valid");
}

#[test]
fn out_must_name_a_directory() {
    let parsed = CliArgs::parse(["--out".to_owned(), String::new()]);
    assert!(parsed.unwrap_err().contains("--out needs a directory"));
}

#[test]
fn a_failed_write_leaves_the_old_file_whole() {
    let dir = std::env::temp_dir().join(format!("cvasoccer-atomic-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("table.json");
    write_text(&path, "complete").unwrap();
    let err = cvasoccer_sim::image_io::write_atomic(&path, |w| {
        std::io::Write::write_all(w, b"partial")?;
        Err(std::io::Error::other("disk full"))
    })
    .unwrap_err();
    assert!(err.to_string().contains("disk full"), "{err}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "complete");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "no temporary file left");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mean_and_sample_std() {
    let (m, s) = mean_std(&[0.2, 0.4, 0.6]);
    assert!((m - 0.4).abs() < 1e-12);
    assert!((s - 0.2).abs() < 1e-12);
    assert_eq!(mean_std(&[0.5]), (0.5, 0.0));
}

#[test]
fn line_plot_draws_its_series() {
    let red = [200, 40, 40];
    let plot = LinePlot::new(100, 60).with("", vec![(0.0, 0.0), (1.0, 1.0)], red);
    let img = plot.render();
    assert_eq!(img.len(), 100 * 60 * 3);
    let red_pixels = img.chunks(3).filter(|p| p == &red).count();
    // A diagonal across the plot area, 2 pixels wide.
    let a = plot.area();
    assert!(red_pixels as f64 > (a.right - a.left).max(a.bottom - a.top), "{red_pixels}");
    // The top-right corner of the plot area carries the end of the line, the bottom-left its start.
    let at = |x: f64, y: f64| {
        let k = (y as usize * 100 + x as usize) * 3;
        img[k..k + 3].to_vec()
    };
    assert_eq!(at(a.right, a.top), red);
    assert_eq!(at(a.left + 1.0, a.bottom - 1.0), red);
    // A plot with no room (the size fields are public) renders to an empty buffer.
    let mut empty = plot.clone().title("t").labels("x", "y");
    (empty.width, empty.height) = (0, 0);
    assert!(empty.render().is_empty());
}

#[test]
fn line_plot_writes_its_title_labels_ticks_and_legend() {
    use cvasoccer_experiments::plot::INK;
    let bare = LinePlot::new(320, 200).with("", vec![(0.0, 0.0), (3000.0, 1.0)], [200, 40, 40]);
    let labelled = bare.clone().title("Learning").labels("episode", "success").with(
        "CVA states",
        vec![(0.0, 0.5), (3000.0, 0.6)],
        [30, 90, 200],
    );
    let ink_in = |plot: &LinePlot, x: std::ops::Range<usize>, y: std::ops::Range<usize>| {
        let img = plot.render();
        y.flat_map(|yy| x.clone().map(move |xx| (yy * 320 + xx) * 3))
            .filter(|&k| img[k..k + 3] == INK)
            .count()
    };
    let (b, l) = (bare.area(), labelled.area());
    // The text takes room: the plot area shrinks on the left (y label), top (title) and bottom.
    assert!(l.left > b.left && l.top > b.top && l.bottom < b.bottom, "{b:?} {l:?}");
    // Tick labels left of the y axis and under the x axis, in both plots.
    for (plot, a) in [(&bare, b), (&labelled, l)] {
        assert!(ink_in(plot, 0..a.left as usize - 2, a.top as usize..a.bottom as usize) > 40);
        assert!(ink_in(plot, a.left as usize..320, a.bottom as usize + 2..200) > 40);
    }
    // The title above the plot area (right of the y tick labels), only when there is one.
    assert_eq!(ink_in(&bare, b.left as usize + 1..320, 0..b.top as usize - 1), 0);
    assert!(ink_in(&labelled, l.left as usize + 1..320, 0..l.top as usize - 1) > 20);
    // The legend names the named series only: ink in the area's top-right corner.
    let corner = |a: cvasoccer_experiments::plot::Area| {
        (a.right as usize - 100..a.right as usize, a.top as usize + 2..a.top as usize + 20)
    };
    let (x, y) = corner(l);
    assert!(ink_in(&labelled, x, y) > 30);
    let (x, y) = corner(b);
    assert_eq!(ink_in(&bare, x, y), 0);
}

/// The `--quick` Table 2 of the passing task: with each kind at its tuned resolution both
/// learners pass, on every seed, most of the time (measured: current 70.0 %, CVA 58.3 %); on the
/// report seeds the two are within 5 points (`docs/experiments.md`). A change to the pipeline that
/// breaks either state kind's learning fails here.
#[test]
fn quick_passing_learners_learn_on_either_state() {
    use cvasoccer_experiments::StateKind;
    use cvasoccer_sim::task::TaskKind;
    let mut config = ReproduceConfig::quick().table2;
    config.tasks = vec![TaskKind::Pass];
    let t = cvasoccer_experiments::tables::table2(&config, None, None).unwrap();
    let cell = |state| t.cells.iter().find(|c| c.state == state).unwrap();
    let (current, cva) = (cell(StateKind::Current), cell(StateKind::Cva));
    assert_eq!(current.success.len(), 2);
    for (a, b) in current.success.iter().zip(&cva.success) {
        assert!(*a >= 0.45 && *b >= 0.45, "current {a}, CVA {b}");
    }
    assert!((cva.mean - current.mean).abs() < 0.3, "CVA {} vs current {}", cva.mean, current.mean);
}

#[test]
fn row_spreads_count_lags_and_orders() {
    use cvasoccer_experiments::tables::{MeanStd, RowSpread};
    assert_eq!(RowSpread::counts(&[3, 2, 3, 3]), vec![(2, 1), (3, 3)]);
    assert_eq!(RowSpread::min_median_max(&[4, 9, 6, 5]), Some((4, 5, 9)));
    assert_eq!(RowSpread::min_median_max(&[]), None);
    let m = MeanStd::of([1.0, 3.0, f64::NAN]);
    assert_eq!((m.mean, m.n), (2.0, 2));
    assert!((m.std - 2.0_f64.sqrt()).abs() < 1e-12);
}
