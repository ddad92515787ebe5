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
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut current = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(ca != *cb);
            current.push(substitution.min(previous[j + 1] + 1).min(current[j] + 1));
        }
        previous = current;
    }
    previous[b.len()]
}

/// The closest candidate to `name`, if it is close enough to be a typo.
pub fn closest_name<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let length = name.chars().count();
    let limit = (length / 3).max(2);
    candidates
        .into_iter()
        // Lengths that differ by more than the limit cannot be within it:
        // skip the quadratic distance for them (long unknown names against
        // many candidates stay linear).
        .filter(|candidate| candidate.chars().count().abs_diff(length) <= limit)
        .map(|candidate| (edit_distance(name, candidate), candidate))
        .filter(|(distance, _)| *distance <= limit)
        .min()
        .map(|(_, candidate)| candidate)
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
        let paint = |code: &str, text: &str| {
            if color {
                format!("\u{1b}[{code}m{text}\u{1b}[0m")
            } else {
                text.to_string()
            }
        };
        let severity_color = match self.severity {
            Severity::Error => "1;31",
            Severity::Warning => "1;33",
        };
        let (message, help) = self.message_and_help();
        let mut out = format!("{}: ", paint(severity_color, self.severity_name()));
        if !self.path.is_empty() {
            out.push_str(&paint("1", &format!("{}: ", self.path)));
        }
        out.push_str(&paint("1", message));
        out.push('\n');
        if let Some(location) = self.location {
            out.push_str(&format!(
                "  {} {}:{}\n",
                paint("1;34", "-->"),
                self.file,
                location
            ));
            let line_text = source.and_then(|s| s.lines().nth(location.line as usize - 1));
            if let Some(line_text) = line_text {
                let number = location.line.to_string();
                let gutter = " ".repeat(number.len());
                let start = location.column as usize - 1;
                let length = line_text.chars().count();
                let end = match self.end {
                    Some(end) if end.line == location.line => (end.column as usize - 1).max(start + 1),
                    _ => length.max(start + 1),
                };
                out.push_str(&format!(" {gutter} {}\n", paint("1;34", "|")));
                out.push_str(&format!(
                    " {} {} {line_text}\n",
                    paint("1;34", &number),
                    paint("1;34", "|")
                ));
                out.push_str(&format!(
                    " {gutter} {} {}{}\n",
                    paint("1;34", "|"),
                    " ".repeat(start),
                    paint(severity_color, &"^".repeat(end - start))
                ));
            }
        }
        if let Some(help) = help {
            out.push_str(&format!("  = {}: did you mean {help}\n", paint("1", "help")));
        }
        out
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
    }
}
