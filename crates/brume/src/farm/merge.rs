//! `brume merge`: parts of one frame ([`crate::film::FilmHeader`] of kind `part`) added into one
//! film, exactly. The parts must belong to one render — same scene identity (input contents
//! and options), seed, strata layout (`--spp`), frame size, frame, AOVs, brume version and
//! build ([`crate::film::filmfile::BUILD_ID`]).
//! Each part holds a sample range of a window of the frame (the whole frame, or a tile rendered
//! with `--crop`): parts whose windows share pixels must hold disjoint sample ranges, and what
//! the parts leave out is reported — samples a region lacks (a gap: the region is then a valid
//! image with fewer samples) and pixels no part covers (the image is then the parts' bounding
//! box, placed in the frame by its data window).
//!
//! Memory: every part's seal is checked, and that its payload can hold the film its header
//! claims ([`crate::film::filmfile::check_film_file`]), then the parts' headers (nothing is
//! decoded from a part that does not belong), then the merged film against the memory budget;
//! then each part is streamed ([`crate::film::filmfile::stream_film_file`]) and its sums added
//! pixel by pixel into the output, so a merge holds the output film and a read buffer, whatever
//! the number and size of the parts.

use crate::film::filmfile::{check_film_file, read_film_header, stream_film_file, FilmSink};
use crate::film::{exact, AovSum, ExactPixel, FileKind, Film, FilmHeader};
use crate::grid::budget::MemoryBudget;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// A rectangle of the frame, `[x0, y0, x1, y1)` in pixels.
pub type Window = [u32; 4];

/// A region of the frame that one set of parts covers (all its pixels hold the same samples).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Region {
    pub window: Window,
    /// The sample ranges its pixels hold, sorted.
    pub ranges: Vec<(u32, u32)>,
    /// The ranges of `[0, strata_spp)` they lack.
    pub gaps: Vec<(u32, u32)>,
    /// Samples per pixel there.
    pub spp: u32,
}

/// A merged frame.
#[derive(Clone, Debug)]
pub struct Merged {
    /// The merged pixels: the window [`Merged::window`] of the frame.
    pub film: Film,
    /// The first part's header (the render's identity).
    pub header: FilmHeader,
    /// The frame's resolution.
    pub frame_size: [u32; 2],
    /// Where the film lies in the frame: the bounding box of the parts' windows (the whole
    /// frame when the tiles cover it).
    pub window: Window,
    /// The regions the parts cover, each with the samples it holds (one region when the parts
    /// all hold the same window).
    pub regions: Vec<Region>,
    /// Rectangles of the frame no part covers (empty when the tiles cover the frame).
    pub uncovered: Vec<Window>,
    /// The smallest sample count of a covered region (`brume/spp`).
    pub spp: u32,
    /// The parts' render seconds, summed.
    pub seconds: f64,
    /// Additions that saturated the fixed-point range.
    pub saturated: u64,
}

impl Merged {
    /// The sample ranges every covered pixel holds, when they all hold the same.
    pub fn uniform_ranges(&self) -> Option<&[(u32, u32)]> {
        let first = &self.regions.first()?.ranges;
        self.regions
            .iter()
            .all(|r| &r.ranges == first)
            .then_some(first.as_slice())
    }
}

/// `x0,y0..x1,y1` for messages.
pub fn show(w: &Window) -> String {
    format!("{},{}..{},{}", w[0], w[1], w[2], w[3])
}

/// What differs between two parts' identities, if anything.
fn mismatch(a: &FilmHeader, b: &FilmHeader) -> Option<String> {
    // Images are bit-identical only within one build.
    if a.build_id != b.build_id {
        return Some(format!(
            "another build of brume: build {}, not build {}",
            b.build(),
            a.build()
        ));
    }
    if a.scene_hash != b.scene_hash {
        return Some(match crate::input::changed(&a.inputs, &b.inputs) {
            Some(why) => format!("a different scene: {why}"),
            None => "a different scene (same input files, other options)".into(),
        });
    }
    let [fa, fb] = [a.frame(), b.frame()];
    let pairs: [(&str, String, String); 5] = [
        ("seed", a.seed.to_string(), b.seed.to_string()),
        (
            "--spp (strata layout)",
            a.strata_spp.to_string(),
            b.strata_spp.to_string(),
        ),
        (
            "resolution",
            format!("{}×{}", fa[0], fa[1]),
            format!("{}×{}", fb[0], fb[1]),
        ),
        ("frame", format!("{:?}", a.frame), format!("{:?}", b.frame)),
        (
            "AOVs",
            format!("{:?}", a.aov_layers),
            format!("{:?}", b.aov_layers),
        ),
    ];
    pairs
        .into_iter()
        .find(|(_, x, y)| x != y)
        .map(|(what, x, y)| format!("a different {what}: {y}, not {x}"))
}

/// Whether two windows share pixels.
fn intersect(a: &Window, b: &Window) -> Option<Window> {
    let w = [
        a[0].max(b[0]),
        a[1].max(b[1]),
        a[2].min(b[2]),
        a[3].min(b[3]),
    ];
    (w[0] < w[2] && w[1] < w[3]).then_some(w)
}

/// Whether `outer` contains `inner`.
fn contains(outer: &Window, inner: &Window) -> bool {
    outer[0] <= inner[0] && outer[1] <= inner[1] && inner[2] <= outer[2] && inner[3] <= outer[3]
}

/// Reads a part and discards it (to check a file's seal before blaming its header).
struct Discard;

impl FilmSink for Discard {
    fn begin(&mut self, _: &FilmHeader) -> Result<()> {
        Ok(())
    }
    fn pixel(&mut self, _: usize, _: &ExactPixel) {}
    fn aov(&mut self, _: usize, _: &AovSum) {}
}

/// An error about `path`'s header — unless the file is damaged, which is then the error.
fn header_error(path: &Path, message: String) -> Error {
    match stream_film_file(path, &mut Discard) {
        Err(e) => e,
        Ok(_) => Error::format(path, message),
    }
}

/// A part's header, checked on its own: a part of this brume, its window inside its frame and
/// of its film's size, its samples inside the strata layout.
fn part_header(path: &Path) -> Result<FilmHeader> {
    let h = read_film_header(path)?;
    if h.kind != FileKind::Part {
        return Err(Error::format(
            path,
            "a checkpoint, not a part file (resume it with `brume render --resume`)",
        ));
    }
    h.check_version(path)?;
    let [fw, fh] = h.frame();
    let w = h.window;
    let consistent = w[0] < w[2]
        && w[1] < w[3]
        && w[2] <= fw
        && w[3] <= fh
        && (w[2] - w[0], w[3] - w[1]) == (h.width, h.height)
        && h.samples[0] < h.samples[1]
        && h.samples[1] <= h.strata_spp
        && !h.adaptive;
    if !consistent {
        return Err(header_error(
            path,
            format!(
                "an inconsistent header (window {:?} of a {fw}×{fh} frame, a {}×{} film, \
                 samples {}..{} of {}): corrupt or edited",
                w, h.width, h.height, h.samples[0], h.samples[1], h.strata_spp
            ),
        ));
    }
    Ok(h)
}

/// Adds one part's sums into the output film's sums.
struct AddInto<'a> {
    expect: &'a FilmHeader,
    /// The output's window in the frame and its sums.
    window: Window,
    pixels: &'a mut [ExactPixel],
    aovs: &'a mut [AovSum],
    acc: exact::Acc,
}

impl AddInto<'_> {
    /// The output index of the part's pixel `i`.
    #[inline]
    fn at(&self, i: usize) -> usize {
        let pw = self.expect.width as usize;
        let (x, y) = (i % pw, i / pw);
        let ow = (self.window[2] - self.window[0]) as usize;
        let ox = (self.expect.window[0] - self.window[0]) as usize + x;
        let oy = (self.expect.window[1] - self.window[1]) as usize + y;
        oy * ow + ox
    }
}

impl FilmSink for AddInto<'_> {
    fn begin(&mut self, h: &FilmHeader) -> Result<()> {
        if h == self.expect {
            Ok(())
        } else {
            Err(Error::Invalid(
                "its header changed while the merge ran (was it being rewritten?)".into(),
            ))
        }
    }

    fn pixel(&mut self, i: usize, p: &ExactPixel) {
        let o = self.at(i);
        let a = &mut self.pixels[o];
        for (ab, bb) in a.batches.iter_mut().zip(&p.batches) {
            for c in 0..3 {
                self.acc.add_fixed(&mut ab[c], bb[c]);
            }
        }
        for c in 0..3 {
            self.acc.add_fixed(&mut a.rgb2[c], p.rgb2[c]);
        }
        self.acc.add_fixed(&mut a.alpha, p.alpha);
        // Ranges are disjoint and below the strata count (a u32), so this cannot overflow.
        a.n = a.n.saturating_add(p.n);
    }

    fn aov(&mut self, i: usize, b: &AovSum) {
        let o = self.at(i);
        let a = &mut self.aovs[o];
        self.acc.add_fixed(&mut a.depth, b.depth);
        for c in 0..3 {
            self.acc.add_fixed(&mut a.albedo[c], b.albedo[c]);
            self.acc
                .add_fixed(&mut a.transmittance[c], b.transmittance[c]);
        }
        a.events = a.events.saturating_add(b.events);
    }
}

/// The sorted, distinct values of `edges`.
fn cuts(mut edges: Vec<u32>) -> Vec<u32> {
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// Merge the part files `paths` (any order), within the machine's memory.
pub fn merge_parts(paths: &[PathBuf]) -> Result<Merged> {
    merge_parts_within(paths, &MemoryBudget::system_default())
}

/// [`merge_parts`] with the merged film checked against `budget` before it is allocated.
pub fn merge_parts_within(paths: &[PathBuf], budget: &MemoryBudget) -> Result<Merged> {
    let Some(first_path) = paths.first() else {
        return Err(Error::Invalid("no part files to merge".into()));
    };
    // 1. Every header, before any payload is decoded; each file's seal, and a payload that can
    // hold the film its header claims (nothing is allocated from a header before that).
    let mut headers: Vec<FilmHeader> = Vec::with_capacity(paths.len());
    for path in paths {
        check_film_file(path)?;
        let h = part_header(path)?;
        if let Some(f) = headers.first() {
            if let Some(why) = mismatch(f, &h) {
                return Err(header_error(
                    path,
                    format!("does not belong with {}: {why}", first_path.display()),
                ));
            }
        }
        headers.push(h);
    }
    let first = headers[0].clone();
    let [fw, fh] = first.frame();
    let strata = first.strata_spp;
    // 2. Parts that share pixels must hold disjoint samples.
    for (j, (hj, pj)) in headers.iter().zip(paths).enumerate() {
        let (a, b) = (hj.samples[0], hj.samples[1]);
        for (hi, pi) in headers[..j].iter().zip(paths) {
            let (c, d) = (hi.samples[0], hi.samples[1]);
            let Some(shared) = intersect(&hj.window, &hi.window) else {
                continue;
            };
            if !(a < d && c < b) {
                continue;
            }
            let what = if (a, b, hj.window) == (c, d, hi.window) {
                format!("duplicates {}", pi.display())
            } else if hj.window == hi.window {
                format!(
                    "samples {a}..{b} overlap samples {c}..{d} of {}",
                    pi.display()
                )
            } else {
                format!(
                    "samples {a}..{b} of tile {} overlap samples {c}..{d} of tile {} in {} \
                     (pixels {}: overlapping tiles hold the same samples twice)",
                    show(&hj.window),
                    show(&hi.window),
                    pi.display(),
                    show(&shared)
                )
            };
            return Err(Error::format(pj, what));
        }
    }
    // 3. The frame cut along every window's edges: each cell is covered by one set of parts.
    let xs = cuts(
        headers
            .iter()
            .flat_map(|h| [h.window[0], h.window[2]])
            .chain([0, fw])
            .collect(),
    );
    let ys = cuts(
        headers
            .iter()
            .flat_map(|h| [h.window[1], h.window[3]])
            .chain([0, fh])
            .collect(),
    );
    let mut regions: Vec<Region> = Vec::new();
    let mut uncovered: Vec<Window> = Vec::new();
    for yw in ys.windows(2) {
        for xw in xs.windows(2) {
            let cell = [xw[0], yw[0], xw[1], yw[1]];
            let mut ranges: Vec<(u32, u32)> = headers
                .iter()
                .filter(|h| contains(&h.window, &cell))
                .map(|h| (h.samples[0], h.samples[1]))
                .collect();
            if ranges.is_empty() {
                uncovered.push(cell);
                continue;
            }
            ranges.sort_unstable();
            let mut gaps = Vec::new();
            let mut at = 0;
            for &(a, b) in &ranges {
                if a > at {
                    gaps.push((at, a));
                }
                at = b;
            }
            if at < strata {
                gaps.push((at, strata));
            }
            let spp = ranges.iter().map(|(a, b)| b - a).sum();
            regions.push(Region {
                window: cell,
                ranges,
                gaps,
                spp,
            });
        }
    }
    let window = headers.iter().fold([u32::MAX, u32::MAX, 0, 0], |w, h| {
        [
            w[0].min(h.window[0]),
            w[1].min(h.window[1]),
            w[2].max(h.window[2]),
            w[3].max(h.window[3]),
        ]
    });
    // 4. Stream every part into the output's sums (the film checked against the budget first).
    let (ow, oh) = (window[2] - window[0], window[3] - window[1]);
    budget.check(
        &format!("the merged {ow}×{oh} film"),
        crate::grid::budget::film_bytes(ow, oh, first.aovs),
    )?;
    let n = ow as usize * oh as usize;
    let mut pixels = vec![ExactPixel::default(); n];
    let mut aovs = if first.aovs {
        vec![AovSum::default(); n]
    } else {
        Vec::new()
    };
    let mut saturated = 0;
    let mut seconds = 0.0;
    for (h, path) in headers.iter().zip(paths) {
        let mut sink = AddInto {
            expect: h,
            window,
            pixels: &mut pixels,
            aovs: &mut aovs,
            acc: exact::Acc::default(),
        };
        stream_film_file(path, &mut sink).map_err(|e| match e {
            Error::Invalid(m) => Error::format(path, m),
            e => e,
        })?;
        saturated += sink.acc.saturated;
        seconds += h.seconds;
    }
    let mut film = Film::from_exact(ow, oh, pixels, aovs, 0)?;
    // 5. Which samples each pixel holds (the error layer's batch counts).
    let mut sets: Vec<Vec<(u32, u32)>> = Vec::new();
    for r in &regions {
        if !sets.contains(&r.ranges) {
            sets.push(r.ranges.clone());
        }
    }
    let holes = uncovered.iter().any(|c| contains(&window, c));
    if sets.len() == 1 && !holes {
        film.set_ranges(sets[0].clone());
    } else {
        // Pixels no part covers hold no samples: the empty set, last.
        let empty = sets.len() as u32;
        sets.push(Vec::new());
        let mut index = vec![empty; n];
        for r in &regions {
            let k = sets.iter().position(|s| s == &r.ranges).unwrap_or(0) as u32;
            for y in r.window[1]..r.window[3] {
                let row = (y - window[1]) as usize * ow as usize;
                let (x0, x1) = (
                    (r.window[0] - window[0]) as usize,
                    (r.window[2] - window[0]) as usize,
                );
                index[row + x0..row + x1].fill(k);
            }
        }
        film.set_pixel_ranges(sets, index)?;
    }
    let spp = regions.iter().map(|r| r.spp).min().unwrap_or(0);
    Ok(Merged {
        film,
        header: first,
        frame_size: [fw, fh],
        window,
        regions,
        uncovered,
        spp,
        seconds,
        saturated,
    })
}
