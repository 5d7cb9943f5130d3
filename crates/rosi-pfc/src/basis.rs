//! Polynomial basis functions of the future input (eq. 4.9) and their responses through the
//! integrator of eq. 4.4 (with eq. 4.10 corrected to accumulate, DESIGN.md correction 6).
//!
//! `u(k+i) = sum_j mu_j U_j(i)` with `U_1 = 1` (step), `U_2 = i/H` (ramp), `U_3 = (i/H)^2`
//! (parabola), `H` the horizon in samples. The thesis writes `i` and `i^2`; dividing by `H`
//! spans the same functions and keeps the normal equations well conditioned. All three are
//! `U_j(0) = [1, 0, 0]`, so the first move of eq. 4.20 is `u(k) = mu_1`.

/// Largest number of basis functions.
pub const MAX_BASIS: usize = 3;

/// The polynomial basis over a horizon of `horizon` samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Basis {
    count: usize,
    horizon: f64,
}

impl Basis {
    /// `count` functions (1 to [`MAX_BASIS`], checked by the configuration) over `horizon`
    /// samples (at least 1).
    pub fn new(count: usize, horizon: usize) -> Self {
        Self {
            count: count.clamp(1, MAX_BASIS),
            horizon: horizon.max(1) as f64,
        }
    }

    /// Number of functions.
    pub fn count(&self) -> usize {
        self.count
    }

    /// `U_j(i)` for the function `j` (0-based: 0 step, 1 ramp, 2 parabola) at sample `i`.
    pub fn value(&self, j: usize, i: usize) -> f64 {
        (i as f64 / self.horizon).powi(j as i32)
    }

    /// The integrator's response at sample `n` to function `j` with unit gain, in units of one
    /// sample time: `sum_{m=0}^{n-1} U_j(m)` (closed-form power sums). Multiply by the sample
    /// time (s) to get the angle change per unit gain, rad per rad/s.
    pub fn accumulated(&self, j: usize, n: usize) -> f64 {
        let n = n as f64;
        let h = self.horizon;
        match j {
            0 => n,
            1 => n * (n - 1.0) / (2.0 * h),
            _ => (n - 1.0) * n * (2.0 * n - 1.0) / (6.0 * h * h),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accumulated_is_the_running_sum() {
        let b = Basis::new(3, 60);
        for j in 0..3 {
            let mut sum = 0.0;
            for n in 0..=60 {
                assert!((b.accumulated(j, n) - sum).abs() < 1e-9, "j {j} n {n}");
                sum += b.value(j, n);
            }
        }
    }
}
