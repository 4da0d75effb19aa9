//! The canonical layout, applied to a token scan. Line breaks are the writer's (at most one
//! blank line in a row, none just inside a block's braces); everything else is decided
//! here: indentation (two spaces per open bracket, two more on a continued expression), one
//! space between tokens except where the language's own style has none (`f(x)`, `a.z`,
//! `[1, 2]`, `0.45..0.65`, `-750`), consecutive rule arms aligned at `=>` and consecutive
//! trailing comments aligned two spaces after the longest line.

use crate::syntax::lex::{Kind, Tok};
use std::collections::HashSet;

const INDENT: usize = 2;

/// Words after which `(` opens an operand, not a call's arguments.
const NOT_CALLEES: &[&str] = &["when", "else", "not", "and", "or", "in"];

/// Binary operators (spaced, and a line that starts or ends with one continues an
/// expression). `+` and `-` are binary only at the offsets in `binary_signs`.
const BINARY: &[&str] = &["*", "/", "<", ">", "<=", ">=", "==", "!=", "=", "=>"];
const BINARY_WORDS: &[&str] = &["and", "or"];
/// Words that cannot end a line without the next line continuing it.
const CONTINUING_WORDS: &[&str] = &["when", "not", "and", "or", "extends"];

struct Ctx<'a> {
    binary_signs: &'a HashSet<usize>,
}

impl Ctx<'_> {
    fn is_sign(&self, t: &Tok<'_>) -> bool {
        t.is("+") || t.is("-")
    }

    fn is_unary(&self, t: &Tok<'_>) -> bool {
        self.is_sign(t) && !self.binary_signs.contains(&t.start)
    }

    fn is_binary(&self, t: &Tok<'_>) -> bool {
        match t.kind {
            Kind::Punct => {
                BINARY.contains(&t.text)
                    || (self.is_sign(t) && self.binary_signs.contains(&t.start))
            }
            Kind::Word => BINARY_WORDS.contains(&t.text),
            _ => false,
        }
    }

    /// Whether one space goes between `a` and `b` on a line.
    fn space(&self, a: &Tok<'_>, b: &Tok<'_>) -> bool {
        if a.is_comment() || b.is_comment() {
            return true;
        }
        if b.is(",") || b.is(")") || b.is("]") || a.is("(") || a.is("[") {
            return false;
        }
        if a.is(".") || b.is(".") || a.is("..") || b.is("..") || a.is("..=") || b.is("..=") {
            return false;
        }
        if a.is("{") && b.is("}") {
            return false;
        }
        if b.is("(") && a.kind == Kind::Word && !NOT_CALLEES.contains(&a.text) {
            return false;
        }
        !self.is_unary(a)
    }

    /// Whether a line that begins with `first`, after a code line that ended with `last`,
    /// continues an expression (one more indent step).
    fn continues(&self, last: Option<&Tok<'_>>, first: &Tok<'_>) -> bool {
        if self.is_binary(first) || first.is_word("else") || first.is(".") {
            return true;
        }
        match last {
            Some(l) => {
                self.is_binary(l)
                    || self.is_unary(l)
                    || (l.kind == Kind::Word && CONTINUING_WORDS.contains(&l.text))
            }
            None => false,
        }
    }
}

/// One output line before alignment.
struct Line {
    /// Blank lines before it.
    blanks: usize,
    indent: usize,
    code: String,
    /// A trailing `//` comment.
    comment: Option<String>,
    /// Byte offset in `code` of the line's first `=>`.
    arrow: Option<usize>,
}

fn is_open(t: &Tok<'_>) -> bool {
    t.is("(") || t.is("[") || t.is("{")
}

fn is_close(t: &Tok<'_>) -> bool {
    t.is(")") || t.is("]") || t.is("}")
}

/// A block comment's text with each line's trailing blanks (and `\r`) dropped.
fn block_comment(text: &str) -> String {
    text.split('\n')
        .map(str::trim_end)
        .collect::<Vec<_>>()
        .join("\n")
}

/// Lay out the tokens. `binary_signs` holds the offsets of the `+`/`-` tokens that are
/// binary operators (every other sign is a prefix and sticks to what follows).
pub(crate) fn layout(toks: &[Tok<'_>], binary_signs: &HashSet<usize>) -> String {
    let ctx = Ctx { binary_signs };
    // Split into source lines.
    let mut rows: Vec<&[Tok<'_>]> = Vec::new();
    let mut from = 0;
    for i in 1..=toks.len() {
        if i == toks.len() || toks[i].breaks > 0 {
            rows.push(&toks[from..i]);
            from = i;
        }
    }
    let mut lines: Vec<Line> = Vec::new();
    let mut depth = 0usize;
    let mut last_code: Option<&Tok<'_>> = None;
    let mut prev_opened = true; // the file's start behaves like just after `{`
    for row in rows {
        let first = &row[0];
        let closers = row.iter().take_while(|t| is_close(t)).count();
        let mut indent = depth.saturating_sub(closers);
        if !first.is_comment() && ctx.continues(last_code, first) {
            indent += 1;
        }
        let blanks = if prev_opened || closers > 0 {
            0
        } else {
            first.breaks.saturating_sub(1).min(1)
        };
        let (body, comment) = match row.split_last() {
            Some((last, rest)) if last.kind == Kind::LineComment && !rest.is_empty() => {
                (rest, Some(last.text.to_string()))
            }
            _ => (row, None),
        };
        let mut code = String::new();
        let mut arrow = None;
        for (k, t) in body.iter().enumerate() {
            if k > 0 && ctx.space(&body[k - 1], t) {
                code.push(' ');
            }
            if t.is("=>") && arrow.is_none() {
                arrow = Some(code.len());
            }
            match t.kind {
                Kind::BlockComment => code.push_str(&block_comment(t.text)),
                _ => code.push_str(t.text),
            }
        }
        for t in row {
            if is_open(t) {
                depth += 1;
            } else if is_close(t) {
                depth = depth.saturating_sub(1);
            }
        }
        if let Some(t) = body.iter().rev().find(|t| !t.is_comment()) {
            last_code = Some(t);
        }
        prev_opened = body.last().is_some_and(|t| t.is("{"));
        lines.push(Line {
            blanks,
            indent,
            code,
            comment,
            arrow,
        });
    }
    align_arrows(&mut lines);
    align_comments(&mut lines);
    let mut out = String::new();
    for line in &lines {
        for _ in 0..line.blanks {
            out.push('\n');
        }
        out.extend(std::iter::repeat_n(' ', line.indent * INDENT));
        out.push_str(&line.code);
        if let Some(c) = &line.comment {
            out.push_str(c);
        }
        out.push('\n');
    }
    out
}

fn width(s: &str) -> usize {
    s.chars().count()
}

/// Runs of adjacent lines (same indent, no blank line between) with the property.
fn runs(lines: &[Line], has: impl Fn(&Line) -> bool) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        if !has(&lines[i]) {
            i += 1;
            continue;
        }
        let mut j = i + 1;
        while j < lines.len() && has(&lines[j]) && lines[j].blanks == 0 {
            j += 1;
        }
        out.push(i..j);
        i = j;
    }
    out
}

/// Consecutive rule arms (lines with `=>` at one indent) are laid out as a table: the
/// `=>` two spaces after the longest condition, and each action but the last padded to the
/// longest action in its column plus one space.
fn align_arrows(lines: &mut [Line]) {
    let has = |l: &Line| l.arrow.is_some() && !l.code.contains('\n') && !l.code.contains("/*");
    for run in runs(lines, has) {
        let mut groups: Vec<std::ops::Range<usize>> = Vec::new();
        for i in run {
            match groups.last_mut() {
                Some(g) if lines[g.start].indent == lines[i].indent => g.end = i + 1,
                _ => groups.push(i..i + 1),
            }
        }
        for g in groups {
            // (condition, actions with their commas)
            let rows: Vec<(String, Vec<String>)> = g
                .clone()
                .map(|i| {
                    let at = lines[i].arrow.unwrap_or(0);
                    let head = lines[i].code[..at].trim_end().to_string();
                    let tail = lines[i].code[at + 2..].trim_start();
                    let parts: Vec<&str> = tail.split(", ").collect();
                    let n = parts.len();
                    let cells = parts
                        .iter()
                        .enumerate()
                        .map(|(k, p)| {
                            if k + 1 < n {
                                format!("{p},")
                            } else {
                                p.to_string()
                            }
                        })
                        .collect();
                    (head, cells)
                })
                .collect();
            let col = rows.iter().map(|(h, _)| width(h)).max().unwrap_or(0) + 2;
            let mut widths: Vec<usize> = Vec::new();
            for (_, cells) in &rows {
                for (k, c) in cells.iter().enumerate().take(cells.len().saturating_sub(1)) {
                    if widths.len() <= k {
                        widths.resize(k + 1, 0);
                    }
                    widths[k] = widths[k].max(width(c));
                }
            }
            for (i, (head, cells)) in g.zip(rows) {
                let mut code = format!("{head}{}=>", " ".repeat(col - width(&head)));
                if !cells.is_empty() {
                    code.push(' ');
                }
                let n = cells.len();
                for (k, c) in cells.iter().enumerate() {
                    code.push_str(c);
                    if k + 1 < n {
                        code.push_str(&" ".repeat(widths[k] - width(c) + 1));
                    }
                }
                lines[i].code = code;
            }
        }
    }
}

/// Consecutive lines with trailing comments get them in one column, two spaces after the
/// longest line's code.
fn align_comments(lines: &mut [Line]) {
    let has = |l: &Line| l.comment.is_some() && !l.code.contains('\n');
    for run in runs(lines, has) {
        let col = run
            .clone()
            .map(|i| lines[i].indent * INDENT + width(&lines[i].code))
            .max()
            .unwrap_or(0);
        for i in run {
            let line = &mut lines[i];
            let pad = col - (line.indent * INDENT + width(&line.code)) + 2;
            line.code.push_str(&" ".repeat(pad));
        }
    }
    // A trailing comment after a multi-line block comment: one space... two, like the rest.
    for line in lines.iter_mut() {
        if line.comment.is_some() && line.code.contains('\n') {
            line.code.push_str("  ");
        }
    }
}
