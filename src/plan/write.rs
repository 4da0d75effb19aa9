//! Plan JSON as people read it and as golden files pin it: two-space indentation, a value
//! on one line when it fits in [`WIDTH`] columns, arrays of plain numbers or strings always
//! on one line (presence vectors, matrix rows), every number exactly as serialized (a
//! [`crate::num::Num`] keeps its written text). The output is a pure function of the plan.

use super::ir::Plan;

/// Lines are kept within this many columns where a value allows it.
pub const WIDTH: usize = 100;

/// The plan's JSON text, newline-terminated.
pub fn plan_to_json(plan: &Plan) -> String {
    let compact = serde_json::to_string(plan).expect("a plan always serializes");
    let mut out = String::with_capacity(compact.len() * 2);
    let tree = parse(&compact, &mut 0);
    write(&tree, 0, &mut out);
    out.push('\n');
    out
}

/// Any JSON value's text in the same layout (used for the `similarity --format json` output).
pub fn value_to_json<T: serde::Serialize>(value: &T) -> String {
    let compact = serde_json::to_string(value).expect("serializable");
    let mut out = String::new();
    let tree = parse(&compact, &mut 0);
    write(&tree, 0, &mut out);
    out.push('\n');
    out
}

enum Node<'a> {
    /// A number, string, bool or null, verbatim.
    Scalar(&'a str),
    Array(Vec<Node<'a>>, usize),
    /// Keys verbatim (with quotes); the flat width.
    Object(Vec<(&'a str, Node<'a>)>, usize),
}

impl Node<'_> {
    /// Width of the value written on one line (`[a, b]`, `{"k": v}`).
    fn flat(&self) -> usize {
        match self {
            Node::Scalar(s) => s.len(),
            Node::Array(_, w) | Node::Object(_, w) => *w,
        }
    }

    fn is_scalar(&self) -> bool {
        matches!(self, Node::Scalar(_))
    }
}

// The input is serde_json's compact output, so it is valid JSON without whitespace.
fn parse<'a>(text: &'a str, i: &mut usize) -> Node<'a> {
    let b = text.as_bytes();
    match b[*i] {
        b'[' => {
            *i += 1;
            let mut items = Vec::new();
            if b[*i] == b']' {
                *i += 1;
                return Node::Array(items, 2);
            }
            loop {
                items.push(parse(text, i));
                let c = b[*i];
                *i += 1;
                if c == b']' {
                    break;
                }
            }
            let w = 2 + items.iter().map(Node::flat).sum::<usize>() + 2 * (items.len() - 1);
            Node::Array(items, w)
        }
        b'{' => {
            *i += 1;
            let mut fields = Vec::new();
            if b[*i] == b'}' {
                *i += 1;
                return Node::Object(fields, 2);
            }
            loop {
                let start = *i;
                skip_string(b, i);
                let key = &text[start..*i];
                *i += 1; // ':'
                let v = parse(text, i);
                fields.push((key, v));
                let c = b[*i];
                *i += 1;
                if c == b'}' {
                    break;
                }
            }
            let w = 2
                + fields
                    .iter()
                    .map(|(k, v)| k.len() + 2 + v.flat())
                    .sum::<usize>()
                + 2 * (fields.len() - 1);
            Node::Object(fields, w)
        }
        b'"' => {
            let start = *i;
            skip_string(b, i);
            Node::Scalar(&text[start..*i])
        }
        _ => {
            let start = *i;
            while *i < b.len() && !matches!(b[*i], b',' | b']' | b'}') {
                *i += 1;
            }
            Node::Scalar(&text[start..*i])
        }
    }
}

fn skip_string(b: &[u8], i: &mut usize) {
    *i += 1;
    while b[*i] != b'"' {
        if b[*i] == b'\\' {
            *i += 1;
        }
        *i += 1;
    }
    *i += 1;
}

fn write_flat(n: &Node<'_>, out: &mut String) {
    match n {
        Node::Scalar(s) => out.push_str(s),
        Node::Array(items, _) => {
            out.push('[');
            for (k, item) in items.iter().enumerate() {
                if k > 0 {
                    out.push_str(", ");
                }
                write_flat(item, out);
            }
            out.push(']');
        }
        Node::Object(fields, _) => {
            out.push('{');
            for (k, (key, v)) in fields.iter().enumerate() {
                if k > 0 {
                    out.push_str(", ");
                }
                out.push_str(key);
                out.push_str(": ");
                write_flat(v, out);
            }
            out.push('}');
        }
    }
}

fn indent(level: usize, out: &mut String) {
    for _ in 0..level {
        out.push_str("  ");
    }
}

/// Write `n` starting at the current column (`col` = chars already on the line).
fn write_at(n: &Node<'_>, level: usize, col: usize, out: &mut String) {
    let fits = col + n.flat() <= WIDTH;
    let all_scalars = match n {
        Node::Array(items, _) => items.iter().all(Node::is_scalar),
        _ => false,
    };
    if fits || n.is_scalar() || all_scalars {
        write_flat(n, out);
        return;
    }
    match n {
        Node::Array(items, _) => {
            out.push_str("[\n");
            for (k, item) in items.iter().enumerate() {
                indent(level + 1, out);
                write_at(item, level + 1, 2 * (level + 1), out);
                if k + 1 < items.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            indent(level, out);
            out.push(']');
        }
        Node::Object(fields, _) => {
            out.push_str("{\n");
            for (k, (key, v)) in fields.iter().enumerate() {
                indent(level + 1, out);
                out.push_str(key);
                out.push_str(": ");
                write_at(v, level + 1, 2 * (level + 1) + key.len() + 2, out);
                if k + 1 < fields.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            indent(level, out);
            out.push('}');
        }
        Node::Scalar(_) => unreachable!("scalars are written flat"),
    }
}

fn write(n: &Node<'_>, level: usize, out: &mut String) {
    // The top level is always expanded, so that every plan field starts its own line.
    match n {
        Node::Object(fields, _) if !fields.is_empty() => {
            out.push_str("{\n");
            for (k, (key, v)) in fields.iter().enumerate() {
                indent(level + 1, out);
                out.push_str(key);
                out.push_str(": ");
                write_at(v, level + 1, 2 * (level + 1) + key.len() + 2, out);
                if k + 1 < fields.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            out.push('}');
        }
        _ => write_at(n, level, 0, out),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_keeps_numbers_and_fits_lines() {
        #[derive(serde::Serialize)]
        struct T {
            presence: Vec<u8>,
            lr: crate::num::Num,
            matrix: Vec<Vec<f64>>,
            nested: Vec<serde_json::Value>,
        }
        let t = T {
            presence: vec![1, 0, 1],
            lr: crate::num::Num::parse("1e-4").unwrap(),
            matrix: vec![vec![1.0, 0.5], vec![0.5, 1.0]],
            nested: vec![
                serde_json::json!({"a": "x".repeat(120)}),
                serde_json::json!({"b": [1, 2]}),
            ],
        };
        let s = value_to_json(&t);
        assert_eq!(
            s,
            format!(
                "{{\n  \"presence\": [1, 0, 1],\n  \"lr\": 1e-4,\n  \"matrix\": [[1.0, 0.5], [0.5, 1.0]],\n  \"nested\": [\n    {{\n      \"a\": \"{}\"\n    }},\n    {{\"b\": [1, 2]}}\n  ]\n}}\n",
                "x".repeat(120)
            )
        );
        // Same data back.
        let back: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(back["lr"].as_f64(), Some(1e-4));
    }
}
