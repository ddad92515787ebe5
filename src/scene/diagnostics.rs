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
