use super::ast::*;
use super::*;

fn parse_ok(text: &str) -> File {
    match parse(text) {
        Ok(f) => f,
        Err(e) => panic!("{e:#?}"),
    }
}

fn parse_err(text: &str) -> SyntaxError {
    match parse(text) {
        Ok(f) => panic!("parsed: {f:#?}"),
        Err(mut e) => e.remove(0),
    }
}

fn component_expr(text: &str) -> Expr {
    let f = parse_ok(&format!("component c = {text}"));
    match &f.items[0].kind {
        ItemKind::Component(c) => c.expr.clone(),
        other => panic!("{other:?}"),
    }
}

/// A compact rendering of an expression tree for precedence tests.
fn show(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Num(n) => n.num.text.clone(),
        ExprKind::Name(i) => i.name.clone(),
        ExprKind::Call { func, args } => {
            format!(
                "{}({})",
                func.name,
                args.iter().map(show).collect::<Vec<_>>().join(", ")
            )
        }
        ExprKind::Vector(items) => format!(
            "[{}]",
            items.iter().map(show).collect::<Vec<_>>().join(", ")
        ),
        ExprKind::Field { of, field } => format!("{}.{}", show(of), field.name),
        ExprKind::Unary { op, arg, .. } => format!(
            "({}{})",
            if *op == UnOp::Neg { "-" } else { "not " },
            show(arg)
        ),
        ExprKind::Binary { op, lhs, rhs, .. } => {
            format!("({} {} {})", show(lhs), op.symbol(), show(rhs))
        }
    }
}

#[test]
fn the_paper_file_parses() {
    let f = parse_ok(include_str!("../../curricula/paper.kcac"));
    // 11 components, 6 tasks, 3 params sets, 1 rules.
    assert_eq!(f.items.len(), 11 + 6 + 3 + 1);
    assert_eq!(f.items[0].doc.as_deref().unwrap().lines().count(), 2);
}

#[test]
fn precedence_and_associativity() {
    assert_eq!(show(&component_expr("1 - 2 - 3")), "((1 - 2) - 3)");
    assert_eq!(
        show(&component_expr("1 + 2 * 3 / 4")),
        "(1 + ((2 * 3) / 4))"
    );
    assert_eq!(show(&component_expr("-a.z * 2")), "((-a.z) * 2)");
    assert_eq!(
        show(&component_expr("not a < b and c > d or e")),
        "(((not (a < b)) and (c > d)) or e)"
    );
    assert_eq!(
        show(&component_expr("clamp(1 - (x - 0.02) / 0.28, 0, 1)")),
        "clamp((1 - ((x - 0.02) / 0.28)), 0, 1)"
    );
    assert_eq!(
        show(&component_expr("init(block_2) + [0, 0, 0.065]")),
        "(init(block_2) + [0, 0, 0.065])"
    );
}

#[test]
fn spans_cover_the_source() {
    let text = "component c = dist(tips, block_2) + 1";
    let e = component_expr("dist(tips, block_2) + 1");
    assert_eq!(&text[e.span.start..e.span.end], "dist(tips, block_2) + 1");
    let ExprKind::Binary { lhs, op_span, .. } = &e.kind else {
        panic!()
    };
    assert_eq!(&text[lhs.span.start..lhs.span.end], "dist(tips, block_2)");
    assert_eq!(&text[op_span.start..op_span.end], "+");
}

#[test]
fn negated_gates_and_else_when_chains() {
    let f = parse_ok(
        "task t { reward = when a > 1 { 1 x } else when a > 0 { 2 y } else { - when b { 3 z } } - 4 * w + v }",
    );
    let ItemKind::Task(t) = &f.items[0].kind else {
        panic!()
    };
    let TaskItem::Reward(r) = &t.items[0] else {
        panic!()
    };
    assert_eq!(r.sum.items.len(), 3);
    assert!(r.sum.items[1].negative);
    let RewardItem::Gate(g) = &r.sum.items[0].item else {
        panic!()
    };
    let inner = &g.otherwise.as_ref().unwrap().items[0];
    let RewardItem::Gate(g2) = &inner.item else {
        panic!()
    };
    let last = &g2.otherwise.as_ref().unwrap().items[0];
    assert!(last.negative);
}

#[test]
fn a_transfer_on_its_own_line_is_curriculum_wide() {
    let f = parse_ok("curriculum c {\n stage a for 5 episodes transfer weights, buffer\n transfer none\n stage b for 1 episode }");
    let ItemKind::Curriculum(c) = &f.items[0].kind else {
        panic!()
    };
    assert!(matches!(&c.items[0], CurriculumItem::Stage(s) if s.mods.len() == 2));
    assert!(matches!(&c.items[1], CurriculumItem::Transfer(t) if t.items[0].name == "none"));
}

#[test]
fn friendly_messages() {
    let e = parse_err("component c = ");
    assert_eq!(e.message, "expected an expression, found end of file");
    let e = parse_err("task t { reward 1 x }");
    assert_eq!(e.message, "expected `=`, found `1`");
    let e = parse_err("compnent c = 1");
    assert!(
        e.message.starts_with("expected a declaration"),
        "{}",
        e.message
    );
}

#[test]
fn bad_numbers_are_located() {
    let e = parse_err("component c = 1e400");
    assert_eq!(e.code, "kcac::parse::number");
    assert_eq!(e.span, Span::new(14, 19));
    let e = parse_err("component c = 007");
    assert!(e.message.contains("leading zero"));
}

#[test]
fn deep_input_does_not_overflow() {
    let deep = format!(
        "component c = {}1{}",
        "(".repeat(100_000),
        ")".repeat(100_000)
    );
    assert_eq!(parse_err(&deep).code, "kcac::limit::too_deep");
    let neg = format!("component c = {}1", "- ".repeat(100_000));
    assert_eq!(parse_err(&neg).code, "kcac::limit::too_deep");
    let long = format!("component c = 1{}", " + 1".repeat(100_000));
    assert_eq!(parse_err(&long).code, "kcac::limit::too_deep");
    let fields = format!("component c = a{}", ".x".repeat(100_000));
    assert_eq!(parse_err(&fields).code, "kcac::limit::too_deep");
    let chain = format!(
        "task t {{ reward = when a {{ 1 x }}{} }}",
        " else when a { 1 x }".repeat(10_000)
    );
    assert_eq!(parse_err(&chain).code, "kcac::limit::too_deep");
}

#[test]
fn unterminated_comment_and_string() {
    assert_eq!(
        parse_err("component c = 1 /* no end").code,
        "kcac::parse::unterminated_comment"
    );
    assert_eq!(
        parse_err("import \"a.kcac").code,
        "kcac::parse::unterminated_string"
    );
}

#[test]
fn empty_and_comment_only_files_parse() {
    assert!(parse_ok("").items.is_empty());
    assert!(parse_ok("// nothing\r\n/* here */\r\n").items.is_empty());
}
