//! A single pass over the raw text before pest sees it: finds unterminated comments and
//! strings (with a better message than the parser would give) and bounds bracket nesting,
//! so that no input can make the recursive-descent parser overflow the stack.

use super::{Span, SyntaxError, MAX_BRACKET_DEPTH};

pub(super) fn prescan(text: &str) -> Result<(), SyntaxError> {
    let bytes = text.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                let start = i;
                i += 2;
                loop {
                    if i + 1 >= bytes.len() {
                        return Err(SyntaxError {
                            code: "kcac::parse::unterminated_comment",
                            message: "this block comment is never closed".into(),
                            span: Span::new(start, start + 2),
                            label: "opened here".into(),
                            help: Some("close it with `*/` (block comments do not nest)".into()),
                        });
                    }
                    if bytes[i] == b'*' && bytes[i + 1] == b'/' {
                        i += 2;
                        break;
                    }
                    i += 1;
                }
                continue;
            }
            b'"' => {
                let start = i;
                i += 1;
                loop {
                    match bytes.get(i) {
                        None | Some(b'\n') | Some(b'\r') => {
                            return Err(SyntaxError {
                                code: "kcac::parse::unterminated_string",
                                message: "this string is never closed".into(),
                                span: Span::new(start, start + 1),
                                label: "opened here".into(),
                                help: Some("close it with `\"` on the same line".into()),
                            });
                        }
                        Some(b'\\') => i += 2,
                        Some(b'"') => break,
                        Some(_) => i += 1,
                    }
                }
            }
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_BRACKET_DEPTH {
                    return Err(SyntaxError {
                        code: "kcac::limit::too_deep",
                        message: format!("brackets nest more than {MAX_BRACKET_DEPTH} deep"),
                        span: Span::new(i, i + 1),
                        label: format!("bracket number {} of this nesting", depth),
                        help: Some("split the expression into components".into()),
                    });
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    Ok(())
}
