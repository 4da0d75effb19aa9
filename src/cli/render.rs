//! `kcacc render`: an episode as an animated GIF (and PNG stills): run here from a plan and
//! a policy, or read from a `kcacc sim --trace` file.

use super::sim::{parse_policy, PolicyArg, Script};
use super::{Failure, Outcome};
use kcac::render::{self, Outputs, RenderOptions};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// A plan (.json) or curriculum (.kcac) to run an episode of, or a trace (.jsonl)
    /// written by `kcacc sim --trace` to draw.
    pub file: PathBuf,
    /// Where to write the animated GIF.
    #[arg(long, short = 'o', value_name = "OUT.gif")]
    pub out: PathBuf,
    /// Also write one PNG still per frame into this directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub frames: Option<PathBuf>,
    /// The task to run (not with a trace).
    #[arg(long)]
    pub task: Option<String>,
    /// For a .kcac file with several curricula: which one.
    #[arg(long, short = 'c')]
    pub curriculum: Option<String>,
    /// scripted | random | zero | hold, or a stage's weights file or directory.
    #[arg(long, default_value = "scripted", value_parser = parse_policy, value_name = "POLICY|PATH")]
    pub policy: PolicyArg,
    /// The scripted policy's job.
    #[arg(long, value_enum, default_value = "stack")]
    pub script: Script,
    /// Reset seed (placement jitter; the random policy's actions).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Control steps to run (default and maximum: the task's episode length).
    #[arg(long)]
    pub steps: Option<u32>,
    /// Draw every K-th control step [default: the stride nearest 60 ms per frame, 5 at the
    /// benchmark's 83 Hz control rate].
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u32).range(1..))]
    pub stride: Option<u32>,
    /// Size of each of the two views, WIDTHxHEIGHT.
    #[arg(long, default_value = "320x240", value_parser = size, value_name = "WxH")]
    pub size: (usize, usize),
}

fn size(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("`{s}` is not a size such as 320x240 (each side 64 to 4096 pixels)");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (usize, usize) = (w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?);
    if !(64..=4096).contains(&w) || !(48..=4096).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

pub fn run(args: Args) -> Outcome {
    let opts = RenderOptions {
        view_w: args.size.0,
        view_h: args.size.1,
        stride: args.stride,
    };
    let outputs = Outputs {
        gif: args.out.clone(),
        frames: args.frames.clone(),
    };
    let is_trace = args.file.extension().is_some_and(|e| e == "jsonl");
    let result = if is_trace {
        if args.task.is_some() || args.steps.is_some() {
            return Err(Failure::usage(format!(
                "{} is a trace: it already holds its task and steps (drop --task and --steps)",
                args.file.display()
            )));
        }
        render::render_trace(&args.file, &outputs, &opts)
    } else {
        let Some(task) = &args.task else {
            return Err(Failure::usage(format!(
                "{}: which task? give --task (or a .jsonl trace written by `kcacc sim --trace`)",
                args.file.display()
            )));
        };
        let plan = super::plan::plan_source(&args.file, args.curriculum.as_deref())?;
        render::render_episode(
            &plan,
            task,
            &super::sim::policy(&args.policy, args.script),
            args.seed,
            args.steps,
            &outputs,
            &opts,
        )
    };
    let r = result?;
    let stills = match &args.frames {
        Some(dir) => format!(" and {} PNG stills in {}", r.stills.len(), dir.display()),
        None => String::new(),
    };
    let (gif, steps, frames, bytes) = (r.gif.display(), r.steps, r.frames, r.gif_bytes);
    println!("wrote {gif} ({steps} steps, {frames} frames, {bytes} bytes){stills}");
    Ok(())
}
