//! A plan as a shell script that runs every task in sequence on one machine (each frame's parts,
//! then its merge), stopping at the first failure.

//!
//! Every value is a [`shell_quote`]d word and every comment a [`comment`] line (see
//! [`super`]'s quoting rules).

use super::{comment, shell_command, shell_quote, Plan};

/// The script.
pub fn write(plan: &Plan) -> String {
    let mut s = String::from("#!/usr/bin/env bash\n");
    s += &comment(&format!(
        "brume farm plan (shell): {} tasks for {}, run in sequence.",
        plan.tasks.len(),
        plan.scene
    ));
    for a in &plan.assumptions {
        s += &comment(&format!("Assumes: {a}."));
    }
    s += "set -euo pipefail\n";
    s += &format!(
        "mkdir -p {} {}\n",
        shell_quote(&format!("{}/parts", plan.out_dir)),
        shell_quote(&format!("{}/frames", plan.out_dir))
    );
    for t in &plan.tasks {
        s += &format!(
            "echo {}\n{}\n",
            shell_quote(&t.id),
            shell_command(&t.command)
        );
    }
    s
}
