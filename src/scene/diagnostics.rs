//! Typed scene errors and warnings that say where and what to do.

use std::fmt;
use std::path::PathBuf;

use super::source_map::Location;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    Error,
    Warning,
}

/// One finding about a scene, tied to an element path and, where known, a
/// line and column in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    pub severity: Severity,
    pub file: String,
    pub path: String,
    pub location: Option<Location>,
    /// Where the element's text ends (the end of its span), when located.
    pub end: Option<Location>,
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let severity = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        match self.location {
            Some(location) => write!(f, "{}:{}: {}: ", self.file, location, severity)?,
            None => write!(f, "{}: {}: ", self.file, severity)?,
        }
        if !self.path.is_empty() {
            write!(f, "{}: ", self.path)?;
        }
        f.write_str(&self.message)
    }
}

/// Why a scene could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The reason is in the message only (not chained as a source), so it
    /// is printed once.
    #[error("cannot read scene file {}: {reason}", path.display())]
    Read { path: PathBuf, reason: String },
    #[error("{file}:{location}: error: {message}")]
    Syntax {
        file: String,
        location: Location,
        message: String,
    },
    #[error("{}", format_errors(.diagnostics))]
    Invalid { diagnostics: Vec<Diagnostic> },
}

fn format_errors(diagnostics: &[Diagnostic]) -> String {
    let errors = diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .count();
    let mut text: Vec<String> = collapse_repeats(diagnostics)
        .iter()
        .map(ToString::to_string)
        .collect();
    text.push(format!(
        "{errors} error{} in scene",
        if errors == 1 { "" } else { "s" }
    ));
    text.join("\n")
}

/// Levenshtein distance, for "did you mean" suggestions.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    edit_distance_within(&a, &b, a.len().max(b.len()), &mut Vec::new()).unwrap_or(usize::MAX)
}

/// The Levenshtein distance of `a` and `b` if it is at most `limit`, else
/// `None`. Only the diagonal band of width `2 * limit + 1` can hold such a
/// distance, and a row whose least entry exceeds `limit` ends the search,
/// so the cost is O(min(|a|, |b|) * limit) and usually far less. `row`
/// is scratch space reused between calls.
fn edit_distance_within(a: &[char], b: &[char], limit: usize, row: &mut Vec<usize>) -> Option<usize> {
    if a.len().abs_diff(b.len()) > limit {
        return None;
    }
    let beyond = limit + 1;
    row.clear();
    row.extend((0..=b.len()).map(|j| j.min(beyond)));
    for (i, ca) in a.iter().enumerate() {
        let first = (i + 1).saturating_sub(limit);
        let last = (i + 1 + limit).min(b.len());
        // `diagonal` is row[j - 1] of the previous row.
        let mut diagonal = row[first.saturating_sub(1)];
        if first == 0 {
            row[0] = (i + 1).min(beyond);
        } else {
            // Left of the band counts as beyond the limit.
            row[first - 1] = beyond;
        }
        let mut least = if first == 0 { row[0] } else { beyond };
        for j in first.max(1)..=last {
            let above = row[j];
            let cost = diagonal + usize::from(*ca != b[j - 1]);
            let value = cost.min(above + 1).min(row[j - 1] + 1).min(beyond);
            diagonal = above;
            row[j] = value;
            least = least.min(value);
        }
        if last < b.len() {
            row[last + 1] = beyond;
        }
        if least > limit {
            return None;
        }
    }
    let distance = row[b.len()];
    (distance <= limit).then_some(distance)
}

/// The closest candidate to `name`, if it is close enough to be a typo:
/// within a third of its length (at least 2 edits).
pub fn closest_name<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let name: Vec<char> = name.chars().collect();
    let mut limit = (name.len() / 3).max(2);
    let mut candidate_chars = Vec::new();
    let mut row = Vec::new();
    let mut best: Option<(usize, &'a str)> = None;
    for candidate in candidates {
        candidate_chars.clear();
        candidate_chars.extend(candidate.chars());
        if let Some(distance) = edit_distance_within(&name, &candidate_chars, limit, &mut row)
            && best.is_none_or(|(d, c)| (distance, candidate) < (d, c))
        {
            best = Some((distance, candidate));
            // Later candidates must do at least as well to matter.
            limit = distance;
        }
    }
    best.map(|(_, candidate)| candidate)
}

/// Diagnostics with runs of the same message collapsed: after
/// [`REPEATS_SHOWN`] of one severity and message, the rest become one
/// note counting them, so 100,000 identical warnings print as four lines.
pub fn collapse_repeats(diagnostics: &[Diagnostic]) -> Vec<Diagnostic> {
    let mut seen: std::collections::HashMap<(bool, &str), usize> = std::collections::HashMap::new();
    let mut shown = Vec::new();
    for diagnostic in diagnostics {
        let count = seen
            .entry((
                diagnostic.severity == Severity::Error,
                diagnostic.message.as_str(),
            ))
            .or_insert(0);
        *count += 1;
        if *count <= REPEATS_SHOWN {
            shown.push(diagnostic.clone());
        }
    }
    let mut notes: Vec<Diagnostic> = Vec::new();
    for diagnostic in diagnostics {
        let key = (
            diagnostic.severity == Severity::Error,
            diagnostic.message.as_str(),
        );
        if let Some(count) = seen.remove(&key)
            && count > REPEATS_SHOWN
        {
            notes.push(Diagnostic {
                path: String::new(),
                location: None,
                end: None,
                message: format!(
                    "... and {} more like the last: {}",
                    count - REPEATS_SHOWN,
                    diagnostic.message
                ),
                ..diagnostic.clone()
            });
        }
    }
    shown.extend(notes);
    shown
}

/// How many diagnostics of one kind are shown before the rest are counted.
pub const REPEATS_SHOWN: usize = 3;

/// Diagnostics in file order (unlocated ones last), so a reader meets
/// them as they meet the file.
pub fn sorted_by_position(diagnostics: &[Diagnostic]) -> Vec<Diagnostic> {
    let mut sorted = diagnostics.to_vec();
    sorted.sort_by_key(|d| (d.location.is_none(), d.location));
    sorted
}

/// How diagnostics are printed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MessageFormat {
    /// rustc-style: the source line with the element underlined, and the
    /// suggestion as a help note.
    Human { color: bool },
    /// `file:line:col: severity: path: message`, one line each.
    Short,
    /// One JSON object per line, for editors and CI annotations.
    Json,
}

impl Diagnostic {
    fn severity_name(&self) -> &'static str {
        match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        }
    }

    /// The message and, split off it, a "did you mean" suggestion.
    fn message_and_help(&self) -> (&str, Option<&str>) {
        match self.message.split_once("; did you mean ") {
            Some((message, suggestion)) => (message, Some(suggestion)),
            None => (&self.message, None),
        }
    }

    /// The diagnostic as one JSON object.
    pub fn to_json(&self) -> String {
        fn escape(text: &str) -> String {
            let mut out = String::with_capacity(text.len() + 2);
            for c in text.chars() {
                match c {
                    '"' => out.push_str("\\\""),
                    '\\' => out.push_str("\\\\"),
                    '\n' => out.push_str("\\n"),
                    c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
                    c => out.push(c),
                }
            }
            out
        }
        let number = |v: Option<u32>| v.map_or("null".to_string(), |v| v.to_string());
        format!(
            "{{\"file\":\"{}\",\"line\":{},\"column\":{},\"end_line\":{},\"end_column\":{},\"severity\":\"{}\",\"path\":\"{}\",\"message\":\"{}\"}}",
            escape(&self.file),
            number(self.location.map(|l| l.line)),
            number(self.location.map(|l| l.column)),
            number(self.end.map(|l| l.line)),
            number(self.end.map(|l| l.column)),
            self.severity_name(),
            escape(&self.path),
            escape(&self.message)
        )
    }

    /// The diagnostic rustc-style, with the line of `source` it points at
    /// and the element underlined up to its end (or the line's end).
    pub fn to_human(&self, source: Option<&str>, color: bool) -> String {
        use annotate_snippets::{Level, Renderer, Snippet};
        let level = match self.severity {
            Severity::Error => Level::Error,
            Severity::Warning => Level::Warning,
        };
        let (message, help) = self.message_and_help();
        let title = if self.path.is_empty() {
            message.to_string()
        } else {
            format!("{}: {message}", self.path)
        };
        let help = help.map(|help| format!("did you mean {help}"));
        let at = self.location.map(|l| format!("at {}:{l}", self.file));
        let line_text = self
            .location
            .and_then(|location| source?.lines().nth((location.line as usize).checked_sub(1)?));
        let mut report = level.title(&title);
        match (self.location, line_text) {
            (Some(location), Some(line_text)) => {
                // Columns count characters; the span is in bytes of the line.
                let byte_at = |column: usize| {
                    line_text
                        .char_indices()
                        .nth(column)
                        .map_or(line_text.len(), |(byte, _)| byte)
                };
                let start = byte_at(location.column as usize - 1);
                let end = match self.end {
                    Some(end) if end.line == location.line => byte_at(end.column as usize - 1),
                    _ => line_text.len(),
                };
                // At least one character is underlined (a span at the end of
                // a line underlines the place after it).
                let end = if end > start {
                    end
                } else {
                    byte_at(location.column as usize).max(start + 1)
                };
                report = report.snippet(
                    Snippet::source(line_text)
                        .line_start(location.line as usize)
                        .origin(&self.file)
                        .annotation(level.span(start..end)),
                );
            }
            _ => {
                if let Some(at) = &at {
                    report = report.footer(Level::Note.title(at));
                }
            }
        }
        if let Some(help) = &help {
            report = report.footer(Level::Help.title(help));
        }
        let renderer = if color {
            Renderer::styled()
        } else {
            Renderer::plain()
        };
        format!("{}\n", renderer.render(report))
    }

    /// The diagnostic in `format`.
    pub fn formatted(&self, format: MessageFormat, source: Option<&str>) -> String {
        match format {
            MessageFormat::Human { color } => self.to_human(source, color),
            MessageFormat::Short => format!("{self}\n"),
            MessageFormat::Json => format!("{}\n", self.to_json()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typo_suggests_the_nearest_name() {
        assert_eq!(closest_name("flor", ["floor", "glass", "water"]), Some("floor"));
        assert_eq!(closest_name("xyzzy", ["floor", "glass"]), None);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("flaw", "lawn"), 2);
    }

    /// The textbook full-table distance, to check the banded one against.
    fn full_table_distance(a: &[char], b: &[char]) -> usize {
        let mut previous: Vec<usize> = (0..=b.len()).collect();
        for (i, ca) in a.iter().enumerate() {
            let mut current = vec![i + 1];
            for (j, cb) in b.iter().enumerate() {
                current.push(
                    (previous[j] + usize::from(ca != cb))
                        .min(previous[j + 1] + 1)
                        .min(current[j] + 1),
                );
            }
            previous = current;
        }
        previous[b.len()]
    }

    #[test]
    fn banded_distance_agrees_with_the_full_table_within_its_limit() {
        let words = [
            "",
            "a",
            "ab",
            "floor",
            "flor",
            "glass",
            "water",
            "lawn",
            "flaw",
            "kitten",
            "sitting",
            "material_01",
            "materail_10",
            "missing_material_00019998",
            "aaaa",
            "bbbb",
            "abab",
            "baba",
        ];
        let mut row = Vec::new();
        for a in words {
            for b in words {
                let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
                let exact = full_table_distance(&a, &b);
                for limit in 0..8 {
                    let expected = (exact <= limit).then_some(exact);
                    assert_eq!(
                        edit_distance_within(&a, &b, limit, &mut row),
                        expected,
                        "{a:?} {b:?} {limit}"
                    );
                }
            }
        }
    }
}
