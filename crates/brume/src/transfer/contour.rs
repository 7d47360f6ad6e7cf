//! Contour lines of a 2-D scalar field by marching squares on its bilinear interpolant.
//!
//! Parameters: a row-major `width × height` array of samples at integer points `(x, y)` and a
//! `level`. Each cell `[x, x+1] × [y, y+1]` contributes 0, 1 or 2 segments whose ends are the exact
//! level crossings of the bilinear interpolant on the cell's edges (linear along each edge); the
//! two ambiguous cases are resolved with the interpolant's value at the saddle (the asymptotic
//! decider), so the segments are topologically consistent with the bilinear contour. Non-finite
//! samples make their cells contribute nothing.

/// One contour segment, ends in sample coordinates `(x, y)`.
pub type ContourSegment = [(f64, f64); 2];

/// Segments of `values == level` (see the module docs). `values.len()` must be `width·height`;
/// otherwise nothing is returned.
pub fn marching_squares(
    values: &[f64],
    width: usize,
    height: usize,
    level: f64,
) -> Vec<ContourSegment> {
    let mut out = Vec::new();
    if width < 2 || height < 2 || width.checked_mul(height) != Some(values.len()) {
        return out;
    }
    for y in 0..height - 1 {
        for x in 0..width - 1 {
            // Corners counter-clockwise from (x, y): v0 (0,0), v1 (1,0), v2 (1,1), v3 (0,1).
            let v = [
                values[y * width + x],
                values[y * width + x + 1],
                values[(y + 1) * width + x + 1],
                values[(y + 1) * width + x],
            ];
            if v.iter().any(|a| !a.is_finite()) {
                continue;
            }
            let c = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
            let above: [bool; 4] = std::array::from_fn(|i| v[i] > level);
            // Crossing point on edge i (between corners i and i+1).
            let cross = |i: usize| {
                let j = (i + 1) % 4;
                let f = (level - v[i]) / (v[j] - v[i]);
                let (a, b) = (c[i], c[j]);
                (
                    x as f64 + a.0 + (b.0 - a.0) * f,
                    y as f64 + a.1 + (b.1 - a.1) * f,
                )
            };
            let edges: Vec<usize> = (0..4).filter(|&i| above[i] != above[(i + 1) % 4]).collect();
            match edges.len() {
                2 => out.push([cross(edges[0]), cross(edges[1])]),
                4 => {
                    // Saddle: value at the bilinear saddle point decides the pairing.
                    let den = v[0] + v[2] - v[1] - v[3];
                    let centre = if den != 0.0 {
                        (v[0] * v[2] - v[1] * v[3]) / den
                    } else {
                        0.25 * (v[0] + v[1] + v[2] + v[3])
                    };
                    if (centre > level) == above[0] {
                        // Corner 0's region connects to corner 2's: cut off corners 1 and 3.
                        out.push([cross(0), cross(1)]);
                        out.push([cross(2), cross(3)]);
                    } else {
                        out.push([cross(3), cross(0)]);
                        out.push([cross(1), cross(2)]);
                    }
                }
                _ => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plane_gives_a_straight_line() {
        // f = x + 0.5·y, level 2.2: every segment end satisfies x + 0.5y = 2.2 exactly.
        let (w, h) = (6, 5);
        let v: Vec<f64> = (0..w * h)
            .map(|i| (i % w) as f64 + 0.5 * (i / w) as f64)
            .collect();
        let segs = marching_squares(&v, w, h, 2.2);
        assert!(!segs.is_empty());
        for s in &segs {
            for p in s {
                assert!((p.0 + 0.5 * p.1 - 2.2).abs() < 1e-12);
            }
        }
        assert!(marching_squares(&v, w, h + 1, 2.2).is_empty());
    }
}
