//! Auto-compensation of the independent model (eq. 4.11-4.13): the predicted model error.
//!
//! `e(k) = y_p(k) - y_m(k)` is the difference between the measured output and the output of the
//! independent model. The predicted error is `e^(k+i) = e(k) + sum_{j=1}^{r} e_j i^j`, the
//! polynomial of degree `r` through the last `r + 1` errors (Newton's backward differences):
//! `r = 0` holds the error, `r = 1` extrapolates its slope, `r = 2` its curvature.

use nalgebra::Vector2;

/// Largest extrapolation degree.
pub const MAX_DEGREE: usize = 2;

/// The error history of every output and its polynomial extrapolation.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorPredictor {
    degree: usize,
    enabled: bool,
    /// `history[0]` is e(k), `history[1]` e(k-1), ...
    history: [Vector2<f64>; MAX_DEGREE + 1],
    len: usize,
}

impl ErrorPredictor {
    /// A predictor of degree `degree` (0 to [`MAX_DEGREE`], checked by the configuration);
    /// when `enabled` is false it predicts zero error (no auto-compensation).
    pub fn new(degree: usize, enabled: bool) -> Self {
        Self {
            degree: degree.min(MAX_DEGREE),
            enabled,
            history: [Vector2::zeros(); MAX_DEGREE + 1],
            len: 0,
        }
    }

    /// Forgets the history.
    pub fn reset(&mut self) {
        self.len = 0;
    }

    /// Records the error of the current sample, e(k) (output units).
    pub fn push(&mut self, error: Vector2<f64>) {
        self.history.rotate_right(1);
        self.history[0] = error;
        self.len = (self.len + 1).min(MAX_DEGREE + 1);
    }

    /// The current error e(k), or zero when disabled.
    pub fn current(&self) -> Vector2<f64> {
        if self.enabled && self.len > 0 {
            self.history[0]
        } else {
            Vector2::zeros()
        }
    }

    /// The predicted error `e^(k+i|k)` i samples ahead.
    pub fn predict(&self, i: usize) -> Vector2<f64> {
        if !self.enabled || self.len == 0 {
            return Vector2::zeros();
        }
        let h = &self.history;
        // Use the highest degree the history supports.
        let degree = self.degree.min(self.len - 1);
        let i = i as f64;
        let mut e = h[0];
        if degree >= 1 {
            e += (h[0] - h[1]) * i;
        }
        if degree >= 2 {
            e += (h[0] - 2.0 * h[1] + h[2]) * (i * (i + 1.0) / 2.0);
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrapolation_is_exact_for_polynomials_of_its_degree() {
        let f = |k: f64| Vector2::new(0.3 - 0.02 * k + 0.001 * k * k, 1.0 + 0.5 * k);
        let mut p = ErrorPredictor::new(2, true);
        for k in 0..5 {
            p.push(f(k as f64));
        }
        for i in 0..10 {
            assert!((p.predict(i) - f(4.0 + i as f64)).norm() < 1e-12);
        }
        let mut hold = ErrorPredictor::new(0, true);
        hold.push(f(0.0));
        hold.push(f(1.0));
        assert_eq!(hold.predict(7), f(1.0));
    }

    #[test]
    fn disabled_predicts_zero() {
        let mut p = ErrorPredictor::new(1, false);
        p.push(Vector2::new(1.0, 2.0));
        assert_eq!(p.predict(3), Vector2::zeros());
        assert_eq!(p.current(), Vector2::zeros());
    }
}
