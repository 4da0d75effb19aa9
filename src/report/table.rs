//! Markdown tables: one summary row per curriculum, the comparison over seeds (Student's t
//! intervals, Kaplan–Meier medians) and the claims against the baseline (Welch's t,
//! log-rank, Holm, power), then one table per curriculum with a row per seed. Each table
//! says which method gives each figure (docs/running.md, "Statistics").

use super::compare::{self, ArmStats, Claim};
use super::learnability::{Censored, Learnability, HOLD_SHARE, RECENT_EVALS, TRAINING_BLOCK};
use super::read::RunData;
use super::stats::{self, Interval, Method};
use super::summary::{CurriculumSummary, MeanStd};
use crate::text::duration;
use std::fmt::Write;

fn episodes(m: &Option<MeanStd>) -> String {
    match m {
        None => "—".into(),
        Some(m) if m.std < 0.5 => format!("{:.0}", m.mean),
        Some(m) => format!("{:.0} ± {:.0}", m.mean, m.std),
    }
}

fn amount(m: &Option<MeanStd>) -> String {
    match m {
        None => "—".into(),
        Some(m) if m.n == 1 => format!("{:.2}", m.mean),
        Some(m) => format!("{:.2} ± {:.2}", m.mean, m.std),
    }
}

fn fraction(m: &Option<MeanStd>) -> String {
    match m {
        None => "—".into(),
        Some(m) if m.n == 1 => format!("{:.3}", m.mean),
        Some(m) => format!("{:.3} ± {:.3}", m.mean, m.std),
    }
}

fn pre(s: &CurriculumSummary) -> String {
    if s.pre_episodes.is_empty() {
        return "0".into();
    }
    s.pre_episodes
        .iter()
        .map(episodes)
        .collect::<Vec<_>>()
        .join(" + ")
}

/// The paper's accounting, e.g. `60 + 900 + 540 = 1500`.
fn total(s: &CurriculumSummary) -> String {
    let pre_sum: f64 = s.pre_episodes.iter().flatten().map(|m| m.mean).sum();
    let mut parts: Vec<String> = s.pre_episodes.iter().map(episodes).collect();
    match &s.to_threshold {
        Some(t) => {
            parts.push(format!("{:.0}", t.mean));
            if parts.len() == 1 {
                format!("{:.0}", t.mean)
            } else {
                format!("{} = {:.0}", parts.join(" + "), pre_sum + t.mean)
            }
        }
        None => "— (threshold not reached)".into(),
    }
}

/// `0.80 [0.70, 0.90]`; one seed: `0.80 [n=1]`; every seed the same: `0.80 [no spread]`;
/// an IQM below [`stats::IQM_MIN_SEEDS`] seeds: the point alone.
fn interval(ci: &Option<Interval>, decimals: usize, bound: &str) -> String {
    match ci {
        None => "—".into(),
        Some(c) if c.n == 1 => format!("{bound}{:.*} [n=1]", decimals, c.estimate),
        Some(c) if c.method == Method::NoSpread => {
            format!("{bound}{:.*} [no spread]", decimals, c.estimate)
        }
        Some(c) if c.method == Method::Single => format!("{bound}{:.*}", decimals, c.estimate),
        Some(c) => format!(
            "{bound}{:.*} [{bound}{:.*}, {bound}{:.*}]",
            decimals, c.estimate, decimals, c.lo, decimals, c.hi
        ),
    }
}

fn comparison(md: &mut String, arms: &[ArmStats], first: &CurriculumSummary) {
    let _ = writeln!(md, "\n## Comparison over seeds\n");
    let _ = writeln!(
        md,
        "Means over seeds with 95 % Student's t intervals (n − 1 degrees of freedom; clipped to \
         [0, 1] when every seed's value lies in it; one seed: the point itself, `[n=1]`; every \
         seed the same: `[no spread]`, there being no spread for t to scale). \"Final \
         success\": each seed's mean success over its last {w} target-stage episodes. \"AUC\": \
         each seed's mean success over all its target-stage episodes (the area under the \
         success curve, normalised to [0, 1]). \"Total episodes to threshold\": episodes over \
         all stages, pre-training included, until the fraction of the last {w} target-stage \
         episodes solved (success above {}) first reaches {}; a seed that never reaches it is \
         censored at the episodes it ran, and the figure is the Kaplan–Meier median with its \
         95 % Brookmeyer–Crowley interval (log(−log) Greenwood band); `≥N` where the median or \
         an end of its interval lies beyond the longest run N. At fewer than 6 seeds no \
         interval of a median reaches 95 % (the widest, min to max, covers it with probability \
         1 − 2^(1−n): 75 % at 3 seeds, 94 % at 5).{}\n",
        first.solved_above,
        first.threshold,
        if arms.iter().any(|a| a.seeds >= 4) {
            format!(
                " \"IQM\": the interquartile mean (rliable's: the mean of the middle half of the \
                 seeds), with a 95 % percentile bootstrap interval ({},{:03} resamples, fixed \
                 generator seed; the IQM has no t form) from {} seeds, the point alone below.",
                stats::RESAMPLES / 1000,
                stats::RESAMPLES % 1000,
                stats::IQM_MIN_SEEDS
            )
        } else {
            String::new()
        },
        w = first.window,
    );
    let iqm = arms.iter().any(|a| a.seeds >= 4);
    let _ = writeln!(
        md,
        "| curriculum | seeds | final success [95 % CI, t] |{} AUC [95 % CI, t] | reached the \
         threshold (fraction solved over {} episodes ≥ {}) | total episodes to threshold, seeds \
         that reached it (mean ± std) | total episodes to threshold, Kaplan–Meier median [95 % \
         CI] |",
        if iqm { " final success IQM |" } else { "" },
        first.window,
        first.threshold
    );
    let _ = writeln!(
        md,
        "|---|---|---|{}---|---|---|---|",
        if iqm { "---|" } else { "" }
    );
    for a in arms {
        let _ = writeln!(
            md,
            "| {} | {} | {} |{} {} | {} of {} seeds | {} | {} |",
            a.label,
            a.seeds,
            interval(&a.final_success, 2, ""),
            if iqm {
                format!(" {} |", interval(&a.final_iqm, 2, ""))
            } else {
                String::new()
            },
            interval(&a.auc, 2, ""),
            a.reached,
            a.seeds,
            episodes(&a.total_reached),
            compare::km_text(&a.total_km)
        );
    }
}

fn claims(md: &mut String, claims: &[Claim]) {
    if claims.is_empty() {
        return;
    }
    let _ = writeln!(md, "\n## Claims\n");
    let m = compare::family(claims);
    let differences = if claims[0].pairing == compare::Pairing::BySeed {
        "Final success and AUC, paired (`--paired`: every arm ran the baseline's seeds): the \
         mean of the seeds' differences (this arm − the baseline, seed against seed) with its \
         95 % paired t interval (pairs − 1 degrees of freedom, `df`; clipped to [−1, 1] for \
         values in [0, 1]) and the paired t test; when every seed's difference is the same, the \
         exact sign-flip test over the pairs instead (no interval)."
    } else {
        "Final success and AUC: the difference of the means (this arm − the baseline) with its \
         95 % Welch interval (Welch–Satterthwaite degrees of freedom, `df`; clipped to [−1, 1] \
         for values in [0, 1]) and Welch's t test; when neither arm has any spread, the exact \
         permutation test over seed labels instead (no interval)."
    };
    let power = if claims[0].pairing == compare::Pairing::BySeed {
        "(t(0.975, df) + t(0.8, df)) × SD of the seeds' differences / √pairs, df = pairs − 1)"
    } else {
        "(t(0.975, df) + t(0.8, df)) × pooled SD × √(1/na + 1/nb), df = na + nb − 2; Welch's \
         test, which gives the verdicts, has somewhat less power at 3 seeds an arm: about 67 % \
         there, 77 % at 5)"
    };
    let _ = writeln!(
        md,
        "Each arm against the baseline `{}`. {differences} Censored figures (total episodes to \
         threshold; target-stage steps to the first solved evaluation, when both arms have \
         evaluations): each arm's Kaplan–Meier \
         median, and the log-rank test between the arms, its p-value exact over every labelling \
         of the seeds up to {},{:03} labellings (about 8 seeds an arm), else from χ². \
         Supported: the interval excludes 0 (the test rejects \"no difference\" at 5 %) in the \
         claimed direction (higher success and AUC, the threshold or a solved evaluation \
         sooner); contradicted: in the other direction; otherwise (or with fewer than 2 seeds \
         in an arm) inconclusive. \
         Multiple comparisons: these lines hold {m} tests; each verdict is at 5 % on its own, so \
         if no arm differed, up to {:.0} % of such reports would show at least one verdict \
         that is not inconclusive. `Holm` is each p-value after Holm's correction over the \
         {m}: a verdict whose Holm p is below 0.05 holds with the family-wise rate kept at 5 \
         %. The power line under each claim: the smallest difference of means its seeds \
         resolve with 80 % power (two-sided α 0.05; {power}, and the hazard ratio the log-rank \
         test's events resolve (Schoenfeld).\n",
        claims[0].baseline,
        super::survival::EXACT_LOG_RANK_LIMIT / 1000,
        super::survival::EXACT_LOG_RANK_LIMIT % 1000,
        100.0 * (1.0 - (1.0 - stats::ALPHA).powi(m as i32)),
    );
    for c in claims {
        let _ = writeln!(md, "{}\n", c.line());
        let _ = writeln!(md, "{}\n", c.power_line());
    }
}

fn reached(s: &CurriculumSummary) -> String {
    let n = s.seeds.len();
    let k = s.seeds.iter().filter(|x| x.to_threshold.is_some()).count();
    if k == n {
        episodes(&s.to_threshold)
    } else {
        format!("{} ({k}/{n} seeds)", episodes(&s.to_threshold))
    }
}

/// `10k` for a multiple of 1000, else the steps.
fn steps_name(b: u64) -> String {
    if b >= 1000 && b % 1000 == 0 {
        format!("{}k", b / 1000)
    } else {
        b.to_string()
    }
}

/// `2 of 3 seeds, mean 1200, median 1500 [1200, ≥3000]`.
fn censored(c: &Censored, evaluated: usize) -> String {
    if evaluated == 0 {
        return "— (no evaluations)".into();
    }
    let num = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:.0}"));
    format!(
        "{} of {} seeds, mean {}, median {}",
        c.reached,
        c.seeds,
        num(c.mean),
        compare::km_text(&c.km)
    )
}

fn per_second(m: &Option<MeanStd>) -> String {
    match m {
        None => "—".into(),
        Some(m) if m.n == 1 => format!("{:.0}", m.mean),
        Some(m) => format!("{:.0} ± {:.0}", m.mean, m.std),
    }
}

fn learnability(md: &mut String, learn: &[Learnability], first: &CurriculumSummary) {
    let Some(budgets) = learn.first().map(|l| &l.budgets) else {
        return;
    };
    let _ = writeln!(md, "\n## Learnability\n");
    let _ = writeln!(
        md,
        "On the target stage. Target-stage steps are environment steps of training counted from \
         the target stage's start (pre-training excluded); total steps include pre-training. \
         \"First solved eval\": the steps at the first evaluation episode of the target stage \
         whose success is above {}; a seed without one is censored at the steps it trained: `k \
         of n seeds` (seeds with evaluations), the mean over the k, and the Kaplan–Meier median \
         over all n with its 95 % Brookmeyer–Crowley interval (`≥N`: beyond the longest \
         follow-up N). \"Eval success @ B\": the fraction of the evaluation episodes solved \
         in the last {RECENT_EVALS} evaluation rounds at or before B target-stage steps, mean \
         over seeds with a 95 % Student's t interval (clipped to [0, 1]; `[no spread]`: every \
         seed the same); a seed that trained fewer than B \
         target-stage steps (or had no evaluation by then) is left out, and `(n=k)` says how \
         many seeds remain. \"Held\": the steps at the first evaluation round that ends {RECENT_EVALS} \
         rounds solving at least {held} % of their episodes (8 of the last 10 with one episode \
         a round), censored as above; \"holding at the end\": seeds whose last {RECENT_EVALS} \
         rounds do. Wall time: `elapsed_s` of the target stage (evaluations included), \
         mean over seeds; steps/s: the target stage's training episodes' `steps` summed over \
         their `wall_s` summed (evaluations excluded), mean over seeds.\n",
        first.solved_above,
        held = HOLD_SHARE * 100.0
    );
    let _ = write!(
        md,
        "| curriculum | seeds | first solved eval (target-stage steps) | first solved eval \
         (total steps) | held (target-stage steps) | holding at the end |"
    );
    for b in budgets {
        let _ = write!(md, " eval success @ {} [95 % CI] |", steps_name(*b));
    }
    let _ = writeln!(
        md,
        " target-stage wall time (elapsed) | steps/s (Σ steps / Σ wall_s) |"
    );
    let _ = writeln!(
        md,
        "|---|---|---|---|---|---|{}---|---|",
        "---|".repeat(budgets.len())
    );
    for l in learn {
        let n = l.seeds.len();
        let _ = write!(
            md,
            "| {} | {n} | {} | {} | {} | {} of {} |",
            l.label,
            censored(&l.first_solved, l.evaluated),
            censored(&l.first_solved_total, l.evaluated),
            censored(&l.first_held, l.evaluated),
            l.holding_at_end,
            l.evaluated
        );
        for ci in &l.at_budget {
            let text = interval(ci, 2, "");
            match ci {
                Some(c) if c.n > 1 && c.n < n => {
                    let _ = write!(md, " {text} (n={}) |", c.n);
                }
                _ => {
                    let _ = write!(md, " {text} |");
                }
            }
        }
        let _ = writeln!(
            md,
            " {} | {} |",
            l.wall_s.map_or("—".to_string(), |w| duration(w.mean)),
            per_second(&l.steps_per_s)
        );
    }
    let _ = writeln!(md, "\nPer seed:\n");
    let _ = write!(
        md,
        "| curriculum | seed | target-stage steps | first solved eval (target-stage steps) | \
         first solved eval (total steps) | held (target-stage steps) | last {RECENT_EVALS} \
         rounds solved |"
    );
    for b in budgets {
        let _ = write!(md, " eval success @ {} |", steps_name(*b));
    }
    let _ = writeln!(
        md,
        " wall time | steps/s | first solved eval (wall time, all stages) | held (wall time, all \
         stages) | scripted steps (in the totals) |"
    );
    let _ = writeln!(
        md,
        "|---|---|---|---|---|---|---|{}---|---|---|---|---|",
        "---|".repeat(budgets.len())
    );
    let opt = |x: Option<u64>| x.map_or("—".to_string(), |v| v.to_string());
    for l in learn {
        for s in &l.seeds {
            let _ = write!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} |",
                l.label,
                s.seed,
                opt(s.target_steps),
                opt(s.first_solved),
                opt(s.first_solved_total),
                opt(s.first_held),
                s.last_recent
                    .map_or("—".to_string(), |v| format!("{:.0} %", v * 100.0))
            );
            for r in &s.at_budget {
                let _ = write!(
                    md,
                    " {} |",
                    r.map_or("—".to_string(), |v| format!("{v:.2}"))
                );
            }
            let _ = writeln!(
                md,
                " {} | {} | {} | {} | {} |",
                s.wall_s.map_or("—".to_string(), duration),
                s.steps_per_s.map_or("—".to_string(), |v| format!("{v:.0}")),
                s.first_solved_wall.map_or("—".to_string(), duration),
                s.first_held_wall.map_or("—".to_string(), duration),
                s.scripted_steps
            );
        }
    }
    course(md, learn);
}

/// The target stage block by block, per seed: whether success came, stayed or flickered.
fn course(md: &mut String, learn: &[Learnability]) {
    let _ = writeln!(
        md,
        "\nThe target stage's course, per seed: evaluation episodes solved (and the best \
         episode's success), solved per block of {RECENT_EVALS} evaluation rounds, the mean \
         success of the last {RECENT_EVALS} rounds' episodes, and the training episodes' mean \
         success per block of {TRAINING_BLOCK} episodes (a last, shorter block as it ran).\n"
    );
    let _ = writeln!(
        md,
        "| curriculum | seed | evaluation episodes solved (best) | solved per block of \
         {RECENT_EVALS} rounds | mean success, last {RECENT_EVALS} rounds | training, mean \
         success per {TRAINING_BLOCK} episodes |\n|---|---|---|---|---|---|"
    );
    let joined = |xs: Vec<String>| {
        if xs.is_empty() {
            "—".to_string()
        } else {
            xs.join(" ")
        }
    };
    for l in learn {
        for s in &l.seeds {
            let c = &s.course;
            let _ = writeln!(
                md,
                "| {} | {} | {} of {}{} | {} | {} | {} |",
                l.label,
                s.seed,
                c.eval_solved,
                c.eval_episodes,
                c.best_eval.map_or(String::new(), |b| format!(" ({b:.2})")),
                joined(c.solved_per_block.iter().map(|n| n.to_string()).collect()),
                c.recent_mean_success
                    .map_or("—".to_string(), |m| format!("{m:.2}")),
                joined(
                    c.training_per_block
                        .iter()
                        .map(|m| format!("{m:.2}"))
                        .collect()
                )
            );
        }
    }
}

/// The whole markdown report.
pub fn markdown(
    runs: &[(RunData, CurriculumSummary)],
    arms: &[ArmStats],
    claim_list: &[Claim],
    learn: &[Learnability],
    plots: &[String],
) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# kcacc report\n");
    let targets: Vec<&str> = runs.iter().map(|(_, s)| s.target.as_str()).collect();
    if let Some((first, s)) = runs.first() {
        let _ = writeln!(
            md,
            "Target task `{}` (success reduced per episode as `{}`). \"To threshold\" is the first \
             target-stage episode at which the fraction of the last {} episodes solved (success \
             above {}) reaches {}; \"final success\" and \"final return\" are means over the \
             last {} target-stage episodes. Mean ± std over seeds.\n",
            s.target, first.reduce, s.window, s.solved_above, s.threshold, s.window
        );
        if targets.iter().any(|t| *t != s.target) {
            let _ = writeln!(
                md,
                "**Note:** these runs have different target tasks: {}.\n",
                targets.join(", ")
            );
        }
    }
    let any_eval = runs.iter().any(|(_, s)| s.final_eval_success.is_some());
    let _ = write!(
        md,
        "| curriculum | seeds | pre-training episodes | target episodes to threshold | total episodes | final success | final return |"
    );
    if any_eval {
        let _ = write!(md, " final eval success |");
    }
    let _ = writeln!(md, " wall time per seed |");
    let _ = writeln!(
        md,
        "|---|---|---|---|---|---|---|{}---|",
        if any_eval { "---|" } else { "" }
    );
    for (_, s) in runs {
        let done = s.seeds.iter().filter(|x| x.finished).count();
        let seeds = if done == s.seeds.len() {
            format!("{}", s.seeds.len())
        } else {
            format!("{} ({done} finished)", s.seeds.len())
        };
        let _ = write!(
            md,
            "| {} | {seeds} | {} | {} | {} | {} | {} |",
            s.label,
            pre(s),
            reached(s),
            total(s),
            fraction(&s.final_success),
            amount(&s.final_return)
        );
        if any_eval {
            let _ = write!(md, " {} |", fraction(&s.final_eval_success));
        }
        let _ = writeln!(
            md,
            " {} |",
            s.wall_s
                .map(|w| duration(w.mean))
                .unwrap_or_else(|| "—".into())
        );
    }
    if let Some((_, first)) = runs.first() {
        comparison(&mut md, arms, first);
    }
    claims(&mut md, claim_list);
    if let Some((_, first)) = runs.first() {
        learnability(&mut md, learn, first);
    }
    for p in plots {
        let _ = writeln!(md, "\n![{p}]({p})");
    }
    for (run, s) in runs {
        let _ = writeln!(md, "\n## {} (`{}`)\n", s.label, run.dir.display());
        let stages: Vec<String> = run
            .stages
            .iter()
            .map(|st| format!("{}, {} ({})", st.task, st.transition, st.params))
            .collect();
        let _ = writeln!(md, "Stages: {}.\n", stages.join(" → "));
        if !run.missing_seeds.is_empty() {
            let _ = writeln!(md, "Seeds without data yet: {:?}.\n", run.missing_seeds);
        }
        let _ = writeln!(md, "| seed | pre-training | target episodes | to threshold | total to threshold | final success | AUC | final return | final eval success | wall time | finished |");
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
        for x in &s.seeds {
            let pre = if x.pre_episodes.is_empty() {
                "0".to_string()
            } else {
                x.pre_episodes
                    .iter()
                    .map(|e| e.to_string())
                    .collect::<Vec<_>>()
                    .join(" + ")
            };
            let _ = writeln!(
                md,
                "| {} | {pre} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                x.seed,
                x.target_episodes,
                x.to_threshold
                    .map(|t| t.to_string())
                    .unwrap_or_else(|| "—".into()),
                x.total_to_threshold
                    .map(|t| t.to_string())
                    .unwrap_or_else(|| format!("≥{} (censored)", x.total_episodes)),
                x.final_success
                    .map(|v| format!("{v:.3}"))
                    .unwrap_or_else(|| "—".into()),
                x.auc
                    .map(|v| format!("{v:.3}"))
                    .unwrap_or_else(|| "—".into()),
                x.final_return
                    .map(|v| format!("{v:.2}"))
                    .unwrap_or_else(|| "—".into()),
                x.final_eval_success
                    .map(|v| format!("{v:.3}"))
                    .unwrap_or_else(|| "—".into()),
                duration(x.wall_s),
                if x.finished { "yes" } else { "no" }
            );
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budgets_and_censored_figures_read_well() {
        assert_eq!(steps_name(10_000), "10k");
        assert_eq!(steps_name(2500), "2500");
        assert_eq!(steps_name(180), "180");
        let c = Censored::of(&[Some(1200.0), None, Some(1800.0)]);
        assert_eq!(
            censored(&c, 3),
            "2 of 3 seeds, mean 1500, median 1800 [1200, ≥1800]"
        );
        let none = Censored::of(&[None, None]);
        assert_eq!(censored(&none, 2), "0 of 2 seeds, mean —, median —");
        assert_eq!(censored(&none, 0), "— (no evaluations)");
    }
}
