//! From the checker's model (`check::Program`) to a [`Compilation`]: the same declarations
//! as plain data, with every source position kept for provenance and diagnostics.

use super::compilation::{scene, Compilation, ComponentDecl, EpisodeLength, TaskDecl};
use super::ir::{self, Evaluation, Placement, Reduce, Success, Transfer};
use crate::analysis::model::{
    At, CurriculumSpec, GenerateSpec, LengthSpec, Named, ParamsSpec, RuleArm, RuleSet, SimBound,
    SimRange, StageSpec,
};
use crate::analysis::similarity::Metric;
use crate::check::model as m;
use crate::num::Num;
use sha2::{Digest, Sha256};

/// Evaluate every 50 training episodes, 5 episodes each, when a curriculum does not say.
pub const DEFAULT_EVALUATION: Evaluation = Evaluation {
    every_episodes: 50,
    episodes: 5,
};

/// Seeds when a curriculum does not say: one run, seed 0.
pub const DEFAULT_SEEDS: [u64; 1] = [0];

fn at(loc: m::Loc) -> At {
    At {
        file: loc.file,
        line: loc.line,
        span: (loc.span.start, loc.span.end),
    }
}

fn named(name: &str, loc: m::Loc) -> Named {
    Named {
        name: name.to_string(),
        at: at(loc),
    }
}

/// SHA-256 of every file's text, concatenated in load order.
pub fn sha256_of(program: &m::Program) -> String {
    let mut h = Sha256::new();
    for f in &program.files {
        h.update(f.text.as_bytes());
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

fn success(s: &m::Success) -> Success {
    Success {
        expr: s.expr.clone(),
        reduce: match s.reduce {
            m::Reduce::Last => Reduce::Last,
            m::Reduce::Mean => Reduce::Mean,
            m::Reduce::Max => Reduce::Max,
        },
        solved_above: s.solved_above.clone(),
    }
}

fn ent_coef(e: &m::EntCoef) -> ir::EntCoef {
    match e {
        m::EntCoef::Fixed(v) => ir::EntCoef::Fixed { value: v.clone() },
        // Stable-Baselines' `auto` starts the learned coefficient at 1.
        m::EntCoef::Auto { init } => ir::EntCoef::Auto {
            init: init
                .clone()
                .unwrap_or_else(|| Num::parse("1").expect("a valid literal")),
        },
    }
}

fn transfer(t: &m::Transfer) -> Transfer {
    Transfer {
        weights: t.weights,
        alpha: t.alpha,
        optimizer: t.optimizer,
        buffer: t.buffer,
    }
}

fn bound(b: &m::Bound) -> Option<SimBound> {
    Some(SimBound {
        value: b.value.clone(),
        inclusive: b.inclusive,
    })
}

fn length(l: &m::Length) -> LengthSpec {
    match l {
        m::Length::Episodes { episodes, loc } => LengthSpec::Episodes {
            episodes: *episodes,
            at: at(*loc),
        },
        m::Length::Until {
            metric,
            cmp,
            threshold,
            window,
            at_most,
            loc,
        } => LengthSpec::Until {
            metric: *metric,
            cmp: *cmp,
            threshold: threshold.clone(),
            window: *window,
            at_most: *at_most,
            at: at(*loc),
        },
    }
}

/// The compilation of a checked program. `file` is the root as the user gave it.
pub fn lower(program: &m::Program, file: &str) -> Compilation {
    let files: Vec<String> = program
        .files
        .iter()
        .enumerate()
        .map(|(i, f)| {
            if i == 0 {
                file.to_string()
            } else {
                normalize(&f.name())
            }
        })
        .collect();
    Compilation {
        file: file.to_string(),
        files,
        sha256: sha256_of(program),
        scene: ir::Scene {
            action: program.scene.action,
            action_rate: program.scene.action_rate(),
            ..scene(program.scene.physics_hz, program.scene.skip_frame)
        },
        components: program
            .components
            .iter()
            .map(|c| ComponentDecl {
                name: c.name.clone(),
                doc: c.doc.clone(),
                expr: c.expr.clone(),
            })
            .collect(),
        tasks: program
            .tasks
            .iter()
            .map(|t| TaskDecl {
                name: t.name.clone(),
                doc: t.doc.clone(),
                at: at(t.loc),
                placements: t
                    .placements
                    .iter()
                    .map(|p| Placement {
                        entity: p.entity,
                        position: p.position.clone(),
                        jitter_xy: p.jitter.clone(),
                    })
                    .collect(),
                reward: t.reward.clone(),
                success: success(&t.success),
                episode: match t.episode.unit {
                    m::EpisodeUnit::Seconds => EpisodeLength::Seconds(t.episode.length.clone()),
                    m::EpisodeUnit::Steps => EpisodeLength::Steps(t.episode.length.value as u32),
                },
            })
            .collect(),
        params: program
            .params
            .iter()
            .map(|p| ParamsSpec {
                name: p.name.clone(),
                at: at(p.loc),
                learning_rate: p.learning_rate.clone(),
                tau: p.tau.clone(),
                gamma: p.gamma.clone(),
                ent_coef: p.ent_coef.as_ref().map(ent_coef),
                target_entropy: p.target_entropy.clone(),
                batch_size: p.batch_size,
                buffer_size: p.buffer_size,
                learning_starts: p.learning_starts,
                train_freq: p.train_freq,
                gradient_steps: p.gradient_steps,
                hidden: p.hidden.clone(),
                n_step: p.n_step,
            })
            .collect(),
        rules: program
            .rules
            .iter()
            .map(|r| RuleSet {
                name: r.name.clone(),
                at: at(r.loc),
                metric: Metric::from_name(&r.metric).unwrap_or_default(),
                arms: r
                    .arms
                    .iter()
                    .map(|a| RuleArm {
                        range: SimRange {
                            lo: bound(&a.lo),
                            hi: bound(&a.hi),
                        },
                        after_episodes: a.after_episodes,
                        next: a.next.clone(),
                        text: a.text.clone(),
                        doc: a.doc.clone(),
                        at: at(a.loc),
                    })
                    .collect(),
            })
            .collect(),
        curricula: program
            .curricula
            .iter()
            .map(|c| curriculum(program, c))
            .collect(),
        generates: program
            .generates
            .iter()
            .map(|g| GenerateSpec {
                name: g.name.clone(),
                at: at(g.loc),
                target: g.target.clone(),
                from: g.from.clone(),
                rules: Some(g.rules.clone()),
                max_stages: g.max_stages,
            })
            .collect(),
    }
}

/// `a/b/../c` → `a/c`, lexically (imports are named relative to the importer, so paths pile
/// up `..`; provenance shows the short form).
pub fn normalize(path: &str) -> String {
    let absolute = path.starts_with('/');
    let mut parts: Vec<&str> = Vec::new();
    for seg in path.split('/') {
        match seg {
            "" | "." => {}
            ".." => {
                if parts.last().is_some_and(|p| *p != "..") {
                    parts.pop();
                } else if !absolute {
                    parts.push("..");
                }
            }
            s => parts.push(s),
        }
    }
    let joined = parts.join("/");
    if absolute {
        format!("/{joined}")
    } else if joined.is_empty() {
        ".".to_string()
    } else {
        joined
    }
}

/// Words of a declaration's body (comments skipped), with their byte spans.
fn words(text: &str, from: usize) -> Vec<(&str, usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = from;
    let mut depth = 0usize;
    while i < b.len() {
        let c = b[i];
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            i = text[i + 2..].find("*/").map_or(b.len(), |k| i + 2 + k + 2);
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
        } else if c.is_ascii_alphanumeric() || c == b'_' {
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'.') {
                i += 1;
            }
            out.push((&text[start..i], start, i));
        } else {
            if c == b'{' {
                depth += 1;
            } else if c == b'}' {
                depth = depth.saturating_sub(1);
                if depth == 0 {
                    out.push(("}", i, i + 1));
                    break;
                }
            }
            i += 1;
        }
    }
    out
}

/// Where `keyword name` is written among `words` (the first occurrence).
fn find_pair(words: &[(&str, usize, usize)], keyword: &str, name: &str) -> Option<(usize, usize)> {
    words
        .windows(2)
        .find(|w| w[0].0 == keyword && w[1].0 == name)
        .map(|w| (w[0].1, w[1].2))
}

/// A position `(start, end)` in the file of `loc` as an [`At`].
fn at_span(program: &m::Program, loc: m::Loc, span: (usize, usize)) -> At {
    let file = program.file_of(loc);
    At {
        file: loc.file,
        line: file.line(span.0),
        span,
    }
}

fn curriculum(program: &m::Program, c: &m::Curriculum) -> CurriculumSpec {
    // The checked model keeps the names of `rules R`, `default P` and `with P`, not where
    // they are written; find them in the text (falling back to the curriculum or stage).
    let text = &program.file_of(c.loc).text;
    let body = words(text, c.loc.span.start);
    let named_in = |keyword: &str, name: &str, words: &[(&str, usize, usize)], fallback: m::Loc| {
        match find_pair(words, keyword, name) {
            Some(span) => Named {
                name: name.to_string(),
                at: at_span(program, fallback, span),
            },
            None => named(name, fallback),
        }
    };
    // Each stage's words: from its `stage` keyword to the next one.
    let stage_starts: Vec<usize> = body
        .iter()
        .filter(|w| w.0 == "stage")
        .map(|w| w.1)
        .collect();
    let stage_words = |loc: m::Loc| -> Vec<(&str, usize, usize)> {
        let start = stage_starts
            .iter()
            .rev()
            .find(|&&s| s <= loc.span.start)
            .copied()
            .unwrap_or(loc.span.start);
        let end = stage_starts
            .iter()
            .find(|&&s| s > start)
            .copied()
            .unwrap_or(usize::MAX);
        body.iter()
            .filter(|w| w.1 >= start && w.1 < end)
            .copied()
            .collect()
    };
    CurriculumSpec {
        name: c.name.clone(),
        doc: c.doc.clone(),
        at: at(c.loc),
        rules: c
            .rules
            .as_deref()
            .map(|r| named_in("rules", r, &body, c.loc)),
        default: c
            .default
            .as_deref()
            .map(|d| named_in("default", d, &body, c.loc)),
        stages: c
            .stages
            .iter()
            .map(|s| StageSpec {
                task: s.task.clone(),
                at: at(s.loc),
                length: s.length.as_ref().map(length),
                params: s
                    .with
                    .as_deref()
                    .map(|w| named_in("with", w, &stage_words(s.loc), s.loc)),
                transfer: s.transfer.as_ref().map(transfer),
            })
            .collect(),
        transfer: c.transfer.as_ref().map(transfer),
        seeds: c
            .seeds
            .as_ref()
            .map_or_else(|| DEFAULT_SEEDS.to_vec(), |s| s.values.clone()),
        evaluation: c.evaluation.map_or(DEFAULT_EVALUATION, |e| Evaluation {
            every_episodes: e.every_episodes,
            episodes: e.episodes,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::{find_pair, normalize, words};

    #[test]
    fn finds_written_names_outside_comments() {
        let text = "x curriculum c {\n  // default no\n  /* rules no */ rules r\n  default d\n  stage a with p\n} default e";
        let w = words(text, text.find("c {").unwrap());
        assert_eq!(w.last().unwrap().0, "}");
        let (s, e) = find_pair(&w, "default", "d").unwrap();
        assert_eq!(&text[s..e], "default d");
        assert!(find_pair(&w, "default", "no").is_none());
        assert!(find_pair(&w, "default", "e").is_none());
        assert_eq!(
            &text[find_pair(&w, "rules", "r").unwrap().0..][..7],
            "rules r"
        );
    }

    #[test]
    fn paths_are_shortened_lexically() {
        assert_eq!(
            normalize("tests/golden/cases/../../../curricula/paper.kcac"),
            "curricula/paper.kcac"
        );
        assert_eq!(normalize("./a/./b"), "a/b");
        assert_eq!(normalize("../x/../../y"), "../../y");
        assert_eq!(normalize("/a/../../b"), "/b");
    }
}
