//! `kcacc lsp` spoken to by a real client over its stdio: initialize, didOpen, didChange
//! with an error, publishDiagnostics, hover, definition, references, symbols, completion,
//! formatting, code actions, shutdown/exit — and the hostile-input corpus (every request on
//! every mutated curriculum answers, and no handler panics).

mod fuzz_support;
mod lsp_support;

use lsp_support::{pos, uri, Client};
use serde_json::{json, Value};
use std::path::Path;

const MAIN: &str = "import \"paper.kcac\"

/// Grasp, then pick; the rules decide how long grasping lasts.
curriculum gp {
  rules paper
  default lr_1e4
  stage grasp
  stage pick for 100 episodes with lr_1e5
}
";

fn workspace() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula/paper.kcac");
    std::fs::copy(src, dir.path().join("paper.kcac")).unwrap();
    std::fs::write(dir.path().join("main.kcac"), MAIN).unwrap();
    dir
}

fn open(c: &mut Client, u: &str, text: &str) {
    c.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": u, "languageId": "kcac", "version": 1, "text": text}}),
    );
}

fn at(u: &str, p: Value) -> Value {
    json!({"textDocument": {"uri": u}, "position": p})
}

fn result(r: Value) -> Value {
    assert!(r.get("error").is_none(), "error response: {r}");
    r["result"].clone()
}

#[test]
fn a_session_over_stdio() {
    let dir = workspace();
    let main = dir.path().join("main.kcac");
    let (u, paper_u) = (uri(&main), uri(&dir.path().join("paper.kcac")));
    let mut c = Client::start(10);
    open(&mut c, &u, MAIN);
    let d = c.wait_for("textDocument/publishDiagnostics", |p| {
        p["uri"] == u.as_str()
    });
    assert_eq!(d["diagnostics"], json!([]), "{d}");

    // Hover: the stage's derived length and params, with the arm that chose them.
    let h = result(c.request("textDocument/hover", at(&u, pos(MAIN, "stage grasp", 7))));
    let text = h["contents"]["value"].as_str().unwrap();
    assert!(
        text.contains("**stage 1 of 2** of `gp`: task `grasp`"),
        "{text}"
    );
    assert!(text.contains("fires `similarity in 0.45..0.65"), "{text}");
    assert!(text.contains("sim(grasp, pick) = 0.500"), "{text}");
    assert!(text.contains("(rules paper, "), "{text}");
    assert!(text.contains("effective reward"), "{text}");
    assert!(text.contains("- `pick`: 0.500"), "{text}");
    // A params set's resolved values, defaults marked.
    let h = result(c.request("textDocument/hover", at(&u, pos(MAIN, "lr_1e5", 1))));
    let text = h["contents"]["value"].as_str().unwrap();
    assert!(text.contains("- `learning_rate` = 1e-5"), "{text}");
    assert!(
        text.contains("- `ent_coef` = 1e-4\n- `target_entropy` = auto"),
        "{text}"
    );
    // `pick extends grasp` and writes its own reward.
    let h = result(c.request("textDocument/hover", at(&u, pos(MAIN, "stage pick", 7))));
    assert!(
        h["contents"]["value"]
            .as_str()
            .unwrap()
            .contains("-750 end - 250 vert"),
        "{h}"
    );

    // Definition across the import; references of a params set across files.
    let def = result(c.request(
        "textDocument/definition",
        at(&u, pos(MAIN, "stage pick", 7)),
    ));
    assert_eq!(def["uri"], paper_u.as_str());
    let paper = std::fs::read_to_string(dir.path().join("paper.kcac")).unwrap();
    assert_eq!(def["range"]["start"], pos(&paper, "task pick", 5));
    let mut refs_params = at(&u, pos(MAIN, "default lr_1e4", 9));
    refs_params["context"] = json!({"includeDeclaration": true});
    let refs = result(c.request("textDocument/references", refs_params));
    let refs = refs.as_array().unwrap();
    assert!(refs.iter().any(|r| r["uri"] == u.as_str()), "{refs:?}");
    // The declaration and the `next lr_1e4` arms of paper's rules.
    assert!(
        refs.iter().filter(|r| r["uri"] == paper_u.as_str()).count() >= 3,
        "{refs:?}"
    );

    // The outline.
    let syms = result(c.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": u}}),
    ));
    assert_eq!(syms[0]["name"], "gp");
    assert_eq!(syms[0]["children"][1]["name"], "stage 2: pick");

    // Completion: params after `with`, keys inside a params block, built-ins in expressions.
    let labels = |r: Value| -> Vec<String> {
        result(r)
            .as_array()
            .unwrap()
            .iter()
            .map(|i| i["label"].as_str().unwrap().to_string())
            .collect()
    };
    let l = labels(c.request(
        "textDocument/completion",
        at(&u, pos(MAIN, "with lr_1e5", 5)),
    ));
    assert!(
        l.contains(&"lr_5e5".to_string()) && !l.contains(&"grasp".to_string()),
        "{l:?}"
    );

    // An error as you type: diagnostics with the checker's code, message, labels and help.
    let broken = MAIN.replace("stage grasp\n", "stage grsp\n");
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": u, "version": 2},
               "contentChanges": [{"range": {"start": pos(MAIN, "grasp\n", 0), "end": pos(MAIN, "grasp\n", 5)}, "text": "grsp"}]}),
    );
    let d = c.wait_for("textDocument/publishDiagnostics", |p| {
        p["uri"] == u.as_str() && p["version"] == 2
    });
    let diag = &d["diagnostics"][0];
    assert_eq!(diag["code"], "kcac::name::unknown", "{d}");
    assert_eq!(diag["range"]["start"], pos(&broken, "grsp", 0));
    assert!(
        diag["message"]
            .as_str()
            .unwrap()
            .contains("help: did you mean `grasp`?"),
        "{diag}"
    );
    assert_eq!(diag["severity"], 1);
    // Its fix.
    let actions = result(c.request(
        "textDocument/codeAction",
        json!({"textDocument": {"uri": u}, "range": diag["range"], "context": {"diagnostics": [diag]}}),
    ));
    assert_eq!(
        actions[0]["title"], "Replace `grsp` with `grasp`",
        "{actions}"
    );
    assert_eq!(actions[0]["edit"]["changes"][&u][0]["newText"], "grasp");

    // Formatting goes through `kcacc fmt`.
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": u, "version": 3},
               "contentChanges": [{"text": MAIN.replace("  stage pick", "stage   pick")}]}),
    );
    let edits = result(c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": u}, "options": {"tabSize": 2, "insertSpaces": true}}),
    ));
    assert_eq!(edits[0]["newText"], MAIN);
    let d = c.wait_for("textDocument/publishDiagnostics", |p| {
        p["uri"] == u.as_str() && p["version"] == 3
    });
    assert_eq!(d["diagnostics"], json!([]));

    assert_eq!(c.stop(), Some(0));
}

/// `main.kcac` and the `lib.kcac` it imports, on disk in a new directory, and their URIs.
fn main_and_lib(main_text: &str, lib_text: &str) -> (tempfile::TempDir, String, String) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("lib.kcac"), lib_text).unwrap();
    std::fs::write(dir.path().join("main.kcac"), main_text).unwrap();
    let (u, lib_u) = (
        uri(&dir.path().join("main.kcac")),
        uri(&dir.path().join("lib.kcac")),
    );
    (dir, u, lib_u)
}

#[test]
fn an_error_in_an_import_is_reported_in_that_file() {
    let main_text = "import \"lib.kcac\"\ntask t { reward = 1 a  success = a < 0.1 }\n";
    let (_dir, u, lib_u) = main_and_lib(main_text, "component a = dist(tips, block_3)\n");
    let mut c = Client::start(0);
    open(&mut c, &u, main_text);
    let d = c.wait_for("textDocument/publishDiagnostics", |p| {
        p["uri"] == lib_u.as_str()
    });
    assert_eq!(d["diagnostics"][0]["code"], "kcac::name::unknown", "{d}");
    assert_eq!(
        d["diagnostics"][0]["range"]["start"],
        json!({"line": 0, "character": 25})
    );
    // Closing the file withdraws what it said about the import.
    c.notify("textDocument/didClose", json!({"textDocument": {"uri": u}}));
    let d = c.wait_for("textDocument/publishDiagnostics", |p| {
        p["uri"] == lib_u.as_str() && p["diagnostics"] == json!([])
    });
    assert_eq!(d["diagnostics"], json!([]));
    assert_eq!(c.stop(), Some(0));
}

/// An import that is open in the editor is read from its buffer, by the diagnostics and
/// by navigation alike (issue #20: both go through the checker's loading and name index);
/// closing the buffer goes back to the disk.
#[test]
fn an_open_import_is_read_from_its_buffer() {
    let main_text = "import \"lib.kcac\"\ntask t { reward = 1 b  success = b < 0.1 }\n";
    let (_dir, u, lib_u) = main_and_lib(main_text, "component a = dist(tips, block_2)\n");
    let mut c = Client::start(0);
    // On disk, `b` is not declared.
    open(&mut c, &u, main_text);
    let d = c.wait_for("textDocument/publishDiagnostics", |p| {
        p["uri"] == u.as_str() && p["diagnostics"] != json!([])
    });
    assert_eq!(d["diagnostics"][0]["code"], "kcac::name::unknown", "{d}");
    // The unsaved buffer declares it: the importer's errors go and its use resolves there.
    let lib_text = "// unsaved\ncomponent b = dist(tips, block_2)\n";
    open(&mut c, &lib_u, lib_text);
    c.wait_for("textDocument/publishDiagnostics", |p| {
        p["uri"] == u.as_str() && p["diagnostics"] == json!([])
    });
    let def = result(c.request("textDocument/definition", at(&u, pos(main_text, "1 b", 2))));
    assert_eq!(def["uri"], lib_u.as_str(), "{def}");
    assert_eq!(def["range"]["start"], json!({"line": 1, "character": 10}));
    // Closed, the disk's text is read again.
    c.notify(
        "textDocument/didClose",
        json!({"textDocument": {"uri": lib_u}}),
    );
    let d = c.wait_for("textDocument/publishDiagnostics", |p| {
        p["uri"] == u.as_str() && p["diagnostics"] != json!([])
    });
    assert_eq!(d["diagnostics"][0]["code"], "kcac::name::unknown", "{d}");
    let def = c.request("textDocument/definition", at(&u, pos(main_text, "1 b", 2)));
    assert_eq!(def["result"], Value::Null, "{def}");
    assert_eq!(c.stop(), Some(0));
}

/// What `kcacc plan` refuses the server publishes as `kcacc check` reports it: a rule arm
/// without `after` that fires for a stage without a length (issue #20).
#[test]
fn a_stage_the_schedule_cannot_time_is_a_diagnostic() {
    let dir = workspace();
    let text = "import \"paper.kcac\"
rules late {
  similarity < 0.45 => after 60 episodes
  similarity >= 0.45 => next lr_1e5
}
curriculum c {
  rules late
  stage grasp
  stage pick for 100 episodes
}
";
    let u = uri(&dir.path().join("late.kcac"));
    let mut c = Client::start(0);
    open(&mut c, &u, text);
    let d = c.wait_for("textDocument/publishDiagnostics", |p| {
        p["uri"] == u.as_str()
    });
    let diags = d["diagnostics"].as_array().unwrap();
    assert_eq!(diags.len(), 1, "{d}");
    let diag = &diags[0];
    assert_eq!(diag["code"], "kcac::schedule::no_length", "{d}");
    assert_eq!(diag["severity"], 1);
    assert_eq!(diag["range"]["start"], pos(text, "stage grasp", 0));
    let related: Vec<&str> = diag["relatedInformation"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["message"].as_str().unwrap())
        .collect();
    assert!(
        related.contains(&"fires for sim(grasp, pick) = 0.500; no `after N episodes`"),
        "{related:?}"
    );
    // The hover still says why there is no plan.
    let h = result(c.request("textDocument/hover", at(&u, pos(text, "stage grasp", 7))));
    let hover = h["contents"]["value"].as_str().unwrap();
    assert!(hover.contains("no plan: "), "{hover}");
    assert_eq!(c.stop(), Some(0));
}

#[test]
fn a_missing_rules_arm_has_a_fix() {
    let dir = workspace();
    let text = "import \"paper.kcac\"\nrules short {\n  similarity < 0.5 => after 10 episodes, next lr_1e4\n}\n";
    let u = uri(&dir.path().join("r.kcac"));
    let mut c = Client::start(0);
    open(&mut c, &u, text);
    let d = c.wait_for("textDocument/publishDiagnostics", |p| {
        p["uri"] == u.as_str()
    });
    let diag = &d["diagnostics"][0];
    assert_eq!(diag["code"], "kcac::rules::gap", "{d}");
    let actions = result(c.request(
        "textDocument/codeAction",
        json!({"textDocument": {"uri": u}, "range": diag["range"], "context": {"diagnostics": [diag]}}),
    ));
    assert_eq!(
        actions[0]["title"], "Add an arm for similarity in [0.5, 1] to `short`",
        "{actions}"
    );
    let edit = &actions[0]["edit"]["changes"][&u][0];
    assert_eq!(
        edit["newText"],
        "  similarity in [0.5, 1] => after 10 episodes, next lr_1e4\n"
    );
    // Applying it leaves a file that checks clean.
    let fixed = format!(
        "{}{}{}",
        &text[..text.len() - 2],
        edit["newText"].as_str().unwrap(),
        "}\n"
    );
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": u, "version": 2}, "contentChanges": [{"text": fixed}]}),
    );
    let d = c.wait_for("textDocument/publishDiagnostics", |p| {
        p["uri"] == u.as_str() && p["version"] == 2
    });
    assert_eq!(d["diagnostics"], json!([]), "{fixed}");
    assert_eq!(c.stop(), Some(0));
}

#[test]
fn every_request_on_hostile_input_answers() {
    let sources = fuzz_support::sources();
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes) in &sources {
        std::fs::write(dir.path().join(name), bytes).unwrap();
    }
    let u = uri(&dir.path().join("hostile.kcac"));
    let mut c = Client::start(0);
    open(&mut c, &u, "");
    let cases: u64 = 150;
    for case in 0..cases {
        let (_, bytes) = fuzz_support::case(&sources, case);
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let version = case as i64 + 2;
        c.notify(
            "textDocument/didChange",
            json!({"textDocument": {"uri": u, "version": version}, "contentChanges": [{"text": text}]}),
        );
        let lines = text.lines().count().max(1) as u64;
        let p =
            |k: u64| json!({"line": (case * 7 + k * 13) % lines, "character": (case + k * 5) % 30});
        let mut refs = at(&u, p(3));
        refs["context"] = json!({"includeDeclaration": true});
        let requests = [
            ("textDocument/hover", at(&u, p(0))),
            ("textDocument/definition", at(&u, p(1))),
            ("textDocument/completion", at(&u, p(2))),
            ("textDocument/references", refs),
            (
                "textDocument/documentSymbol",
                json!({"textDocument": {"uri": u}}),
            ),
            (
                "textDocument/formatting",
                json!({"textDocument": {"uri": u}, "options": {"tabSize": 2, "insertSpaces": true}}),
            ),
            (
                "textDocument/codeAction",
                json!({"textDocument": {"uri": u}, "range": {"start": p(4), "end": p(5)}, "context": {"diagnostics": []}}),
            ),
        ];
        for (method, params) in requests {
            let r = c.request(method, params);
            assert!(r.get("error").is_none(), "case {case}: {method}: {r}");
        }
        c.wait_for("textDocument/publishDiagnostics", |p| {
            p["uri"] == u.as_str() && p["version"] == version
        });
    }
    // Positions past the end and garbage params answer too.
    let r = c.request(
        "textDocument/hover",
        at(&u, json!({"line": 99999, "character": 99999})),
    );
    assert!(r.get("error").is_none(), "{r}");
    let r = c.request("textDocument/hover", json!({"nonsense": true}));
    assert_eq!(r["error"]["code"], -32602, "{r}");
    let r = c.request(
        "textDocument/hover",
        at("file:///not/open.kcac", json!({"line": 0, "character": 0})),
    );
    assert_eq!(r["result"], Value::Null);
    assert_eq!(c.stop(), Some(0));
}
