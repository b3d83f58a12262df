//! The report as one HTML page: inline CSS, the figures as images and a small inline script
//! that sorts the runs table (click a column's head; `#sort=<column>` or `#sort=-<column>` in the
//! address sorts on load, so a sorted view can be linked) and counts the figures that failed to
//! render into `<body data-broken-figures>`. No network, no external file.
//!
//! Every figure, the study's from `figures/` and the runs' drawn here, goes into the page as an
//! `<img>` of a `data:image/svg+xml` URI, never as inline markup: a browser runs no script of an
//! SVG shown as an image and loads nothing it names, so an SVG someone put in a shared folder
//! (with a `<script>` or an `onload` handler) cannot act in the reader's browser. All text is
//! escaped, control characters (NUL, ...) shown as U+FFFD.

use std::fmt::Write;

use base64::Engine;

use super::{Report, RunSection};
use crate::scores::columns;

/// Whether `c` is a control character that a page must not carry as it is (every C0 control
/// but tab, line feed and carriage return, DEL, the C1 controls).
pub fn is_hidden_control(c: char) -> bool {
    c.is_control() && !matches!(c, '\t' | '\n' | '\r')
}

/// `text` with `& < > " '` escaped, for element content and attribute values alike, and control
/// characters replaced by U+FFFD.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c if is_hidden_control(c) => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

/// An SVG document as an image's source: a base64 `data:` URI, which a browser shows without
/// running its scripts.
fn svg_image_source(svg: &str) -> String {
    format!(
        "data:image/svg+xml;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(svg)
    )
}

/// The anchor of a run's section.
fn anchor(run_id: &str) -> String {
    let safe: String = run_id
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect();
    format!("run-{safe}")
}

/// A number as a person reads it in a table: four significant digits (`0.1402`, `2.818e8`);
/// integers and text as they are. The full value goes in the cell's `data-v` (the sort key)
/// and `title` (shown on hover), so nothing is lost.
fn short(value: &str) -> String {
    let Ok(x) = value.parse::<f64>() else {
        return value.to_string();
    };
    if !x.is_finite() || !value.contains(['.', 'e', 'E']) {
        return value.to_string();
    }
    if x == 0.0 {
        return "0".to_string();
    }
    let magnitude = x.abs().log10().floor();
    if (-3.0..5.0).contains(&magnitude) {
        let decimals = (3.0 - magnitude) as usize;
        let fixed = format!("{x:.decimals$}");
        let trimmed = if fixed.contains('.') {
            fixed.trim_end_matches('0').trim_end_matches('.')
        } else {
            &fixed
        };
        trimmed.to_string()
    } else {
        format!("{x:.3e}")
    }
}

/// A table cell of a value: shortened for reading, the full value kept as its sort key and
/// tooltip.
fn value_cell(value: &str) -> String {
    let shown = short(value);
    if shown == value {
        format!("<td>{}</td>", escape(value))
    } else {
        format!(
            "<td data-v=\"{0}\" title=\"{0}\">{1}</td>",
            escape(value),
            escape(&shown)
        )
    }
}

/// A column's head: its name and unit, as the CSV columns' documentation gives them.
fn head(column: &str) -> String {
    match columns::unit(column) {
        Some(unit) if unit != "-" && unit != "text" => {
            format!(
                "{} <span class=unit>({})</span>",
                escape(column),
                escape(unit)
            )
        }
        _ => escape(column),
    }
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:1.5em;color:#222;max-width:1400px}\
h1{font-size:1.6em}h2{margin-top:1.6em;border-bottom:1px solid #ccc}\
pre{background:#f6f6f6;padding:.6em;overflow:auto;max-height:24em}\
table{border-collapse:collapse;font-size:.85em}td,th{border:1px solid #ddd;padding:.2em .4em;text-align:right}\
th{background:#eee;cursor:pointer;position:sticky;top:0}td.t,th.t{text-align:left}\
.unit{font-weight:normal;color:#666}\
.status{padding:0 .4em;border-radius:.3em;color:#fff;font-weight:bold}\
.ok{background:#2a7a2a}.noisy{background:#c07a00}.unstable{background:#b02020}.timeout{background:#6040a0}.failed{background:#555}\
.problems{background:#fff3f3;border:1px solid #e0a0a0;padding:.4em 1em}\
.figures{display:flex;flex-wrap:wrap;gap:.5em}.figures figure{margin:0;width:480px}\
.figures img{width:100%;height:auto;border:1px solid #eee}figcaption{font-size:.8em;color:#555}\
.scroll{overflow:auto;max-height:40em}";

const SCRIPT: &str = r#"(function(){
var table=document.getElementById('runs');
function key(td){var v=td.getAttribute('data-v');if(v===null)v=td.textContent;var x=parseFloat(v);return isNaN(x)?{n:false,v:v}:{n:true,v:x};}
function sortBy(col,desc){if(!table)return;var heads=table.tHead.rows[0].cells,k=-1;
for(var i=0;i<heads.length;i++){if(heads[i].getAttribute('data-col')===col)k=i;}
if(k<0)return;var body=table.tBodies[0],rows=Array.prototype.slice.call(body.rows);
rows.sort(function(a,b){var x=key(a.cells[k]),y=key(b.cells[k]);
var ex=a.cells[k].textContent==='',ey=b.cells[k].textContent==='';if(ex!==ey)return ex?1:-1;
var c=(x.n&&y.n)?x.v-y.v:String(x.v).localeCompare(String(y.v));return desc?-c:c;});
rows.forEach(function(r){body.appendChild(r);});
table.setAttribute('data-sorted',(desc?'-':'')+col);}
if(table){var heads=table.tHead.rows[0].cells;for(var i=0;i<heads.length;i++){(function(h){
h.addEventListener('click',function(){var col=h.getAttribute('data-col');
sortBy(col,table.getAttribute('data-sorted')===col);});})(heads[i]);}}
var m=/sort=(-?)([^&]+)/.exec(location.hash);if(m)sortBy(decodeURIComponent(m[2]),m[1]==='-');
window.addEventListener('load',function(){var broken=0,figs=document.querySelectorAll('figure img');
for(var j=0;j<figs.length;j++){var f=figs[j];if(!f.complete||!(f.naturalWidth>0))broken++;}
document.body.setAttribute('data-figures',figs.length);
document.body.setAttribute('data-broken-figures',broken);});
})();"#;

/// The whole page.
pub fn render(report: &Report) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8><title>{}</title><style>{STYLE}</style></head><body>\n<h1>{}</h1>\n<p>Folder <code>{}</code>. Rerun: <code>{}</code></p>\n",
        escape(&report.title),
        escape(&report.title),
        escape(&report.folder.display().to_string()),
        escape(&report.rerun)
    );
    if !report.problems.is_empty() {
        h.push_str("<div class=problems id=problems><h2>Missing or damaged</h2><ul>\n");
        for p in &report.problems {
            let _ = writeln!(h, "<li>{}</li>", escape(p));
        }
        h.push_str("</ul></div>\n");
    }
    summary(&mut h, report);
    runs_table(&mut h, report);
    if !report.figures.is_empty() {
        h.push_str("<h2 id=figures>Figures</h2><div class=figures>\n");
        for (name, svg) in &report.figures {
            figure(&mut h, name, svg);
        }
        h.push_str("</div>\n");
    }
    if !report.runs.is_empty() {
        h.push_str("<h2 id=runs-detail>Runs</h2>\n");
        for run in &report.runs {
            run_section(&mut h, run, report.runs.len() > 1);
        }
    }
    if let Some(definition) = &report.definition {
        let _ = writeln!(
            h,
            "<h2 id=definition>Definition</h2><pre>{}</pre>",
            escape(definition)
        );
    }
    let _ = write!(h, "<script>{SCRIPT}</script>\n</body></html>\n");
    h
}

fn figure(h: &mut String, name: &str, svg: &str) {
    let _ = writeln!(
        h,
        "<figure><img alt=\"{}\" src=\"{}\"><figcaption>{}</figcaption></figure>",
        escape(name),
        svg_image_source(svg),
        escape(name)
    );
}

fn status_badge(status: &str) -> String {
    let class = match status {
        "ok" | "noisy" | "unstable" | "timeout" | "failed" => status,
        _ => "failed",
    };
    if status.is_empty() {
        return String::new();
    }
    format!("<span class=\"status {class}\">{}</span>", escape(status))
}

/// The summary: the runs by verdict, the ranking, the best runs, what separates compared runs,
/// when and why each pruned run was stopped, the optimiser's progress and the stability
/// prediction's verdicts.
fn summary(h: &mut String, report: &Report) {
    h.push_str("<h2 id=summary>Summary</h2>\n");
    status_counts(h, report);
    ranking_line(h, report);
    best_runs(h, report);
    comparison_lines(h, report);
    pruned_runs(h, report);
    optimiser_line(h, report);
    stability_table(h, report);
}

/// The count of runs by verdict.
fn status_counts(h: &mut String, report: &Report) {
    if let Some(table) = &report.table {
        let mut counts: std::collections::BTreeMap<&str, usize> = Default::default();
        if let Some(k) = table.index("status") {
            for row in &table.rows {
                *counts.entry(row[k].as_str()).or_default() += 1;
            }
        }
        let parts: Vec<String> = counts
            .iter()
            .map(|(s, n)| format!("{n} {}", status_badge(s)))
            .collect();
        let _ = writeln!(h, "<p>{} runs: {}</p>", table.rows.len(), parts.join(", "));
    }
}

/// The study's ranking, in words.
fn ranking_line(h: &mut String, report: &Report) {
    if let Some(ranking) = &report.ranking {
        let _ = writeln!(h, "<p>Ranking: {}.</p>", escape(ranking));
    }
}

/// The best runs with their objective, settings and ranking columns.
fn best_runs(h: &mut String, report: &Report) {
    if !report.best.is_empty() {
        h.push_str("<table id=best><thead><tr><th class=t>best runs</th><th>objective</th>");
        for p in &report.parameters {
            let _ = write!(h, "<th>{}</th>", escape(p));
        }
        for c in &report.ranking_columns {
            let _ = write!(h, "<th>{}</th>", head(c));
        }
        h.push_str("</tr></thead><tbody>\n");
        for (k, (run_id, objective)) in report.best.iter().enumerate() {
            // A run past a bound carries the penalty (definition::past_bounds): say so.
            let shown = match crate::study::definition::excess_past_bounds(*objective) {
                Some(excess) => format!("past a bound by {:.1}%", 100.0 * excess),
                None => format!("{objective:.6e}"),
            };
            let _ = write!(
                h,
                "<tr><td class=t><a href=\"#{}\">{}</a></td><td>{shown}</td>",
                anchor(run_id),
                escape(run_id)
            );
            if let Some(run) = report.runs.iter().find(|r| &r.run_id == run_id) {
                for (_, v) in &run.settings {
                    h.push_str(&value_cell(v));
                }
            }
            for v in report.ranking_values.get(k).into_iter().flatten() {
                h.push_str(&value_cell(v));
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</tbody></table>\n");
    }
}

/// What separates the runs a study sets against each other (issue 44).
fn comparison_lines(h: &mut String, report: &Report) {
    if !report.comparisons.is_empty() {
        h.push_str("<ul id=comparisons>\n");
        for line in &report.comparisons {
            let _ = writeln!(h, "<li>{}</li>", escape(line));
        }
        h.push_str("</ul>\n");
    }
}

/// Each pruned run (issue 46, docs/pruning.md): when it was stopped (`status_time`, the
/// simulated time) and why (`status_reason`, the bound its scores broke for good).
fn pruned_runs(h: &mut String, report: &Report) {
    let Some(table) = &report.table else {
        return;
    };
    let (Some(id), Some(status)) = (table.index("run_id"), table.index("status")) else {
        return;
    };
    let pruned: Vec<&Vec<String>> = table
        .rows
        .iter()
        .filter(|row| row.get(status).map(String::as_str) == Some("pruned"))
        .collect();
    if pruned.is_empty() {
        return;
    }
    let _ = writeln!(
        h,
        "<p>{} pruned (stopped once their scores broke a bound for good):</p>\n<ul id=pruned>",
        pruned.len()
    );
    for row in pruned {
        let run_id = &row[id];
        let _ = writeln!(
            h,
            "<li><a href=\"#{}\">{}</a> at t = {} s: {}</li>",
            anchor(run_id),
            escape(run_id),
            escape(table.cell(row, "status_time").unwrap_or_default()),
            escape(table.cell(row, "status_reason").unwrap_or_default())
        );
    }
    h.push_str("</ul>\n");
}

/// How far the optimiser came.
fn optimiser_line(h: &mut String, report: &Report) {
    if let Some((evaluations, best, at)) = report.history {
        let _ = writeln!(
            h,
            "<p>Optimiser: {evaluations} evaluations, the best objective {best:.6e} reached at evaluation {at} (figure <em>convergence</em> below).</p>"
        );
        if report
            .figures
            .iter()
            .any(|(name, _)| name.starts_with("surrogate-"))
        {
            h.push_str("<p>What the search learnt: figures <em>surrogate-objective-k</em> and <em>surrogate-feasibility-k</em> below, the predicted objective and the probability that a run finishes ok within every bound over each pair k of parameters (the rest at the best), from Gaussian processes refitted to the search's evaluations, which are drawn on top, projected (docs/pruning.md).</p>\n");
        }
    }
}

/// The runs' verdicts against the linear prediction of their stability.
fn stability_table(h: &mut String, report: &Report) {
    if !report.stability.is_empty() {
        h.push_str("<table id=stability><thead><tr><th class=t>predicted stable (docs/stability.md)</th><th class=t>verdict</th><th>runs</th></tr></thead><tbody>\n");
        for (predicted, status, n) in &report.stability {
            let _ = writeln!(
                h,
                "<tr><td class=t>{}</td><td class=t>{}</td><td>{n}</td></tr>",
                escape(predicted),
                status_badge(status)
            );
        }
        h.push_str("</tbody></table>\n");
    }
}

fn runs_table(h: &mut String, report: &Report) {
    let Some(table) = &report.table else {
        return;
    };
    if report.runs.len() <= 1 && report.parameters.is_empty() {
        return;
    }
    h.push_str("<h2>Runs table</h2><p>Click a column's head to sort by it (again to reverse).</p><div class=scroll><table id=runs><thead><tr>");
    for column in &table.header {
        let class = if matches!(
            column.as_str(),
            "run_id" | "status" | "status_reason" | "integrator"
        ) {
            " class=t"
        } else {
            ""
        };
        let _ = write!(
            h,
            "<th{class} data-col=\"{}\">{}</th>",
            escape(column),
            head(column)
        );
    }
    h.push_str("</tr></thead><tbody>\n");
    for row in &table.rows {
        h.push_str("<tr>");
        for (column, value) in table.header.iter().zip(row) {
            match column.as_str() {
                "run_id" => {
                    let _ = write!(
                        h,
                        "<td class=t><a href=\"#{}\">{}</a></td>",
                        anchor(value),
                        escape(value)
                    );
                }
                "status" => {
                    let _ = write!(
                        h,
                        "<td class=t data-v=\"{}\">{}</td>",
                        escape(value),
                        status_badge(value)
                    );
                }
                "status_reason" | "integrator" => {
                    let _ = write!(h, "<td class=t>{}</td>", escape(value));
                }
                _ => h.push_str(&value_cell(value)),
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody></table></div>\n");
}

fn run_section(h: &mut String, run: &RunSection, fold: bool) {
    let _ = writeln!(
        h,
        "<section id=\"{}\"><h3>{} {}</h3>",
        anchor(&run.run_id),
        escape(&run.run_id),
        status_badge(&run.status)
    );
    if !run.status_reason.is_empty() {
        let _ = writeln!(h, "<p>Status reason: {}</p>", escape(&run.status_reason));
    }
    if !run.settings.is_empty() {
        let parts: Vec<String> = run
            .settings
            .iter()
            .map(|(p, v)| format!("<code>{} = {}</code>", escape(p), escape(v)))
            .collect();
        let _ = writeln!(h, "<p>Settings: {}</p>", parts.join(", "));
    }
    if !run.scores.is_empty() {
        h.push_str("<details><summary>Scores</summary><table><tbody>\n");
        for (column, value) in &run.scores {
            let unit = columns::unit(column).unwrap_or("-");
            let _ = writeln!(
                h,
                "<tr><td class=t>{}</td>{}<td class=t>{}</td></tr>",
                escape(column),
                value_cell(value),
                escape(unit)
            );
        }
        h.push_str("</tbody></table></details>\n");
    }
    if let Some(config) = &run.config {
        let _ = writeln!(
            h,
            "<details><summary>config.toml</summary><pre>{}</pre></details>",
            escape(config)
        );
    }
    if !run.figures.is_empty() {
        let open = if fold { "" } else { " open" };
        let _ = writeln!(
            h,
            "<details{open}><summary>Time series ({} figures)</summary><div class=figures>",
            run.figures.len()
        );
        for (name, svg) in &run.figures {
            figure(h, name, svg);
        }
        h.push_str("</div></details>\n");
    }
    h.push_str("</section>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_figures_are_images() {
        assert_eq!(
            escape("a<b & \"c\" 'd'>"),
            "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;"
        );
        assert_eq!(escape("a\0b\u{7}c\td\ne"), "a\u{FFFD}b\u{FFFD}c\td\ne");
        assert_eq!(anchor("ab/../c"), "run-ab----c");
        // The SVG's markup never reaches the page: only its base64, which decodes to it.
        let svg = "<svg width=\"1\" onload=\"alert(1)\"><script>alert(2)</script></svg>";
        let mut h = String::new();
        figure(&mut h, "f", svg);
        assert!(!h.contains("<svg") && !h.contains("<script") && !h.contains("onload"));
        let encoded = h
            .split("base64,")
            .nth(1)
            .and_then(|rest| rest.split('"').next())
            .unwrap();
        let decoded = base64::engine::general_purpose::STANDARD
            .decode(encoded)
            .unwrap();
        assert_eq!(decoded, svg.as_bytes());
    }

    /// Four significant digits shown, the full value kept; integers, text and values already
    /// short stay as they are.
    #[test]
    fn values_are_shown_short_and_kept_whole() {
        let cases = [
            ("0.14023314074957824", "0.1402"),
            ("12.632322452271032", "12.63"),
            ("15.0", "15"),
            ("281804600.0", "2.818e8"),
            ("0.000045912", "4.591e-5"),
            ("-0.0047", "-0.0047"),
            ("0.0", "0"),
            ("30", "30"),
            ("NaN", "NaN"),
            ("ok", "ok"),
        ];
        for (value, shown) in cases {
            assert_eq!(short(value), shown, "{value}");
        }
        assert_eq!(value_cell("30"), "<td>30</td>");
        assert_eq!(
            value_cell("0.14023314074957824"),
            "<td data-v=\"0.14023314074957824\" title=\"0.14023314074957824\">0.1402</td>"
        );
    }
}
