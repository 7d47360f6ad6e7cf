//! A plan for Slurm, as a bash script that submits it (`bash submit.sh`, or `brume farm plan
//! --submit`): `sbatch` job arrays with a task per frame × tile × part (`--array=0-N%THROTTLE`,
//! at most [`MAX_ARRAY`] tasks per array, a log per task, each command retried on failure), then
//! one merge job per frame with `--dependency=afterok:` on all of that frame's array tasks. It prints
//! each job id (`render array N: JOBID`, `merge-NAME: JOBID`).
//!
//! Options: `--partition`, `--time` (per task), `--cpus-per-task` (also each render's
//! `--threads`), `--mem`, `--throttle` (array tasks running at once), `--retries` (extra
//! attempts of a failed task, default 2, at most [`MAX_RETRIES`]).
//!
//! Every value is a [`shell_quote`]d word and every comment a [`comment`] line (see [`super`]'s
//! quoting rules); the lines that print job ids print the values as quoted words too. Log paths
//! are sbatch filename patterns: a `%` in them is written `%%`, and a backslash (which turns
//! sbatch's `%A_%a` off, so every task would write one log) is refused.

use super::{check_no_control, comment, shell_command, shell_quote, Plan, Task, TaskKind};
use crate::{Error, Result};

/// The most tasks one job array holds (Slurm's default `MaxArraySize` is 1001: indices 0–1000).
pub const MAX_ARRAY: usize = 1000;

/// The most extra attempts of a failed task (`--retries`).
pub const MAX_RETRIES: u32 = 100;

/// Slurm resources and behaviour.
#[derive(Clone, Debug, Default)]
pub struct SlurmOptions {
    pub partition: Option<String>,
    /// Time limit per task (`sbatch --time`, e.g. `1:00:00`).
    pub time: Option<String>,
    pub cpus_per_task: Option<u32>,
    /// Memory per task (`sbatch --mem`, e.g. `8G`).
    pub mem: Option<String>,
    /// The most array tasks running at once (`--array=…%N`).
    pub throttle: Option<u32>,
    /// Extra attempts of a failed task (on whichever node runs it).
    pub retries: u32,
    /// The job name prefix.
    pub job_name: String,
}

/// The `sbatch` options shared by the render arrays and the merges.
fn resources(o: &SlurmOptions) -> String {
    let mut s = String::new();
    for (flag, v) in [
        ("--partition", o.partition.clone()),
        ("--time", o.time.clone()),
        ("--cpus-per-task", o.cpus_per_task.map(|c| c.to_string())),
        ("--mem", o.mem.clone()),
    ] {
        if let Some(v) = v {
            s += &format!(" {flag}={}", shell_quote(&v));
        }
    }
    s
}

/// The retry helper every job script starts with (`attempts` = 1 + retries).
fn retry_fn(attempts: u32) -> String {
    format!(
        "retry() {{\n  for attempt in $(seq 1 {attempts}); do\n    \"$@\" && return 0\n    \
         echo \"brume task: attempt $attempt of {attempts} failed on $(hostname)\" >&2\n    \
         [ \"$attempt\" -lt {attempts} ] && sleep 5\n  done\n  return 1\n}}\n"
    )
}

/// `path` as an sbatch `--output` filename pattern, as one shell word: `%` is written `%%`
/// (the pattern's `%A`, `%a`, `%j` come from `pattern`, appended after).
fn log_pattern(path: &str, pattern: &str) -> String {
    shell_quote(&format!("{}{pattern}", path.replace('%', "%%")))
}

/// One job array's submission: tasks `chunk`, array number `k`.
fn array(k: usize, chunk: &[&Task], o: &SlurmOptions, logs: &str, attempts: u32) -> String {
    let throttle = o.throttle.map(|t| format!("%{t}")).unwrap_or_default();
    let mut s = format!(
        "render_job_{k}=$(sbatch --parsable --job-name={} --array=0-{}{throttle} --output={}{} <<'BRUME_RENDER'\n",
        shell_quote(&format!("{}-render", o.job_name)),
        chunk.len() - 1,
        log_pattern(&format!("{logs}/render-"), "%A_%a.log"),
        resources(o)
    );
    s += "#!/usr/bin/env bash\nset -uo pipefail\n";
    s += &retry_fn(attempts);
    s += "case \"$SLURM_ARRAY_TASK_ID\" in\n";
    for (i, t) in chunk.iter().enumerate() {
        s += &format!(
            "  {i}) {}    retry {} ;;\n",
            comment(&t.id),
            shell_command(&t.command)
        );
    }
    s += "  *) echo \"no task $SLURM_ARRAY_TASK_ID in this plan\" >&2; exit 2 ;;\nesac\n";
    s += &format!("BRUME_RENDER\n)\nrender_job_{k}=${{render_job_{k}%%;*}}\n");
    // The values as quoted words beside the job id's expansions.
    s += &format!(
        "printf '%s\\n' \"render array {k}: ${{render_job_{k}}} ({} tasks, logs \"{}\"${{render_job_{k}}}_N.log)\"\n",
        chunk.len(),
        shell_quote(&format!("{logs}/render-"))
    );
    s
}

/// Refuse what would break the script or sbatch (see the module header).
fn check(plan: &Plan, o: &SlurmOptions) -> Result<u32> {
    if o.retries > MAX_RETRIES {
        return Err(Error::Invalid(format!(
            "--retries {}: at most {MAX_RETRIES} extra attempts of a failed task",
            o.retries
        )));
    }
    if o.throttle == Some(0) {
        return Err(Error::Invalid(
            "--throttle 0: at least 1 render task must run at once (leave --throttle out for \
             no limit)"
                .into(),
        ));
    }
    for (what, v) in [
        ("--partition", &o.partition),
        ("--time", &o.time),
        ("--mem", &o.mem),
    ] {
        if let Some(v) = v {
            check_no_control(what, v)?;
        }
    }
    check_no_control("the job name", &o.job_name)?;
    if plan.out_dir.contains('\\') {
        return Err(Error::Invalid(format!(
            "--out-dir {:?} contains a backslash, which turns off sbatch's log file patterns \
             (every task would write the same log): choose another folder",
            plan.out_dir
        )));
    }
    if let Some(t) = plan.tasks.iter().find(|t| t.id.contains('\\')) {
        return Err(Error::Invalid(format!(
            "task {:?} contains a backslash, which turns off sbatch's log file patterns",
            t.id
        )));
    }
    Ok(o.retries + 1)
}

/// The submission script.
pub fn write(plan: &Plan, o: &SlurmOptions) -> Result<String> {
    let attempts = check(plan, o)?;
    let renders: Vec<&Task> = plan
        .tasks
        .iter()
        .filter(|t| t.kind == TaskKind::Render)
        .collect();
    let logs = format!("{}/logs", plan.out_dir);
    let mut s = String::from("#!/usr/bin/env bash\n");
    s += &comment(&format!(
        "brume farm plan (Slurm): {} render tasks and {} merges for {}.",
        renders.len(),
        plan.tasks.len() - renders.len(),
        plan.scene
    ));
    for a in &plan.assumptions {
        s += &comment(&format!("Assumes: {a}."));
    }
    s += "# Run this script to submit (it calls sbatch and prints the job ids); cancel with\n";
    s += "# scancel on the printed ids. A frame's merge runs once all its parts succeeded.\n";
    s += "set -euo pipefail\n";
    s += &format!(
        "mkdir -p {} {} {}\n",
        shell_quote(&logs),
        shell_quote(&format!("{}/parts", plan.out_dir)),
        shell_quote(&format!("{}/frames", plan.out_dir))
    );
    for (k, chunk) in renders.chunks(MAX_ARRAY).enumerate() {
        s += &array(k, chunk, o, &logs, attempts);
    }
    for t in plan.tasks.iter().filter(|t| t.kind == TaskKind::Merge) {
        let deps: Vec<String> = t
            .depends_on
            .iter()
            .filter_map(|d| renders.iter().position(|r| &r.id == d))
            .map(|i| format!("${{render_job_{}}}_{}", i / MAX_ARRAY, i % MAX_ARRAY))
            .collect();
        s += &format!(
            "merge_job=$(sbatch --parsable --job-name={} --dependency=afterok:{} --kill-on-invalid-dep=yes --output={}{} <<'BRUME_MERGE'\n",
            shell_quote(&format!("{}-merge", o.job_name)),
            deps.join(":"),
            log_pattern(&format!("{logs}/{}-", t.id), "%j.log"),
            resources(o)
        );
        s += "#!/usr/bin/env bash\nset -uo pipefail\n";
        s += &retry_fn(attempts);
        s += &format!("retry {}\nBRUME_MERGE\n)\n", shell_command(&t.command));
        s += &format!(
            "printf '%s\\n' {}\"${{merge_job%%;*}}\"\n",
            shell_quote(&format!("{}: ", t.id))
        );
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::super::{plan, PlanOptions};
    use super::*;

    #[test]
    fn arrays_are_chunked_and_merges_depend_on_their_parts() {
        let opts = PlanOptions {
            scene: "/s/scene.toml".into(),
            name: "smoke".into(),
            frames: Some((1..=501).collect()),
            split: 2,
            spp: 8,
            out_dir: "/s/farm".into(),
            brume: "/s/brume".into(),
            ..Default::default()
        };
        let p = plan(&opts, &[]).unwrap();
        let text = write(
            &p,
            &SlurmOptions {
                throttle: Some(3),
                partition: Some("gpu".into()),
                job_name: "b".into(),
                ..Default::default()
            },
        )
        .unwrap();
        // 1002 tasks: arrays of 1000 and 2.
        assert!(text.contains("--array=0-999%3"), "{text}");
        assert!(text.contains("--array=0-1%3"));
        assert!(text.contains("--partition=gpu"));
        // Frame 501's parts are tasks 1000 and 1001: the second array's 0 and 1.
        assert!(text.contains("--dependency=afterok:${render_job_1}_0:${render_job_1}_1 "));
        assert!(text.contains("--dependency=afterok:${render_job_0}_0:${render_job_0}_1 "));
        assert_eq!(text.matches("merge_job=$(sbatch").count(), 501);
    }
}
