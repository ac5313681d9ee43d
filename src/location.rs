//! Where in a text a problem is: the one position type every parser's errors carry (profile text, scene files,
//! OBJ files).

use std::fmt;

/// A position in a text: its source when known, a 1-based line, and a 1-based column (in characters) where the
/// parser knows one. Shown as `source:line:column`, `source:line`, or `line L, column C` without a source.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file name (or another name for the text: `<input>` for a profile parsed without one); `None` for a
    /// scene parsed from text ([`Scene::parse`](crate::Scene::parse)).
    pub source: Option<String>,
    /// 1-based line (for profiles built in code: the 1-based point number).
    pub line: usize,
    /// 1-based column, counted in characters, where the parser knows it (scene files).
    pub column: Option<usize>,
}

impl Location {
    /// Line `line` of `source`, without a column.
    pub fn line(source: impl Into<String>, line: usize) -> Location {
        Location {
            source: Some(source.into()),
            line,
            column: None,
        }
    }

    /// The line and column of byte `offset` in `text` (clamped to the text's length), without a source.
    pub fn of_offset(text: &str, offset: usize) -> Location {
        let mut offset = offset.min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &text[..offset];
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        Location {
            source: None,
            line: before.matches('\n').count() + 1,
            column: Some(before[line_start..].chars().count() + 1),
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.source, self.column) {
            (Some(s), Some(c)) => write!(f, "{s}:{}:{c}", self.line),
            (Some(s), None) => write!(f, "{s}:{}", self.line),
            (None, Some(c)) => write!(f, "line {}, column {c}", self.line),
            (None, None) => write!(f, "line {}", self.line),
        }
    }
}
