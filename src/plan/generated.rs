//! `kcacc generate`: the paper's G (`analysis::generate`) over a checked compilation, its
//! ranked chains as a table, and the best chain as a curriculum (`.kcac` text or a plan).

use super::compilation::Compilation;
use super::write::plan_to_json;
use crate::analysis::generate::{generate, Chain, GenerateError, GenerateRequest, Generated};
use crate::analysis::similarity::Metric;
use crate::check::model::{
    Curriculum, Length, Loc, Named, Rules, Stage, DEFAULT_EVALUATION, DEFAULT_SEEDS,
};
use crate::text::aligned_table;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What the best chain is emitted as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Emit {
    Kcac,
    Plan,
}

/// What `kcacc generate` is asked: each setting given here overrides the named block's.
#[derive(Debug, Clone)]
pub struct GenerateQuery {
    /// The `.kcac` file the compilation is of (an emitted `.kcac` file imports it).
    pub file: PathBuf,
    /// The file's `generate NAME { ... }` block to start from.
    pub block: Option<String>,
    pub target: Option<String>,
    /// Candidate sub-tasks; empty: the block's, else every other task.
    pub from: Vec<String>,
    pub max_stages: Option<u32>,
    /// Default: the block's, else the file's only `rules`.
    pub rules: Option<String>,
    /// Ranked chains to show (at least 1).
    pub top: usize,
    /// Length of the target stage in the emitted curriculum.
    pub final_episodes: u32,
    /// Name of the emitted curriculum (default: `<target>_generated` or `<block>_curriculum`,
    /// made unique).
    pub as_name: Option<String>,
    pub emit: Option<Emit>,
    /// Where the emitted text will be written (an emitted `.kcac` then imports `file`
    /// relative to it).
    pub output: Option<PathBuf>,
}

/// The ranked table and, when asked, the emitted curriculum.
#[derive(Debug, Clone)]
pub struct GenerateOutput {
    pub table: String,
    pub emitted: Option<Emitted>,
}

#[derive(Debug, Clone)]
pub struct Emitted {
    /// The curriculum's name.
    pub name: String,
    /// `.kcac` text or plan JSON.
    pub text: String,
}

/// Why nothing was generated.
#[derive(Debug, Clone, PartialEq)]
pub enum GenerateFailure {
    /// The query names what the file lacks, or is incomplete (a usage problem).
    Query(String),
    /// The query is sound but has no answer (no valid chain, or the chain's plan fails).
    NoAnswer(String),
}

impl std::fmt::Display for GenerateFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GenerateFailure::Query(m) | GenerateFailure::NoAnswer(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for GenerateFailure {}

/// Run G for `query` over `c`: the ranked chains and, with `emit`, the best one as a
/// curriculum.
pub fn generate_curriculum(
    c: &Compilation,
    query: &GenerateQuery,
) -> Result<GenerateOutput, GenerateFailure> {
    let req = resolve_request(query, c).map_err(GenerateFailure::Query)?;
    let rules = c.program.rules_named(&req.rules).expect("resolved above");
    let tv = c.vectors();
    let g = generate(
        &tv,
        &GenerateRequest {
            target: &req.target,
            candidates: req.from.clone(),
            rules,
            max_stages: req.max_stages,
            top: query.top.max(1),
        },
    )
    .map_err(|e| match e {
        GenerateError::NoChain { .. } => GenerateFailure::NoAnswer(e.to_string()),
        other => GenerateFailure::Query(other.to_string()),
    })?;
    let table = chain_table(&g, &req, rules.metric);
    let Some(emit) = query.emit else {
        return Ok(GenerateOutput {
            table,
            emitted: None,
        });
    };
    let best = &g.chains[0];
    let base = match &query.block {
        Some(block) => format!("{block}_curriculum"),
        None => format!("{}_generated", req.target),
    };
    let name = query
        .as_name
        .clone()
        .unwrap_or_else(|| fresh_name(c, &base));
    let text = match emit {
        Emit::Kcac => {
            let body = chain_kcac(best, rules, &name, query.final_episodes, &req.origin);
            match &query.output {
                Some(out) => format!("import \"{}\"\n\n{body}", import_path(&query.file, out)),
                None => body,
            }
        }
        Emit::Plan => {
            let mut with = c.clone();
            with.program.curricula.push(chain_curriculum(
                best,
                rules,
                &name,
                query.final_episodes,
                &req.origin,
            ));
            let plan = with
                .plan(Some(&name))
                .map_err(|e| GenerateFailure::NoAnswer(e.to_string()))?;
            plan_to_json(&plan)
        }
    };
    Ok(GenerateOutput {
        table,
        emitted: Some(Emitted { name, text }),
    })
}

/// A generate request resolved from the query and an optional block.
struct Request {
    target: String,
    from: Vec<String>,
    rules: String,
    max_stages: usize,
    /// What produced it, for the header and the emitted doc comment.
    origin: String,
}

fn resolve_request(a: &GenerateQuery, c: &Compilation) -> Result<Request, String> {
    let block = match &a.block {
        None => None,
        Some(n) => match c.program.generates.iter().find(|g| &g.name == n) {
            Some(g) => Some(g),
            None => {
                let names: Vec<&str> = c
                    .program
                    .generates
                    .iter()
                    .map(|g| g.name.as_str())
                    .collect();
                return Err(if names.is_empty() {
                    format!("no generate block `{n}`: the file declares none")
                } else {
                    format!(
                        "no generate block `{n}`; the file declares: {}",
                        names.join(", ")
                    )
                });
            }
        },
    };
    let target = a
        .target
        .clone()
        .or_else(|| block.map(|b| b.target.clone()))
        .ok_or("say which task to generate a curriculum for: --target TASK (or --name BLOCK)")?;
    if c.program.task(&target).is_none() {
        return Err(format!("no task `{target}` is declared"));
    }
    let from = if !a.from.is_empty() {
        a.from.clone()
    } else if let Some(b) = block.filter(|b| !b.from.is_empty()) {
        b.from.clone()
    } else {
        c.program
            .tasks
            .iter()
            .map(|t| t.name.clone())
            .filter(|t| *t != target)
            .collect()
    };
    for f in &from {
        if c.program.task(f).is_none() {
            return Err(format!("--from names task `{f}`, which is not declared"));
        }
    }
    let rules = match a
        .rules
        .clone()
        .or_else(|| block.and_then(|b| b.rules.clone()))
    {
        Some(r) => {
            if c.program.rules_named(&r).is_none() {
                return Err(format!("no rules `{r}` are declared"));
            }
            r
        }
        None => match c.program.rules.as_slice() {
            [only] => only.name.clone(),
            [] => return Err("the file declares no rules to time the stages with".into()),
            many => {
                let names: Vec<&str> = many.iter().map(|r| r.name.as_str()).collect();
                return Err(format!(
                    "the file declares several rules ({}): pick one with --rules R",
                    names.join(", ")
                ));
            }
        },
    };
    let max_stages = a
        .max_stages
        .or_else(|| block.and_then(|b| b.max_stages))
        .map_or(from.len() + 1, |n| n as usize);
    let origin = match block {
        Some(b) => format!("generate block `{}`", b.name),
        None => "the command line".to_string(),
    };
    Ok(Request {
        target,
        from,
        rules,
        max_stages,
        origin,
    })
}

fn chain_table(g: &Generated, req: &Request, metric: Metric) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "G({}) from {} · rules {} ({metric}) · at most {} stages",
        req.target,
        req.from.join(", "),
        req.rules,
        req.max_stages
    );
    let rows: Vec<Vec<String>> = g
        .chains
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let f3 = |v: &[f64]| {
                v.iter()
                    .map(|x| format!("{x:.3}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            let eps: Vec<String> = c.episodes.iter().map(u32::to_string).collect();
            vec![
                (i + 1).to_string(),
                c.tasks.join(" → "),
                f3(&c.to_target),
                f3(&c.steps),
                eps.join(" + "),
                c.total.to_string(),
            ]
        })
        .collect();
    let header = [
        "rank",
        "chain",
        "sim to target",
        "transition sims",
        "episodes",
        "pre-training",
    ];
    s.push_str(&aligned_table(&header, &rows, &[0, 5]));
    let shown = g.chains.len();
    let _ = write!(
        s,
        "{shown} chain(s) shown of {} valid chain(s) met",
        g.chains_seen
    );
    if g.pruned > 0 {
        let _ = write!(
            s,
            "; {} branch(es) cut (could not reach the top {shown})",
            g.pruned
        );
    }
    let _ = writeln!(s);
    for r in &g.rejected {
        let _ = writeln!(s, "note: {}: {}", r.task, r.reason);
    }
    s
}

/// A name no declaration uses yet.
fn fresh_name(c: &Compilation, base: &str) -> String {
    let taken = |n: &str| {
        c.program.curricula.iter().any(|x| x.name == n)
            || c.program.generates.iter().any(|x| x.name == n)
            || c.program.tasks.iter().any(|x| x.name == n)
            || c.program.params.iter().any(|x| x.name == n)
            || c.program.rules.iter().any(|x| x.name == n)
            || c.program.components.iter().any(|x| x.name == n)
    };
    if !taken(base) {
        return base.to_string();
    }
    (2..)
        .map(|k| format!("{base}_{k}"))
        .find(|n| !taken(n))
        .expect("some suffix is free")
}

/// The best chain as a curriculum: derived stages, then the target for `final_episodes`.
pub fn chain_curriculum(
    chain: &Chain,
    rules: &Rules,
    name: &str,
    final_episodes: u32,
    origin: &str,
) -> Curriculum {
    // Written by no one: its explicit values (the target's length) have line 0.
    let at = Loc::default();
    let last = chain.tasks.len() - 1;
    Curriculum {
        name: name.to_string(),
        doc: Some(format!(
            "Generated by `kcacc generate` ({origin}): the best-ranked chain for `{}`,\n{} episodes of pre-training under rules `{}`.",
            chain.tasks[last], chain.total, rules.name
        )),
        loc: at,
        rules: Some(Named {
            name: rules.name.clone(),
            loc: at,
        }),
        default: None,
        stages: chain
            .tasks
            .iter()
            .enumerate()
            .map(|(i, t)| Stage {
                task: t.clone(),
                loc: at,
                length: (i == last).then_some(Length::Episodes {
                    episodes: final_episodes,
                    loc: at,
                }),
                with: None,
                transfer: None,
            })
            .collect(),
        transfer: None,
        seeds: DEFAULT_SEEDS.to_vec(),
        evaluation: DEFAULT_EVALUATION,
    }
}

/// The curriculum's .kcac text; every value in it is either derived (commented) or the
/// target's length.
pub fn chain_kcac(
    chain: &Chain,
    rules: &Rules,
    name: &str,
    final_episodes: u32,
    origin: &str,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/// Generated by `kcacc generate` ({origin}): the best-ranked chain for `{}`,",
        chain.tasks.last().expect("non-empty")
    );
    let _ = writeln!(
        s,
        "/// {} episodes of pre-training under rules `{}`.",
        chain.total, rules.name
    );
    let _ = writeln!(s, "curriculum {name} {{");
    let _ = writeln!(s, "  rules {}", rules.name);
    let width = chain.tasks.iter().map(|t| t.len()).max().unwrap_or(0);
    for (i, t) in chain.tasks.iter().enumerate() {
        if i + 1 < chain.tasks.len() {
            let _ = writeln!(
                s,
                "  stage {t:<width$}  // sim({t}, {}) = {:.3} → after {} episodes",
                chain.tasks[i + 1],
                chain.steps[i],
                chain.episodes[i]
            );
        } else {
            let _ = writeln!(s, "  stage {t} for {final_episodes} episodes");
        }
    }
    let _ = writeln!(s, "}}");
    s
}

/// `import "…"` of `source` as seen from the directory of `output`.
fn import_path(source: &Path, output: &Path) -> String {
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let src = abs(source);
    let out_dir = output
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .map_or_else(|| abs(Path::new(".")), abs);
    let rel = pathdiff::diff_paths(&src, &out_dir).unwrap_or(src);
    rel.to_string_lossy().replace('\\', "/")
}
