//! The live display: one indicatif line per seed (stage k/N and task, episode, env steps,
//! moving-average success, steps/s, ETA). Hidden when stderr is not a terminal, so logs
//! and CI output stay clean.
// The one layer of the library that talks to the terminal (see src/lib.rs).
#![allow(clippy::print_stdout, clippy::print_stderr)]

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::collections::VecDeque;
use std::io::IsTerminal;

/// Where progress goes.
#[derive(Clone)]
pub struct Progress {
    multi: Option<MultiProgress>,
}

impl Progress {
    /// Bars on stderr when it is a terminal, nothing otherwise.
    pub fn auto() -> Progress {
        if std::io::stderr().is_terminal() {
            Progress {
                multi: Some(MultiProgress::with_draw_target(ProgressDrawTarget::stderr())),
            }
        } else {
            Progress::hidden()
        }
    }

    pub fn hidden() -> Progress {
        Progress { multi: None }
    }

    /// Print a line above the bars (or to stderr when there are none).
    pub fn println(&self, line: &str) {
        match &self.multi {
            Some(m) => {
                let _ = m.println(line);
            }
            None => eprintln!("{line}"),
        }
    }

    pub(crate) fn seed_bar(&self, seed: u64, total_steps: u64) -> SeedBar {
        let bar = match &self.multi {
            Some(m) => {
                let style = ProgressStyle::with_template(
                    "{prefix:.bold} [{bar:24.cyan/blue}] {msg} {steps_per_s:.dim} ETA≤{eta}",
                )
                .map(|s| {
                    // indicatif's own {per_sec} prints four decimals.
                    s.with_key(
                        "steps_per_s",
                        |st: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                            let _ = write!(w, "{:.0} steps/s", st.per_sec());
                        },
                    )
                })
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> ");
                m.add(
                    ProgressBar::new(total_steps)
                        .with_style(style)
                        .with_prefix(format!("seed {seed}")),
                )
            }
            None => ProgressBar::hidden(),
        };
        SeedBar {
            bar,
            recent_success: VecDeque::new(),
        }
    }
}

/// One seed's line.
pub(crate) struct SeedBar {
    bar: ProgressBar,
    recent_success: VecDeque<f64>,
}

/// Episodes in the displayed success average.
const SUCCESS_WINDOW: usize = 20;

impl SeedBar {
    pub fn set_steps(&self, env_steps: u64) {
        self.bar.set_position(env_steps);
    }

    /// Forget the rate so far (after a resume jumped the position).
    pub fn restart_rate(&self) {
        self.bar.reset_eta();
    }

    pub fn episode_done(&mut self, success: f64) {
        self.recent_success.push_back(success);
        if self.recent_success.len() > SUCCESS_WINDOW {
            self.recent_success.pop_front();
        }
    }

    pub fn stage_changed(&mut self) {
        self.recent_success.clear();
    }

    pub fn describe(
        &self,
        stage: usize,
        stages: usize,
        task: &str,
        stage_episode: u32,
        max: u32,
        env_steps: u64,
    ) {
        if self.bar.is_hidden() {
            return;
        }
        let success = if self.recent_success.is_empty() {
            "-".to_string()
        } else {
            let mean = self.recent_success.iter().sum::<f64>() / self.recent_success.len() as f64;
            format!("{mean:.2}")
        };
        self.bar.set_message(format!(
            "stage {stage}/{stages} {task} · ep {stage_episode}/{max} · {} steps · success({}) {success}",
            human(env_steps),
            self.recent_success.len()
        ));
    }

    pub fn finish(&self, message: &str) {
        self.bar.abandon_with_message(message.to_string());
    }
}

fn human(n: u64) -> String {
    match n {
        0..=9_999 => n.to_string(),
        10_000..=999_999 => format!("{:.1}k", n as f64 / 1e3),
        _ => format!("{:.2}M", n as f64 / 1e6),
    }
}
