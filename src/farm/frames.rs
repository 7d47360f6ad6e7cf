//! Frame ranges for farm plans: `7`, `1-240`, `1-240x4` (every 4th frame), and comma-separated
//! lists of those (`1-10,20,30-40x5`). A stand-in with one entry point, [`parse_frames`], until
//! the scene's own frame specification (`--frames` of `brume render`) replaces it.

use crate::{Error, Result};

/// The most frames a plan may list.
pub const MAX_FRAMES: usize = 1_000_000;

/// The frames of `spec`, in the order given, without repeats.
pub fn parse_frames(spec: &str) -> Result<Vec<i64>> {
    let bad = |m: String| Error::Invalid(format!("--frames `{spec}`: {m}"));
    let mut out: Vec<i64> = Vec::new();
    for item in spec.split(',').map(str::trim) {
        if item.is_empty() {
            return Err(bad("an empty item".into()));
        }
        let (range, step) = match item.split_once('x') {
            Some((r, s)) => {
                let s: i64 = s.parse().map_err(|e| bad(format!("step `{s}`: {e}")))?;
                if s < 1 {
                    return Err(bad(format!("step {s} must be ≥ 1")));
                }
                (r, s)
            }
            None => (item, 1),
        };
        // A leading minus is a negative frame, not a range.
        let split = range[1..].find('-').map(|i| i + 1);
        let num = |t: &str| {
            t.trim()
                .parse::<i64>()
                .map_err(|e| bad(format!("`{t}`: {e}")))
        };
        let (a, b) = match split {
            Some(i) => (num(&range[..i])?, num(&range[i + 1..])?),
            None => {
                let v = num(range)?;
                (v, v)
            }
        };
        if b < a {
            return Err(bad(format!("{a}-{b} runs backwards")));
        }
        if ((b - a) / step) as u128 + out.len() as u128 >= MAX_FRAMES as u128 {
            return Err(bad(format!("more than {MAX_FRAMES} frames")));
        }
        let mut f = a;
        while f <= b {
            if !out.contains(&f) {
                out.push(f);
            }
            f += step;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_steps_and_lists() {
        assert_eq!(parse_frames("7").unwrap(), vec![7]);
        assert_eq!(parse_frames("1-4").unwrap(), vec![1, 2, 3, 4]);
        assert_eq!(parse_frames("1-9x4,2").unwrap(), vec![1, 5, 9, 2]);
        assert_eq!(parse_frames("-2--1").unwrap(), vec![-2, -1]);
        assert_eq!(parse_frames("3,3").unwrap(), vec![3]);
        for bad in ["", "4-1", "1-x", "1-5x0", "a", "1,,2", "0-99999999"] {
            assert!(parse_frames(bad).is_err(), "{bad}");
        }
    }
}
