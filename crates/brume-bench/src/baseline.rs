//! The committed baseline (`benches/baseline.json`) and the comparison with it.
//!
//! An entry per scene, study and setting (key `scene/study/setting`) holds the top-of-ladder
//! samples per second and efficiency 1/(MSE·s), and the lookups per sample. `--compare` prints
//! current/baseline ratios: below 1 is a regression of speed or efficiency (lookups per sample
//! are machine-independent; their ratio above 1 means more work per sample).

use super::SceneResult;
use brume::{Error, Result};
use std::collections::BTreeMap;
use std::path::Path;

/// One baseline number set.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    pub samples_per_second: f64,
    pub efficiency: f64,
    pub lookups_per_sample: f64,
}

/// A whole baseline. Unknown keys are refused (a misspelt key would otherwise be dropped
/// silently).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// `full` or `quick`: ratios are only meaningful between runs of the same profile.
    pub profile: String,
    pub entries: BTreeMap<String, Entry>,
}

/// The baseline of a run.
pub fn from_results(profile: &str, scenes: &[SceneResult]) -> Baseline {
    let mut entries = BTreeMap::new();
    for s in scenes {
        for series in &s.series {
            let p = series.last();
            entries.insert(
                format!("{}/{}/{}", s.name, series.study.name(), series.label),
                Entry {
                    samples_per_second: p.samples_per_second(),
                    efficiency: p.efficiency(),
                    lookups_per_sample: p.lookups_per_sample,
                },
            );
        }
    }
    Baseline {
        profile: profile.to_string(),
        entries,
    }
}

pub fn read(path: &Path) -> Result<Baseline> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text)
        .map_err(|e| Error::Invalid(format!("{}: not a brume baseline: {e}", path.display())))
}

pub fn write(path: &Path, b: &Baseline) -> Result<()> {
    let text = serde_json::to_string_pretty(b)
        .map_err(|e| Error::Invalid(format!("cannot encode the baseline: {e}")))?;
    brume::film::write_atomically(path, |tmp| {
        std::fs::write(tmp, format!("{text}\n")).map_err(|e| Error::io(tmp, e))
    })
}

/// Current/baseline ratios of one key.
#[derive(Clone, Debug, PartialEq)]
pub struct Ratio {
    pub key: String,
    pub samples_per_second: f64,
    pub efficiency: f64,
    pub lookups_per_sample: f64,
}

fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 && a.is_finite() && b.is_finite() {
        a / b
    } else {
        f64::NAN
    }
}

/// Ratios for every key present in both; keys only in one are listed in the second result.
pub fn compare(current: &Baseline, baseline: &Baseline) -> (Vec<Ratio>, Vec<String>) {
    let mut out = Vec::new();
    let mut missing = Vec::new();
    for (k, c) in &current.entries {
        match baseline.entries.get(k) {
            Some(b) => out.push(Ratio {
                key: k.clone(),
                samples_per_second: ratio(c.samples_per_second, b.samples_per_second),
                efficiency: ratio(c.efficiency, b.efficiency),
                lookups_per_sample: ratio(c.lookups_per_sample, b.lookups_per_sample),
            }),
            None => missing.push(format!("{k} (not in the baseline)")),
        }
    }
    for k in baseline.entries.keys() {
        if !current.entries.contains_key(k) {
            missing.push(format!("{k} (not in this run)"));
        }
    }
    (out, missing)
}

/// The ratios as a Markdown table (with a warning line when the profiles differ).
pub fn format(
    current: &Baseline,
    baseline: &Baseline,
    ratios: &[Ratio],
    missing: &[String],
) -> String {
    let mut s = String::new();
    if current.profile != baseline.profile {
        s.push_str(&format!(
            "Warning: this run's profile is `{}` but the baseline's is `{}`; the ratios compare \
             different resolutions and sample counts.\n\n",
            current.profile, baseline.profile
        ));
    }
    s.push_str(
        "| scene/study/setting | samples/s ratio | efficiency ratio | lookups/sample ratio |\n",
    );
    s.push_str("| --- | ---: | ---: | ---: |\n");
    for r in ratios {
        s.push_str(&format!(
            "| {} | {:.3} | {:.3} | {:.3} |\n",
            r.key, r.samples_per_second, r.efficiency, r.lookups_per_sample
        ));
    }
    if !missing.is_empty() {
        s.push('\n');
        for m in missing {
            s.push_str(&format!("- {m}\n"));
        }
    }
    s
}
