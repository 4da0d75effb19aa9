//! How fast `kcacc lsp` answers an edit in a 5,000-line file, and that its memory stays
//! flat over 1,000 edits. Starts the release binary (`target/release/kcacc lsp`, beside
//! this example) as a real client would, opens a generated 5,000-line curriculum file,
//! then sends 1,000 `didChange` edits (each changes one number; every tenth adds an unknown
//! name, the next removes it) with the debounce at 0 and waits for each edit's
//! `publishDiagnostics`. Prints: the wall time from sending an edit to receiving its
//! diagnostics (median, 95th percentile, max), the server's CPU time per edit (from
//! /proc/PID/stat over all edits), the baseline — the same check (`kcac::check::check_source`)
//! called in this process on the same text — and the server's resident memory every 100
//! edits.
//!
//! `cargo build --release && cargo run --release --example bench_lsp`

use serde_json::{json, Value};
use std::io::{BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

#[path = "../tests/lsp_support/frame.rs"]
mod frame;
#[path = "support/mod.rs"]
mod support;
use frame::read_frame;

fn send(w: &mut impl Write, v: &Value) {
    frame::write_frame(w, v).unwrap();
}

/// utime + stime of a process, in seconds.
fn cpu_of(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let after = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = f.get(11).and_then(|x| x.parse().ok()).unwrap_or(0.0)
        + f.get(12).and_then(|x| x.parse().ok()).unwrap_or(0.0);
    ticks / 100.0
}

fn rss_kib(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .unwrap_or_default()
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

fn thread_cpu() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    s.split_whitespace()
        .next()
        .and_then(|x| x.parse::<f64>().ok())
        .unwrap_or(0.0)
        * 1e-9
}

fn exe() -> PathBuf {
    let me = std::env::current_exe().expect("current exe");
    let dir = me.parent().and_then(Path::parent).expect("target/release");
    dir.join("kcacc")
}

fn main() {
    let edits = 1000;
    let mut units = 1;
    while support::generated_source(units, "bench_lsp")
        .lines()
        .count()
        < 5000
    {
        units += 1;
    }
    let text = support::generated_source(units, "bench_lsp");
    let lines = text.lines().count();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bench.kcac");
    std::fs::write(&path, &text).unwrap();
    let uri = format!("file://{}", path.display());

    // The baseline: what the server runs per edit, the checker and then the schedule of
    // every curriculum (`plan::check_and_schedule_source`), in this process, on the same
    // text; and the checker alone, for the share the schedule adds.
    let reps = 20;
    let t = thread_cpu();
    for _ in 0..reps {
        let s = kcac::plan::check_and_schedule_source(&path, &text, &|_| None);
        assert!(
            s.compilation.is_some() && s.diagnostics.is_empty(),
            "{:?}",
            s.diagnostics.first().map(|d| d.to_string())
        );
    }
    let check_ms = (thread_cpu() - t) / reps as f64 * 1e3;
    let t = thread_cpu();
    for _ in 0..reps {
        let (p, _) = kcac::check::check_source(&path, &text);
        assert!(p.is_some());
    }
    let checker_ms = (thread_cpu() - t) / reps as f64 * 1e3;

    let bin = exe();
    let mut child = Command::new(&bin)
        .arg("lsp")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{}: {e} (build it: cargo build --release)", bin.display()));
    let pid = child.id();
    let mut w = child.stdin.take().unwrap();
    let mut r = BufReader::new(child.stdout.take().unwrap());
    send(
        &mut w,
        &json!({"jsonrpc": "2.0", "id": 1, "method": "initialize", "params": {"capabilities": {}, "initializationOptions": {"debounceMs": 0}}}),
    );
    while read_frame(&mut r).expect("initialize answer").get("id") != Some(&json!(1)) {}
    send(
        &mut w,
        &json!({"jsonrpc": "2.0", "method": "initialized", "params": {}}),
    );
    send(
        &mut w,
        &json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {"textDocument": {"uri": uri, "languageId": "kcac", "version": 1, "text": text}}}),
    );
    let wait = |r: &mut BufReader<std::process::ChildStdout>, version: i64| -> usize {
        loop {
            let v = read_frame(r).expect("server alive");
            if v["method"] == "textDocument/publishDiagnostics" && v["params"]["version"] == version
            {
                return v["params"]["diagnostics"].as_array().map_or(0, Vec::len);
            }
        }
    };
    assert_eq!(wait(&mut r, 1), 0, "the generated file checks clean");
    let rss_open = rss_kib(pid);
    // The line `component a0 = delta(dist(tips, block_2)) * 0.5 + 0`: its last number.
    let line0 = text
        .lines()
        .position(|l| l.starts_with("component a0 "))
        .unwrap();
    let col = text.lines().nth(line0).unwrap().len();
    let mut cur_len = 1; // length of the number at the end of that line
    let mut latencies = Vec::with_capacity(edits);
    let mut rss = vec![(0, rss_open)];
    let cpu0 = cpu_of(pid);
    let mut errors_seen = 0;
    for i in 0..edits {
        let version = i as i64 + 2;
        // Every tenth edit writes an unknown name, the next a number again.
        let new = if i % 10 == 0 {
            "nope".to_string()
        } else {
            format!("{}", i % 97)
        };
        let change = json!({"range": {"start": {"line": line0, "character": col - 1}, "end": {"line": line0, "character": col - 1 + cur_len}}, "text": new});
        let t = Instant::now();
        send(
            &mut w,
            &json!({"jsonrpc": "2.0", "method": "textDocument/didChange", "params": {"textDocument": {"uri": uri, "version": version}, "contentChanges": [change]}}),
        );
        let n = wait(&mut r, version);
        latencies.push(t.elapsed().as_secs_f64() * 1e3);
        cur_len = new.len();
        if i % 10 == 0 {
            assert!(n > 0, "edit {i}: the unknown name is reported");
            errors_seen += 1;
        } else {
            assert_eq!(n, 0, "edit {i}");
        }
        if (i + 1) % 100 == 0 {
            rss.push((i + 1, rss_kib(pid)));
        }
    }
    let server_cpu_ms = (cpu_of(pid) - cpu0) / edits as f64 * 1e3;
    send(
        &mut w,
        &json!({"jsonrpc": "2.0", "id": 2, "method": "shutdown", "params": null}),
    );
    while read_frame(&mut r).is_some_and(|v| v.get("id") != Some(&json!(2))) {}
    send(
        &mut w,
        &json!({"jsonrpc": "2.0", "method": "exit", "params": null}),
    );
    let status = child.wait().unwrap();
    latencies.sort_by(f64::total_cmp);
    let q = |p: f64| latencies[((latencies.len() - 1) as f64 * p).round() as usize];
    println!(
        "file: {lines} lines, {} bytes; {edits} edits ({errors_seen} with an error), debounce 0",
        text.len()
    );
    println!(
        "edit → publishDiagnostics, wall: median {:.1} ms, p95 {:.1} ms, max {:.1} ms",
        q(0.5),
        q(0.95),
        q(1.0)
    );
    println!(
        "server CPU per edit: {server_cpu_ms:.1} ms; baseline check_and_schedule_source in-process: {check_ms:.1} ms (ratio {:.2}; the checker alone {checker_ms:.1} ms)",
        server_cpu_ms / check_ms
    );
    let rs: Vec<String> = rss
        .iter()
        .map(|(i, k)| format!("{i}: {:.1}", *k as f64 / 1024.0))
        .collect();
    println!("server RSS MiB after N edits: {}", rs.join(", "));
    let half = rss.len() / 2;
    println!(
        "RSS change over the last {} edits: {:+.1} MiB; server exit: {status}",
        edits - rss[half].0,
        (rss.last().unwrap().1 as f64 - rss[half].1 as f64) / 1024.0
    );
}
