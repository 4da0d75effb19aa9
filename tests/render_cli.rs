//! `kcacc render` and `kcacc sim --render` end to end: the scripted stack's last frame shows
//! block_2 on block_1 inside goal_2, a zero-action episode's first frame shows the layout,
//! the same episode gives the same bytes however it is rendered, and bad input is refused
//! with nothing left behind.

mod cli_support;
mod render_support;
mod sim_common;

use cli_support::{kcacc, text};
use kcac::render::palette::{Material, GOAL_2};
use kcac::render::{RenderOptions, Renderer};
use kcac::sim::layout::Layout;
use nalgebra::Vector3;
use render_support::*;
use std::path::{Path, PathBuf};

fn plan_file(dir: &Path) -> PathBuf {
    let path = dir.join("plan.json");
    std::fs::write(
        &path,
        kcac::plan::plan_to_json(&sim_common::stack_plan(1666)),
    )
    .unwrap();
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn the_scripted_stack_ends_with_block_2_on_block_1_inside_goal_2_in_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let plan = plan_file(dir.path());
    let (trace, by_sim) = (dir.path().join("t.jsonl"), dir.path().join("sim.gif"));
    let o = kcacc(&[
        "sim",
        s(&plan),
        "--task",
        "stack",
        "--policy",
        "scripted",
        "--steps",
        "700",
        "--trace",
        s(&trace),
        "--render",
        s(&by_sim),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let (by_trace, stills) = (dir.path().join("trace.gif"), dir.path().join("stills"));
    let o = kcacc(&[
        "render",
        s(&trace),
        "-o",
        s(&by_trace),
        "--frames",
        s(&stills),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("700 steps, 141 frames"), "{}", text(&o));
    let by_plan = dir.path().join("plan.gif");
    let o = kcacc(&[
        "render",
        s(&plan),
        "--task",
        "stack",
        "--policy",
        "scripted",
        "--steps",
        "700",
        "-o",
        s(&by_plan),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let gif = std::fs::read(&by_sim).unwrap();
    assert!(gif.starts_with(b"GIF89a"));
    assert_eq!(
        gif,
        std::fs::read(&by_trace).unwrap(),
        "sim --render vs render TRACE"
    );
    assert_eq!(
        gif,
        std::fs::read(&by_plan).unwrap(),
        "render TRACE vs render PLAN"
    );
    // Rendering the trace again gives the same bytes.
    let again = dir.path().join("again.gif");
    let o = kcacc(&["render", s(&trace), "-o", s(&again)]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(gif, std::fs::read(&again).unwrap());

    // One still per frame: step 1, every 5th, the last.
    let names = files_in(&stills);
    assert_eq!(names.len(), 141);
    assert_eq!(names[0], "step_00001.png");
    assert_eq!(names[140], "step_00700.png");
    let img = decode_png(&std::fs::read(stills.join("step_00700.png")).unwrap());
    let w = RenderOptions::default().view_w;
    assert_eq!((img.w, img.h), (2 * w, 240));
    let (b1, b2) = (
        img.material(0, w, Material::Block1),
        img.material(0, w, Material::Block2),
    );
    let (c1, c2) = (centroid(&b1), centroid(&b2));
    assert!(
        c2.1 < c1.1 - 10.0,
        "side view: block_2 at {c2:?} above block_1 at {c1:?}"
    );
    assert!((c2.0 - c1.0).abs() < 10.0, "and over it: {c2:?} {c1:?}");
    let top = img.material(w, 2 * w, Material::Block2);
    let outline = bbox(&img.colour(w, 2 * w, GOAL_2));
    let c = centroid(&top);
    assert!(
        c.0 > outline.0 && c.0 < outline.2 && c.1 > outline.1 && c.1 < outline.3,
        "top view: block_2 at {c:?}, goal_2's outline {outline:?}"
    );
    let inside = top
        .iter()
        .filter(|p| p.0 >= outline.0 && p.0 <= outline.2 && p.1 >= outline.1 && p.1 <= outline.3)
        .count();
    assert!(
        inside as f64 > 0.8 * top.len() as f64,
        "{inside} of {}",
        top.len()
    );
}

#[test]
fn a_zero_action_episode_starts_with_the_blocks_where_the_layout_puts_them() {
    let dir = tempfile::tempdir().unwrap();
    let plan = plan_file(dir.path());
    let (out, stills) = (dir.path().join("zero.gif"), dir.path().join("f"));
    let o = kcacc(&[
        "render",
        s(&plan),
        "--task",
        "stack",
        "--policy",
        "zero",
        "--steps",
        "3",
        "-o",
        s(&out),
        "--frames",
        s(&stills),
        "--stride",
        "1",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        files_in(&stills),
        ["step_00001.png", "step_00002.png", "step_00003.png"]
    );
    let img = decode_png(&std::fs::read(stills.join("step_00001.png")).unwrap());
    let r = Renderer::new(&RenderOptions::default(), "stack");
    let [side, top] = *r.views();
    let w = side.viewport.w;
    // The stack plan puts block_1 on goal_1; block_2 stays where the layout has it.
    let l = Layout::default();
    let centres = [l.goals[0].position, l.blocks[1].position];
    for (p, m) in centres.iter().zip([Material::Block1, Material::Block2]) {
        let centre = Vector3::new(p[0], p[1], p[2]);
        let want = top
            .project(&(centre + Vector3::new(0.0, 0.0, 0.0325)))
            .unwrap();
        let got = centroid(&img.material(w, 2 * w, m));
        assert!(
            (got.0 - want[0]).abs() < 3.0 && (got.1 - want[1]).abs() < 3.0,
            "{m:?} top: {got:?} vs {want:?}"
        );
        let want = side.project(&centre).unwrap();
        let got = centroid(&img.material(0, w, m));
        assert!(
            (got.0 - want[0]).abs() < 6.0 && (got.1 - want[1]).abs() < 6.0,
            "{m:?} side: {got:?} vs {want:?}"
        );
    }
}

#[test]
fn bad_input_is_one_clear_line_and_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let plan = plan_file(dir.path());
    let trace = dir.path().join("t.jsonl");
    let o = kcacc(&[
        "sim",
        s(&plan),
        "--task",
        "stack",
        "--policy",
        "zero",
        "--steps",
        "4",
        "--trace",
        s(&trace),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let lines: Vec<String> = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(lines.len(), 4);
    let out = dir.path().join("out.gif");
    let render = |input: &Path| kcacc(&["render", s(input), "-o", s(&out)]);
    let refused = |o: &std::process::Output, code: i32, needle: &str| {
        assert_eq!(o.status.code(), Some(code), "{}", text(o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.starts_with("error: ") && err.contains(needle), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(!out.exists());
    };

    // Another schema version: the old unversioned trace, and a future one.
    let v1 = dir.path().join("v1.jsonl");
    let old: Vec<String> = lines
        .iter()
        .map(|l| l.replacen("\"trace_version\":2,", "", 1))
        .collect();
    std::fs::write(&v1, old.join("\n") + "\n").unwrap();
    refused(&render(&v1), 1, "v1.jsonl:1: no `trace_version`");
    let v3 = dir.path().join("v3.jsonl");
    std::fs::write(
        &v3,
        lines[0].replacen("\"trace_version\":2", "\"trace_version\":3", 1) + "\n",
    )
    .unwrap();
    refused(&render(&v3), 1, "trace version 3");
    // Truncated: cut in the middle of a line, or whole lines missing.
    let cut = dir.path().join("cut.jsonl");
    let text_all = lines.join("\n") + "\n";
    std::fs::write(&cut, &text_all[..text_all.len() - 40]).unwrap();
    refused(&render(&cut), 1, "cut.jsonl:4: the last line is cut off");
    std::fs::write(&cut, lines[..3].join("\n") + "\n").unwrap();
    refused(&render(&cut), 1, "ends at step 3 of 4");
    let gap = dir.path().join("gap.jsonl");
    std::fs::write(
        &gap,
        [&lines[0], &lines[2]].map(|l| l.as_str()).join("\n") + "\n",
    )
    .unwrap();
    refused(
        &render(&gap),
        1,
        "gap.jsonl:2: step 3 where step 2 was expected",
    );
    refused(&render(&dir.path().join("none.jsonl")), 2, "none.jsonl");

    // A policy for another network size.
    use kcac::rl::{Sac, SacConfig};
    let config = SacConfig {
        hidden: vec![16],
        ..SacConfig::sb3()
    };
    let small = dir.path().join("small.safetensors");
    Sac::new(3, 1, &config, 7, &candle_core::Device::Cpu)
        .unwrap()
        .save_weights(&small)
        .unwrap();
    let o = kcacc(&[
        "render",
        s(&plan),
        "--task",
        "stack",
        "--policy",
        s(&small),
        "-o",
        s(&out),
    ]);
    refused(
        &o,
        1,
        "small.safetensors was trained for 3 observations and 1 actions",
    );

    // An output in a missing directory: refused before any work, for render and sim.
    let missing = dir.path().join("no/such/dir/x.gif");
    let o = kcacc(&["render", s(&trace), "-o", s(&missing)]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("no/such/dir/x.gif: the directory"),
        "{}",
        text(&o)
    );
    let o = kcacc(&[
        "sim",
        s(&plan),
        "--task",
        "stack",
        "--steps",
        "2",
        "--render",
        s(&missing),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("does not exist"), "{}", text(&o));
    let o = kcacc(&[
        "sim",
        s(&plan),
        "--task",
        "stack",
        "--steps",
        "2",
        "--trace",
        s(&missing),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("no/such/dir/x.gif"), "{}", text(&o));
    // A plan without --task, a trace with one.
    let o = kcacc(&["render", s(&plan), "-o", s(&out)]);
    refused(&o, 2, "--task");
    let o = kcacc(&["render", s(&trace), "--task", "stack", "-o", s(&out)]);
    refused(&o, 2, "is a trace");

    // Nothing half-written: only the inputs are left in the directory.
    assert_eq!(
        files_in(dir.path()),
        [
            "cut.jsonl",
            "gap.jsonl",
            "plan.json",
            "small.safetensors",
            "t.jsonl",
            "v1.jsonl",
            "v3.jsonl"
        ]
    );
}

#[test]
fn a_report_draws_each_finished_stage_and_notes_one_it_cannot_draw() {
    use kcac::render::report::{section, stage_episodes};
    use kcac::rl::{Sac, SacConfig};
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let out = dir.path().join("report");
    std::fs::create_dir_all(&run).unwrap();
    let tiny = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/run_fixtures/tiny.kcac");
    let plan = kcac::plan::compile_file(Path::new(tiny), None).unwrap();
    std::fs::write(run.join("plan.json"), kcac::plan::plan_to_json(&plan)).unwrap();
    let opts = RenderOptions::default();
    // No stage finished: nothing to draw, and the section says so.
    let none = stage_episodes(&run, &out, "run", &opts).unwrap();
    assert!(none.is_empty());
    assert!(section(&[(run.clone(), "tiny".into(), none)]).contains("No stage has finished"));
    // Stage 1 with a policy of the task's sizes, stage 2 with one for another network.
    let config = SacConfig {
        hidden: vec![16],
        ..SacConfig::sb3()
    };
    let cpu = candle_core::Device::Cpu;
    for (stage, (obs, act)) in [("stage_1_reach", (84, 9)), ("stage_2_lift", (3, 1))] {
        let d = run.join("seed_0/checkpoints").join(stage);
        std::fs::create_dir_all(&d).unwrap();
        Sac::new(obs, act, &config, 7, &cpu)
            .unwrap()
            .save_weights(d.join("weights.safetensors"))
            .unwrap();
    }
    let list = stage_episodes(&run, &out, "run", &opts).unwrap();
    assert_eq!(list.len(), 2);
    let gif = list[0].gif.as_ref().expect("stage 1 drawn");
    assert!(std::fs::read(out.join(gif)).unwrap().starts_with(b"GIF89a"));
    assert_eq!(list[0].seed, Some(0));
    assert!(list[0].episode_return.is_finite());
    assert!(list[1].gif.is_none());
    let err = list[1].error.as_deref().expect("stage 2 not drawn");
    assert!(
        err.contains("trained for 3 observations and 1 actions"),
        "{err}"
    );
    let md = section(&[(run.clone(), "tiny".into(), list)]);
    assert!(
        md.contains("![stage 1 reach](episodes/run_stage_1_reach.gif)"),
        "{md}"
    );
    assert!(
        md.contains("Stage 2 `lift` (seed 0's weights): not drawn: "),
        "{md}"
    );
}
