//! Syntax errors as data, and the translation of pest's errors into messages that name
//! what was expected in the language's terms ("expected an expression"), not rule names.

use super::{Rule, Span};
use pest::error::{ErrorVariant, InputLocation};

/// One syntax error: a stable code, a message, the span it is about and what to do.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SyntaxError {
    /// E.g. `kcac::parse::syntax`; see docs/language.md for the list.
    pub code: &'static str,
    pub message: String,
    pub span: Span,
    /// Text of the label on `span`.
    pub label: String,
    pub help: Option<String>,
}

/// What a rule is called in an "expected ..." message; `None` for rules that never show up
/// on their own (their parent is named instead).
fn friendly(rule: Rule) -> Option<&'static str> {
    use Rule::*;
    Some(match rule {
        EOI => "end of file",
        ident | name => "a name",
        number | signed_number => "a number",
        string => "a string",
        expr | term_expr | call | vector | paren | neg | not => "an expression",
        or | and | le | ge | eq | ne | lt | gt | add | sub | mul | div => "an operator",
        field => "`.x`, `.y` or `.z`",
        sign => "`+` or `-`",
        times => "`*`",
        reward_sum | reward_term | gate => "a reward term",
        reduce => "`last`, `mean` or `max`",
        unit => "a unit (`s` or `steps`)",
        cmp_op => "a comparison (`<`, `<=`, `>`, `>=`)",
        range_op => "`..` or `..=`",
        open_bracket => "`[` or `(`",
        close_bracket => "`]` or `)`",
        number_list => "a list `[...]`",
        auto => "`auto`",
        k_import => "`import`",
        k_scene => "`scene`",
        k_component => "`component`",
        k_task => "`task`",
        k_extends => "`extends`",
        k_reward => "`reward`",
        k_success => "`success`",
        k_solved => "`solved`",
        k_above => "`above`",
        k_episode => "`episodes`",
        k_jitter => "`jitter`",
        k_yaw => "`yaw`",
        k_when => "`when`",
        k_else => "`else`",
        k_params => "`params`",
        k_auto => "`auto`",
        k_rules => "`rules`",
        k_metric => "`metric`",
        k_similarity => "`similarity`",
        k_in => "`in`",
        k_after => "`after`",
        k_next => "`next`",
        k_curriculum => "`curriculum`",
        k_default => "`default`",
        k_stage => "`stage`",
        k_stages => "`stages`",
        k_for => "`for`",
        k_until => "`until`",
        k_over => "`over`",
        k_at => "`at`",
        k_most => "`most`",
        k_with => "`with`",
        k_transfer => "`transfer`",
        k_seeds => "`seeds`",
        k_evaluate => "`evaluate`",
        k_every => "`every`",
        k_never => "`never`",
        k_generate => "`generate`",
        k_target => "`target`",
        k_from => "`from`",
        file | import | scene | component | task | params | rules | curriculum | generate => {
            "a declaration"
        }
        placement => "a placement (`goal_2 = ...`)",
        reward_def => "`reward`",
        success_def => "`success`",
        episode_def => "`episode`",
        extends => "`extends`",
        jitter => "`jitter`",
        yaw => "`yaw`",
        solved => "`solved above`",
        setting | param => "a setting",
        rules_metric => "`metric`",
        rule_arm => "a rule arm (`similarity ...`)",
        cmp_cond | range_cond | dots_range | interval => "a similarity condition",
        after_action | next_action => "`after` or `next`",
        uses_rules => "`rules`",
        uses_default => "`default`",
        stage => "`stage`",
        for_length => "`for`",
        until_length => "`until`",
        at_most => "`at most`",
        with_params => "`with`",
        transfer => "`transfer`",
        seeds => "`seeds`",
        evaluate => "`evaluate`",
        evaluate_every => "`every`",
        gen_target => "`target`",
        gen_from => "`from`",
        gen_max => "`at most`",
        else_when | else_block => "`else`",
        // Sweeps (docs/sweeps.md).
        k_sweep => "`sweep`",
        sweep => "a declaration",
        sweep_base => "`curriculum`",
        sweep_stage => "`stage`",
        sweep_for => "`for`",
        sweep_with => "`with`",
        sweep_rules => "`rules`",
        sweep_numbers => "a list of numbers `[...]`",
        sweep_names => "a list of names `[...]`",
        _ => return None,
    })
}

/// The token at `pos` for "found ..." (a word, a number, or one character).
fn token_at(text: &str, pos: usize) -> Span {
    let rest = &text[pos..];
    let mut chars = rest.char_indices();
    match chars.next() {
        None => Span::new(pos, pos),
        Some((_, c)) if c.is_ascii_alphanumeric() || c == '_' => {
            let len = rest
                .find(|ch: char| !(ch.is_ascii_alphanumeric() || ch == '_' || ch == '.'))
                .unwrap_or(rest.len());
            // A word stops at a dot unless it is a number (`0.45`).
            let word = &rest[..len];
            let len = if c.is_ascii_digit() {
                len
            } else {
                word.find('.').unwrap_or(len)
            };
            Span::new(pos, pos + len)
        }
        Some((_, c)) => Span::new(pos, pos + c.len_utf8()),
    }
}

/// `a`, `a or b`, `a, b or c`.
fn join_or(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [one] => one.to_string(),
        [init @ .., last] => format!("{} or {}", init.join(", "), last),
    }
}

pub(super) fn from_pest(err: &pest::error::Error<Rule>, text: &str) -> SyntaxError {
    let mut pos = match err.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let mut expected: Vec<&str> = Vec::new();
    let add = |name: &'static str, expected: &mut Vec<&'static str>| {
        if !expected.contains(&name) {
            expected.push(name);
        }
    };
    let attempts = err.parse_attempts();
    // The furthest position where a literal token was tried is usually the real place of
    // the mistake (`reward 1 x` fails at `1`, after the keyword).
    let from_attempts = attempts.as_ref().is_some_and(|a| a.max_position > pos);
    if from_attempts {
        let a = attempts.as_ref().expect("checked");
        pos = a.max_position;
        for stack in a.call_stacks() {
            if let Some(&rule) = stack.deepest.get_rule() {
                if let Some(name) = friendly(rule) {
                    // A rule that already matched up to here names a context, not a token.
                    if !matches!(
                        rule,
                        Rule::placement | Rule::reward_def | Rule::success_def | Rule::episode_def
                    ) {
                        add(name, &mut expected);
                    }
                }
            }
        }
    } else if let ErrorVariant::ParsingError { positives, .. } = &err.variant {
        for rule in positives {
            if let Some(name) = friendly(*rule) {
                add(name, &mut expected);
            }
        }
    }
    if let Some(a) = &attempts {
        if a.max_position == pos {
            for token in a.expected_tokens() {
                // `ParsingToken` is not exported; its Display is the literal text.
                let name: &'static str = match token.to_string().as_str() {
                    "=" => "`=`",
                    "{" => "`{`",
                    "}" => "`}`",
                    "(" => "`(`",
                    ")" => "`)`",
                    "[" => "`[`",
                    "]" => "`]`",
                    "," => "`,`",
                    "=>" => "`=>`",
                    "component" | "task" | "params" | "rules" | "curriculum" | "generate"
                    | "import" | "scene" | "sweep" => "a declaration",
                    _ => continue,
                };
                add(name, &mut expected);
            }
        }
    }
    let pos = pos.min(text.len());
    // Tokens that merely start or continue something already named are implied by it.
    if expected.contains(&"an expression") {
        expected.retain(|e| !matches!(*e, "`(`" | "`[`" | "a name" | "a number"));
    }
    if expected.contains(&"a reward term") {
        expected.retain(|e| {
            !matches!(
                *e,
                "`(`" | "`[`" | "a name" | "a number" | "an expression" | "`when`"
            )
        });
    }
    if expected.contains(&"a list `[...]`") {
        expected.retain(|e| *e != "`[`");
    }
    if expected.contains(&"an operator") {
        expected.retain(|e| !matches!(*e, "`(`" | "`.x`, `.y` or `.z`"));
    }
    if expected
        .iter()
        .filter(|e| is_declaration_keyword(e))
        .count()
        >= 2
    {
        add("a declaration", &mut expected);
    }
    if expected.contains(&"a declaration") {
        expected.retain(|e| !is_declaration_keyword(e) && *e != "end of file");
    }
    // Sorted for stable messages: words first, then punctuation.
    expected.sort_by_key(|e| {
        (
            e.starts_with('`') && e.len() <= 4,
            *e == "a declaration",
            *e,
        )
    });
    let found = token_at(text, pos);
    let found_text = if found.is_empty() {
        "end of file".to_string()
    } else {
        format!("`{}`", &text[found.start..found.end])
    };
    let message = if expected.is_empty() {
        format!("unexpected {found_text}")
    } else {
        format!("expected {}, found {found_text}", join_or(&expected))
    };
    let label = if expected.is_empty() {
        "unexpected here".to_string()
    } else {
        format!("expected {}", join_or(&expected))
    };
    SyntaxError {
        code: "kcac::parse::syntax",
        message,
        span: found,
        label,
        help: None,
    }
}

fn is_declaration_keyword(e: &str) -> bool {
    matches!(
        e,
        "`import`"
            | "`scene`"
            | "`component`"
            | "`task`"
            | "`params`"
            | "`rules`"
            | "`curriculum`"
            | "`generate`"
    )
}
