//! Where each element of a scene file starts, by element path.
//!
//! serde hands the loader values without positions, yet a scene author wants
//! `scene.ron:14:5` beside `objects[3].material: unknown material`. After RON
//! has parsed the file successfully, this scanner walks the same text once
//! more, tracking nesting only, and records the line and column of every
//! struct field, sequence element and map entry under the path the loader
//! uses: `camera.fov`, `objects[3]`, `objects[3].material`,
//! `materials.floor`, `objects[0].objects[2].transform.scale`.

use std::collections::HashMap;

pub use crate::world::Location;

/// Element path to location.
#[derive(Clone, Debug, Default)]
pub struct SourceMap {
    locations: HashMap<String, Location>,
}

impl SourceMap {
    /// Scans `text`; a text RON rejected yields a partial map, never a panic.
    pub fn scan(text: &str) -> SourceMap {
        let tokens = tokenize(text);
        let mut scanner = Scanner {
            tokens: &tokens,
            index: 0,
            locations: HashMap::new(),
        };
        scanner.skip_attributes();
        scanner.value("");
        SourceMap {
            locations: scanner.locations,
        }
    }

    /// The location of `path`, or of its nearest recorded ancestor.
    pub fn locate(&self, path: &str) -> Option<Location> {
        let mut current = path;
        loop {
            if let Some(location) = self.locations.get(current) {
                return Some(*location);
            }
            let cut = current.rfind(['.', '['])?;
            current = &current[..cut];
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum TokenKind {
    Open(char),
    Close,
    Colon,
    Comma,
    Hash,
    Bang,
    Word(String),
    Text(String),
}

#[derive(Clone, Debug)]
struct Token {
    kind: TokenKind,
    location: Location,
}

fn tokenize(text: &str) -> Vec<Token> {
    let chars: Vec<char> = text.chars().collect();
    let mut tokens = Vec::new();
    let (mut i, mut line, mut column) = (0usize, 1usize, 1usize);
    let advance = |i: &mut usize, line: &mut usize, column: &mut usize, chars: &[char]| {
        if chars[*i] == '\n' {
            *line += 1;
            *column = 1;
        } else {
            *column += 1;
        }
        *i += 1;
    };
    while i < chars.len() {
        let c = chars[i];
        let location = Location { line, column };
        let next = chars.get(i + 1).copied();
        if c.is_whitespace() {
            advance(&mut i, &mut line, &mut column, &chars);
        } else if c == '/' && next == Some('/') {
            while i < chars.len() && chars[i] != '\n' {
                advance(&mut i, &mut line, &mut column, &chars);
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0usize;
            while i < chars.len() {
                if chars[i] == '/' && chars.get(i + 1) == Some(&'*') {
                    depth += 1;
                    advance(&mut i, &mut line, &mut column, &chars);
                } else if chars[i] == '*' && chars.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    advance(&mut i, &mut line, &mut column, &chars);
                    if depth == 0 {
                        advance(&mut i, &mut line, &mut column, &chars);
                        break;
                    }
                }
                advance(&mut i, &mut line, &mut column, &chars);
            }
        } else if c == '"' || c == '\'' {
            let quote = c;
            let mut content = String::new();
            advance(&mut i, &mut line, &mut column, &chars);
            while i < chars.len() && chars[i] != quote {
                if chars[i] == '\\' && i + 1 < chars.len() {
                    advance(&mut i, &mut line, &mut column, &chars);
                }
                content.push(chars[i]);
                advance(&mut i, &mut line, &mut column, &chars);
            }
            if i < chars.len() {
                advance(&mut i, &mut line, &mut column, &chars);
            }
            tokens.push(Token {
                kind: TokenKind::Text(content),
                location,
            });
        } else if c == 'r' && matches!(next, Some('"') | Some('#')) {
            advance(&mut i, &mut line, &mut column, &chars);
            let mut hashes = 0;
            while i < chars.len() && chars[i] == '#' {
                hashes += 1;
                advance(&mut i, &mut line, &mut column, &chars);
            }
            if i < chars.len() {
                advance(&mut i, &mut line, &mut column, &chars);
            }
            let mut content = String::new();
            while i < chars.len() {
                if chars[i] == '"' && (1..=hashes).all(|k| chars.get(i + k) == Some(&'#')) {
                    for _ in 0..=hashes {
                        advance(&mut i, &mut line, &mut column, &chars);
                    }
                    break;
                }
                content.push(chars[i]);
                advance(&mut i, &mut line, &mut column, &chars);
            }
            tokens.push(Token {
                kind: TokenKind::Text(content),
                location,
            });
        } else {
            let kind = match c {
                '(' | '[' | '{' => Some(TokenKind::Open(c)),
                ')' | ']' | '}' => Some(TokenKind::Close),
                ':' => Some(TokenKind::Colon),
                ',' => Some(TokenKind::Comma),
                '#' => Some(TokenKind::Hash),
                '!' => Some(TokenKind::Bang),
                _ => None,
            };
            if let Some(kind) = kind {
                tokens.push(Token { kind, location });
                advance(&mut i, &mut line, &mut column, &chars);
            } else {
                let mut word = String::new();
                while i < chars.len() && !chars[i].is_whitespace() && !"()[]{}:,\"'#!".contains(chars[i]) {
                    word.push(chars[i]);
                    advance(&mut i, &mut line, &mut column, &chars);
                }
                tokens.push(Token {
                    kind: TokenKind::Word(word),
                    location,
                });
            }
        }
    }
    tokens
}

struct Scanner<'a> {
    tokens: &'a [Token],
    index: usize,
    locations: HashMap<String, Location>,
}

impl Scanner<'_> {
    fn peek(&self, offset: usize) -> Option<&TokenKind> {
        self.tokens.get(self.index + offset).map(|t| &t.kind)
    }

    fn skip_attributes(&mut self) {
        while self.peek(0) == Some(&TokenKind::Hash) {
            self.index += 1;
            if self.peek(0) == Some(&TokenKind::Bang) {
                self.index += 1;
            }
            self.skip_balanced();
        }
    }

    /// Skips one bracketed group (or a single token).
    fn skip_balanced(&mut self) {
        let mut depth = 0usize;
        while let Some(kind) = self.peek(0).cloned() {
            self.index += 1;
            match kind {
                TokenKind::Open(_) => depth += 1,
                TokenKind::Close => depth = depth.saturating_sub(1),
                _ => {}
            }
            if depth == 0 {
                break;
            }
        }
    }

    fn record(&mut self, path: &str) {
        if let Some(token) = self.tokens.get(self.index) {
            self.locations.entry(path.to_string()).or_insert(token.location);
        }
    }

    fn value(&mut self, path: &str) {
        self.record(path);
        if let Some(TokenKind::Word(_)) = self.peek(0) {
            self.index += 1;
            if self.peek(0) != Some(&TokenKind::Open('(')) {
                return;
            }
        }
        match self.peek(0).cloned() {
            Some(TokenKind::Open('(')) => {
                self.index += 1;
                self.body(path);
            }
            Some(TokenKind::Open('[')) => {
                self.index += 1;
                self.sequence(path);
            }
            Some(TokenKind::Open('{')) => {
                self.index += 1;
                self.map(path);
            }
            Some(TokenKind::Close) | None => {}
            Some(_) => self.index += 1,
        }
    }

    fn close(&mut self) -> bool {
        match self.peek(0) {
            Some(TokenKind::Close) => {
                self.index += 1;
                true
            }
            None => true,
            Some(TokenKind::Comma) => {
                self.index += 1;
                if matches!(self.peek(0), Some(TokenKind::Close)) {
                    self.index += 1;
                    return true;
                }
                false
            }
            _ => false,
        }
    }

    fn child(path: &str, name: &str) -> String {
        if path.is_empty() {
            name.to_string()
        } else {
            format!("{path}.{name}")
        }
    }

    fn body(&mut self, path: &str) {
        let is_struct = matches!(
            (self.peek(0), self.peek(1)),
            (Some(TokenKind::Word(_)), Some(TokenKind::Colon))
        );
        let mut element = 0usize;
        loop {
            if self.close() {
                return;
            }
            let start = self.index;
            if is_struct {
                if let (Some(TokenKind::Word(name)), Some(TokenKind::Colon)) =
                    (self.peek(0).cloned(), self.peek(1))
                {
                    let field = Self::child(path, &name);
                    self.record(&field);
                    self.index += 2;
                    self.value(&field);
                }
            } else {
                self.value(&format!("{path}[{element}]"));
                element += 1;
            }
            if self.index == start {
                self.index += 1;
            }
        }
    }

    fn sequence(&mut self, path: &str) {
        let mut element = 0usize;
        loop {
            if self.close() {
                return;
            }
            let start = self.index;
            self.value(&format!("{path}[{element}]"));
            element += 1;
            if self.index == start {
                self.index += 1;
            }
        }
    }

    fn map(&mut self, path: &str) {
        loop {
            if self.close() {
                return;
            }
            let start = self.index;
            let key = match self.peek(0).cloned() {
                Some(TokenKind::Text(key)) | Some(TokenKind::Word(key)) => key,
                _ => String::new(),
            };
            let entry = Self::child(path, &key);
            self.record(&entry);
            self.index += 1;
            if self.peek(0) == Some(&TokenKind::Colon) {
                self.index += 1;
            }
            self.value(&entry);
            if self.index == start {
                self.index += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"#![enable(implicit_some)]
// a comment with ( and "
(
    camera: (fov: 40),
    materials: {
        "floor": (diffuse: (1, 1, 1)),
    },
    objects: [
        Sphere(radius: 1),
        /* block ] comment */ Group(objects: [
            Plane(material: "floor"),
        ]),
    ],
)"#;

    #[test]
    fn fields_elements_and_entries_are_located() {
        let map = SourceMap::scan(TEXT);
        let at = |path: &str| map.locate(path).map(|l| (l.line, l.column));
        assert_eq!(at("camera.fov"), Some((4, 14)));
        assert_eq!(at("materials.floor"), Some((6, 9)));
        assert_eq!(at("materials.floor.diffuse"), Some((6, 19)));
        assert_eq!(at("objects[0]"), Some((9, 9)));
        assert_eq!(at("objects[0].radius"), Some((9, 16)));
        assert_eq!(at("objects[1]"), Some((10, 31)));
        assert_eq!(at("objects[1].objects[0].material"), Some((11, 19)));
    }

    #[test]
    fn unknown_path_falls_back_to_its_parent() {
        let map = SourceMap::scan(TEXT);
        assert_eq!(map.locate("objects[0].transform"), map.locate("objects[0]"));
    }

    #[test]
    fn garbage_does_not_panic() {
        for text in ["((((", ")))", "[\"unterminated", "r#\"x", "/* open", ": , :"] {
            let _ = SourceMap::scan(text);
        }
    }
}
