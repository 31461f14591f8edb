//! The runner's output: one JSON line per file and a summary table per corpus folder.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::check::{Record, Status};
use crate::expectations::Outcome;

/// One JSON object (a single line) for a record.
pub fn json_line(r: &Record) -> String {
    let e = &r.expectation;
    let expect = match (e.outcome, e.at, e.line) {
        (Outcome::Accept, _, _) => "accept".to_string(),
        (Outcome::Reject, Some(at), _) => format!("reject at {at}"),
        (Outcome::Reject, None, Some(l)) => format!("reject on line {l}"),
        (Outcome::Reject, None, None) => "reject".to_string(),
    };
    let error = r.error.as_ref().map(|e| match e.position {
        Some(p) => format!("{p}: {}", e.message),
        None => e.message.clone(),
    });
    let fields: [(&str, serde_json::Value); 11] = [
        ("file", r.file.key.clone().into()),
        ("status", r.status.as_str().into()),
        ("error", error.into()),
        (
            "lossless",
            r.lossless
                .map(|l| if l { "identical" } else { "differs" })
                .into(),
        ),
        (
            "pretty",
            r.pretty
                .as_ref()
                .map(|p| match p {
                    Ok(true) => "equal",
                    Ok(false) | Err(_) => "differs",
                })
                .into(),
        ),
        ("skipped", r.skipped.into()),
        ("expect", expect.into()),
        ("held", r.held().into()),
        ("failure", r.failure.clone().into()),
        (
            "known_failure",
            (r.known_failure.is_some() && !r.held()).into(),
        ),
        ("folder", r.file.folder.clone().into()),
    ];
    // Written by hand so the keys keep this order (file first), which serde_json's map does not.
    let body: Vec<String> = fields
        .iter()
        .map(|(k, v)| format!("{}:{v}", serde_json::Value::from(*k)))
        .collect();
    format!("{{{}}}", body.join(","))
}

/// Counts for one folder.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FolderSummary {
    pub files: usize,
    pub checked: usize,
    pub skipped: BTreeMap<&'static str, usize>,
    pub accepted: usize,
    pub rejected: usize,
    pub lossless_identical: usize,
    pub lossless_differs: usize,
    pub pretty_equal: usize,
    pub pretty_differs: usize,
    pub expected_reject: usize,
    pub held: usize,
    pub failed: usize,
    /// Failures that are recorded as known failures of the parser.
    pub known: usize,
}

/// Summaries by folder, in folder order.
pub fn summarise(records: &[Record]) -> BTreeMap<String, FolderSummary> {
    let mut out: BTreeMap<String, FolderSummary> = BTreeMap::new();
    for r in records {
        let s = out.entry(r.file.folder.clone()).or_default();
        s.files += 1;
        match r.status {
            Status::Skipped => {
                *s.skipped.entry(r.skipped.unwrap_or("skipped")).or_default() += 1;
                continue;
            }
            Status::Accepted => s.accepted += 1,
            Status::Rejected => s.rejected += 1,
        }
        s.checked += 1;
        match r.lossless {
            Some(true) => s.lossless_identical += 1,
            Some(false) => s.lossless_differs += 1,
            None => {}
        }
        match r.pretty {
            Some(Ok(true)) => s.pretty_equal += 1,
            Some(_) => s.pretty_differs += 1,
            None => {}
        }
        if r.expectation.outcome == Outcome::Reject {
            s.expected_reject += 1;
        }
        if r.held() {
            s.held += 1;
        } else {
            s.failed += 1;
            if r.known_failure.is_some() {
                s.known += 1;
            }
        }
    }
    out
}

/// The summary as a Markdown table, with skip reasons below it.
pub fn summary_table(summary: &BTreeMap<String, FolderSummary>) -> String {
    let mut t = String::new();
    t.push_str("| folder | checked | accepted | rejected | expected rejected | lossless identical/differs | pretty equal/differs | held | failed (known) | skipped |\n");
    t.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
    let mut total = FolderSummary::default();
    for (folder, s) in summary {
        let skipped: usize = s.skipped.values().sum();
        let _ = writeln!(
            t,
            "| {folder} | {} | {} | {} | {} | {}/{} | {}/{} | {} | {} ({}) | {skipped} |",
            s.checked,
            s.accepted,
            s.rejected,
            s.expected_reject,
            s.lossless_identical,
            s.lossless_differs,
            s.pretty_equal,
            s.pretty_differs,
            s.held,
            s.failed,
            s.known,
        );
        total.checked += s.checked;
        total.accepted += s.accepted;
        total.rejected += s.rejected;
        total.expected_reject += s.expected_reject;
        total.lossless_identical += s.lossless_identical;
        total.lossless_differs += s.lossless_differs;
        total.pretty_equal += s.pretty_equal;
        total.pretty_differs += s.pretty_differs;
        total.held += s.held;
        total.failed += s.failed;
        total.known += s.known;
        for (k, v) in &s.skipped {
            *total.skipped.entry(k).or_default() += v;
        }
    }
    if summary.len() > 1 {
        let skipped: usize = total.skipped.values().sum();
        let _ = writeln!(
            t,
            "| total | {} | {} | {} | {} | {}/{} | {}/{} | {} | {} ({}) | {skipped} |",
            total.checked,
            total.accepted,
            total.rejected,
            total.expected_reject,
            total.lossless_identical,
            total.lossless_differs,
            total.pretty_equal,
            total.pretty_differs,
            total.held,
            total.failed,
            total.known,
        );
    }
    for (reason, n) in &total.skipped {
        let _ = writeln!(t, "skipped {n} file(s): {reason}");
    }
    t
}
