//! A plan as JSON, for any farm manager (Deadline, OpenCue, Tractor, Flamenco, …): the scene,
//! frames, split, spp, seed, the plan's assumptions, and the tasks — id, kind (`render` or
//! `merge`), frame, command (one argument per element), inputs, outputs and `depends_on` (task
//! ids that must succeed first).

use super::Plan;

/// The plan as pretty-printed JSON.
pub fn write(plan: &Plan) -> String {
    serde_json::to_string_pretty(plan).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}
