//! `pidsph report`: the committed studies' pages as a person sees them, rendered in headless
//! Chromium (Debian's `chromium`, which `.ci/run` installs; without it, and without
//! `PIDSPH_REQUIRE_CHROMIUM` set, the browser checks are skipped with a message), and what a
//! damaged folder gets.

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::{fresh, outcome, pidsph};

const CHROMIUM: &str = "/usr/bin/chromium";

/// A copy of a committed results folder to write a report into (the committed folders stay as
/// they are).
fn copy_of(name: &str, test: &str) -> PathBuf {
    let from = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("results")
        .join(name);
    let to = fresh(&format!("report-{test}-{name}"));
    copy_dir(&from, &to);
    // A page an earlier `pidsph run` or `report` left in the working tree (it is not committed).
    let _ = std::fs::remove_file(to.join("report.html"));
    to
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.path().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

/// Every file under `dir`, relative to it.
fn files(dir: &Path) -> BTreeSet<PathBuf> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                out.insert(path.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out
}

/// The run ids of a `runs.csv`, in order.
fn run_ids(folder: &Path) -> Vec<String> {
    let table = pidsph::output::Csv::read(&folder.join("runs.csv")).unwrap();
    table.rows.iter().map(|r| r[0].clone()).collect()
}

/// The rendered page (the DOM after its script ran) and the browser's console lines, or `None`
/// when no browser is installed and none is required.
fn render(page: &Path, fragment: &str) -> Option<(String, Vec<String>)> {
    if !Path::new(CHROMIUM).exists() {
        assert!(
            std::env::var_os("PIDSPH_REQUIRE_CHROMIUM").is_none(),
            "PIDSPH_REQUIRE_CHROMIUM is set and {CHROMIUM} is missing"
        );
        eprintln!("skipped: no {CHROMIUM} (apt-get install chromium)");
        return None;
    }
    // A profile of its own for each start: tests render at once, and a shared profile is locked.
    static STARTS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let start = STARTS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let profile = fresh(&format!(
        "chromium-profile-{}-{start}",
        page.parent()
            .unwrap()
            .file_name()
            .unwrap()
            .to_string_lossy()
    ));
    let mut command = Command::new(CHROMIUM);
    command.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--enable-logging=stderr",
        "--v=0",
        "--virtual-time-budget=10000",
        &format!("--user-data-dir={}", profile.display()),
        "--dump-dom",
        &format!("file://{}{fragment}", page.display()),
    ]);
    let (code, dom, stderr) = outcome(command);
    assert_eq!(code, 0, "chromium: {stderr}");
    let console = stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect();
    Some((dom, console))
}

/// The rows of the rendered runs table: each row's cells' text (tags stripped).
fn table_rows(dom: &str) -> Vec<Vec<String>> {
    let start = dom.find("id=\"runs\"").expect("a runs table");
    let body = &dom[start..];
    let body = &body[body.find("<tbody>").unwrap()..body.find("</tbody>").unwrap()];
    body.split("<tr>")
        .skip(1)
        .map(|row| {
            row.split("<td")
                .skip(1)
                .map(|cell| {
                    let inner = &cell[cell.find('>').unwrap() + 1..];
                    let inner = &inner[..inner.find("</td>").unwrap_or(inner.len())];
                    let mut text = String::new();
                    let mut in_tag = false;
                    for c in inner.chars() {
                        match c {
                            '<' => in_tag = true,
                            '>' => in_tag = false,
                            c if !in_tag => text.push(c),
                            _ => {}
                        }
                    }
                    text
                })
                .collect()
        })
        .collect()
}

/// Every committed study's report: one self-contained file and nothing else written; one
/// table row and one section per run, each row linking to its section; every study figure
/// inline; in the browser the table has one row per run, sorting by a column (`#sort=`) orders
/// the rows by it (and `#sort=-` the other way), every figure renders and the console stays
/// silent.
#[test]
fn the_committed_studies_reports_render_in_a_browser() {
    let results = Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
    let mut studies: Vec<String> = std::fs::read_dir(&results)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("runs.csv").is_file())
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    studies.sort();
    assert!(studies.len() >= 8, "{studies:?}");
    let mut sorted_studies = 0;
    for name in &studies {
        let (name, sort_by) = (name.as_str(), "density_error_mean");
        let folder = copy_of(name, "render");
        let before = files(&folder);
        let (code, _, stderr) = pidsph(&["report", folder.to_str().unwrap(), "-q"]);
        assert_eq!(code, 0, "{stderr}");
        let after = files(&folder);
        let added: Vec<_> = after.difference(&before).collect();
        assert_eq!(
            added,
            [Path::new("report.html")],
            "{name}: writes report.html only"
        );
        let page = folder.join("report.html");
        let html = std::fs::read_to_string(&page).unwrap();
        for attribute in ["src=\"http", "href=\"http", "src=\"//", "<link"] {
            assert!(
                !html.contains(attribute),
                "{name}: {attribute}: not self-contained"
            );
        }
        // Figures are images of data URIs, and nothing else is an image.
        assert_eq!(
            html.matches("<img").count(),
            html.matches("src=\"data:image/svg+xml;base64,").count(),
            "{name}: an image from elsewhere"
        );
        let ids = run_ids(&folder);
        for id in &ids {
            assert!(
                html.contains(&format!("href=\"#run-{id}\"")),
                "{name}: row {id}"
            );
            assert!(
                html.contains(&format!("<section id=\"run-{id}\">")),
                "{name}: {id}"
            );
        }
        let study_figures = std::fs::read_dir(folder.join("figures"))
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .path()
                    .extension()
                    .is_some_and(|x| x == "svg")
            })
            .count();
        assert!(study_figures > 0);
        let figures = html.matches("<figure>").count();
        assert!(
            figures > study_figures,
            "{name}: the study's and the runs' figures"
        );

        let Some((dom, console)) = render(&page, "") else {
            continue;
        };
        assert!(console.is_empty(), "{name}: console: {console:?}");
        assert!(
            dom.contains(&format!("data-figures=\"{figures}\"")),
            "{name}"
        );
        assert!(dom.contains("data-broken-figures=\"0\""), "{name}");
        let rows = table_rows(&dom);
        assert_eq!(rows.len(), ids.len(), "{name}: one row per run");
        // Sorted by a score: the rows come in its order (empty cells last).
        let (dom, console) = render(&page, &format!("#sort={sort_by}")).unwrap();
        assert!(console.is_empty(), "{console:?}");
        let table = pidsph::output::Csv::read(&folder.join("runs.csv")).unwrap();
        let k = table.index(sort_by);
        let sorted = table_rows(&dom);
        assert_eq!(sorted.len(), ids.len());
        // A study of one run with the score (a confirmation at a finer resolution, or beside
        // a stopped run) has nothing to order; the others must order theirs.
        let values: Vec<f64> = k
            .map(|k| sorted.iter().filter_map(|r| r[k].parse().ok()).collect())
            .unwrap_or_default();
        if let (Some(k), true) = (k, values.len() >= 2) {
            sorted_studies += 1;
            assert!(
                values.windows(2).all(|w| w[0] <= w[1]),
                "{name}: {values:?}"
            );
            let (dom, _) = render(&page, &format!("#sort=-{sort_by}")).unwrap();
            let reversed: Vec<f64> = table_rows(&dom)
                .iter()
                .filter_map(|r| r[k].parse().ok())
                .collect();
            assert!(
                reversed.windows(2).all(|w| w[0] >= w[1]),
                "{name}: {reversed:?}"
            );
            assert_ne!(values, reversed);
        }
    }
    if Path::new(CHROMIUM).exists() {
        assert!(
            sorted_studies >= 8,
            "{sorted_studies} studies' tables were sorted"
        );
    }
}

/// A damaged study folder still gets its page, which says what is missing: a runs table torn
/// in its last line keeps the other rows, a run without `summary.csv` and a run folder the
/// table does not list are named; a folder that is neither a study nor a run is refused.
#[test]
fn a_damaged_study_gets_a_report_that_says_what_is_missing() {
    let folder = copy_of("paper-hydrostatic", "damaged");
    let ids = run_ids(&folder);
    let table = folder.join("runs.csv");
    let text = std::fs::read_to_string(&table).unwrap();
    let torn = &text[..text.trim_end().rfind(',').unwrap()];
    std::fs::write(&table, torn).unwrap();
    std::fs::remove_file(folder.join("runs").join(&ids[0]).join("summary.csv")).unwrap();
    std::fs::create_dir_all(folder.join("runs").join("0123456789abcdef")).unwrap();
    std::fs::remove_dir_all(folder.join("figures")).unwrap();
    let (code, _, stderr) = pidsph(&["report", folder.to_str().unwrap(), "-q"]);
    assert_eq!(code, 0, "{stderr}");
    let html = std::fs::read_to_string(folder.join("report.html")).unwrap();
    let problems = &html[html.find("id=problems").expect("a list of problems")..];
    let problems = &problems[..problems.find("</div>").unwrap()];
    assert!(
        problems.contains(&format!("line {}", ids.len() + 1)),
        "{problems}"
    );
    assert!(problems.contains(&format!("run {}", ids[0])), "{problems}");
    assert!(problems.contains("0123456789abcdef"), "{problems}");
    assert!(problems.contains("figures"), "{problems}");
    for id in &ids[..ids.len() - 1] {
        assert!(html.contains(&format!("<section id=\"run-{id}\">")));
    }
    assert!(!html.contains(&format!("<section id=\"run-{}\">", ids[ids.len() - 1])));
    if let Some((dom, console)) = render(&folder.join("report.html"), "") {
        assert!(console.is_empty(), "{console:?}");
        assert_eq!(table_rows(&dom).len(), ids.len() - 1);
    }

    let neither = fresh("report-neither");
    std::fs::create_dir_all(&neither).unwrap();
    let (code, _, stderr) = pidsph(&["report", neither.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("neither a study folder"), "{stderr}");
    assert!(files(&neither).is_empty(), "nothing written");
    let (code, _, stderr) = pidsph(&["report", "/nonexistent/folder"]);
    assert_eq!(code, 2, "{stderr}");
}

/// Issue 48: a report is a page people share and open from results other people wrote, so the
/// folder it reads is not trusted. An SVG of `figures/` with a script or an `onload` handler
/// cannot run (figures are images); a run id that climbs out of the folder, a `runs.csv` or a
/// run folder that is a link out of it, are not read (each said in the problems); NUL bytes in
/// the table do not reach the page; a `report.html` that is a link is replaced, not written
/// through.
#[cfg(unix)]
#[test]
fn a_shared_folder_cannot_reach_outside_itself_or_script_the_page() {
    use std::os::unix::fs::symlink;
    let folder = copy_of("paper-hydrostatic", "hostile");
    let outside = fresh("report-hostile-outside");
    std::fs::create_dir_all(outside.join("run")).unwrap();
    std::fs::write(outside.join("run/config.toml"), "SECRET_CONFIG = 1\n").unwrap();
    std::fs::write(outside.join("page.html"), "SECRET_PAGE").unwrap();
    let ids = run_ids(&folder);
    // An SVG that would act in the reader's browser if it were inlined.
    std::fs::write(
        folder.join("figures/evil.svg"),
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"20\" height=\"20\" onload=\"document.body.setAttribute('data-pwned','onload')\"><script>document.body.setAttribute('data-pwned','script')</script><rect width=\"20\" height=\"20\"/></svg>",
    )
    .unwrap();
    // A row whose run id climbs to the outside run, and a NUL in another row's reason.
    let table = folder.join("runs.csv");
    let text = std::fs::read_to_string(&table).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let climbing = format!(
        "../../{}/run{}",
        outside.file_name().unwrap().to_string_lossy(),
        &lines[1][lines[1].find(',').unwrap()..]
    );
    let header: Vec<&str> = lines[0].split(',').collect();
    let reason = header.iter().position(|h| *h == "status_reason").unwrap();
    let mut cells: Vec<String> = lines[2].split(',').map(str::to_string).collect();
    cells[reason] = "bad\0byte".into();
    lines[2] = cells.join(",");
    lines.push(climbing);
    std::fs::write(&table, lines.join("\n") + "\n").unwrap();
    // A run folder that is a link out of the folder.
    let linked = folder.join("runs").join(&ids[0]);
    std::fs::remove_dir_all(&linked).unwrap();
    symlink(outside.join("run"), &linked).unwrap();
    // A report.html that is a link to a file outside.
    symlink(outside.join("page.html"), folder.join("report.html")).unwrap();

    let (code, _, stderr) = pidsph(&["report", folder.to_str().unwrap(), "-q"]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(
        std::fs::read_to_string(outside.join("page.html")).unwrap(),
        "SECRET_PAGE",
        "the link's target is untouched"
    );
    let page = folder.join("report.html");
    assert!(!std::fs::symlink_metadata(&page).unwrap().is_symlink());
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(!html.contains("SECRET_CONFIG"), "read outside the folder");
    assert!(!html.contains('\0'), "a NUL byte in the page");
    assert!(
        !html.contains("data-pwned") && !html.contains("<svg"),
        "markup inlined"
    );
    let problems = &html[html.find("id=problems").expect("a list of problems")..];
    let problems = &problems[..problems.find("</div>").unwrap()];
    for words in [
        "is not a run id",
        "leads out of the folder",
        "control characters",
    ] {
        assert!(problems.contains(words), "{words}: {problems}");
    }
    // A runs.csv that is a link out of the folder is not read either.
    std::fs::write(outside.join("runs.csv"), "run_id,status\nSECRET_TABLE,ok\n").unwrap();
    std::fs::remove_file(&table).unwrap();
    symlink(outside.join("runs.csv"), &table).unwrap();
    let (code, _, stderr) = pidsph(&["report", folder.to_str().unwrap(), "-q"]);
    assert_eq!(code, 0, "{stderr}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(!html.contains("SECRET_TABLE"), "followed runs.csv out");
    assert!(html.contains("leads out of the folder"));

    // In a browser: the hostile SVG shows as a picture, and nothing of it ran.
    lines.pop();
    std::fs::remove_file(&table).unwrap();
    std::fs::write(&table, lines.join("\n") + "\n").unwrap();
    let (code, _, stderr) = pidsph(&["report", folder.to_str().unwrap(), "-q"]);
    assert_eq!(code, 0, "{stderr}");
    if let Some((dom, console)) = render(&page, "") {
        assert!(!dom.contains("data-pwned"), "the SVG's script ran");
        assert!(dom.contains("data-broken-figures=\"0\""), "{console:?}");
    }
}

/// A run folder's page: its scores with units, its settings as the command that reruns it,
/// and every time-series figure.
#[test]
fn a_run_folder_gets_its_own_page() {
    let study = copy_of("paper-hydrostatic", "run");
    let id = &run_ids(&study)[0];
    let run = study.join("runs").join(id);
    let (code, _, stderr) = pidsph(&["report", run.to_str().unwrap(), "-q"]);
    assert_eq!(code, 0, "{stderr}");
    let html = std::fs::read_to_string(run.join("report.html")).unwrap();
    assert!(html.contains(&format!("<h1>run {id}</h1>")));
    assert!(
        html.contains("pidsph simulate hydrostatic"),
        "the rerun command"
    );
    // The scores with their units, each value shortened but kept whole as its sort key.
    let mean_dt = &html[html.find("<td class=t>mean_dt</td>").expect("scores")..];
    let mean_dt = &mean_dt[..mean_dt.find("</tr>").unwrap()];
    assert!(mean_dt.ends_with("<td class=t>s</td>"), "{mean_dt}");
    let summary = pidsph::output::Csv::read(&run.join("summary.csv")).unwrap();
    let whole = &summary.rows[0][summary.index("mean_dt").unwrap()];
    assert!(
        mean_dt.contains(&format!(">{whole}<")) || mean_dt.contains(&format!("data-v=\"{whole}\"")),
        "{mean_dt} against {whole}"
    );
    let columns = std::fs::read_to_string(run.join("timeseries.csv"))
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .split(',')
        .count();
    // Every column but `t` (and `ki_scale`, drawn only when it moved).
    assert!(html.matches("<figure>").count() >= columns - 2);
}

/// A screenshot of a rendered report, to look at (`cargo test --release --test report --
/// --ignored`): target/tmp/report-screenshot.png.
#[test]
#[ignore]
fn screenshot_of_a_report() {
    let folder = copy_of("cheapest-incompressible-dambreak", "screenshot");
    let (code, _, stderr) = pidsph(&["report", folder.to_str().unwrap(), "-q"]);
    assert_eq!(code, 0, "{stderr}");
    let shot = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report-screenshot.png");
    let profile = fresh("chromium-profile-shot");
    let (code, _, stderr) = outcome({
        let mut c = Command::new(CHROMIUM);
        c.args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--window-size=1400,2400",
            &format!("--user-data-dir={}", profile.display()),
            &format!("--screenshot={}", shot.display()),
            &format!("file://{}", folder.join("report.html").display()),
        ]);
        c
    });
    assert_eq!(code, 0, "{stderr}");
    assert!(shot.is_file());
}
