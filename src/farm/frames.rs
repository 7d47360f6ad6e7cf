//! Frame lists for farm plans: `7`, `1-240`, `1-240:2` (every 2nd frame), negative frames
//! (`-3-2`) and comma-separated lists of those (`1,5,9-12`); ascending, each frame once.
//!
//! The same notation as `brume render --frames`; this module is the plan's one entry point,
//! [`parse_frames`], kept apart so that it can defer to the scene's frame-list parser.

use crate::{Error, Result};

/// The most frames a plan may list.
pub const MAX_FRAMES: usize = 1_000_000;

/// The frames of `spec`, ascending, without repeats.
pub fn parse_frames(spec: &str) -> Result<Vec<i64>> {
    let bad = |m: String| Error::Invalid(format!("--frames `{spec}`: {m}"));
    let mut out: Vec<i64> = Vec::new();
    for item in spec.split(',').map(str::trim) {
        if item.is_empty() {
            return Err(bad(
                "an empty item (expected e.g. `1-240`, `1-240:2` or `1,5,9-12`)".into(),
            ));
        }
        let (range, step) = match item.split_once(':') {
            Some((r, s)) => {
                let s: i64 = s
                    .trim()
                    .parse()
                    .map_err(|_| bad(format!("step `{s}` is not a whole number")))?;
                if s < 1 {
                    return Err(bad(format!("step must be ≥ 1, got {s}")));
                }
                (r.trim(), s)
            }
            None => (item, 1),
        };
        let num = |t: &str| {
            t.trim()
                .parse::<i64>()
                .map_err(|_| bad(format!("`{t}` is not a frame number")))
        };
        // A '-' after the first character separates the ends (the first may be a sign).
        let (a, b) = match range.char_indices().skip(1).find(|&(_, c)| c == '-') {
            Some((i, _)) => (num(&range[..i])?, num(&range[i + 1..])?),
            None => {
                let v = num(range)?;
                (v, v)
            }
        };
        if b < a {
            return Err(bad(format!("the range {a}-{b} ends before it starts")));
        }
        let count = (b as i128 - a as i128) / step as i128 + 1;
        if out.len() as i128 + count > MAX_FRAMES as i128 {
            return Err(bad(format!("more than {MAX_FRAMES} frames")));
        }
        out.extend((0..count as i64).map(|k| a + k * step));
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_steps_and_lists() {
        assert_eq!(parse_frames("7").unwrap(), vec![7]);
        assert_eq!(parse_frames("1-4").unwrap(), vec![1, 2, 3, 4]);
        assert_eq!(parse_frames("1-9:4,2").unwrap(), vec![1, 2, 5, 9]);
        assert_eq!(parse_frames("1-240:2").unwrap().len(), 120);
        assert_eq!(parse_frames("-2--1").unwrap(), vec![-2, -1]);
        assert_eq!(parse_frames("-3-2").unwrap(), vec![-3, -2, -1, 0, 1, 2]);
        assert_eq!(parse_frames("3,3").unwrap(), vec![3]);
        for bad in [
            "",
            "4-1",
            "1-x",
            "1-5:0",
            "a",
            "1,,2",
            "0-99999999",
            "1-5x2",
        ] {
            assert!(parse_frames(bad).is_err(), "{bad}");
        }
    }
}
