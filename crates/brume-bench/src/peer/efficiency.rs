//! The efficiency measurement shared by both peers: brume and a peer renderer on the same scene,
//! in one run, each against its own high-spp reference.
//!
//! Method (also printed in the section):
//! - References: brume at `reference_spp` (its per-pixel variance of the mean from its samples);
//!   the peer at `reference_spp / 2` with two seeds (their mean, variance (a₁ − a₂)²/4). The two
//!   references are compared ([`super::agreement`]): per-channel mean difference over its
//!   standard error, and the z-score of the squared pixel difference. Efficiency is only
//!   meaningful where they agree (both unbiased, converging to one image).
//! - Ladder: at each spp, brume (uniform sampling, unbiased defaults) and the peer with fresh
//!   seeds, one after the other so both see the same machine load. MSE = mean over pixels and
//!   channels of (image − own reference)² less the reference's own variance: an unbiased
//!   estimate of the image's variance, i.e. its MSE against the true image once the renderer is
//!   unbiased. Efficiency 1/(MSE·seconds); the ratio brume ÷ peer.
//! - The headline ratio is the top rung's (the longest renders, the least timing noise). That
//!   rung is rendered `top_repeats` times by each renderer, alternately, with fresh seeds: its
//!   MSE is the mean of theirs, its seconds the fastest, since the machine's other load only
//!   ever adds time (on the shared two-core machines one render of a renderer took up to twice
//!   another's at the same settings).
//! - Adaptive: brume `--adaptive` at the top rung's spp (the same sample budget), its MSE against
//!   brume's uniform reference, so its (small) bias counts; reported apart from the unbiased
//!   ratio.

use super::{agreement, mse_against, Agreement, BrumeRun, Image};
use brume::{Error, Result};
use std::fmt::Write as _;

/// Sample counts of one scene's measurement.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub reference_spp: u32,
    pub ladder: Vec<u32>,
    pub adaptive: bool,
    /// Renders per renderer at the top rung (at least 1), alternating, each with its own seed:
    /// the rung's MSE is their mean, its seconds the fastest (see the module docs).
    pub top_repeats: u32,
}

/// One render: its spp, seconds (as the section counts them) and MSE against its reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rung {
    pub spp: u32,
    pub seconds: f64,
    pub mse: f64,
}

impl Rung {
    /// 1/(MSE·seconds).
    pub fn efficiency(&self) -> f64 {
        1.0 / (self.mse * self.seconds).max(1e-300)
    }
}

/// A finished measurement of brume against one peer on one scene.
#[derive(Clone, Debug)]
pub struct Measurement {
    pub scene: String,
    pub resolution: [u32; 2],
    pub reference_spp: u32,
    pub agreement: Agreement,
    /// (brume, peer) per spp.
    pub rungs: Vec<(Rung, Rung)>,
    /// brume `--adaptive` at the top rung's spp.
    pub adaptive: Option<Rung>,
    /// A sentence for the section (start-up, load times).
    pub note: String,
}

impl Measurement {
    /// brume ÷ peer efficiency at the top rung.
    pub fn ratio(&self) -> Option<f64> {
        self.rungs
            .last()
            .map(|(b, p)| b.efficiency() / p.efficiency())
    }

    /// brume adaptive ÷ peer (uniform, its only mode) at the top rung.
    pub fn adaptive_ratio(&self) -> Option<f64> {
        let (_, p) = self.rungs.last()?;
        Some(self.adaptive?.efficiency() / p.efficiency())
    }
}

/// Measure. `brume(spp, seed, adaptive)` renders brume; `peer(spp, seed)` renders the peer and
/// returns its image and the seconds to count.
pub fn measure(
    scene: &str,
    plan: &Plan,
    mut brume: impl FnMut(u32, u64, bool) -> Result<BrumeRun>,
    mut peer: impl FnMut(u32, u64) -> Result<(Image, f64)>,
) -> Result<Measurement> {
    let b = brume(plan.reference_spp, 1, false)?;
    let half = (plan.reference_spp / 2).max(1);
    let (p1, _) = peer(half, 1)?;
    let (p2, _) = peer(half, 2)?;
    p1.check_size(&b.mean, scene)?;
    p2.check_size(&b.mean, scene)?;
    if !(b.mean.is_finite() && p1.is_finite() && p2.is_finite()) {
        return Err(Error::Invalid(format!("{scene}: non-finite pixels")));
    }
    let pm = p1.zip(&p2, |a, c| 0.5 * (a + c));
    let pv = p1.zip(&p2, |a, c| 0.25 * (a - c) * (a - c));
    let agreement = agreement(&b.mean, &b.var, &pm, &pv);
    let mut rungs = Vec::new();
    for (k, &spp) in plan.ladder.iter().enumerate() {
        let top = k + 1 == plan.ladder.len();
        let repeats = if top { plan.top_repeats.max(1) } else { 1 };
        let mut pair: Option<(Rung, Rung)> = None;
        for r in 0..repeats {
            let seed = 100 + k as u64 + 1000 * r as u64;
            let bs = brume(spp, seed, false)?;
            let (pi, ps) = peer(spp, seed)?;
            pi.check_size(&b.mean, scene)?;
            let this = (
                Rung {
                    spp,
                    seconds: bs.seconds,
                    mse: mse_against(&bs.mean, &b.mean, &b.var),
                },
                Rung {
                    spp,
                    seconds: ps,
                    mse: mse_against(&pi, &pm, &pv),
                },
            );
            // Sums of MSE (divided below), minima of seconds.
            pair = Some(match pair {
                None => this,
                Some((pb, pp)) => (
                    Rung {
                        spp,
                        seconds: pb.seconds.min(this.0.seconds),
                        mse: pb.mse + this.0.mse,
                    },
                    Rung {
                        spp,
                        seconds: pp.seconds.min(this.1.seconds),
                        mse: pp.mse + this.1.mse,
                    },
                ),
            });
        }
        if let Some((mut pb, mut pp)) = pair {
            pb.mse /= repeats as f64;
            pp.mse /= repeats as f64;
            rungs.push((pb, pp));
        }
    }
    let adaptive = match (plan.adaptive, plan.ladder.last()) {
        (true, Some(&spp)) => {
            let a = brume(spp, 200, true)?;
            Some(Rung {
                spp,
                seconds: a.seconds,
                mse: mse_against(&a.mean, &b.mean, &b.var),
            })
        }
        _ => None,
    };
    Ok(Measurement {
        scene: scene.to_string(),
        resolution: [b.mean.width, b.mean.height],
        reference_spp: plan.reference_spp,
        agreement,
        rungs,
        adaptive,
        note: String::new(),
    })
}

/// The method paragraph.
pub fn method(peer: &str, quick: bool) -> String {
    let top = if quick {
        "top rung".to_string()
    } else {
        "top rung, which each renderer renders three times, alternately, with fresh seeds: \
         its MSE is their mean, its seconds the fastest (the machine's other load only adds \
         time)"
            .to_string()
    };
    format!(
        "Method: one run; brume's reference at the listed spp, {peer}'s at half that with two \
         seeds (their mean, per-pixel variance (a₁ − a₂)²/4). Agreement of the references: \
         mean ratio brume ÷ peer per channel, the mean difference ÷ its standard error \
         (z R, G, B) and the z-score of the squared pixel difference (z px); |z| ≤ 5 is agreement within noise. Ladder: both \
         renderers at each spp with fresh seeds, brume uniform (unbiased defaults); MSE against \
         the renderer's *own* reference less that reference's variance (an unbiased estimate \
         of its variance); efficiency 1/(MSE·s); the ratio is brume ÷ {peer}, headline at the \
         {top}. brume `--adaptive` (slightly biased; its MSE is against brume's uniform \
         reference, so the bias counts) at the top rung's spp, reported apart.\n"
    )
}

/// The section's tables for `ms`.
pub fn tables(peer: &str, ms: &[Measurement], md: &mut String) {
    let _ = writeln!(
        md,
        "| scene | pixels | reference spp brume / {peer} | mean ratio R, G, B | z R, G, B | z px | ratio brume/{peer} | adaptive brume/{peer} |"
    );
    let _ = writeln!(md, "| --- | --- | --- | --- | --- | --- | --- | --- |");
    for m in ms {
        let a = &m.agreement;
        let fmt = |r: Option<f64>| r.map_or("–".to_string(), |r| format!("**{r:.2}**"));
        let _ = writeln!(
            md,
            "| {} | {}×{} | {} / 2×{} | {:.4}, {:.4}, {:.4} | {:+.1}, {:+.1}, {:+.1} | {:+.1} | {} | {} |",
            m.scene,
            m.resolution[0],
            m.resolution[1],
            m.reference_spp,
            (m.reference_spp / 2).max(1),
            a.mean_ratio[0],
            a.mean_ratio[1],
            a.mean_ratio[2],
            a.mean_z[0],
            a.mean_z[1],
            a.mean_z[2],
            a.z(),
            fmt(m.ratio()),
            fmt(m.adaptive_ratio()),
        );
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "| scene | spp | brume s | brume MSE | {peer} s | {peer} MSE | brume 1/(MSE·s) | {peer} 1/(MSE·s) | brume/{peer} |"
    );
    let _ = writeln!(
        md,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for m in ms {
        for (b, p) in &m.rungs {
            let _ = writeln!(
                md,
                "| {} | {} | {:.3} | {:.3e} | {:.3} | {:.3e} | {:.3e} | {:.3e} | {:.2} |",
                m.scene,
                b.spp,
                b.seconds,
                b.mse,
                p.seconds,
                p.mse,
                b.efficiency(),
                p.efficiency(),
                b.efficiency() / p.efficiency()
            );
        }
        if let (Some(a), Some((_, p))) = (m.adaptive, m.rungs.last()) {
            let _ = writeln!(
                md,
                "| {} | {} adaptive | {:.3} | {:.3e} | {:.3} | {:.3e} | {:.3e} | {:.3e} | {:.2} |",
                m.scene,
                a.spp,
                a.seconds,
                a.mse,
                p.seconds,
                p.mse,
                a.efficiency(),
                p.efficiency(),
                a.efficiency() / p.efficiency()
            );
        }
    }
    for m in ms {
        if !m.note.is_empty() {
            let _ = writeln!(md, "\n{}: {}", m.scene, m.note);
        }
    }
    let _ = writeln!(md);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(w: u32, h: u32, v: f64) -> Image {
        let mut i = Image::new(w, h);
        i.rgb.iter_mut().for_each(|p| *p = [v; 3]);
        i
    }

    /// Synthetic renderers with known variance c/spp and cost t·spp: the measured ratio is
    /// (c_p·t_p)/(c_b·t_b) up to the noise of the synthetic images.
    #[test]
    fn ratio_of_synthetic_renderers() {
        use brume::sampler::{mix64, Sampler};
        let (w, h) = (64, 64);
        let noisy = |spp: u32, seed: u64, c: f64| {
            let mut s = Sampler::from_seed(mix64(seed));
            let sd = (c / spp as f64).sqrt();
            let mut i = flat(w, h, 1.0);
            for p in &mut i.rgb {
                for v in p.iter_mut() {
                    // Uniform noise of variance sd²: width sd·√12.
                    *v += sd * 12f64.sqrt() * (s.next_f64() - 0.5);
                }
            }
            i
        };
        let plan = Plan {
            reference_spp: 4096,
            ladder: vec![4, 16],
            adaptive: false,
            top_repeats: 3,
        };
        let m = measure(
            "synthetic",
            &plan,
            |spp, seed, _| {
                let mean = noisy(spp, seed, 1.0);
                Ok(BrumeRun {
                    mean,
                    var: flat(w, h, 1.0 / spp as f64),
                    seconds: 0.001 * spp as f64,
                })
            },
            |spp, seed| Ok((noisy(spp, seed + 7, 2.0), 0.003 * spp as f64)),
        )
        .unwrap();
        let r = m.ratio().unwrap();
        // Expected 6; the MSE of 64² × 3 values is known to about 2·sqrt(2/12288) ≈ 2.6 %
        // per renderer.
        assert!((r / 6.0 - 1.0).abs() < 0.1, "ratio {r}");
        assert!(m.agreement.z().abs() < 5.0);
        assert!(m.adaptive_ratio().is_none());
    }
}
