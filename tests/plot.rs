//! Figures (issue 8): every figure kind is written as a valid, non-blank PNG of the documented
//! size and a well-formed SVG: time series and vertical profiles (hydrostatic run), particle
//! fields with a colour bar (dam-break snapshot), heatmaps over two swept gains with the
//! predicted stability boundary, and optimisation convergence.

mod common;

use std::path::Path;

use common::{fresh, pidsph};

/// A PNG that decodes, has the figure size and is not one flat colour; its SVG twin.
fn assert_figure(png: &Path) {
    let image = image::open(png)
        .unwrap_or_else(|e| panic!("{}: not a PNG: {e}", png.display()))
        .to_rgb8();
    assert_eq!(
        (image.width(), image.height()),
        pidsph::plot::SIZE,
        "{}",
        png.display()
    );
    let first = image.get_pixel(0, 0);
    let different = image.pixels().filter(|p| *p != first).count();
    assert!(
        different > 1000,
        "{}: only {different} pixels differ from the background",
        png.display()
    );
    let svg = std::fs::read_to_string(png.with_extension("svg")).expect("the SVG twin");
    assert!(
        svg.trim_start().starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
        "{}: not an SVG document",
        png.display()
    );
    assert!(svg.contains("<text"), "{}: no text", png.display());
}

fn figures(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir.join("figures"))
        .expect("a figures folder")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png"))
        .collect();
    names.sort();
    names
}

#[test]
fn run_folders_get_time_series_profiles_and_fields() {
    let column = fresh("plot-column");
    let dambreak = fresh("plot-dambreak");
    let c = column.to_str().unwrap();
    let d = dambreak.to_str().unwrap();
    let (code, _, err) = pidsph(&[
        "simulate",
        "hydrostatic",
        "--set",
        "numerics.end_time=0.3",
        "--out",
        c,
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = pidsph(&[
        "simulate",
        "dambreak",
        "--set",
        "case.dp=0.04",
        "--set",
        "numerics.end_time=0.12",
        "--set",
        "case.field_times=[0.1]",
        "--out",
        d,
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    for dir in [&column, &dambreak] {
        let (code, out, err) = pidsph(&["plot", dir.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("figures"), "{out}");
    }
    let column_figures = figures(&column);
    for expected in [
        "timeseries-mean_density.png",
        "timeseries-div_rms.png",
        "profile-density.png",
        "profile-pressure.png",
    ] {
        assert!(
            column_figures.contains(&expected.to_string()),
            "{column_figures:?}"
        );
    }
    let dambreak_figures = figures(&dambreak);
    for expected in [
        "timeseries-front_x.png",
        "timeseries-probe_p1.png",
        "field-0.1-density.png",
        "field-0.1-pressure.png",
        "field-0.1-div.png",
    ] {
        assert!(
            dambreak_figures.contains(&expected.to_string()),
            "{dambreak_figures:?}"
        );
    }
    for name in column_figures {
        assert_figure(&column.join("figures").join(name));
    }
    for name in dambreak_figures {
        assert_figure(&dambreak.join("figures").join(name));
    }
}

#[test]
fn studies_get_heatmaps_overlays_and_convergence() {
    let dir = fresh("plot-studies");
    std::fs::create_dir_all(&dir).unwrap();
    let grid = dir.join("grid.toml");
    std::fs::write(
        &grid,
        r#"name = "grid"
description = "a 3 x 2 grid"
case = "hydrostatic"
[base]
"numerics.end_time" = 0.2
[[axes]]
path = "eos.ki_factor"
values = [0.5, 2.0, 50.0]
[[axes]]
path = "eos.kd_factor"
values = [0.5, 1.0]
"#,
    )
    .unwrap();
    let out = dir.join("grid-out");
    let (code, _, err) = pidsph(&[
        "run",
        grid.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let names = figures(&out);
    for expected in [
        "heatmap-density_error_mean.png",
        "heatmap-density_oscillation.png",
        "timeseries-mean_density.png",
        "profile-density.png",
    ] {
        assert!(names.contains(&expected.to_string()), "{names:?}");
    }
    for name in &names {
        assert_figure(&out.join("figures").join(name));
    }
    // The predicted boundary is drawn: its legend entry is in the SVG.
    let svg = std::fs::read_to_string(out.join("figures/heatmap-density_error_mean.svg")).unwrap();
    assert!(svg.contains("predicted stability limit"));

    let optimise = dir.join("optimise.toml");
    std::fs::write(
        &optimise,
        r#"name = "opt"
description = "a short optimisation"
case = "hydrostatic"
[base]
"numerics.end_time" = 0.2
[optimise]
solver = "nelder-mead"
max_evaluations = 4
seed = 1
parameters = [{ path = "eos.ki_factor", min = 0.1, max = 10.0, scale = "log" }]
"#,
    )
    .unwrap();
    let out = dir.join("opt-out");
    let (code, _, err) = pidsph(&[
        "run",
        optimise.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_figure(&out.join("figures/convergence.png"));
    assert_figure(&out.join("figures/convergence-time.png"));

    // --no-plots leaves the figures out.
    let bare = dir.join("bare");
    let (code, _, err) = pidsph(&[
        "run",
        grid.to_str().unwrap(),
        "--out",
        bare.to_str().unwrap(),
        "-q",
        "--no-plots",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!bare.join("figures").exists());
}

#[test]
fn plotting_a_folder_without_results_is_bad_input() {
    let dir = fresh("plot-empty");
    std::fs::create_dir_all(&dir).unwrap();
    let (code, _, err) = pidsph(&["plot", dir.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("runs.csv") && err.contains("timeseries.csv"),
        "{err}"
    );
    let (code, _, err) = pidsph(&["plot", dir.join("missing").to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
}

/// Damaged tables are bad input (exit 2, the file and the line named), not a crash or exit 1:
/// a `timeseries.csv` with invalid UTF-8 and a `runs.csv` with a ragged row given to `plot`, a
/// shard table with a ragged row given to `merge`; and `--out` under an existing file.
#[test]
fn damaged_tables_and_an_out_folder_under_a_file_are_bad_input() {
    let dir = fresh("plot-damaged");
    let run = dir.join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(
        run.join("timeseries.csv"),
        b"t,div_rms\n0.0,1.0\n0.1,\xff\xfe\n",
    )
    .unwrap();
    let (code, _, err) = pidsph(&["plot", run.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("timeseries.csv") && err.contains("line 3"),
        "{err}"
    );

    let study = dir.join("study");
    std::fs::create_dir_all(&study).unwrap();
    std::fs::write(
        study.join("runs.csv"),
        "run_id,status,div_rms\nab,ok,1.0\ncd,ok\n",
    )
    .unwrap();
    let (code, _, err) = pidsph(&["plot", study.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("runs.csv") && err.contains("line 3"), "{err}");

    std::fs::create_dir_all(study.join("shards")).unwrap();
    std::fs::write(study.join(".study-runs"), "ab\ncd\n").unwrap();
    std::fs::write(study.join("runs.csv"), "run_id,status\nab,ok\n").unwrap();
    // Damage before the last line (a torn last line is a kill mid-write, dropped on resume).
    let shard = study.join("shards").join("runs-1-of-2.csv");
    for damaged in [
        &b"run_id,status\ncd,ok,extra\nef,ok\n"[..],
        &b"run_id,status\ncd,\xff\nef,ok\n"[..],
    ] {
        std::fs::write(&shard, damaged).unwrap();
        let (code, _, err) = pidsph(&["merge", study.to_str().unwrap(), "--no-plots"]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("runs-1-of-2.csv"), "{err}");
    }

    let file = dir.join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let under = file.join("out");
    let (code, _, err) = pidsph(&[
        "simulate",
        "hydrostatic",
        "--set",
        "numerics.max_steps=1",
        "--out",
        under.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("is a file"), "{err}");
}

/// Names read from a folder never steer where figures go or what is read: a time-series column
/// named `x/../../../../escaped` gives a figure inside `figures/`, nothing above it, and a
/// `runs.csv` whose run id climbs out of the folder is refused (exit 2, the row named).
#[test]
fn names_from_data_cannot_write_or_read_outside_the_folder() {
    let root = fresh("plot-escape");
    let run = root.join("a").join("b").join("run");
    let (code, _, err) = pidsph(&[
        "simulate",
        "hydrostatic",
        "--set",
        "numerics.end_time=0.05",
        "--out",
        run.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let series = run.join("timeseries.csv");
    let text = std::fs::read_to_string(&series).unwrap();
    std::fs::write(
        &series,
        text.replacen("mean_density", "x/../../../../escaped", 1),
    )
    .unwrap();
    let (code, _, err) = pidsph(&["plot", run.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let escaped = |dir: &Path| {
        std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .any(|e| e.file_name().to_string_lossy().contains("escaped"))
    };
    assert!(escaped(&run.join("figures")), "{:?}", figures(&run));
    for dir in [&root, &root.join("a"), &root.join("a").join("b"), &run] {
        assert!(!escaped(dir), "a figure escaped into {}", dir.display());
    }

    let study = root.join("study");
    std::fs::create_dir_all(&study).unwrap();
    std::fs::write(
        study.join("runs.csv"),
        "run_id,eos.ki_factor,status\n0123456789abcdef,1,ok\n../../../etc,2,ok\n",
    )
    .unwrap();
    let (code, _, err) = pidsph(&["plot", study.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("row 3") && err.contains("not a run id"),
        "{err}"
    );
}

/// A factorial of named levels (the EOS against the diffusion) gets heatmaps over its levels,
/// one cell a run, whose tick labels are the levels' names: the committed factorials had no
/// figure before (more runs than an overlay takes, and no numeric axis).
#[test]
fn a_factorial_of_named_levels_gets_heatmaps_of_its_levels() {
    let dir = fresh("plot-levels");
    std::fs::create_dir_all(&dir).unwrap();
    let study = dir.join("levels.toml");
    std::fs::write(
        &study,
        r#"name = "levels"
description = "test"
case = "hydrostatic"

[base]
"case.dp" = 0.04
"case.width" = 0.4
"numerics.end_time" = 0.05
"numerics.integrator" = "kick-drift-kick"

[[axes]]
path = "eos.model"
values = ["tait", "pid", "pid-levelled"]

[[axes]]
path = "density_diffusion.model"
values = ["none", "fourtakas"]
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let (code, _, stderr) = pidsph(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let names = figures(&out);
    for score in ["density_error_mean", "pressure_error"] {
        let name = format!("heatmap-{score}.png");
        assert!(names.contains(&name), "{names:?}");
        assert_figure(&out.join("figures").join(&name));
        let svg = std::fs::read_to_string(out.join("figures").join(format!("heatmap-{score}.svg")))
            .unwrap();
        for level in ["tait", "pid-levelled", "fourtakas", "none"] {
            assert!(
                svg.contains(&format!(">\n{level}\n<")),
                "{score}: no tick `{level}`"
            );
        }
    }
}
