//! The one place where non-basic floating-point functions come from.
//!
//! Every transcendental or rounding function used by `wearcore` goes through this module,
//! which forwards to the pure-Rust [`libm`] crate. `std`'s float methods call the platform's
//! C library (glibc on the build host, nothing on a microcontroller) whose results differ in
//! the last bits between platforms; libm gives bit-identical results on the host and on the
//! Cortex-M target. Basic IEEE operations (`+ - * /`, comparisons, `min`/`max`) are exact
//! everywhere and are used directly.

/// π.
pub const PI: f64 = core::f64::consts::PI;

/// Square root.
#[inline]
pub fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}
/// Cube root.
#[inline]
pub fn cbrt(x: f64) -> f64 {
    libm::cbrt(x)
}
/// Absolute value.
#[inline]
pub fn abs(x: f64) -> f64 {
    libm::fabs(x)
}
/// `x` with the sign of `s`.
#[inline]
pub fn copysign(x: f64, s: f64) -> f64 {
    libm::copysign(x, s)
}
/// Sine.
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}
/// Cosine.
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}
/// Tangent.
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}
/// Arc sine.
#[inline]
pub fn asin(x: f64) -> f64 {
    libm::asin(x)
}
/// Arc cosine.
#[inline]
pub fn acos(x: f64) -> f64 {
    libm::acos(x)
}
/// Arc tangent.
#[inline]
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}
/// Four-quadrant arc tangent of `y / x`.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}
/// `sqrt(x² + y²)` without undue overflow.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}
/// Exponential.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}
/// Natural logarithm.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}
/// `x` raised to the power `y`.
#[inline]
pub fn pow(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}
/// Largest integer value not greater than `x`.
#[inline]
pub fn floor(x: f64) -> f64 {
    libm::floor(x)
}
/// Smallest integer value not less than `x`.
#[inline]
pub fn ceil(x: f64) -> f64 {
    libm::ceil(x)
}
/// Nearest integer, halfway cases away from zero.
#[inline]
pub fn round(x: f64) -> f64 {
    libm::round(x)
}
/// `x` clamped to `[lo, hi]` (NaN stays NaN).
#[inline]
pub fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// Golden-section search for a minimum of `f` on `[a, b]` (unimodal there): shrinks the bracket
/// until it is narrower than `tol` or `max_iter` steps were taken, and returns the better of the
/// two final interior points as `(x, f(x))`. An error of `f` stops the search and is returned.
pub fn golden_min<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    a: f64,
    b: f64,
    tol: f64,
    max_iter: u32,
) -> Result<(f64, f64), E> {
    let inv_phi = 0.5 * (sqrt(5.0) - 1.0);
    let (mut a, mut b) = (a, b);
    let mut c = b - inv_phi * (b - a);
    let mut d = a + inv_phi * (b - a);
    let (mut fc, mut fd) = (f(c)?, f(d)?);
    for _ in 0..max_iter {
        if abs(b - a) <= tol {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - inv_phi * (b - a);
            fc = f(c)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + inv_phi * (b - a);
            fd = f(d)?;
        }
    }
    Ok(if fc < fd { (c, fc) } else { (d, fd) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forwards_to_libm() {
        assert_eq!(sqrt(2.0).to_bits(), libm::sqrt(2.0).to_bits());
        assert_eq!(atan2(1.0, -1.0), 3.0 * PI / 4.0);
        assert_eq!(clamp(5.0, 0.0, 1.0), 1.0);
        assert_eq!(clamp(-5.0, 0.0, 1.0), 0.0);
        assert!(clamp(f64::NAN, 0.0, 1.0).is_nan());
        assert_eq!(cbrt(27.0), 3.0);
    }

    #[test]
    fn golden_min_finds_a_parabola_minimum() {
        let r: Result<(f64, f64), ()> =
            golden_min(|x| Ok((x - 0.3) * (x - 0.3)), -1.0, 1.0, 1e-12, 200);
        let (x, fx) = r.unwrap();
        assert!((x - 0.3).abs() < 1e-11 && fx < 1e-22, "{x} {fx}");
        let e: Result<(f64, f64), u8> = golden_min(|_| Err(7), 0.0, 1.0, 1e-9, 10);
        assert_eq!(e, Err(7));
    }
}
