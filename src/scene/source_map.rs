//! Where each element of a scene file is, by element path.
//!
//! serde hands the loader values without positions, yet a scene author wants
//! `scene.ron:14:5` beside `objects[3].material: unknown material`. After RON
//! has parsed the file successfully, this scanner walks the same text once
//! more, tracking nesting only, under the paths the loader uses:
//! `camera.fov`, `objects[3]`, `objects[3].material`, `materials.floor`,
//! `objects[0].objects[2].transform.scale`. Each path maps to a [`Span`]:
//! the byte range from a field's name or a map entry's key (or an
//! element's first token) to the end of its value, so a diagnostic can
//! underline whole tokens.
//!
//! The scan is built for files of millions of objects. It reads the text as
//! bytes once, keeps no token list, and records eagerly only the paths a
//! scene has one of per element: the top-level fields and their fields,
//! the elements of `objects`, `lights` and `render.mode`, the entries of
//! `materials`, and the members of groups, each under a 64-bit hash of its
//! path. Everything
//! deeper (`objects[3].radius`) is found on demand by scanning the text of
//! its nearest recorded ancestor again, which costs as much as that element
//! is long. A line index turns byte offsets into lines and columns.

use std::collections::HashMap;

pub use crate::world::Location;

/// A byte range of the scene text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Span {
    pub start: u32,
    pub end: u32,
}

/// Element paths to spans, for one scene text.
#[derive(Clone, Debug, Default)]
pub struct SourceMap<'a> {
    text: &'a str,
    /// Byte offset of the start of every line.
    line_starts: Vec<u32>,
    /// Hash of an element path to its span.
    spans: HashMap<u64, Span>,
}

/// FNV-1a, continued from `state` over `bytes`.
fn hash_continue(mut state: u64, bytes: &[u8]) -> u64 {
    for byte in bytes {
        state ^= u64::from(*byte);
        state = state.wrapping_mul(0x0000_0100_0000_01b3);
    }
    state
}

const HASH_START: u64 = 0xcbf2_9ce4_8422_2325;

fn hash_path(path: &str) -> u64 {
    hash_continue(HASH_START, path.as_bytes())
}

impl<'a> SourceMap<'a> {
    /// Scans `text`; a text RON rejected yields a partial map, never a panic.
    pub fn scan(text: &'a str) -> SourceMap<'a> {
        let mut line_starts = vec![0u32];
        line_starts.extend(
            text.bytes()
                .enumerate()
                .filter(|(_, b)| *b == b'\n')
                .map(|(i, _)| i as u32 + 1),
        );
        let mut scanner = Scanner::new(text, 0, Recording::Elements);
        scanner.skip_attributes();
        scanner.value(Path::root(), Depth::Root);
        SourceMap {
            text,
            line_starts,
            spans: scanner.spans,
        }
    }

    /// The 1-based line and column (in characters) of a byte offset.
    pub fn location_of(&self, offset: u32) -> Location {
        let line = self.line_starts.partition_point(|start| *start <= offset).max(1);
        let start = self.line_starts[line - 1] as usize;
        let end = (offset as usize).min(self.text.len());
        let column = self
            .text
            .get(start..end)
            .map_or(end - start, |s| s.chars().count())
            + 1;
        Location {
            line: line as u32,
            column: column as u32,
        }
    }

    /// The span of `path`, or of its nearest ancestor that the text has.
    pub fn span(&self, path: &str) -> Option<Span> {
        if let Some(span) = self.spans.get(&hash_path(path)) {
            return Some(*span);
        }
        // The nearest recorded ancestor, rescanned in full for `path`.
        let mut ancestor = path;
        let (ancestor_path, ancestor_span) = loop {
            let cut = ancestor.rfind(['.', '['])?;
            ancestor = &ancestor[..cut];
            if let Some(span) = self.spans.get(&hash_path(ancestor)) {
                break (ancestor, *span);
            }
            if ancestor.is_empty() {
                return None;
            }
        };
        let mut scanner = Scanner::new(self.text, ancestor_span.start as usize, Recording::Everything);
        scanner.end = ancestor_span.end as usize;
        // A field's or entry's span starts at its name or key.
        if matches!(scanner.peek_kind(0), Some(TokenKind::Word | TokenKind::Text))
            && scanner.peek_kind(1) == Some(TokenKind::Colon)
        {
            scanner.advance();
            scanner.advance();
        }
        scanner.value(Path::from_str(ancestor_path), Depth::Field);
        let mut current = path;
        loop {
            if let Some(span) = scanner.spans.get(&hash_path(current)) {
                return Some(*span);
            }
            let cut = current.rfind(['.', '['])?;
            current = &current[..cut];
            if current.len() <= ancestor_path.len() {
                return Some(ancestor_span);
            }
        }
    }

    /// The location of `path`, or of its nearest ancestor that the text has.
    pub fn locate(&self, path: &str) -> Option<Location> {
        self.span(path).map(|span| self.location_of(span.start))
    }
}

/// A path being built: its text (only kept when recording everything) and
/// its hash, extended without allocating.
#[derive(Clone, Debug)]
struct Path {
    hash: u64,
    /// Whether the path is empty (the root).
    empty: bool,
}

impl Path {
    fn root() -> Path {
        Path {
            hash: HASH_START,
            empty: true,
        }
    }

    fn from_str(path: &str) -> Path {
        Path {
            hash: hash_path(path),
            empty: path.is_empty(),
        }
    }

    fn field(&self, name: &[u8]) -> Path {
        let hash = if self.empty {
            hash_continue(self.hash, name)
        } else {
            hash_continue(hash_continue(self.hash, b"."), name)
        };
        Path { hash, empty: false }
    }

    fn index(&self, index: usize) -> Path {
        let mut digits = [0u8; 20];
        let mut n = index;
        let mut at = digits.len();
        loop {
            at -= 1;
            digits[at] = b'0' + (n % 10) as u8;
            n /= 10;
            if n == 0 {
                break;
            }
        }
        let hash = hash_continue(hash_continue(hash_continue(self.hash, b"["), &digits[at..]), b"]");
        Path { hash, empty: false }
    }
}

/// Which paths a scan records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Recording {
    /// Top-level fields and per-element paths only (the whole-file scan).
    Elements,
    /// Every path (the rescan of one element).
    Everything,
}

/// Where in the scene's structure a value sits, for the eager rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Depth {
    /// The file's root value.
    Root,
    /// The value of a top-level field, or of a group's `objects`.
    Collection,
    /// An element of a collection (an object, light, material, flag).
    Element,
    /// Anything below.
    Field,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TokenKind {
    Open(u8),
    Close,
    Colon,
    Comma,
    Hash,
    Bang,
    Word,
    Text,
}

#[derive(Clone, Copy, Debug)]
struct Token {
    kind: TokenKind,
    start: usize,
    end: usize,
}

struct Scanner<'a> {
    text: &'a [u8],
    /// Next byte to lex.
    position: usize,
    /// Where the scan stops.
    end: usize,
    /// Lexed tokens not yet consumed (a lookahead of at most two).
    lookahead: [Option<Token>; 2],
    recording: Recording,
    spans: HashMap<u64, Span>,
    /// Byte offset after the last consumed token.
    consumed_end: usize,
}

impl<'a> Scanner<'a> {
    fn new(text: &'a str, start: usize, recording: Recording) -> Scanner<'a> {
        Scanner {
            text: text.as_bytes(),
            position: start,
            end: text.len(),
            lookahead: [None, None],
            recording,
            spans: HashMap::new(),
            consumed_end: start,
        }
    }

    /// Lexes the next token from `position`.
    fn lex(&mut self) -> Option<Token> {
        let text = self.text;
        let end = self.end;
        let mut i = self.position;
        while i < end {
            let c = text[i];
            let next = text.get(i + 1).copied();
            if c.is_ascii_whitespace() {
                i += 1;
            } else if c == b'/' && next == Some(b'/') {
                while i < end && text[i] != b'\n' {
                    i += 1;
                }
            } else if c == b'/' && next == Some(b'*') {
                let mut depth = 0usize;
                while i < end {
                    if text[i] == b'/' && text.get(i + 1) == Some(&b'*') {
                        depth += 1;
                        i += 2;
                    } else if text[i] == b'*' && text.get(i + 1) == Some(&b'/') {
                        depth -= 1;
                        i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        i += 1;
                    }
                }
            } else {
                break;
            }
        }
        if i >= end {
            self.position = end;
            return None;
        }
        let start = i;
        let c = text[i];
        let kind = match c {
            b'(' | b'[' | b'{' => {
                i += 1;
                TokenKind::Open(c)
            }
            b')' | b']' | b'}' => {
                i += 1;
                TokenKind::Close
            }
            b':' => {
                i += 1;
                TokenKind::Colon
            }
            b',' => {
                i += 1;
                TokenKind::Comma
            }
            b'#' => {
                i += 1;
                TokenKind::Hash
            }
            b'!' => {
                i += 1;
                TokenKind::Bang
            }
            b'"' | b'\'' => {
                i += 1;
                while i < end && text[i] != c {
                    if text[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                i = (i + 1).min(end);
                TokenKind::Text
            }
            b'r' if matches!(text.get(i + 1), Some(b'"') | Some(b'#')) => {
                i += 1;
                let mut hashes = 0;
                while i < end && text[i] == b'#' {
                    hashes += 1;
                    i += 1;
                }
                i += 1;
                while i < end {
                    if text[i] == b'"' && (1..=hashes).all(|k| text.get(i + k) == Some(&b'#')) {
                        i += 1 + hashes;
                        break;
                    }
                    i += 1;
                }
                i = i.min(end);
                TokenKind::Text
            }
            _ => {
                while i < end && !text[i].is_ascii_whitespace() && !b"()[]{}:,\"'#!".contains(&text[i]) {
                    i += 1;
                }
                TokenKind::Word
            }
        };
        self.position = i;
        Some(Token { kind, start, end: i })
    }

    fn peek(&mut self, offset: usize) -> Option<Token> {
        for slot in 0..=offset {
            if self.lookahead[slot].is_none() {
                self.lookahead[slot] = self.lex();
                self.lookahead[slot]?;
            }
        }
        self.lookahead[offset]
    }

    fn peek_kind(&mut self, offset: usize) -> Option<TokenKind> {
        self.peek(offset).map(|t| t.kind)
    }

    /// Consumes one token.
    fn advance(&mut self) {
        if self.lookahead[0].is_none() {
            self.lookahead[0] = self.lex();
        }
        if let Some(token) = self.lookahead[0] {
            self.consumed_end = token.end;
        }
        self.lookahead[0] = self.lookahead[1].take();
    }

    fn skip_attributes(&mut self) {
        while self.peek_kind(0) == Some(TokenKind::Hash) {
            self.advance();
            if self.peek_kind(0) == Some(TokenKind::Bang) {
                self.advance();
            }
            self.skip_balanced();
        }
    }

    /// Skips one bracketed group (or a single token).
    fn skip_balanced(&mut self) {
        let mut depth = 0usize;
        while let Some(kind) = self.peek_kind(0) {
            self.advance();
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

    fn records(&self, depth: Depth) -> bool {
        self.recording == Recording::Everything || matches!(depth, Depth::Collection | Depth::Element)
    }

    /// Records `path` from the next token to where the value ends.
    fn value(&mut self, path: Path, depth: Depth) {
        let start = self.peek(0).map(|t| t.start);
        self.value_from(path, depth, start);
    }

    /// Records `path` from `start` (a field's name, or the value) to where
    /// the value ends.
    fn value_from(&mut self, path: Path, depth: Depth, start: Option<usize>) {
        self.value_body(&path, depth);
        if let Some(start) = start
            && self.records(depth)
        {
            let span = Span {
                start: start as u32,
                end: self.consumed_end.max(start) as u32,
            };
            self.spans.entry(path.hash).or_insert(span);
        }
    }

    fn value_body(&mut self, path: &Path, depth: Depth) {
        if self.peek_kind(0) == Some(TokenKind::Word) {
            self.advance();
            if self.peek_kind(0) != Some(TokenKind::Open(b'(')) {
                return;
            }
        }
        match self.peek_kind(0) {
            Some(TokenKind::Open(b'(')) => {
                self.advance();
                self.body(path, depth);
            }
            Some(TokenKind::Open(b'[')) => {
                self.advance();
                self.sequence(path, depth);
            }
            Some(TokenKind::Open(b'{')) => {
                self.advance();
                self.map(path, depth);
            }
            Some(TokenKind::Close) | None => {}
            Some(_) => self.advance(),
        }
    }

    fn close(&mut self) -> bool {
        match self.peek_kind(0) {
            Some(TokenKind::Close) => {
                self.advance();
                true
            }
            None => true,
            Some(TokenKind::Comma) => {
                self.advance();
                if matches!(self.peek_kind(0), Some(TokenKind::Close)) {
                    self.advance();
                    return true;
                }
                false
            }
            _ => false,
        }
    }

    /// The depth of a child: collections hold elements; the root's fields
    /// and a group's `objects` are collections; anything else is a field.
    fn child_depth(depth: Depth, field: Option<&[u8]>) -> Depth {
        match (depth, field) {
            (Depth::Root, Some(_)) => Depth::Collection,
            // The render mode's flags and a group's members are
            // collections too: scenes can have very many of either.
            (Depth::Collection, Some(b"mode")) => Depth::Collection,
            (Depth::Collection, _) => Depth::Element,
            (Depth::Element, Some(b"objects")) => Depth::Collection,
            _ => Depth::Field,
        }
    }

    fn body(&mut self, path: &Path, depth: Depth) {
        let is_struct = matches!(
            (self.peek_kind(0), self.peek_kind(1)),
            (Some(TokenKind::Word), Some(TokenKind::Colon))
        );
        let mut element = 0usize;
        loop {
            if self.close() {
                return;
            }
            let start = (self.position, self.lookahead[0].map(|t| t.start));
            if is_struct {
                if let (Some(name), Some(TokenKind::Colon)) = (self.peek(0), self.peek_kind(1))
                    && name.kind == TokenKind::Word
                {
                    let field_name = &self.text[name.start..name.end];
                    let field = path.field(field_name);
                    let child = Self::child_depth(depth, Some(field_name));
                    self.advance();
                    self.advance();
                    self.value_from(field, child, Some(name.start));
                }
            } else {
                self.value(path.index(element), Self::child_depth(depth, None));
                element += 1;
            }
            if (self.position, self.lookahead[0].map(|t| t.start)) == start {
                self.advance();
            }
        }
    }

    fn sequence(&mut self, path: &Path, depth: Depth) {
        let mut element = 0usize;
        loop {
            if self.close() {
                return;
            }
            let start = (self.position, self.lookahead[0].map(|t| t.start));
            self.value(path.index(element), Self::child_depth(depth, None));
            element += 1;
            if (self.position, self.lookahead[0].map(|t| t.start)) == start {
                self.advance();
            }
        }
    }

    fn map(&mut self, path: &Path, depth: Depth) {
        loop {
            if self.close() {
                return;
            }
            let start = (self.position, self.lookahead[0].map(|t| t.start));
            let key = self.peek(0);
            let entry = match key {
                Some(token) if token.kind == TokenKind::Text => {
                    // The key without its quotes (escapes are not expected in
                    // material names; a key with one is located by its parent).
                    let inner = &self.text
                        [(token.start + 1).min(token.end)..token.end.saturating_sub(1).max(token.start + 1)];
                    path.field(inner)
                }
                Some(token) if token.kind == TokenKind::Word => {
                    path.field(&self.text[token.start..token.end])
                }
                _ => path.field(b""),
            };
            let child = Self::child_depth(depth, None);
            // The entry's location is its key; its span runs to the value's end.
            let key_start = key.map(|t| t.start);
            self.advance();
            if self.peek_kind(0) == Some(TokenKind::Colon) {
                self.advance();
            }
            let value_path = entry.clone();
            self.value_body(&value_path, child);
            if let Some(start) = key_start
                && self.records(child)
            {
                let span = Span {
                    start: start as u32,
                    end: self.consumed_end.max(start) as u32,
                };
                // A key written again is recorded as `path#2`, `path#3`...
                let mut hash = entry.hash;
                let mut repeat = 1;
                while self.spans.contains_key(&hash) && repeat < 16 {
                    repeat += 1;
                    hash = hash_continue(entry.hash, format!("#{repeat}").as_bytes());
                }
                self.spans.entry(hash).or_insert(span);
            }
            if (self.position, self.lookahead[0].map(|t| t.start)) == start {
                self.advance();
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
    fn spans_cover_whole_values() {
        let map = SourceMap::scan(TEXT);
        let text_of = |path: &str| {
            let span = map.span(path).expect("located");
            &TEXT[span.start as usize..span.end as usize]
        };
        assert_eq!(text_of("objects[0]"), "Sphere(radius: 1)");
        assert_eq!(text_of("objects[0].radius"), "radius: 1");
        assert_eq!(text_of("materials.floor"), "\"floor\": (diffuse: (1, 1, 1))");
        assert_eq!(text_of("objects[1].objects[0].material"), "material: \"floor\"");
    }

    #[test]
    fn unknown_path_falls_back_to_its_parent() {
        let map = SourceMap::scan(TEXT);
        assert_eq!(map.locate("objects[0].transform"), map.locate("objects[0]"));
    }

    #[test]
    fn garbage_does_not_panic() {
        for text in [
            "((((",
            ")))",
            "[\"unterminated",
            "r#\"x",
            "/* open",
            ": , :",
            "(a: \"é",
            "(objects: [S(x: 1",
        ] {
            let map = SourceMap::scan(text);
            let _ = map.locate("objects[0].x");
            let _ = map.locate("a");
        }
    }

    #[test]
    fn columns_count_characters_not_bytes() {
        let text = "(materials: {\"é\": (x: 1), \"b\": (y: 2)})";
        let map = SourceMap::scan(text);
        assert_eq!(map.locate("materials.b").map(|l| l.column), Some(27));
    }
}
