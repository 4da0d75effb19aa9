//! Positions in JSON text: which value a byte offset falls in, and where a value named by a
//! path starts. serde reports a line and column but no path; consistency checks know a path
//! but no position. This small scanner joins the two for error messages. It only runs when
//! something is wrong, so it favours simplicity over speed.

use std::fmt;

/// One step of a JSON path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Seg {
    Key(String),
    Index(usize),
}

/// A path from the top-level value, shown as `stages[2].params.batch_size`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct JsonPath(pub Vec<Seg>);

impl JsonPath {
    pub fn root() -> JsonPath {
        JsonPath(Vec::new())
    }

    pub fn key(&self, k: &str) -> JsonPath {
        let mut p = self.clone();
        p.0.push(Seg::Key(k.to_string()));
        p
    }

    pub fn index(&self, i: usize) -> JsonPath {
        let mut p = self.clone();
        p.0.push(Seg::Index(i));
        p
    }
}

impl fmt::Display for JsonPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("(top level)");
        }
        for (i, seg) in self.0.iter().enumerate() {
            match seg {
                Seg::Key(k) if i == 0 => write!(f, "{k}")?,
                Seg::Key(k) => write!(f, ".{k}")?,
                Seg::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Byte offset of a 1-based line and column (as serde_json reports them).
pub fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let mut start = 0;
    for _ in 1..line {
        match text[start..].find('\n') {
            Some(i) => start += i + 1,
            None => return text.len(),
        }
    }
    let rest = &text[start..];
    let col_bytes = rest
        .char_indices()
        .nth(column.saturating_sub(1))
        .map_or(rest.len(), |(i, _)| i);
    start + col_bytes
}

struct Scanner<'a> {
    b: &'a [u8],
    i: usize,
    path: Vec<Seg>,
}

/// What the scanner reports: every value's path, start and end (exclusive).
trait Visit {
    /// Return true to stop scanning.
    fn value(&mut self, path: &[Seg], start: usize, end: usize) -> bool;
    /// Called before a value's contents are scanned; return true to stop.
    fn enter(&mut self, _path: &[Seg], _start: usize) -> bool {
        false
    }
}

impl Scanner<'_> {
    fn ws(&mut self) {
        while self.i < self.b.len() && matches!(self.b[self.i], b' ' | b'\t' | b'\n' | b'\r') {
            self.i += 1;
        }
    }

    /// Scan one value. Returns false when the visitor asked to stop or the text ended.
    fn value(&mut self, v: &mut dyn Visit) -> bool {
        self.ws();
        let start = self.i;
        if self.i >= self.b.len() {
            return false;
        }
        if v.enter(&self.path, start) {
            return false;
        }
        match self.b[self.i] {
            b'{' => {
                self.i += 1;
                loop {
                    self.ws();
                    match self.b.get(self.i) {
                        Some(b'}') => {
                            self.i += 1;
                            break;
                        }
                        Some(b',') => {
                            self.i += 1;
                            continue;
                        }
                        Some(b'"') => {
                            let key = self.string();
                            self.ws();
                            if self.b.get(self.i) == Some(&b':') {
                                self.i += 1;
                            }
                            self.path.push(Seg::Key(key));
                            let go_on = self.value(v);
                            self.path.pop();
                            if !go_on {
                                return false;
                            }
                        }
                        _ => return false,
                    }
                }
            }
            b'[' => {
                self.i += 1;
                let mut n = 0;
                loop {
                    self.ws();
                    match self.b.get(self.i) {
                        Some(b']') => {
                            self.i += 1;
                            break;
                        }
                        Some(b',') => {
                            self.i += 1;
                            continue;
                        }
                        Some(_) => {
                            self.path.push(Seg::Index(n));
                            let go_on = self.value(v);
                            self.path.pop();
                            if !go_on {
                                return false;
                            }
                            n += 1;
                        }
                        None => return false,
                    }
                }
            }
            b'"' => {
                self.string();
            }
            _ => {
                while self.i < self.b.len()
                    && !matches!(
                        self.b[self.i],
                        b',' | b'}' | b']' | b' ' | b'\t' | b'\n' | b'\r'
                    )
                {
                    self.i += 1;
                }
            }
        }
        !v.value(&self.path, start, self.i)
    }

    fn string(&mut self) -> String {
        let start = self.i + 1;
        self.i += 1;
        while self.i < self.b.len() && self.b[self.i] != b'"' {
            if self.b[self.i] == b'\\' {
                self.i += 1;
            }
            self.i += 1;
        }
        let end = self.i.min(self.b.len());
        self.i = (self.i + 1).min(self.b.len());
        let raw = String::from_utf8_lossy(&self.b[start.min(end)..end]).into_owned();
        serde_json::from_str::<String>(&format!("\"{raw}\"")).unwrap_or(raw)
    }
}

/// The innermost value containing the byte at `offset` (serde_json reports an error at the
/// last character it read: a value's closing quote, an object's closing brace).
pub fn path_at(text: &str, offset: usize) -> JsonPath {
    struct Innermost {
        offset: usize,
        best: Vec<Seg>,
    }
    impl Visit for Innermost {
        fn value(&mut self, path: &[Seg], start: usize, end: usize) -> bool {
            if start <= self.offset
                && self.offset < end
                && (path.len() > self.best.len() || self.best.is_empty())
            {
                self.best = path.to_vec();
            }
            false
        }
    }
    let mut v = Innermost {
        offset,
        best: Vec::new(),
    };
    let mut s = Scanner {
        b: text.as_bytes(),
        i: 0,
        path: Vec::new(),
    };
    s.value(&mut v);
    JsonPath(v.best)
}

/// Byte offset where the value at `path` starts, if it exists.
pub fn locate(text: &str, path: &JsonPath) -> Option<usize> {
    struct Find<'p> {
        want: &'p [Seg],
        found: Option<usize>,
    }
    impl Visit for Find<'_> {
        fn value(&mut self, _path: &[Seg], _start: usize, _end: usize) -> bool {
            self.found.is_some()
        }
        fn enter(&mut self, path: &[Seg], start: usize) -> bool {
            if path == self.want {
                self.found = Some(start);
                return true;
            }
            false
        }
    }
    let mut v = Find {
        want: &path.0,
        found: None,
    };
    let mut s = Scanner {
        b: text.as_bytes(),
        i: 0,
        path: Vec::new(),
    };
    s.value(&mut v);
    v.found
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "{\n  \"a\": 1,\n  \"stages\": [\n    {\"task\": \"x\", \"n\": [1, 2]},\n    {\"task\": \"y\\\"z\"}\n  ]\n}";

    #[test]
    fn locates_paths() {
        let p = JsonPath::root().key("stages").index(1).key("task");
        assert_eq!(p.to_string(), "stages[1].task");
        let at = locate(TEXT, &p).unwrap();
        assert_eq!(&TEXT[at..at + 3], "\"y\\");
        assert_eq!(line_col(TEXT, at), (5, 14));
        let n = JsonPath::root().key("stages").index(0).key("n").index(1);
        assert_eq!(&TEXT[locate(TEXT, &n).unwrap()..][..1], "2");
        assert_eq!(locate(TEXT, &JsonPath::root().key("nope")), None);
        assert_eq!(JsonPath::root().to_string(), "(top level)");
    }

    #[test]
    fn finds_the_innermost_value() {
        let at = TEXT.find("[1, 2]").unwrap() + 4;
        assert_eq!(path_at(TEXT, at).to_string(), "stages[0].n[1]");
        let quote_of_x = TEXT.find("\"x\"").unwrap() + 2;
        assert_eq!(path_at(TEXT, quote_of_x).to_string(), "stages[0].task");
        let brace = TEXT.find("]},").unwrap() + 1;
        assert_eq!(path_at(TEXT, brace).to_string(), "stages[0]");
        assert_eq!(path_at(TEXT, 0).to_string(), "(top level)");
    }

    #[test]
    fn line_and_column_round_trip() {
        let off = offset_of(TEXT, 4, 6);
        assert_eq!(line_col(TEXT, off), (4, 6));
        // Truncated text does not panic.
        assert_eq!(path_at("{\"a\": [1, 2", 7).to_string(), "a[0]");
    }
}
