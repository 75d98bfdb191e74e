//! The report as Markdown and as self-contained HTML (`[conformance.report]`); `report.json`
//! is the [`Report`] itself.

use super::rows::{Report, Row, Status};

fn max_err_text(r: &Row) -> (String, String) {
    let e = r.max_error.as_ref().map_or(String::new(), |(q, e, at)| format!("{q} {e:.3e} at {at}"));
    let t = r.tolerance.map_or(String::new(), |t| format!("atol {:e}, rtol {:e}", t.atol, t.rtol));
    (e, t)
}

/// The rows that did not pass, in row order.
fn failing(rep: &Report) -> impl Iterator<Item = &Row> {
    rep.rows.iter().filter(|r| matches!(r.status, Status::Fail | Status::Error | Status::Timeout))
}

/// `N passed, N failed`, with the errors among the failures when there are any.
pub fn summary_line(rep: &Report) -> String {
    let errors = if rep.errored > 0 { format!(" ({} of them errors or timeouts: nothing compared)", rep.errored) } else { String::new() };
    format!("{} passed, {} failed{errors}", rep.passed, rep.failed)
}

/// `report.md`.
pub fn render_md(rep: &Report) -> String {
    let esc = |s: &str| s.replace('|', "\\|");
    let mut o = String::new();
    o += "# chalk conformance report\n\n";
    o += &format!(
        "- implementation: `{}`\n- chalk {} (git {})\n- spec version {}\n- golden manifest sha256 `{}`\n- mode: {:?}\n\n",
        rep.implementation, rep.chalk_version, rep.git_revision, rep.spec_version, rep.golden_manifest_sha256, rep.mode
    );
    o += &format!("**{}**\n\n", summary_line(rep));
    for n in &rep.notes {
        o += &format!("- {n}\n");
    }
    if !rep.notes.is_empty() {
        o += "\n";
    }
    let failures: Vec<String> = failing(rep).map(|r| format!("- {}\n", r.failure_line())).collect();
    if !failures.is_empty() {
        o += "## Failures\n\n";
        o += &failures.concat();
        o += "\n";
    }
    o += "| scene | reading | expect | status | detail | max error | tolerance | clauses |\n|---|---|---|---|---|---|---|---|\n";
    for r in &rep.rows {
        let (e, t) = max_err_text(r);
        o += &format!(
            "| {} | {} | {:?} | {} | {} | {} | {} | {} |\n",
            r.scene,
            r.reading,
            r.expect,
            r.status.as_str(),
            esc(&r.reason),
            esc(&e),
            t,
            r.clauses.join(" ")
        );
    }
    o += "\n## Clauses\n\n| clause | status | exercised by | failed in |\n|---|---|---|---|\n";
    for c in &rep.clauses {
        o += &format!("| `[{}]` | {} | {} | {} |\n", c.clause, c.status.as_str(), c.scenes.len(), c.failed_in.join(" "));
    }
    o += &format!("\n{}\n", summary_line(rep));
    o
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// `report.html` (self-contained, no scripts).
pub fn render_html(rep: &Report) -> String {
    let mut o = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>chalk conformance report</title>\n<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%}.PASS{background:#dfd}.FAIL,.ERROR,.TIMEOUT{background:#fdd}.SKIP{background:#eee}</style></head><body>\n<h1>chalk conformance report</h1>\n",
    );
    o += &format!(
        "<ul><li>implementation: <code>{}</code></li><li>chalk {} (git {})</li><li>spec version {}</li><li>golden manifest sha256 <code>{}</code></li><li>mode: {:?}</li></ul>\n",
        html_escape(&rep.implementation),
        html_escape(&rep.chalk_version),
        html_escape(&rep.git_revision),
        html_escape(&rep.spec_version),
        rep.golden_manifest_sha256,
        rep.mode
    );
    o += &format!("<p><b>{}</b></p>\n", html_escape(&summary_line(rep)));
    if !rep.notes.is_empty() {
        o += &format!("<ul>{}</ul>\n", rep.notes.iter().map(|n| format!("<li>{}</li>", html_escape(n))).collect::<String>());
    }
    let failures: Vec<String> = failing(rep).map(|r| format!("<li>{}</li>", html_escape(&r.failure_line()))).collect();
    if !failures.is_empty() {
        o += &format!("<h2>Failures</h2>\n<ul>{}</ul>\n", failures.concat());
    }
    o += "<table><tr><th>scene</th><th>reading</th><th>expect</th><th>status</th><th>detail</th><th>max error</th><th>tolerance</th><th>clauses</th></tr>\n";
    for r in &rep.rows {
        let (e, t) = max_err_text(r);
        let s = r.status.as_str();
        o += &format!(
            "<tr class=\"{s}\"><td>{}</td><td>{}</td><td>{:?}</td><td>{s}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            // [view.cli] a failing trace row links to its view (written by `chalk conformance`)
            if r.status == Status::Fail && r.first_divergence.is_some() {
                format!("<a href=\"views/{0}-{1}.html\">{0}</a>", html_escape(&r.scene), r.reading)
            } else {
                html_escape(&r.scene)
            },
            r.reading,
            r.expect,
            html_escape(&r.reason),
            html_escape(&e),
            t,
            r.clauses.join(" ")
        );
    }
    o += "</table>\n<h2>Clauses</h2>\n<table><tr><th>clause</th><th>status</th><th>exercised by</th><th>failed in</th></tr>\n";
    for c in &rep.clauses {
        let s = c.status.as_str();
        o += &format!(
            "<tr class=\"{s}\"><td><code>[{}]</code></td><td>{s}</td><td>{}</td><td>{}</td></tr>\n",
            c.clause,
            c.scenes.len(),
            html_escape(&c.failed_in.join(" "))
        );
    }
    o += &format!("</table>\n<p>{}</p>\n</body></html>\n", html_escape(&summary_line(rep)));
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verify::compare::{Mode, Policy};
    use crate::verify::conformance::report;

    /// A row of the physical reading's trace check with this status and reason, and no more.
    fn plain(scene: &str, status: Status, reason: &str) -> Row {
        Row {
            scene: scene.into(),
            reading: "physical".into(),
            expect: crate::verify::conformance::cases::Expect::Trace,
            clauses: Vec::new(),
            status,
            reason: reason.into(),
            first_divergence: None,
            max_error: None,
            tolerance: None,
            charged: Vec::new(),
        }
    }

    /// `[conformance.report]` both renderings list the failing rows (FAIL, ERROR, TIMEOUT) under
    /// Failures, each by its failure line, and not a passing or skipped one; a report with none
    /// has no Failures section.
    #[test]
    fn the_failures_section_lists_the_failing_rows_only() {
        let rows = |statuses: &[Status]| {
            statuses.iter().enumerate().map(|(k, &st)| plain(&format!("s{k}"), st, &format!("why {k}"))).collect::<Vec<_>>()
        };
        let all = rows(&[Status::Pass, Status::Fail, Status::Skip, Status::Error, Status::Timeout]);
        let rep = report("impl", Mode::Trajectory, &Policy::default(), all, &[]);
        let (html, md) = (render_html(&rep), render_md(&rep));
        let want = ["FAIL s1 physical: why 1", "ERROR s3 physical: why 3", "TIMEOUT s4 physical: why 4"];
        let md_list: String = want.iter().map(|l| format!("- {l}\n")).collect();
        assert!(md.contains(&format!("## Failures\n\n{md_list}\n|")), "{md}");
        let html_list: String = want.iter().map(|l| format!("<li>{l}</li>")).collect();
        assert!(html.contains(&format!("<h2>Failures</h2>\n<ul>{html_list}</ul>\n<table>")), "{html}");
        let rep = report("impl", Mode::Trajectory, &Policy::default(), rows(&[Status::Pass, Status::Skip]), &[]);
        let (html, md) = (render_html(&rep), render_md(&rep));
        assert!(!md.contains("Failures") && !html.contains("Failures"), "{md}\n{html}");
    }

    /// `[conformance.report]` the run's notes (a shrunk scene and where it went) are listed in
    /// both renderings, escaped in HTML, and a report without notes lists none.
    #[test]
    fn notes_are_listed_when_there_are_some() {
        let mut rep = report("impl <x>", Mode::Trajectory, &Policy::default(), Vec::new(), &[]);
        let (html, md) = (render_html(&rep), render_md(&rep));
        assert!(!html.contains("<ul><li>shrunk") && !md.contains("- shrunk"));
        rep.notes = vec!["shrunk to <1 step> in R/shrunk".to_string()];
        let (html, md) = (render_html(&rep), render_md(&rep));
        assert!(html.contains("<ul><li>shrunk to &lt;1 step&gt; in R/shrunk</li></ul>"), "{html}");
        assert!(md.contains("\n- shrunk to <1 step> in R/shrunk\n\n"), "{md}");
    }

    /// `[conformance.report]` `[compare.clauses]` the clause roll-up lists the spec's clauses in
    /// order, then each other clause a row names or is charged to, once: a clause a row is
    /// charged to fails, one a passing row exercises passes, and one exercised only by a row
    /// that compared nothing (an ERROR), or by no row, is skipped.
    #[test]
    fn the_roll_up_lists_each_clause_once() {
        let row = |scene: &str, status: Status, clauses: &[&str], charged: &[&str]| Row {
            clauses: clauses.iter().map(|c| c.to_string()).collect(),
            charged: charged.iter().map(|c| c.to_string()).collect(),
            ..plain(scene, status, "")
        };
        let rows = vec![
            row("a", Status::Pass, &["step.normal", "board.mark"], &[]),
            row("b", Status::Error, &["board.mark", "wear.bond"], &["conformance.impl"]),
        ];
        let spec = ["step.normal".to_string(), "step.bond".to_string()];
        let rep = report("impl", Mode::Trajectory, &Policy::default(), rows, &spec);
        let roll: Vec<(&str, Status)> = rep.clauses.iter().map(|c| (c.clause.as_str(), c.status)).collect();
        assert_eq!(
            roll,
            [
                ("step.normal", Status::Pass),
                ("step.bond", Status::Skip),
                ("board.mark", Status::Pass),
                ("wear.bond", Status::Skip),
                ("conformance.impl", Status::Fail)
            ]
        );
        assert_eq!((rep.passed, rep.failed, rep.errored, rep.skipped), (1, 1, 1, 0));
    }

    /// `[conformance.report]` the summary line: the counts, and the errors among the failures
    /// only when there are some; it heads the Markdown report.
    #[test]
    fn the_summary_line_counts_rows() {
        let mut rep = report("impl", Mode::Trajectory, &Policy::default(), Vec::new(), &[]);
        (rep.passed, rep.failed, rep.errored) = (7, 2, 0);
        assert_eq!(summary_line(&rep), "7 passed, 2 failed");
        rep.errored = 1;
        assert_eq!(summary_line(&rep), "7 passed, 2 failed (1 of them errors or timeouts: nothing compared)");
        assert!(render_md(&rep).contains("\n**7 passed, 2 failed (1 of them errors or timeouts: nothing compared)**\n"));
    }

    /// `[conformance.report]` a row's largest error (quantity, size to three decimals, where) and
    /// the tolerance applied to it are in its line of both renderings; a row without them leaves
    /// both cells empty.
    #[test]
    fn a_rows_largest_error_and_tolerance_are_shown() {
        let row = |max_error: Option<(String, f64, String)>, tolerance: Option<crate::verify::compare::Tolerance>| Row {
            clauses: vec!["contact.touching".into()],
            max_error,
            tolerance,
            ..plain("resting", Status::Pass, "")
        };
        let tol = crate::verify::compare::Tolerance { atol: 1e-9, rtol: 1e-6 };
        let rows = vec![row(Some(("center_m".into(), 2.5e-12, "step 7 z".into())), Some(tol)), row(None, None)];
        let rep = report("impl", Mode::Trajectory, &Policy::default(), rows, &[]);
        let (html, md) = (render_html(&rep), render_md(&rep));
        assert!(md.contains("| center_m 2.500e-12 at step 7 z | atol 1e-9, rtol 1e-6 | contact.touching |"), "{md}");
        assert!(md.contains("| PASS |  |  |  | contact.touching |"), "{md}");
        assert!(html.contains("center_m 2.500e-12 at step 7 z") && html.contains("atol 1e-9, rtol 1e-6"), "{html}");
    }
}
