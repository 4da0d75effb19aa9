//! A single pass over the tokens before pest sees the text: unterminated comments and
//! strings get a better message than the parser would give, and bracket nesting is
//! bounded, so that no input can make the recursive-descent parser overflow the stack.
//! The tokens are the lexical grammar's ([`super::lex`]), the formatter's too.

use super::lex::{tokens, Kind, LexError, Unclosed};
use super::{Span, SyntaxError, MAX_BRACKET_DEPTH};

pub(super) fn prescan(text: &str) -> Result<(), SyntaxError> {
    let mut depth = 0usize;
    for tok in tokens(text) {
        let tok = tok.map_err(unclosed)?;
        if tok.kind != Kind::Punct {
            continue;
        }
        match tok.text {
            "(" | "[" | "{" => {
                depth += 1;
                if depth > MAX_BRACKET_DEPTH {
                    return Err(SyntaxError {
                        code: "kcac::limit::too_deep",
                        message: format!("brackets nest more than {MAX_BRACKET_DEPTH} deep"),
                        span: Span::new(tok.start, tok.start + 1),
                        label: format!("bracket number {} of this nesting", depth),
                        help: Some("split the expression into components".into()),
                    });
                }
            }
            ")" | "]" | "}" => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    Ok(())
}

fn unclosed(e: LexError) -> SyntaxError {
    match e.kind {
        Unclosed::BlockComment => SyntaxError {
            code: "kcac::parse::unterminated_comment",
            message: "this block comment is never closed".into(),
            span: Span::new(e.at, e.at + 2),
            label: "opened here".into(),
            help: Some("close it with `*/` (block comments do not nest)".into()),
        },
        Unclosed::String => SyntaxError {
            code: "kcac::parse::unterminated_string",
            message: "this string is never closed".into(),
            span: Span::new(e.at, e.at + 1),
            label: "opened here".into(),
            help: Some("close it with `\"` on the same line".into()),
        },
    }
}
