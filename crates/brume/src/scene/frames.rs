//! Frame numbers and frame patterns in file paths.
//!
//! A path may hold one or more frame patterns, replaced by the frame number when a sequence is
//! rendered:
//!
//! | pattern | frame 7 | frame 1234 |
//! | --- | --- | --- |
//! | `####` (padded to the number of `#`) | `0007` | `1234` |
//! | `%04d`, `%d` (printf) | `0007`, `7` | `1234` |
//! | `$F4`, `$F` (Houdini) | `0007`, `7` | `1234` |
//! | `{frame:04}`, `{frame}` | `0007`, `7` | `1234` |
//!
//! A pattern pads to at most [`MAX_PAD`] digits: a wider one (`%70000d`, `$F65536`,
//! `{frame:99999999999999999999}`, 33 `#`) is an error naming it.
//!
//! A frame list (`--frames`) is `A-B` (inclusive), `A-B:STEP`, a single frame, or a
//! comma-separated list of those (`1,5,9-12`); frames may be negative (`-3-2`) and lie in
//! [`MIN_FRAME`]..=[`MAX_FRAME`] (the EXR's `brume/frame` is a 32-bit integer). The frames are
//! rendered in ascending order, each once.
//!
//! ```
//! use brume::scene::frames::{expand_pattern, has_pattern, FrameSpec};
//! assert_eq!(FrameSpec::parse("1,5,9-12").unwrap().frames(), vec![1, 5, 9, 10, 11, 12]);
//! assert_eq!(expand_pattern("smoke.####.vdb", 7).unwrap(), "smoke.0007.vdb");
//! assert!(has_pattern("fluid_data_$F4.vdb") && !has_pattern("smoke.vdb"));
//! assert!(expand_pattern("smoke.%70000d.vdb", 7).is_err());
//! ```

use crate::{Error, Result};

/// The most frames one list may name (a guard against `1-1000000000`).
pub const MAX_FRAMES: usize = 1_000_000;

/// The widest zero padding a frame pattern may ask for, in digits (a frame number has at most
/// 11 characters; wider padding is a typo, and `format!` cannot pad beyond 65535).
pub const MAX_PAD: usize = 32;

/// The frame numbers a sequence may hold: those the EXR's `brume/frame` (a 32-bit integer) and
/// the part files record losslessly.
pub const MIN_FRAME: i64 = i32::MIN as i64;
pub const MAX_FRAME: i64 = i32::MAX as i64;

/// A list of frames, as given to `--frames`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FrameSpec {
    frames: Vec<i64>,
}

impl FrameSpec {
    /// Parse `1-240`, `1-240:2`, `7`, `1,5,9-12` (see the module docs).
    pub fn parse(text: &str) -> Result<FrameSpec> {
        let bad = |why: String| Error::Invalid(format!("--frames `{text}`: {why}"));
        let mut frames = Vec::new();
        for part in text.split(',') {
            let part = part.trim();
            if part.is_empty() {
                return Err(bad(
                    "an empty item (expected e.g. `1-240`, `1-240:2` or `1,5,9-12`)".into(),
                ));
            }
            let (range, step) = match part.split_once(':') {
                Some((r, s)) => {
                    let step: i64 = s
                        .trim()
                        .parse()
                        .map_err(|_| bad(format!("step `{s}` is not a whole number")))?;
                    if step < 1 {
                        return Err(bad(format!("step must be ≥ 1, got {step}")));
                    }
                    (r.trim(), step)
                }
                None => (part, 1),
            };
            let num = |s: &str| -> Result<i64> {
                s.trim()
                    .parse()
                    .map_err(|_| bad(format!("`{s}` is not a frame number")))
            };
            // A '-' after the first character separates the ends (the first may be a sign).
            let (a, b) = match range.char_indices().skip(1).find(|&(_, c)| c == '-') {
                Some((i, _)) => (num(&range[..i])?, num(&range[i + 1..])?),
                None => {
                    let f = num(range)?;
                    (f, f)
                }
            };
            if b < a {
                return Err(bad(format!("the range {a}-{b} ends before it starts")));
            }
            if let Some(f) = [a, b]
                .into_iter()
                .find(|f| !(MIN_FRAME..=MAX_FRAME).contains(f))
            {
                return Err(bad(format!(
                    "frame {f} is outside the frame numbers {MIN_FRAME}..{MAX_FRAME} (the EXR \
                     records a frame as a 32-bit integer)"
                )));
            }
            // In i128: the ends may be as far apart as i64 allows.
            let count = (b as i128 - a as i128) / step as i128 + 1;
            if frames.len() as i128 + count > MAX_FRAMES as i128 {
                return Err(bad(format!("more than {MAX_FRAMES} frames")));
            }
            frames.extend((0..count as i64).map(|k| a + k * step));
        }
        frames.sort_unstable();
        frames.dedup();
        Ok(FrameSpec { frames })
    }

    /// One frame.
    pub fn single(frame: i64) -> FrameSpec {
        FrameSpec {
            frames: vec![frame],
        }
    }

    /// The frames, ascending, each once.
    pub fn frames(&self) -> Vec<i64> {
        self.frames.clone()
    }
}

impl std::str::FromStr for FrameSpec {
    type Err = Error;
    fn from_str(s: &str) -> Result<FrameSpec> {
        FrameSpec::parse(s)
    }
}

/// One pattern found in a path: its byte range and the zero padding it asks for (`None` when
/// its width does not even fit a `usize`).
struct Found {
    start: usize,
    end: usize,
    pad: Option<usize>,
}

/// A pattern's width digits (none: no padding); `None` beyond `usize`.
fn width(digits: &str) -> Option<usize> {
    if digits.is_empty() {
        Some(0)
    } else {
        digits.parse().ok()
    }
}

/// The next frame pattern at or after byte `from` of `s`.
fn next_pattern(s: &str, from: usize) -> Option<Found> {
    let b = s.as_bytes();
    let digits = |i: usize| b[i..].iter().take_while(|c| c.is_ascii_digit()).count();
    let mut i = from;
    while i < b.len() {
        match b[i] {
            b'#' => {
                let n = b[i..].iter().take_while(|&&c| c == b'#').count();
                return Some(Found {
                    start: i,
                    end: i + n,
                    pad: Some(n),
                });
            }
            b'%' => {
                // %d, %4d, %04d.
                let n = digits(i + 1);
                if b.get(i + 1 + n) == Some(&b'd') {
                    let pad = width(&s[i + 1..i + 1 + n]);
                    return Some(Found {
                        start: i,
                        end: i + n + 2,
                        pad,
                    });
                }
            }
            b'$' if b.get(i + 1) == Some(&b'F') => {
                let n = digits(i + 2);
                let pad = width(&s[i + 2..i + 2 + n]);
                return Some(Found {
                    start: i,
                    end: i + 2 + n,
                    pad,
                });
            }
            b'{' if s[i..].starts_with("{frame") => {
                let rest = &s[i + 6..];
                if rest.starts_with('}') {
                    return Some(Found {
                        start: i,
                        end: i + 7,
                        pad: Some(0),
                    });
                }
                if let Some(spec) = rest.strip_prefix(':') {
                    let n = spec.bytes().take_while(|c| c.is_ascii_digit()).count();
                    if n > 0 && spec.as_bytes().get(n) == Some(&b'}') {
                        let pad = width(&spec[..n]);
                        return Some(Found {
                            start: i,
                            end: i + 8 + n,
                            pad,
                        });
                    }
                }
            }
            _ => {}
        }
        i += 1;
    }
    None
}

/// Whether `path` holds a frame pattern.
pub fn has_pattern(path: &str) -> bool {
    next_pattern(path, 0).is_some()
}

/// An error unless every frame pattern in `path` pads to at most [`MAX_PAD`] digits; the
/// message names the pattern and the path.
pub fn check_pattern(path: &str) -> Result<()> {
    let mut at = 0;
    while let Some(f) = next_pattern(path, at) {
        if f.pad.map_or(true, |p| p > MAX_PAD) {
            let pattern = &path[f.start..f.end];
            let shown = if pattern.len() > 40 {
                format!("{}… ({} characters)", &pattern[..24], pattern.len())
            } else {
                pattern.to_string()
            };
            return Err(Error::Invalid(format!(
                "`{path}`: the frame pattern `{shown}` pads to {} digits; at most {MAX_PAD}",
                f.pad.map_or_else(
                    || pattern
                        .trim_matches(|c: char| !c.is_ascii_digit())
                        .to_string(),
                    |p| p.to_string()
                )
            )));
        }
        at = f.end;
    }
    Ok(())
}

/// `path` with every frame pattern replaced by `frame` (zero-padded as the pattern asks; a
/// negative frame keeps its sign: `####` at −3 is `-003`). A path without a pattern is returned
/// unchanged; a pattern wider than [`MAX_PAD`] is an error ([`check_pattern`]).
pub fn expand_pattern(path: &str, frame: i64) -> Result<String> {
    check_pattern(path)?;
    let mut out = String::with_capacity(path.len() + 4);
    let mut at = 0;
    while let Some(f) = next_pattern(path, at) {
        out.push_str(&path[at..f.start]);
        out.push_str(&format!("{frame:0width$}", width = f.pad.unwrap_or(0)));
        at = f.end;
    }
    out.push_str(&path[at..]);
    Ok(out)
}

/// `output` for a sequence: the path itself when it holds a pattern, else `stem.####.ext`.
pub fn sequence_output(output: &str) -> String {
    if has_pattern(output) {
        return output.to_string();
    }
    match output.rsplit_once('.') {
        Some((stem, ext)) if !ext.contains('/') && !stem.is_empty() => {
            format!("{stem}.####.{ext}")
        }
        _ => format!("{output}.####"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pattern_form_expands() {
        for (p, f, want) in [
            ("a.####.vdb", 7, "a.0007.vdb"),
            ("a.#.vdb", 12, "a.12.vdb"),
            ("a.%04d.vdb", 7, "a.0007.vdb"),
            ("a.%d.vdb", 7, "a.7.vdb"),
            ("a.%3d.vdb", 7, "a.007.vdb"),
            ("a.$F4.vdb", 42, "a.0042.vdb"),
            ("a.$F.vdb", 42, "a.42.vdb"),
            ("a_{frame}.vdb", 3, "a_3.vdb"),
            ("a_{frame:04}.vdb", 3, "a_0003.vdb"),
            ("a.####.vdb", 12345, "a.12345.vdb"),
            ("a.####.vdb", -3, "a.-003.vdb"),
            ("d$F2/x.####.vdb", 5, "d05/x.0005.vdb"),
            ("plain.vdb", 5, "plain.vdb"),
            ("100%.vdb", 5, "100%.vdb"),
            ("$HOME/{frames}.vdb", 5, "$HOME/{frames}.vdb"),
        ] {
            assert_eq!(expand_pattern(p, f).unwrap(), want, "{p}");
            assert_eq!(
                has_pattern(p),
                p != "plain.vdb" && !p.starts_with("100%") && !p.starts_with("$HOME"),
                "{p}"
            );
        }
    }

    #[test]
    fn pattern_widths_are_capped() {
        let wide = "#".repeat(MAX_PAD + 1);
        for p in [
            "a.%70000d.exr",
            "a.$F65536.exr",
            "a.{frame:99999999999999999999}.exr",
            "a.%99999999999999999999999d.exr",
            "a.%33d.exr",
            wide.as_str(),
        ] {
            let e = expand_pattern(p, 1).unwrap_err().to_string();
            assert!(e.contains(p) && e.contains("at most 32"), "{p}: {e}");
            assert!(check_pattern(p).is_err());
        }
        let at_cap = "#".repeat(MAX_PAD);
        assert_eq!(expand_pattern(&at_cap, 7).unwrap(), format!("{:032}", 7));
        assert_eq!(
            expand_pattern("a.%032d", 7).unwrap(),
            format!("a.{:032}", 7)
        );
    }

    #[test]
    fn frame_lists_parse() {
        let f = |s: &str| FrameSpec::parse(s).map(|f| f.frames());
        assert_eq!(f("1-5").unwrap(), vec![1, 2, 3, 4, 5]);
        assert_eq!(f("1-10:3").unwrap(), vec![1, 4, 7, 10]);
        assert_eq!(f("1,5,9-12").unwrap(), vec![1, 5, 9, 10, 11, 12]);
        assert_eq!(f("7").unwrap(), vec![7]);
        assert_eq!(f("5,1,5").unwrap(), vec![1, 5]);
        assert_eq!(f("-3-1").unwrap(), vec![-3, -2, -1, 0, 1]);
        assert_eq!(f(" 2 - 3 ").unwrap(), vec![2, 3]);
        assert_eq!(
            f("2147483646-2147483647").unwrap(),
            vec![i32::MAX as i64 - 1, i32::MAX as i64]
        );
        assert_eq!(f("-2147483648").unwrap(), vec![i32::MIN as i64]);
        for bad in [
            "",
            "1,",
            "a-3",
            "5-1",
            "1-3:0",
            "1-3:x",
            "1-2000000000",
            "4294967297",
            "-2147483649",
            "2147483647-2147483648",
        ] {
            let e = f(bad).unwrap_err().to_string();
            assert!(e.contains("--frames"), "{bad}: {e}");
        }
    }

    #[test]
    fn sequence_outputs_get_a_pattern() {
        assert_eq!(sequence_output("smoke.exr"), "smoke.####.exr");
        assert_eq!(sequence_output("out/smoke.$F4.exr"), "out/smoke.$F4.exr");
        assert_eq!(sequence_output("smoke"), "smoke.####");
    }

    /// The lists `brume farm plan --frames` takes (the same parser).
    #[test]
    fn farm_frame_lists() {
        let f = |s: &str| FrameSpec::parse(s).map(|f| f.frames());
        assert_eq!(f("7").unwrap(), vec![7]);
        assert_eq!(f("1-4").unwrap(), vec![1, 2, 3, 4]);
        assert_eq!(f("1-9:4,2").unwrap(), vec![1, 2, 5, 9]);
        assert_eq!(f("1-240:2").unwrap().len(), 120);
        assert_eq!(f("-2--1").unwrap(), vec![-2, -1]);
        assert_eq!(f("-3-2").unwrap(), vec![-3, -2, -1, 0, 1, 2]);
        assert_eq!(f("3,3").unwrap(), vec![3]);
        let far = format!("{}-{}", i64::MIN + 1, i64::MAX);
        for bad in [
            "",
            "4-1",
            "1-x",
            "1-5:0",
            "a",
            "1,,2",
            "0-99999999",
            "1-5x2",
            far.as_str(),
        ] {
            assert!(f(bad).is_err(), "{bad}");
        }
    }
}
