//! Slurm: a sweep directory plus a job-array script (one array task per job), a collect
//! script that reports over the results, and a submit script that queues both.
//!
//! The scheduler does all the scheduling: the array script only maps
//! `SLURM_ARRAY_TASK_ID` to its job through `jobs.tsv` and runs
//! `kcacc run <plan> --seed S --out <jobdir> --resume`, so a requeued (preempted) or
//! resubmitted task continues from its last checkpoint and a finished one returns at once.

use super::layout::{
    write_if_changed, LayoutError, Manifest, SweepDir, JOBS_TSV, LOGS_DIR, POINTS_TSV, REPORT_DIR,
};
use crate::rundir::{EPISODES_CSV, EVENTS_JSONL, FINISHED_KIND, SEED_DIR_PREFIX};
use std::fmt;
use std::path::{Path, PathBuf};

pub const ARRAY_SCRIPT: &str = "array.sbatch";
pub const COLLECT_SCRIPT: &str = "collect.sh";
pub const SUBMIT_SCRIPT: &str = "submit.sh";

/// Resources asked of Slurm for every array task; `None`: the cluster's default.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SlurmOptions {
    pub partition: Option<String>,
    /// `--time`: minutes, `MM:SS`, `HH:MM:SS`, `D-HH`, `D-HH:MM` or `D-HH:MM:SS`.
    pub time: Option<String>,
    pub cpus_per_task: Option<u32>,
    /// `--gpus`: `N` or `TYPE:N`.
    pub gpus: Option<String>,
    /// `--mem`: a size such as `4G` or `4000M`.
    pub mem: Option<String>,
    /// At most this many array tasks at once (`--array=0-N%K`).
    pub max_parallel: Option<u32>,
}

/// An option Slurm would not take, or a path it would misread.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmOptionError {
    pub option: String,
    pub value: String,
    pub expected: String,
}

impl fmt::Display for SlurmOptionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} `{}`: expected {}",
            self.option, self.value, self.expected
        )
    }
}

impl std::error::Error for SlurmOptionError {}

fn bad(option: &str, value: &str, expected: &str) -> SlurmOptionError {
    SlurmOptionError {
        option: option.into(),
        value: value.into(),
        expected: expected.into(),
    }
}

fn all_digits(s: &str) -> bool {
    !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit())
}

/// Slurm's time formats (sbatch(1), `--time`).
pub fn valid_time(t: &str) -> bool {
    if t == "infinite" || t == "UNLIMITED" {
        return true;
    }
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, t),
    };
    if let Some(d) = days {
        if !all_digits(d) {
            return false;
        }
    }
    let parts: Vec<&str> = rest.split(':').collect();
    if !parts.iter().all(|p| all_digits(p)) {
        return false;
    }
    match days {
        // D-HH, D-HH:MM, D-HH:MM:SS
        Some(_) => (1..=3).contains(&parts.len()),
        // M, MM:SS, HH:MM:SS
        None => (1..=3).contains(&parts.len()),
    }
}

impl SlurmOptions {
    pub fn validate(&self) -> Result<(), SlurmOptionError> {
        if let Some(p) = &self.partition {
            let ok = !p.is_empty()
                && p.bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b"_-.,".contains(&b));
            if !ok {
                return Err(bad(
                    "--partition",
                    p,
                    "a partition name (letters, digits, `_-.`, comma-separated)",
                ));
            }
        }
        if let Some(t) = &self.time {
            if !valid_time(t) {
                return Err(bad(
                    "--time",
                    t,
                    "minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS",
                ));
            }
        }
        if let Some(0) = self.cpus_per_task {
            return Err(bad("--cpus-per-task", "0", "at least 1"));
        }
        if let Some(g) = &self.gpus {
            let (ty, n) = match g.rsplit_once(':') {
                Some((ty, n)) => (Some(ty), n),
                None => (None, g.as_str()),
            };
            let type_ok = ty.is_none_or(|t| {
                !t.is_empty()
                    && t.bytes()
                        .all(|b| b.is_ascii_alphanumeric() || b"_-.".contains(&b))
            });
            if !type_ok || !all_digits(n) {
                return Err(bad("--gpus", g, "a count, or TYPE:COUNT such as a100:1"));
            }
        }
        if let Some(m) = &self.mem {
            let digits = m.trim_end_matches(['K', 'M', 'G', 'T', 'k', 'm', 'g', 't']);
            if !all_digits(digits) || m.len() - digits.len() > 1 {
                return Err(bad("--mem", m, "a size such as 4000M or 4G"));
            }
        }
        if let Some(0) = self.max_parallel {
            return Err(bad("--max-parallel", "0", "at least 1"));
        }
        Ok(())
    }
}

/// A path Slurm and bash take verbatim: Slurm expands `%` in `--output`, `#SBATCH` lines
/// are split at white space, and the scripts hold the path unquoted in those lines.
fn check_path(what: &str, p: &Path) -> Result<String, SlurmOptionError> {
    let s = p
        .to_str()
        .ok_or_else(|| bad(what, &p.display().to_string(), "a UTF-8 path"))?;
    let plain = |c: char| c.is_alphanumeric() || "/._-+@=,:~".contains(c);
    if !s.chars().all(plain) {
        return Err(bad(
            what,
            s,
            "a path of letters, digits and `/._-+@=,:~` only (Slurm expands `%` and splits `#SBATCH` lines at spaces)",
        ));
    }
    Ok(s.to_string())
}

/// Single-quoted for bash.
fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// What [`write_slurm`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmFiles {
    pub array: PathBuf,
    pub collect: PathBuf,
    pub submit: PathBuf,
    pub tasks: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    #[error(transparent)]
    Option(SlurmOptionError),
    #[error(transparent)]
    Layout(LayoutError),
}

/// Everything a script needs to know, paths absolute.
pub struct ScriptContext<'a> {
    pub manifest: &'a Manifest,
    /// The sweep directory, absolute.
    pub dir: &'a str,
    /// The kcacc binary the tasks run (overridable with `KCACC=...` at submission).
    pub kcacc: &'a str,
    pub options: &'a SlurmOptions,
}

fn resource_lines(o: &SlurmOptions, out: &mut String) {
    if let Some(p) = &o.partition {
        out.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(t) = &o.time {
        out.push_str(&format!("#SBATCH --time={t}\n"));
    }
    if let Some(c) = o.cpus_per_task {
        out.push_str(&format!("#SBATCH --cpus-per-task={c}\n"));
    }
    if let Some(g) = &o.gpus {
        out.push_str(&format!("#SBATCH --gpus={g}\n"));
    }
    if let Some(m) = &o.mem {
        out.push_str(&format!("#SBATCH --mem={m}\n"));
    }
}

/// The job-array script: one task per job of the manifest.
pub fn array_script(cx: &ScriptContext<'_>) -> String {
    let m = cx.manifest;
    let n = m.jobs.len();
    let last = n.saturating_sub(1);
    let throttle = cx
        .options
        .max_parallel
        .map(|k| format!("%{k}"))
        .unwrap_or_default();
    let dir = cx.dir;
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# kcacc sweep `{}`: {n} job{} of curriculum `{}`.\n",
        m.sweep,
        plural(n),
        m.curriculum
    ));
    s.push_str("# Written by `kcacc sweep --slurm`; regenerate it rather than editing it.\n");
    s.push_str(&format!("# Submit: sbatch {dir}/{ARRAY_SCRIPT}   (or {dir}/{SUBMIT_SCRIPT}: this, then the report)\n"));
    s.push_str(&format!(
        "# Array task i runs the job with index i in {JOBS_TSV}:\n"
    ));
    s.push_str("#   kcacc run <plan> --seed <seed> --out <dir> --resume\n");
    s.push_str(
        "# --resume: a requeued or resubmitted task continues from its last checkpoint, and a\n",
    );
    s.push_str("# finished job returns at once. Set KCACC=/path/to/kcacc to run another binary.\n");
    s.push_str(&format!("#SBATCH --job-name=kcac-{}\n", m.sweep));
    s.push_str(&format!("#SBATCH --array=0-{last}{throttle}\n"));
    s.push_str("#SBATCH --requeue\n");
    s.push_str(&format!("#SBATCH --chdir={dir}\n"));
    s.push_str(&format!("#SBATCH --output={dir}/{LOGS_DIR}/%A_%a.out\n"));
    s.push_str("#SBATCH --open-mode=append\n");
    resource_lines(cx.options, &mut s);
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!("SWEEP_DIR={}\n", sh_quote(dir)));
    s.push_str(&format!("KCACC=\"${{KCACC:-{}}}\"\n", cx.kcacc));
    s.push_str(": \"${SLURM_ARRAY_TASK_ID:?submit this script with sbatch: it is a job array}\"\n");
    s.push_str("cd \"$SWEEP_DIR\"\n");
    s.push_str(&format!(
        "line=\"$(awk -F '\\t' -v i=\"$SLURM_ARRAY_TASK_ID\" 'NR > 1 && $1 == i {{ print; exit }}' {JOBS_TSV})\"\n"
    ));
    s.push_str("if [ -z \"$line\" ]; then\n");
    s.push_str(&format!(
        "    echo \"kcac sweep: no job with index $SLURM_ARRAY_TASK_ID in $SWEEP_DIR/{JOBS_TSV}\" >&2\n"
    ));
    s.push_str("    exit 2\nfi\n");
    s.push_str("IFS=$'\\t' read -r index id seed plan dir <<<\"$line\"\n");
    s.push_str(&format!(
        "echo \"kcac sweep {}: array task $SLURM_ARRAY_TASK_ID of job ${{SLURM_ARRAY_JOB_ID:-?}} = job $id (seed $seed) on $(hostname), restart ${{SLURM_RESTART_COUNT:-0}}\"\n",
        m.sweep
    ));
    s.push_str("exec \"$KCACC\" run \"$plan\" --seed \"$seed\" --out \"$dir\" --resume\n");
    s
}

/// The collect step: `kcacc report` over every job that has results.
pub fn collect_script(cx: &ScriptContext<'_>) -> String {
    let m = cx.manifest;
    let dir = cx.dir;
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# kcacc sweep `{}`: the combined report of every job that has results.\n",
        m.sweep
    ));
    s.push_str(&format!(
        "# After the array: sbatch --dependency=afterany:<array job id> {dir}/{COLLECT_SCRIPT}\n"
    ));
    s.push_str("# (afterany: it runs even if some tasks failed, and lists those.) Also runs as a plain script.\n");
    s.push_str(&format!("#SBATCH --job-name=kcac-{}-collect\n", m.sweep));
    s.push_str(&format!("#SBATCH --chdir={dir}\n"));
    s.push_str(&format!(
        "#SBATCH --output={dir}/{LOGS_DIR}/collect_%j.out\n"
    ));
    if let Some(p) = &cx.options.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    s.push_str("#SBATCH --cpus-per-task=1\n");
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!("SWEEP_DIR={}\n", sh_quote(dir)));
    s.push_str(&format!("KCACC=\"${{KCACC:-{}}}\"\n", cx.kcacc));
    s.push_str("cd \"$SWEEP_DIR\"\n");
    s.push_str(
        "# Jobs that have not finished are listed; every grid point with results is reported\n",
    );
    s.push_str("# (one line per point, its seeds pooled; points/ links each point to its jobs).\n");
    s.push_str("unfinished=()\n");
    s.push_str("while IFS=$'\\t' read -r index id seed plan dir; do\n");
    s.push_str("    [ \"$index\" = index ] && continue\n");
    // A finished seed's events.jsonl has this line (`rundir::FINISHED_KIND`, written compactly).
    s.push_str(&format!(
        "    grep -q '\"event\":\"{FINISHED_KIND}\"' \"$dir/{SEED_DIR_PREFIX}$seed/{EVENTS_JSONL}\" 2>/dev/null || unfinished+=(\"#$index($id)\")\n"
    ));
    s.push_str(&format!("done <{JOBS_TSV}\n"));
    s.push_str("if [ ${#unfinished[@]} -gt 0 ]; then\n");
    s.push_str("    echo \"kcac sweep: ${#unfinished[@]} job(s) have not finished: ${unfinished[*]}\" >&2\nfi\n");
    s.push_str("points=()\n");
    s.push_str("while IFS=$'\\t' read -r index dir jobs; do\n");
    s.push_str("    [ \"$index\" = index ] && continue\n");
    s.push_str(&format!(
        "    if compgen -G \"$dir/{SEED_DIR_PREFIX}*/{EPISODES_CSV}\" >/dev/null; then points+=(\"$dir\"); fi\n",
    ));
    s.push_str(&format!("done <{POINTS_TSV}\n"));
    s.push_str("if [ ${#points[@]} -eq 0 ]; then\n");
    s.push_str("    echo \"kcac sweep: no job has results yet\" >&2\n    exit 1\nfi\n");
    s.push_str(&format!(
        "exec \"$KCACC\" report \"${{points[@]}}\" --out {REPORT_DIR}\n"
    ));
    s
}

/// Queue the array and then the collect step after it.
pub fn submit_script(cx: &ScriptContext<'_>) -> String {
    let m = cx.manifest;
    let n = m.jobs.len();
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# kcacc sweep `{}`: queue the {n}-task array, then the report after it.\n",
        m.sweep
    ));
    s.push_str("# Extra arguments go to the array's sbatch (e.g. --qos=...).\n");
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!("SWEEP_DIR={}\n", sh_quote(cx.dir)));
    s.push_str(&format!(
        "array=\"$(sbatch --parsable \"$@\" \"$SWEEP_DIR/{ARRAY_SCRIPT}\")\"\n"
    ));
    s.push_str("array=\"${array%%;*}\"\n");
    s.push_str(&format!(
        "collect=\"$(sbatch --parsable --dependency=afterany:\"$array\" \"$SWEEP_DIR/{COLLECT_SCRIPT}\")\"\n"
    ));
    s.push_str("collect=\"${collect%%;*}\"\n");
    s.push_str(&format!(
        "echo \"submitted array job $array ({n} task{}) and collect job $collect (runs after it)\"\n",
        plural(n)
    ));
    s.push_str("echo \"watch: squeue -j $array,$collect   logs: $SWEEP_DIR/logs/\"\n");
    s
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// `kcacc sweep --slurm DIR`: the options checked first (a typo must not leave a
/// half-written directory behind), then the jobs' plans and manifest, then the scripts.
pub fn write_sweep_slurm(
    exp: &super::Expansion,
    dir: &Path,
    kcacc: &Path,
    options: &SlurmOptions,
) -> Result<SlurmFiles, SlurmError> {
    options.validate().map_err(SlurmError::Option)?;
    let sweep_dir = SweepDir::new(dir);
    let manifest = sweep_dir.write(exp).map_err(SlurmError::Layout)?;
    write_slurm(&sweep_dir, &manifest, kcacc, options)
}

impl SlurmFiles {
    /// What was written and how to submit it, for people.
    pub fn instructions(&self) -> String {
        let root = self
            .array
            .parent()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        format!(
            "wrote {root}/: plans/, sweep.json, jobs.tsv, {ARRAY_SCRIPT}, {COLLECT_SCRIPT}, submit.sh\n\
             submit the array and the report after it:  {}\n\
             or by hand:  sbatch {}\n             \
             sbatch --dependency=afterany:<array job id> {}\n",
            self.submit.display(),
            self.array.display(),
            self.collect.display()
        )
    }
}

/// Write the array, collect and submit scripts into a sweep directory whose manifest is
/// already written. `dir` and `kcacc` are made absolute.
pub fn write_slurm(
    sweep_dir: &SweepDir,
    manifest: &Manifest,
    kcacc: &Path,
    options: &SlurmOptions,
) -> Result<SlurmFiles, SlurmError> {
    options.validate().map_err(SlurmError::Option)?;
    let root = std::path::absolute(sweep_dir.root()).map_err(|e| {
        SlurmError::Layout(LayoutError {
            action: "resolve".into(),
            path: sweep_dir.root().to_path_buf(),
            message: e.to_string(),
        })
    })?;
    let dir = check_path("the sweep directory", &root).map_err(SlurmError::Option)?;
    let kcacc_abs = std::path::absolute(kcacc).unwrap_or_else(|_| kcacc.to_path_buf());
    let kcacc = check_path("the kcacc binary", &kcacc_abs).map_err(SlurmError::Option)?;
    let cx = ScriptContext {
        manifest,
        dir: &dir,
        kcacc: &kcacc,
        options,
    };
    let files = SlurmFiles {
        array: root.join(ARRAY_SCRIPT),
        collect: root.join(COLLECT_SCRIPT),
        submit: root.join(SUBMIT_SCRIPT),
        tasks: manifest.jobs.len(),
    };
    for (path, text) in [
        (&files.array, array_script(&cx)),
        (&files.collect, collect_script(&cx)),
        (&files.submit, submit_script(&cx)),
    ] {
        write_if_changed(path, text.as_bytes()).map_err(SlurmError::Layout)?;
        make_executable(path).map_err(SlurmError::Layout)?;
    }
    Ok(files)
}

fn make_executable(path: &Path) -> Result<(), LayoutError> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let perm = std::fs::Permissions::from_mode(0o755);
        std::fs::set_permissions(path, perm).map_err(|e| LayoutError {
            action: "make executable".into(),
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    }
    #[cfg(not(unix))]
    let _ = path;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slurm_time_formats() {
        for ok in [
            "30",
            "30:00",
            "1:00:00",
            "2-0",
            "2-12:00",
            "2-12:00:00",
            "infinite",
        ] {
            assert!(valid_time(ok), "{ok}");
        }
        for no in ["", "1h", "1:2:3:4", "a-1", "-1", "1-", "1:00 ", "2-1:2:3:4"] {
            assert!(!valid_time(no), "{no}");
        }
    }

    #[test]
    fn options_are_checked_before_anything_is_written() {
        let ok = SlurmOptions {
            partition: Some("gpu".into()),
            time: Some("4:00:00".into()),
            cpus_per_task: Some(2),
            gpus: Some("a100:1".into()),
            mem: Some("16G".into()),
            max_parallel: Some(8),
        };
        assert!(ok.validate().is_ok());
        let cases = [
            SlurmOptions {
                partition: Some("gpu\n#SBATCH --x".into()),
                ..Default::default()
            },
            SlurmOptions {
                time: Some("4h".into()),
                ..Default::default()
            },
            SlurmOptions {
                cpus_per_task: Some(0),
                ..Default::default()
            },
            SlurmOptions {
                gpus: Some("one".into()),
                ..Default::default()
            },
            SlurmOptions {
                mem: Some("16GB".into()),
                ..Default::default()
            },
            SlurmOptions {
                max_parallel: Some(0),
                ..Default::default()
            },
        ];
        for c in cases {
            assert!(c.validate().is_err(), "{c:?}");
        }
    }

    #[test]
    fn paths_slurm_would_misread_are_refused() {
        assert!(check_path("d", Path::new("/tmp/a b")).is_err());
        assert!(check_path("d", Path::new("/tmp/100%")).is_err());
        assert_eq!(
            check_path("d", Path::new("/tmp/ok-dir_1")).unwrap(),
            "/tmp/ok-dir_1"
        );
    }
}
