//! Forward-mode automatic differentiation with six partials: the cost's gradient with respect
//! to one sample's velocity and acceleration (the flat outputs' first and second derivatives)
//! is exact, not a finite difference. The chain to the Bezier coefficients is linear and done
//! by hand in `cost`.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Number of partials: velocity x, y, z and acceleration x, y, z.
pub const N: usize = 6;

/// A value and its partial derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual {
    /// The value.
    pub v: f64,
    /// Its partials.
    pub d: [f64; N],
}

impl Dual {
    /// A constant.
    pub const fn c(v: f64) -> Self {
        Self { v, d: [0.0; N] }
    }

    /// The `i`-th independent variable with value `v`.
    pub fn var(v: f64, i: usize) -> Self {
        let mut d = [0.0; N];
        d[i] = 1.0;
        Self { v, d }
    }

    fn chain(self, v: f64, dv: f64) -> Self {
        let mut d = self.d;
        for x in &mut d {
            *x *= dv;
        }
        Self { v, d }
    }

    /// Square root.
    pub fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        self.chain(r, if r > 0.0 { 0.5 / r } else { 0.0 })
    }

    /// Sine.
    pub fn sin(self) -> Self {
        self.chain(self.v.sin(), self.v.cos())
    }

    /// Cosine.
    pub fn cos(self) -> Self {
        self.chain(self.v.cos(), -self.v.sin())
    }

    /// Exponential.
    pub fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e)
    }

    /// Arcsine, its argument clamped to [-1, 1] (a zero derivative at the clamp).
    pub fn asin(self) -> Self {
        let x = self.v.clamp(-1.0, 1.0);
        let k = 1.0 - x * x;
        self.chain(x.asin(), if k > 1e-12 { 1.0 / k.sqrt() } else { 0.0 })
    }

    /// `atan2(self, x)`.
    pub fn atan2(self, x: Dual) -> Self {
        let r2 = self.v * self.v + x.v * x.v;
        let v = self.v.atan2(x.v);
        if r2 <= 0.0 {
            return Dual::c(v);
        }
        let mut d = [0.0; N];
        for (i, di) in d.iter_mut().enumerate() {
            *di = (x.v * self.d[i] - self.v * x.d[i]) / r2;
        }
        Self { v, d }
    }

    /// The square.
    pub fn sq(self) -> Self {
        self * self
    }
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(o.d) {
            *a += b;
        }
        Dual { v: self.v + o.v, d }
    }
}

impl Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        self + (-o)
    }
}

impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        self.chain(-self.v, -1.0)
    }
}

impl Mul for Dual {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        let mut d = [0.0; N];
        for (i, di) in d.iter_mut().enumerate() {
            *di = self.d[i] * o.v + self.v * o.d[i];
        }
        Dual { v: self.v * o.v, d }
    }
}

impl Div for Dual {
    type Output = Dual;
    fn div(self, o: Dual) -> Dual {
        let inv = 1.0 / o.v;
        let mut d = [0.0; N];
        for (i, di) in d.iter_mut().enumerate() {
            *di = (self.d[i] - self.v * inv * o.d[i]) * inv;
        }
        Dual { v: self.v * inv, d }
    }
}

impl Mul<f64> for Dual {
    type Output = Dual;
    fn mul(self, k: f64) -> Dual {
        self.chain(self.v * k, k)
    }
}

impl Add<f64> for Dual {
    type Output = Dual;
    fn add(self, k: f64) -> Dual {
        Dual {
            v: self.v + k,
            d: self.d,
        }
    }
}

/// The arithmetic the flatness inverse needs, for plain numbers (the cost alone) and duals (the
/// cost and its gradient), so one formula serves both.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Mul<f64, Output = Self>
    + Add<f64, Output = Self>
{
    /// Its value.
    fn value(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Arcsine (argument clamped to [-1, 1]).
    fn asin(self) -> Self;
    /// `atan2(self, x)`.
    fn atan2(self, x: Self) -> Self;
    /// The square.
    fn sq(self) -> Self {
        self * self
    }
    /// `f(self)` for an outside function with value `f` and slope `slope` at `self`.
    fn through(self, f: f64, slope: f64) -> Self;
}

impl Scalar for f64 {
    fn through(self, f: f64, _slope: f64) -> Self {
        f
    }
    fn value(self) -> f64 {
        self
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn asin(self) -> Self {
        self.clamp(-1.0, 1.0).asin()
    }
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
}

impl Scalar for Dual {
    fn through(self, f: f64, slope: f64) -> Self {
        self.chain(f, slope)
    }
    fn value(self) -> f64 {
        self.v
    }
    fn sqrt(self) -> Self {
        Dual::sqrt(self)
    }
    fn asin(self) -> Self {
        Dual::asin(self)
    }
    fn atan2(self, x: Self) -> Self {
        Dual::atan2(self, x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let f = |a: Dual, b: Dual| {
            (a * b + a.sin()).atan2(b.sq() + 1.0) + (a / b).exp().sqrt() + (a * 0.1).asin()
        };
        let (a0, b0) = (0.7, 1.9);
        let r = f(Dual::var(a0, 0), Dual::var(b0, 1));
        let h = 1e-6;
        let fa = |a: f64, b: f64| f(Dual::c(a), Dual::c(b)).v;
        let da = (fa(a0 + h, b0) - fa(a0 - h, b0)) / (2.0 * h);
        let db = (fa(a0, b0 + h) - fa(a0, b0 - h)) / (2.0 * h);
        assert!((r.d[0] - da).abs() < 1e-7, "{} vs {da}", r.d[0]);
        assert!((r.d[1] - db).abs() < 1e-7, "{} vs {db}", r.d[1]);
    }
}
