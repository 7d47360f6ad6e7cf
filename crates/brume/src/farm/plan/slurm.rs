//! A plan for Slurm, as a bash script that submits it (`bash submit.sh`, or `brume farm plan
//! --submit`): `sbatch` job arrays with a task per frame × tile × part (`--array=0-N%THROTTLE`,
//! at most [`MAX_ARRAY`] tasks per array, a log per task, each command retried on failure), then
//! one merge job per frame with `--dependency=afterok:` on all of that frame's array tasks. It prints
//! each job id (`render array N: JOBID`, `merge-NAME: JOBID`).
//!
//! Options: `--partition`, `--time` (per task), `--cpus-per-task` (also each render's
//! `--threads`), `--mem`, `--throttle` (array tasks running at once), `--retries` (extra
//! attempts of a failed task, default 2).

use super::{shell_command, shell_quote, Plan, Task, TaskKind};

/// The most tasks one job array holds (Slurm's default `MaxArraySize` is 1001: indices 0–1000).
pub const MAX_ARRAY: usize = 1000;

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

/// The retry helper every job script starts with.
fn retry_fn(retries: u32) -> String {
    format!(
        "retry() {{\n  for attempt in $(seq 1 {n}); do\n    \"$@\" && return 0\n    \
         echo \"brume task: attempt $attempt of {n} failed on $(hostname)\" >&2\n    \
         [ \"$attempt\" -lt {n} ] && sleep 5\n  done\n  return 1\n}}\n",
        n = retries + 1
    )
}

/// One job array's submission: tasks `chunk`, array number `k`.
fn array(k: usize, chunk: &[&Task], o: &SlurmOptions, logs: &str) -> String {
    let throttle = o.throttle.map(|t| format!("%{t}")).unwrap_or_default();
    let mut s = format!(
        "render_job_{k}=$(sbatch --parsable --job-name={} --array=0-{}{throttle} --output={}{} <<'BRUME_RENDER'\n",
        shell_quote(&format!("{}-render", o.job_name)),
        chunk.len() - 1,
        shell_quote(&format!("{logs}/render-%A_%a.log")),
        resources(o)
    );
    s += "#!/usr/bin/env bash\nset -uo pipefail\n";
    s += &retry_fn(o.retries);
    s += "case \"$SLURM_ARRAY_TASK_ID\" in\n";
    for (i, t) in chunk.iter().enumerate() {
        s += &format!(
            "  {i}) # {}\n    retry {} ;;\n",
            t.id,
            shell_command(&t.command)
        );
    }
    s += "  *) echo \"no task $SLURM_ARRAY_TASK_ID in this plan\" >&2; exit 2 ;;\nesac\n";
    s += &format!("BRUME_RENDER\n)\nrender_job_{k}=${{render_job_{k}%%;*}}\n");
    s += &format!(
        "echo \"render array {k}: $render_job_{k} ({} tasks, logs {logs}/render-${{render_job_{k}}}_N.log)\"\n",
        chunk.len()
    );
    s
}

/// The submission script.
pub fn write(plan: &Plan, o: &SlurmOptions) -> String {
    let renders: Vec<&Task> = plan
        .tasks
        .iter()
        .filter(|t| t.kind == TaskKind::Render)
        .collect();
    let logs = format!("{}/logs", plan.out_dir);
    let mut s = String::from("#!/usr/bin/env bash\n");
    s += &format!(
        "# brume farm plan (Slurm): {} render tasks and {} merges for {}.\n",
        renders.len(),
        plan.tasks.len() - renders.len(),
        plan.scene
    );
    for a in &plan.assumptions {
        s += &format!("# Assumes: {a}.\n");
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
        s += &array(k, chunk, o, &logs);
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
            shell_quote(&format!("{logs}/{}-%j.log", t.id)),
            resources(o)
        );
        s += "#!/usr/bin/env bash\nset -uo pipefail\n";
        s += &retry_fn(o.retries);
        s += &format!("retry {}\nBRUME_MERGE\n)\n", shell_command(&t.command));
        s += &format!("echo \"{}: ${{merge_job%%;*}}\"\n", t.id);
    }
    s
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
        );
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
