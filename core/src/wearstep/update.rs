//! The profile update of a wear step (module docs of [`crate::wearstep`], "Profile update"):
//! the step wear interpolated on the profile ([`depth_at`]),
//! and the moved, resampled profile ([`updated_profile`]; the profile smoothing acts on the
//! normal depth along the arc, so the update only removes material), built in place in the
//! workspace's [`Scratch`].

use super::{WearStepError, WearStepParams};
use crate::math;
use crate::profile::spline::{self, SmoothingWork};
use crate::profile::{Profile, ProfileError};
use crate::wear::WearGrid;

/// The `N`-point buffers of [`super::WearWork`] that the profile update builds in.
pub(crate) struct Scratch<'w, const N: usize> {
    pub(crate) py: &'w mut [f64; N],
    pub(crate) pz: &'w mut [f64; N],
    pub(crate) fz: &'w mut [f64; N],
    pub(crate) fm: &'w mut [f64; N],
    pub(crate) prof: &'w mut Profile<N>,
    pub(crate) smooth: &'w mut SmoothingWork<N>,
}

/// Linear interpolation of a bin-centred distribution at `y` (0 outside the grid;
/// [`WearGrid::interpolate`]).
pub(crate) fn depth_at<const M: usize>(depth: &[f64; M], grid: &WearGrid, y: f64) -> f64 {
    grid.interpolate(depth, y)
}

/// Floor below which a smoothed depth is a tail of the smoothing splines, not wear: 1e-9 of
/// the step's deepest bin (the Reinsch splines leave tails of ~1e-20 far from the worn zone).
const TAIL: f64 = 1e-9;

/// Trapezoidal integral of `f` over the abscissae `x` (the same length).
fn trapezoid(x: &[f64], f: &[f64]) -> f64 {
    let mut a = 0.0;
    for (xs, fs) in x.windows(2).zip(f.windows(2)) {
        if let ([x0, x1], [f0, f1]) = (xs, fs) {
            a += 0.5 * (f0 + f1) * (x1 - x0);
        }
    }
    a
}

/// The updated `profile` (module docs, "Profile update") into `s.prof`, in place. The update
/// only removes material:
/// 1. the step depth `d(s)` at the old knots (normal depth, along the arc `s`);
/// 2. profile smoothing (`params.profile_smoothing`) of the **normal depth field** along the
///    arc, not of `z(y)`: a Reinsch spline of `d(s)`, clamped to `≥ 0` (tails below
///    [`TAIL`]` · top` dropped), re-scaled to the unsmoothed `∫ d ds`: the removed area is
///    conserved and no point moves outward; the unworn shape is kept exactly;
/// 3. every knot moved by `d` along its inward normal (fold check);
/// 4. with `params.profile_step > 0`: resampled on the old profile's grid `y_min,old + k·step`
///    over the **old** range (the extent is kept; grid points beyond a moved end take the
///    end's height), each grid height clamped to `≥` the old profile's there (material lies
///    above the curve: the new profile is then never outside the old one).
#[allow(clippy::too_many_arguments)]
pub(crate) fn updated_profile<const N: usize, const M: usize>(
    index: usize,
    profile: &Profile<N>,
    depth: &[f64; M],
    grid: &WearGrid,
    params: &WearStepParams,
    top: f64,
    s: &mut Scratch<'_, N>,
) -> Result<(), WearStepError> {
    let bad = |error| WearStepError::InvalidProfile {
        profile: index,
        error,
    };
    let kind = profile.kind();
    let n = profile.len().min(N);
    let ys = profile.y();
    let zs = profile.z();
    // 1. Arc coordinate (chords) into `fz`, depth at the knots into `fm`.
    let mut arc = 0.0;
    let mut last: Option<(f64, f64)> = None;
    for (i, ((&y, &z), (os, od))) in ys
        .iter()
        .zip(zs.iter())
        .zip(s.fz.iter_mut().zip(s.fm.iter_mut()))
        .enumerate()
    {
        let w = depth_at(depth, grid, y);
        if !(w.is_finite() && w >= 0.0) {
            return Err(bad(ProfileError::NonFinite { index: i }));
        }
        if let Some((y0, z0)) = last {
            let (dy, dz) = (y - y0, z - z0);
            arc += math::sqrt(dy * dy + dz * dz);
        }
        last = Some((y, z));
        *os = arc;
        *od = w;
    }
    let area = trapezoid(s.fz.get(..n).unwrap_or(&[]), s.fm.get(..n).unwrap_or(&[]));
    // 2. Smoothing of the normal depth along the arc, area conserving, never negative.
    if params.profile_smoothing > 0.0 && area > 0.0 && n >= 3 {
        let (x, d) = (s.fz.get(..n).unwrap_or(&[]), s.fm.get(..n).unwrap_or(&[]));
        let (f, m) = (
            s.py.get_mut(..n).unwrap_or(&mut []),
            s.pz.get_mut(..n).unwrap_or(&mut []),
        );
        spline::smoothing_spline(
            x,
            d,
            spline::lambda_for_wavelength(params.profile_smoothing),
            f,
            m,
            s.smooth,
        )
        .map_err(|e| bad(ProfileError::from(e)))?;
        let floor = TAIL * top;
        for v in f.iter_mut() {
            if v.is_nan() || *v <= floor {
                *v = 0.0;
            }
        }
        let smoothed = trapezoid(x, f);
        if smoothed > 0.0 {
            let scale = area / smoothed;
            for (o, v) in s.fm.iter_mut().zip(s.py.iter()).take(n) {
                *o = v * scale;
            }
        }
    }
    // 3. The moved knots.
    let mut prev = f64::NEG_INFINITY;
    for (i, (((&y, &z), &w), (oy, oz))) in ys
        .iter()
        .zip(zs.iter())
        .zip(s.fm.iter())
        .zip(s.py.iter_mut().zip(s.pz.iter_mut()))
        .enumerate()
    {
        let slope = profile
            .eval_on(i.min(n.saturating_sub(2)), y)
            .map_or(0.0, |v| v.slope);
        let q = math::sqrt(1.0 + slope * slope);
        let (sin_g, cos_g) = (slope / q, 1.0 / q);
        let (ny, nz) = (y - w * sin_g, z + w * cos_g);
        if !(ny.is_finite() && nz.is_finite()) {
            return Err(bad(ProfileError::NonFinite { index: i }));
        }
        if ny <= prev {
            return Err(WearStepError::Fold { profile: index, y });
        }
        prev = ny;
        *oy = ny;
        *oz = nz;
    }
    {
        let (py, pz) = (s.py.get(..n).unwrap_or(&[]), s.pz.get(..n).unwrap_or(&[]));
        s.prof.fill_from_slices(kind, py, pz).map_err(bad)?;
    }
    if params.profile_step > 0.0 {
        // 4. Resample on the old profile's grid over the old range (the grid of
        // `resample_range_into(y_min_old, y_max_old, step)`: a uniformly spaced profile stays
        // uniform on the same knots, and the contact scan visits its knots directly).
        let step = params.profile_step;
        let (y0, y1) = (profile.y_min(), profile.y_max());
        if y1.is_nan() || y0.is_nan() || y1 <= y0 {
            return Err(bad(ProfileError::InvalidArgument));
        }
        let span = (y1 - y0) / step;
        let whole = math::floor(span + 1e-9);
        let ends_on_grid = (span - whole).abs() < 1e-9;
        let needed = whole + if ends_on_grid { 1.0 } else { 2.0 };
        if needed.is_nan() || needed > N as f64 {
            return Err(bad(ProfileError::Capacity {
                capacity: N,
                needed: needed as usize,
            }));
        }
        let count = needed as usize;
        let moved = &*s.prof;
        let (mlo, mhi) = (moved.y_min(), moved.y_max());
        let mz = moved.z();
        let (z_first, z_last) = (
            mz.first().copied().unwrap_or(0.0),
            mz.last().copied().unwrap_or(0.0),
        );
        let (mut hm, mut ho) = (0usize, 0usize);
        let (mn, on) = (moved.len(), n);
        let my = moved.y();
        for (i, (oy, oz)) in s.py.iter_mut().zip(s.pz.iter_mut()).take(count).enumerate() {
            let yi = if i + 1 == count {
                y1
            } else {
                y0 + step * i as f64
            };
            let zn = if yi <= mlo {
                z_first
            } else if yi >= mhi {
                z_last
            } else {
                while hm + 2 < mn && my.get(hm + 1).is_some_and(|v| *v <= yi) {
                    hm += 1;
                }
                moved
                    .value_on(hm, yi)
                    .ok_or(bad(ProfileError::OutOfRange))?
            };
            while ho + 2 < on && ys.get(ho + 1).is_some_and(|v| *v <= yi) {
                ho += 1;
            }
            let zo = profile
                .value_on(ho, yi)
                .ok_or(bad(ProfileError::OutOfRange))?;
            *oy = yi;
            *oz = zn.max(zo);
        }
        let (py, pz) = (
            s.py.get(..count).unwrap_or(&[]),
            s.pz.get(..count).unwrap_or(&[]),
        );
        s.prof.fill_from_slices(kind, py, pz).map_err(bad)?;
    }
    if let Some(i) = s.prof.z().iter().position(|z| !z.is_finite()) {
        return Err(bad(ProfileError::NonFinite { index: i }));
    }
    Ok(())
}
