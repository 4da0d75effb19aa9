//! The lexical grammar, once outside pest: a lossless token scan of a `.kcac` text, every
//! token the grammar sees plus the comments it skips, each with the number of line breaks
//! before it. Whitespace is the only thing it drops. Two readers: the parser's pre-scan
//! (unterminated comments and strings get their own messages, bracket nesting is bounded
//! before pest recurses) and the formatter (which re-lays a file without touching its
//! tokens). `grammar/kcac.pest` says the same for the parser; `tests` below and the
//! formatter's reparse check hold the two to one meaning.

/// What a token is, as far as layout cares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A name or a keyword.
    Word,
    Number,
    /// A string literal, quotes included.
    Str,
    /// An operator or a bracket.
    Punct,
    /// `// ...` or `/// ...` up to the end of the line (trailing blanks and `\r` dropped).
    LineComment,
    /// `/* ... */`, possibly over several lines.
    BlockComment,
    /// A character no token starts with (only in a text that does not parse; the parser
    /// says what it expected there).
    Unknown,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Tok<'t> {
    pub kind: Kind,
    pub text: &'t str,
    /// Byte offset in the scanned text.
    pub start: usize,
    /// Line breaks in the whitespace before the token (0: on the previous token's line).
    pub breaks: usize,
}

impl Tok<'_> {
    pub fn is(&self, punct: &str) -> bool {
        self.kind == Kind::Punct && self.text == punct
    }

    pub fn is_word(&self, word: &str) -> bool {
        self.kind == Kind::Word && self.text == word
    }

    pub fn is_comment(&self) -> bool {
        matches!(self.kind, Kind::LineComment | Kind::BlockComment)
    }
}

/// The operators and brackets, multi-character ones first (the scan takes the longest).
#[cfg(test)]
const PUNCT: &[&str] = &[
    "..=", "..", "=>", "<=", ">=", "==", "!=", "(", ")", "[", "]", "{", "}", ",", "=", "+", "-",
    "*", "/", "<", ">", ".",
];

/// The length of the operator or bracket at `i`, the longest that matches (`PUNCT`, by its
/// first byte: this runs on every token the parser's pre-scan sees).
fn punct_len(bytes: &[u8], i: usize) -> Option<usize> {
    let next = bytes.get(i + 1).copied();
    match bytes[i] {
        b'.' if next == Some(b'.') && bytes.get(i + 2) == Some(&b'=') => Some(3),
        b'.' if next == Some(b'.') => Some(2),
        b'=' if matches!(next, Some(b'>' | b'=')) => Some(2),
        b'<' | b'>' | b'!' if next == Some(b'=') => Some(2),
        b'(' | b')' | b'[' | b']' | b'{' | b'}' | b',' | b'=' | b'+' | b'-' | b'*' | b'/'
        | b'<' | b'>' | b'.' => Some(1),
        _ => None,
    }
}

/// A comment or string that never closes; `at` is where it opens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LexError {
    pub at: usize,
    pub kind: Unclosed,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unclosed {
    BlockComment,
    String,
}

fn is_ident_char(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

/// The grammar's `number`: `digits ("." digits)? (("e"|"E") ("+"|"-")? digits)?`, each
/// optional part taken only when complete.
fn number_end(bytes: &[u8], mut i: usize) -> usize {
    let digits = |mut j: usize| {
        while j < bytes.len() && bytes[j].is_ascii_digit() {
            j += 1;
        }
        j
    };
    i = digits(i);
    if bytes.get(i) == Some(&b'.') && bytes.get(i + 1).is_some_and(u8::is_ascii_digit) {
        i = digits(i + 1);
    }
    if matches!(bytes.get(i), Some(b'e' | b'E')) {
        let mut j = i + 1;
        if matches!(bytes.get(j), Some(b'+' | b'-')) {
            j += 1;
        }
        if bytes.get(j).is_some_and(u8::is_ascii_digit) {
            i = digits(j);
        }
    }
    i
}

/// Every token and comment of `text`, in order, without allocating; the first unclosed
/// comment or string ends the scan.
pub fn tokens(text: &str) -> Tokens<'_> {
    Tokens {
        text,
        i: 0,
        done: false,
    }
}

/// Every token of `text`, or the offset of the first character no token starts with or
/// of the first unclosed comment or string (neither is in a text that parses): for
/// readers that need the whole text tokenised, the formatter and completion.
pub fn scan(text: &str) -> Result<Vec<Tok<'_>>, usize> {
    tokens(text)
        .map(|t| match t {
            Ok(t) if t.kind == Kind::Unknown => Err(t.start),
            Ok(t) => Ok(t),
            Err(e) => Err(e.at),
        })
        .collect()
}

/// The iterator [`tokens`] returns.
pub struct Tokens<'t> {
    text: &'t str,
    i: usize,
    done: bool,
}

impl<'t> Iterator for Tokens<'t> {
    type Item = Result<Tok<'t>, LexError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let r = self.step();
        if !matches!(r, Some(Ok(_))) {
            self.done = true;
        }
        r
    }
}

impl<'t> Tokens<'t> {
    fn step(&mut self) -> Option<Result<Tok<'t>, LexError>> {
        let text = self.text;
        let bytes = text.as_bytes();
        let mut breaks = 0;
        let mut i = self.i;
        let unclosed = |at, kind| Some(Err(LexError { at, kind }));
        while i < bytes.len() {
            let b = bytes[i];
            let start = i;
            let kind = match b {
                b'\n' => {
                    breaks += 1;
                    i += 1;
                    continue;
                }
                b' ' | b'\t' | b'\r' => {
                    i += 1;
                    continue;
                }
                // U+FEFF (a byte-order mark) is whitespace to the grammar.
                0xEF if text[i..].starts_with('\u{FEFF}') => {
                    i += '\u{FEFF}'.len_utf8();
                    continue;
                }
                b'/' if bytes.get(i + 1) == Some(&b'/') => {
                    while i < bytes.len() && bytes[i] != b'\n' {
                        i += 1;
                    }
                    Kind::LineComment
                }
                b'/' if bytes.get(i + 1) == Some(&b'*') => {
                    i = match text[i + 2..].find("*/") {
                        Some(k) => i + 2 + k + 2,
                        None => return unclosed(start, Unclosed::BlockComment),
                    };
                    Kind::BlockComment
                }
                b'"' => {
                    i += 1;
                    loop {
                        match bytes.get(i) {
                            None | Some(b'\n') | Some(b'\r') => {
                                return unclosed(start, Unclosed::String)
                            }
                            Some(b'\\') => i += 2,
                            Some(b'"') => {
                                i += 1;
                                break;
                            }
                            Some(_) => i += 1,
                        }
                    }
                    if i > bytes.len() {
                        return unclosed(start, Unclosed::String);
                    }
                    Kind::Str
                }
                b'0'..=b'9' => {
                    i = number_end(bytes, i);
                    Kind::Number
                }
                b if b.is_ascii_alphabetic() || b == b'_' => {
                    while i < bytes.len() && is_ident_char(bytes[i]) {
                        i += 1;
                    }
                    Kind::Word
                }
                _ => match punct_len(bytes, i) {
                    Some(n) => {
                        i += n;
                        Kind::Punct
                    }
                    None => {
                        i += text[i..].chars().next().map_or(1, char::len_utf8);
                        Kind::Unknown
                    }
                },
            };
            let mut tok_text = &text[start..i];
            if kind == Kind::LineComment {
                tok_text = tok_text.trim_end();
            }
            self.i = i;
            return Some(Ok(Tok {
                kind,
                text: tok_text,
                start,
                breaks,
            }));
        }
        self.i = i;
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(s: &str) -> Result<Vec<Tok<'_>>, LexError> {
        tokens(s).collect()
    }

    fn texts(s: &str) -> Vec<&str> {
        scan(s).unwrap().into_iter().map(|t| t.text).collect()
    }

    #[test]
    fn every_operator_is_one_token_and_the_longest_wins() {
        for p in PUNCT {
            assert_eq!(punct_len(p.as_bytes(), 0), Some(p.len()), "{p}");
            let with = format!("{p}x");
            assert_eq!(texts(&with), [*p, "x"]);
        }
        assert_eq!(punct_len(b"!", 0), None);
        assert_eq!(
            texts("a..=b<=c=>d!=e"),
            ["a", "..=", "b", "<=", "c", "=>", "d", "!=", "e"]
        );
    }

    #[test]
    fn numbers_follow_the_grammar() {
        assert_eq!(texts("0.45..0.65"), ["0.45", "..", "0.65"]);
        assert_eq!(texts("1..=2"), ["1", "..=", "2"]);
        assert_eq!(texts("1e-4 2E5 3e x"), ["1e-4", "2E5", "3", "e", "x"]);
        assert_eq!(texts("250episodes"), ["250", "episodes"]);
        assert_eq!(texts("block_2.z"), ["block_2", ".", "z"]);
    }

    #[test]
    fn comments_and_breaks_are_kept() {
        let toks = scan("a // c  \r\n\n/// d\nb /* x\ny */ c").unwrap();
        let got: Vec<_> = toks.iter().map(|t| (t.kind, t.text, t.breaks)).collect();
        assert_eq!(
            got,
            [
                (Kind::Word, "a", 0),
                (Kind::LineComment, "// c", 0),
                (Kind::LineComment, "/// d", 2),
                (Kind::Word, "b", 1),
                (Kind::BlockComment, "/* x\ny */", 0),
                (Kind::Word, "c", 0),
            ]
        );
    }

    #[test]
    fn open_strings_and_comments_are_errors_and_unknown_characters_tokens() {
        let open = |at, kind| Err(LexError { at, kind });
        assert_eq!(all("a \"abc"), open(2, Unclosed::String));
        assert_eq!(all("\"a\\"), open(0, Unclosed::String));
        assert_eq!(all("x /* open"), open(2, Unclosed::BlockComment));
        assert_eq!(scan("a ! b"), Err(2));
        assert_eq!(scan("é"), Err(0));
        let kinds: Vec<_> = all("a ! é b")
            .unwrap()
            .iter()
            .map(|t| (t.kind, t.text))
            .collect();
        assert_eq!(
            kinds,
            [
                (Kind::Word, "a"),
                (Kind::Unknown, "!"),
                (Kind::Unknown, "é"),
                (Kind::Word, "b")
            ]
        );
    }
}
