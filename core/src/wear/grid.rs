//! The lateral grid of the wear bins ([`WearGrid`]): uniform (the host's `y0 + k·dy`), or
//! piecewise uniform — up to [`MAX_SEGMENTS`] consecutive segments of equal bins each, e.g. fine
//! on the flange flank and the running band of a wheel and coarse on the flange back and the
//! field side (the onboard configuration, docs/onboard.md §3).
//!
//! A uniform grid is a grid of one segment, and every position it gives (bin edges, centres,
//! the bin coordinate of a `y`) is computed with exactly the expressions of a plain
//! `y0 + k·dy` grid: the host's results do not depend on this type.

use crate::math;

/// Largest number of segments of a [`WearGrid`].
pub const MAX_SEGMENTS: usize = 3;

/// A piecewise-uniform grid of wear bins on the profile's lateral coordinate. Segment `j`
/// has `bins_j` bins of width `width_j`; the segments follow each other without gap from `y0`.
/// Bin `k` covers `[lower_edge(k), lower_edge(k) + width(k))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WearGrid {
    /// Origin of each segment (`origin[0] = y0`, `origin[j+1] = origin[j] + bins_j · width_j`).
    origin: [f64; MAX_SEGMENTS],
    /// Bin width of each segment.
    width: [f64; MAX_SEGMENTS],
    /// First bin of each segment.
    first: [usize; MAX_SEGMENTS],
    /// Bins of each segment (0 for an unused segment).
    bins: [usize; MAX_SEGMENTS],
    /// Used segments (≥ 1 once valid).
    segments: usize,
}

impl WearGrid {
    /// No grid (every query is outside; `const` placeholder).
    pub const EMPTY: WearGrid = WearGrid {
        origin: [0.0; MAX_SEGMENTS],
        width: [0.0; MAX_SEGMENTS],
        first: [0; MAX_SEGMENTS],
        bins: [0; MAX_SEGMENTS],
        segments: 0,
    };

    /// The uniform grid `y0 + k·dy`, `k = 0..bins` (`None` unless `y0`, `dy` are finite,
    /// `dy > 0` and `bins > 0`).
    pub const fn uniform(y0: f64, dy: f64, bins: usize) -> Option<Self> {
        Self::graded(y0, &[(dy, bins)])
    }

    /// Consecutive segments `(width, bins)` from `y0` (1 to [`MAX_SEGMENTS`] of them; `None`
    /// for a non-finite or non-positive width, an empty segment or too many segments).
    pub const fn graded(y0: f64, segments: &[(f64, usize)]) -> Option<Self> {
        if segments.is_empty() || segments.len() > MAX_SEGMENTS || !y0.is_finite() {
            return None;
        }
        let mut g = Self::EMPTY;
        let mut at = y0;
        let mut k = 0usize;
        let mut j = 0usize;
        while j < segments.len() {
            let (w, n) = segments[j];
            if !(w.is_finite() && w > 0.0) || n == 0 {
                return None;
            }
            g.origin[j] = at;
            g.width[j] = w;
            g.first[j] = k;
            g.bins[j] = n;
            at += n as f64 * w;
            k += n;
            j += 1;
        }
        if !at.is_finite() {
            return None;
        }
        g.segments = segments.len();
        Some(g)
    }

    /// Number of bins.
    pub const fn bins(&self) -> usize {
        let mut s = 0;
        let mut j = 0;
        while j < self.segments {
            s += self.bins[j];
            j += 1;
        }
        s
    }

    /// `(y0, dy)` if the grid is uniform (one segment).
    pub fn as_uniform(&self) -> Option<(f64, f64)> {
        (self.segments == 1).then_some((self.origin[0], self.width[0]))
    }

    /// First edge \[m\].
    pub const fn start(&self) -> f64 {
        self.origin[0]
    }

    /// Last edge \[m\] (the upper edge of the last bin).
    pub const fn end(&self) -> f64 {
        if self.segments == 0 {
            return self.origin[0];
        }
        let j = self.segments - 1;
        self.origin[j] + self.bins[j] as f64 * self.width[j]
    }

    /// Edge `k = 0..=bins()`: the lower edge of bin `k`, and [`Self::end`] for `k = bins()`
    /// (e.g. the knots of a wheel profile whose bins match its knot intervals).
    pub fn edge(&self, k: usize) -> f64 {
        if k >= self.bins() {
            self.end()
        } else {
            self.lower_edge(k)
        }
    }

    /// Segment index of bin `k` (the last used segment for `k` beyond the grid).
    fn segment_of_bin(&self, k: usize) -> usize {
        let mut j = 0;
        while j + 1 < self.segments && k >= self.first[j + 1] {
            j += 1;
        }
        j
    }

    /// Segment `(origin, width, first bin)` of bin `k`.
    fn seg(&self, k: usize) -> (f64, f64, usize) {
        let j = self.segment_of_bin(k);
        (
            self.origin.get(j).copied().unwrap_or(0.0),
            self.width.get(j).copied().unwrap_or(0.0),
            self.first.get(j).copied().unwrap_or(0),
        )
    }

    /// Lower edge of bin `k` \[m\] (`y0 + k·dy` on a uniform grid).
    pub fn lower_edge(&self, k: usize) -> f64 {
        let (o, w, f) = self.seg(k);
        if f == 0 {
            o + k as f64 * w
        } else {
            o + (k - f) as f64 * w
        }
    }

    /// Width of bin `k` \[m\].
    pub fn width(&self, k: usize) -> f64 {
        self.seg(k).1
    }

    /// Centre of bin `k` \[m\] (`y0 + (k + ½)·dy` on a uniform grid).
    pub fn centre(&self, k: usize) -> f64 {
        let (o, w, f) = self.seg(k);
        if f == 0 {
            o + (k as f64 + 0.5) * w
        } else {
            o + ((k - f) as f64 + 0.5) * w
        }
    }

    /// Width of the bins of segment `j` (for per-segment factors), 0 beyond the used ones.
    pub fn segment_width(&self, j: usize) -> f64 {
        if j < self.segments {
            self.width.get(j).copied().unwrap_or(0.0)
        } else {
            0.0
        }
    }

    /// Segment of bin `k` (for [`Self::segment_width`]).
    pub fn segment(&self, k: usize) -> usize {
        self.segment_of_bin(k)
    }

    /// Continuous bin coordinate of `y`: bin `k` is `[k, k + 1)` (`(y − y0)/dy` on a uniform
    /// grid); below the grid it is negative, above it `≥ bins()` (extrapolated with the first
    /// and the last segment's width).
    pub fn locate(&self, y: f64) -> f64 {
        let mut j = 0;
        while j + 1 < self.segments && self.origin.get(j + 1).is_some_and(|&o| y >= o) {
            j += 1;
        }
        let (o, w, f) = (
            self.origin.get(j).copied().unwrap_or(0.0),
            self.width.get(j).copied().unwrap_or(1.0),
            self.first.get(j).copied().unwrap_or(0),
        );
        if f == 0 {
            (y - o) / w
        } else {
            f as f64 + (y - o) / w
        }
    }

    /// Linear interpolation of the bin-centred values `v` (one per bin) at `y`: between the
    /// centres of neighbouring bins, constant from the first/last centre to the grid's ends,
    /// 0 outside the grid. On a uniform grid the expressions of the former `y0 + k·dy` code.
    pub fn interpolate(&self, v: &[f64], y: f64) -> f64 {
        let m = v.len();
        if m == 0 {
            return 0.0;
        }
        if let Some((y0, dy)) = self.as_uniform() {
            let u = (y - y0) / dy - 0.5;
            if !(u >= -0.5 && u <= m as f64 - 0.5) {
                return 0.0;
            }
            let u = math::clamp(u, 0.0, (m - 1) as f64);
            let k = math::floor(u);
            let t = u - k;
            let k = k as usize;
            let a = v.get(k).copied().unwrap_or(0.0);
            let b = v.get(k + 1).copied().unwrap_or(a);
            return a + t * (b - a);
        }
        let u = self.locate(y);
        if !(u >= 0.0 && u <= m as f64) {
            return 0.0;
        }
        let k = (math::floor(u) as usize).min(m - 1);
        let c = self.centre(k);
        let (lo, hi) = if y >= c {
            (k, k + 1)
        } else if k > 0 {
            (k - 1, k)
        } else {
            (0, 0)
        };
        let a = v.get(lo).copied().unwrap_or(0.0);
        if hi == lo || hi >= m {
            return a;
        }
        let b = v.get(hi).copied().unwrap_or(a);
        let (c0, c1) = (self.centre(lo), self.centre(hi));
        let t = math::clamp((y - c0) / (c1 - c0), 0.0, 1.0);
        a + t * (b - a)
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    #[test]
    fn uniform_grid_is_the_plain_formula() {
        let (y0, dy) = (-0.070, 0.1e-3);
        let g = WearGrid::uniform(y0, dy, 1301).unwrap();
        assert_eq!(g.bins(), 1301);
        for k in [0usize, 1, 7, 650, 1300] {
            assert_eq!(g.lower_edge(k).to_bits(), (y0 + k as f64 * dy).to_bits());
            assert_eq!(
                g.centre(k).to_bits(),
                (y0 + (k as f64 + 0.5) * dy).to_bits()
            );
            assert_eq!(g.width(k), dy);
        }
        for y in [-0.08, -0.07, -0.0123, 0.0, 0.06] {
            assert_eq!(g.locate(y).to_bits(), ((y - y0) / dy).to_bits());
        }
    }

    #[test]
    fn graded_grid_tiles_and_interpolates() {
        let g = WearGrid::graded(-0.070, &[(2e-3, 14), (0.5e-3, 128), (2.375e-3, 16)]).unwrap();
        assert_eq!(g.bins(), 158);
        assert!(g.as_uniform().is_none());
        assert!((g.lower_edge(14) - -0.042).abs() < 1e-15);
        assert!((g.lower_edge(142) - 0.022).abs() < 1e-15);
        assert!((g.lower_edge(157) + g.width(157) - 0.060).abs() < 1e-15);
        for k in 0..158 {
            let c = g.centre(k);
            let u = g.locate(c);
            assert!((u - (k as f64 + 0.5)).abs() < 1e-9, "bin {k}: {u}");
            assert!(g.locate(g.lower_edge(k) + 1e-12) >= k as f64);
        }
        // Linear between centres: a linear function of y is reproduced between the first and
        // the last centre.
        let v: std::vec::Vec<f64> = (0..158).map(|k| 3.0 * g.centre(k) + 1.0).collect();
        let mut y = g.centre(0);
        while y < g.centre(157) {
            assert!(
                (g.interpolate(&v, y) - (3.0 * y + 1.0)).abs() < 1e-12,
                "{y}"
            );
            y += 0.37e-3;
        }
        assert_eq!(g.interpolate(&v, -0.0701), 0.0);
        assert_eq!(g.interpolate(&v, 0.0601), 0.0);
        assert_eq!(g.interpolate(&v, -0.0700), v[0]);
        assert!(WearGrid::graded(0.0, &[(1e-3, 0)]).is_none());
        assert!(WearGrid::graded(0.0, &[(1e-3, 1); 4]).is_none());
        assert!(WearGrid::graded(0.0, &[(-1e-3, 1)]).is_none());
    }
}
