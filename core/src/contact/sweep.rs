//! Contact geometry functions over the wheelset's lateral displacement — what GENSYS's KPF
//! pre-processor tabulates: per position the contact point(s), contact angle(s) and rolling
//! radius of each wheel, the rolling-radius difference `Δr(y)`, the roll and the number of
//! contacts.
//!
//! The sweep is a streaming, allocation-free loop: [`sweep`] solves every position of a uniform
//! grid (warm-starting each roll iteration from the previous position) and hands each result to
//! a callback, so the caller decides what to keep (a CSV row, a Δr array, …).

use crate::contact::{ContactError, ContactGeometry, ContactWork, WheelsetContact};
use crate::math;

/// A uniform grid of lateral displacements `from, from + step, …, to` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LateralGrid {
    /// First displacement \[m\].
    pub from: f64,
    /// Last displacement \[m\] (included when it lies on the grid within 1e-9 of a step).
    pub to: f64,
    /// Step \[m\] (> 0).
    pub step: f64,
}

impl Default for LateralGrid {
    /// −10 … 10 mm in steps of 0.1 mm (201 positions).
    fn default() -> Self {
        Self {
            from: -10e-3,
            to: 10e-3,
            step: 0.1e-3,
        }
    }
}

impl LateralGrid {
    /// Number of grid positions, or an error for an invalid grid.
    pub fn len(&self) -> Result<usize, ContactError> {
        let ok = self.from.is_finite() && self.to.is_finite() && self.step.is_finite();
        if !ok || self.step <= 0.0 || self.to < self.from {
            return Err(ContactError::InvalidParameter);
        }
        let n = math::floor((self.to - self.from) / self.step + 1e-9);
        if n > 1e7 {
            return Err(ContactError::InvalidParameter);
        }
        Ok(n as usize + 1)
    }

    /// `true` if the grid has no positions (never, for a valid grid).
    pub fn is_empty(&self) -> bool {
        self.len().map_or(true, |n| n == 0)
    }

    /// Displacement of position `i` (computed as `from + i·step`, not accumulated).
    pub fn at(&self, i: usize) -> f64 {
        self.from + self.step * i as f64
    }
}

/// Solve every position of `grid` with the wheel loads `loads` (`[left, right]`, N) and call
/// `row` with each result in increasing `y`. The roll iteration of each position starts from the
/// previous position's roll. Stops at the first error (returned with its position index).
pub fn sweep<const N: usize, const R: usize, const C: usize, const F: usize>(
    geometry: &ContactGeometry<'_, N, R>,
    grid: &LateralGrid,
    loads: [f64; 2],
    work: &mut ContactWork<C, F>,
    mut row: impl FnMut(usize, &WheelsetContact),
) -> Result<usize, (usize, ContactError)> {
    let n = grid.len().map_err(|e| (0, e))?;
    // Left to right, each roll iteration warm-started from the quadratic extrapolation of the
    // three previous positions' rolls (the solver falls back to a bracketing full-scan iteration
    // when a warm start does not converge). A good guess lets the solver skip its verification
    // rescan.
    let mut hist: [Option<f64>; 3] = [None; 3];
    for i in 0..n {
        let y = grid.at(i);
        let guess = match hist {
            [Some(a), Some(b), Some(c)] => 3.0 * a - 3.0 * b + c,
            [Some(a), Some(b), None] => 2.0 * a - b,
            [Some(a), None, _] => a,
            _ => 0.0,
        };
        let c = match (geometry.solve(y, loads, guess, work), hist[0]) {
            (Ok(c), _) => c,
            // A contact jump can make the extrapolation a poor guess: retry from the last roll.
            (Err(_), Some(last)) => geometry.solve(y, loads, last, work).map_err(|e| (i, e))?,
            (Err(e), None) => return Err((i, e)),
        };
        hist = [Some(c.roll), hist[0], hist[1]];
        row(i, &c);
    }
    Ok(n)
}

/// Fill `out` with `Δr(y) = r_left − r_right` \[m\] on `grid` (rigid contact, main points) and
/// return the number of values. A position where a wheel has no contact is an error
/// ([`ContactError::NoConvergence`] at its index), since Δr is undefined there.
pub fn delta_r_table<const N: usize, const R: usize, const C: usize, const F: usize>(
    geometry: &ContactGeometry<'_, N, R>,
    grid: &LateralGrid,
    work: &mut ContactWork<C, F>,
    out: &mut [f64],
) -> Result<usize, (usize, ContactError)> {
    let n = grid.len().map_err(|e| (0, e))?;
    if out.len() < n {
        return Err((0, ContactError::InvalidParameter));
    }
    let mut missing: Option<usize> = None;
    sweep(geometry, grid, [0.0, 0.0], work, |i, c| match c.delta_r() {
        Some(d) => {
            if let Some(slot) = out.get_mut(i) {
                *slot = d;
            }
        }
        None => {
            missing.get_or_insert(i);
        }
    })?;
    match missing {
        Some(i) => Err((i, ContactError::NoConvergence)),
        None => Ok(n),
    }
}
