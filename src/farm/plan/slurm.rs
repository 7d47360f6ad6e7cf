//! A plan for Slurm, as a bash script that submits it (`bash plan.sh`, or `brume farm plan
//! --submit`): one `sbatch` job array with a task per frame × part (`--array=0-N%THROTTLE`, a
//! log per task, each command retried), then one merge job per frame with
//! `--dependency=afterok:` on that frame's array tasks. It prints each job id.

use super::{shell_command, shell_quote, Plan, TaskKind};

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

/// The `sbatch` options shared by the render array and the merges.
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
         echo \"attempt $attempt of {n} failed on $(hostname)\" >&2\n    \
         [ \"$attempt\" -lt {n} ] && sleep 5\n  done\n  return 1\n}}\n",
        n = retries + 1
    )
}

/// The submission script.
pub fn write(plan: &Plan, o: &SlurmOptions) -> String {
    let renders: Vec<_> = plan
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
    s += "# Run this script to submit (it calls sbatch and prints the job ids).\n";
    s += "set -euo pipefail\n";
    s += &format!(
        "mkdir -p {} {} {}\n",
        shell_quote(&logs),
        shell_quote(&format!("{}/parts", plan.out_dir)),
        shell_quote(&format!("{}/frames", plan.out_dir))
    );
    let throttle = o.throttle.map(|t| format!("%{t}")).unwrap_or_default();
    s += &format!(
        "render_job=$(sbatch --parsable --job-name={} --array=0-{}{throttle} --output={}{} <<'BRUME_RENDER'\n",
        shell_quote(&format!("{}-render", o.job_name)),
        renders.len().saturating_sub(1),
        shell_quote(&format!("{logs}/render-%A_%a.log")),
        resources(o)
    );
    s += "#!/usr/bin/env bash\nset -uo pipefail\n";
    s += &retry_fn(o.retries);
    s += "case \"$SLURM_ARRAY_TASK_ID\" in\n";
    for (i, t) in renders.iter().enumerate() {
        s += &format!("  {i}) retry {} ;;\n", shell_command(&t.command));
    }
    s += "  *) echo \"no task $SLURM_ARRAY_TASK_ID in this plan\" >&2; exit 2 ;;\nesac\n";
    s += "BRUME_RENDER\n)\nrender_job=${render_job%%;*}\n";
    s += &format!(
        "echo \"render array: $render_job ({} tasks)\"\n",
        renders.len()
    );
    for t in plan.tasks.iter().filter(|t| t.kind == TaskKind::Merge) {
        let deps: Vec<String> = t
            .depends_on
            .iter()
            .filter_map(|d| renders.iter().position(|r| &r.id == d))
            .map(|i| format!("${{render_job}}_{i}"))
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
