//! Every diagnostic code the syntax and check stages emit, and the schedule's own codes
//! (`kcac::schedule::*`, given by `plan::check_and_schedule`, which `kcacc check` runs after
//! the checker), with what each means. The reference (docs/language.md) lists them with
//! examples; a test keeps one failing example per code under tests/diagnostics/.

/// (code, meaning), grouped by stage.
pub const CODES: &[(&str, &str)] = &[
    (
        "kcac::io::read",
        "an input file cannot be read (missing, a directory, too large)",
    ),
    (
        "kcac::io::utf8",
        "a file is not valid UTF-8 (located at the first bad byte)",
    ),
    (
        "kcac::parse::syntax",
        "the text does not follow the grammar (says what was expected)",
    ),
    (
        "kcac::parse::number",
        "a number is out of range (1e400) or has a leading zero (007)",
    ),
    (
        "kcac::parse::escape",
        "a string has an escape other than \\\" or \\\\",
    ),
    (
        "kcac::parse::unterminated_comment",
        "a /* comment is never closed",
    ),
    (
        "kcac::parse::unterminated_string",
        "a string is not closed on its line",
    ),
    (
        "kcac::limit::too_deep",
        "brackets, expressions, unary operators, gates or component references nest too deep",
    ),
    (
        "kcac::import::missing",
        "an imported file does not exist or cannot be read",
    ),
    ("kcac::import::cycle", "files import each other in a cycle"),
    (
        "kcac::name::unknown",
        "a name does not refer to anything of the expected kind",
    ),
    (
        "kcac::name::duplicate",
        "a name (or the scene) is declared twice",
    ),
    (
        "kcac::name::reserved",
        "a component is named like a built-in entity",
    ),
    (
        "kcac::type::mismatch",
        "an operand or argument has the wrong type",
    ),
    (
        "kcac::type::arity",
        "a function or vector has the wrong number of items",
    ),
    ("kcac::type::field", "a field other than .x, .y, .z"),
    (
        "kcac::component::cycle",
        "components refer to each other in a cycle",
    ),
    (
        "kcac::reward::term",
        "a reward term is not a constant times a component",
    ),
    (
        "kcac::task::missing",
        "a task (with what it extends) has no reward or no success metric",
    ),
    (
        "kcac::task::duplicate",
        "a task writes reward, success, episode or one entity's placement twice",
    ),
    (
        "kcac::task::placement",
        "a placement sets something that is not a block or a goal",
    ),
    (
        "kcac::task::extends_cycle",
        "tasks extend each other in a cycle",
    ),
    (
        "kcac::params::unknown_key",
        "a params set has an unknown key",
    ),
    (
        "kcac::params::duplicate_key",
        "a params set sets a key twice",
    ),
    (
        "kcac::params::value",
        "a parameter has the wrong kind of value (list, auto, number, word)",
    ),
    (
        "kcac::params::script",
        "demonstrations or scripted starts without the `script` they come from, or a `demo_ratio` or `demo_bc` without `demos`",
    ),
    (
        "kcac::scene::unknown_key",
        "the scene has an unknown setting",
    ),
    (
        "kcac::scene::duplicate_key",
        "the scene sets a setting twice",
    ),
    (
        "kcac::scene::action",
        "the scene names an unknown action mode",
    ),
    (
        "kcac::scene::action_rate",
        "the scene gives a rate to an action mode that has none",
    ),
    (
        "kcac::value::range",
        "a number is outside its allowed range",
    ),
    (
        "kcac::rules::gap",
        "no rule arm covers part of similarity 0..=1",
    ),
    (
        "kcac::rules::overlap",
        "two rule arms cover the same similarity",
    ),
    ("kcac::rules::empty", "a rule arm's interval is empty"),
    (
        "kcac::rules::action",
        "a rule arm repeats `after` or `next`",
    ),
    (
        "kcac::rules::metric",
        "an unknown or repeated similarity metric",
    ),
    ("kcac::curriculum::no_stages", "a curriculum has no stages"),
    (
        "kcac::curriculum::length",
        "a stage has no length and the curriculum names no rules to derive one",
    ),
    (
        "kcac::curriculum::last_length",
        "the last stage has no `for N` or `until ... at most N`",
    ),
    (
        "kcac::curriculum::duplicate",
        "a curriculum or stage setting is written twice",
    ),
    (
        "kcac::curriculum::seeds",
        "a seed list is empty or repeats a seed",
    ),
    (
        "kcac::curriculum::transfer",
        "a transfer item is unknown, repeated or combined with none",
    ),
    (
        "kcac::generate::missing",
        "a generate block lacks target, from or rules",
    ),
    (
        "kcac::generate::duplicate",
        "a generate block repeats a setting or a task, or lists its target",
    ),
    (
        "kcac::schedule::no_length",
        "a stage has no length and the rule arm that fires for it gives no `after N episodes`",
    ),
    (
        "kcac::schedule::no_cap",
        "an `until` has no `at most` and the rule arm that fires for it gives no `after N episodes`",
    ),
    (
        "kcac::unused::component",
        "warning: a component no task or expression uses",
    ),
    (
        "kcac::unused::task",
        "warning: a task no curriculum, generate block or task uses",
    ),
    (
        "kcac::unused::params",
        "warning: a params set no curriculum or rule uses",
    ),
];
