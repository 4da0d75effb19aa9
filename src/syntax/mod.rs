//! Text → syntax tree. The pest grammar (`grammar/kcac.pest`), the lexical grammar's token
//! scan ([`lex`], which the formatter reads too) and a pre-scan over it that bounds nesting
//! before pest recurses, and the builder that turns pest pairs into the
//! spanned [`ast`] (with a Pratt parser for expressions). Errors are data ([`SyntaxError`]).

pub mod ast;
mod build;
mod error;
pub mod lex;
mod prescan;

pub use ast::Span;
pub use error::SyntaxError;

/// Deepest bracket nesting (`(`, `[`, `{` together) a file may use. Bounds the recursion
/// of the parser, which otherwise overflows the stack on adversarial input.
pub const MAX_BRACKET_DEPTH: usize = 64;
/// Deepest expression tree (operators and calls). Keeps every later tree walk shallow and
/// keeps plans loadable (`serde_json` refuses JSON nested more than 128 levels).
pub const MAX_EXPR_DEPTH: usize = 48;
/// Deepest nesting of reward gates (`when` inside `when`, or `else when` chains).
pub const MAX_GATE_DEPTH: usize = 8;

#[derive(pest_derive::Parser)]
#[grammar = "grammar/kcac.pest"]
pub(crate) struct KcacParser;

/// Parse one file's text. On failure returns every syntax error found (at least one).
pub fn parse(text: &str) -> Result<ast::File, Vec<SyntaxError>> {
    prescan::prescan(text).map_err(|e| vec![e])?;
    let pairs = match <KcacParser as pest::Parser<Rule>>::parse(Rule::file, text) {
        Ok(pairs) => pairs,
        Err(first) => {
            // Parse again with pest's error detail on, which reports the literal tokens
            // (`=`, `{`, ...) it expected, for the message. Tracking them costs about a
            // third of the parse time, so clean files never pay for it. The switch is
            // process-wide and is never turned off again, so concurrent parses always
            // see it on once any parse has failed (messages stay deterministic).
            pest::set_error_detail(true);
            let e = <KcacParser as pest::Parser<Rule>>::parse(Rule::file, text)
                .err()
                .unwrap_or(first);
            return Err(vec![error::from_pest(&e, text)]);
        }
    };
    build::build_file(pairs, text)
}

#[cfg(test)]
mod tests;
