//! The saturator of Fig. 4.12, a rate limit, and the joint-workspace guard.
//!
//! The limited move is what the flippers are commanded and what the independent model is fed
//! (no windup). The guard keeps every flipper inside its joint limits for good: it admits only
//! speeds from which the flipper can still stop before its limit while obeying the rate limit.
//! Braking from `u` at `delta` per sample covers at most `dt (u^2 / (2 delta) + u / 2 + delta / 8)`
//! (and `dt u` if `u <= delta`), so with `R` the distance to the limit (rad) the guard admits
//! `u <= max(min(R / dt, delta), sqrt(2 delta R / dt) - delta / 2)`. That bound decreases by
//! exactly `u` per sample when braking, so staying inside it is always possible.

use crate::model::Joints;

/// What changed a requested move.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LimitFlags {
    /// The rate limit bound the move.
    pub rate: bool,
    /// The saturator bound the move.
    pub saturated: bool,
    /// The joint-workspace guard bound the move.
    pub workspace: bool,
}

impl LimitFlags {
    /// Whether any limit was active.
    pub fn any(&self) -> bool {
        self.rate || self.saturated || self.workspace
    }
}

/// Limits of one input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limiter {
    /// Saturation, rad/s.
    pub max_speed: f64,
    /// Largest change of the move per sample, rad/s, or infinity.
    pub max_step: f64,
    /// Sample time, s.
    pub sample_time: f64,
    /// Whether the workspace guard is applied.
    pub guard: bool,
}

impl Limiter {
    /// The largest speed toward a limit `distance` rad away from which the flipper can stop in
    /// time (rad/s); zero at or beyond the limit.
    pub fn stopping_speed(&self, distance: f64) -> f64 {
        if distance.is_nan() || distance <= 0.0 {
            return 0.0;
        }
        let r = distance / self.sample_time;
        let delta = self.max_step;
        if delta.is_infinite() {
            return r;
        }
        r.min(delta).max((2.0 * delta * r).sqrt() - 0.5 * delta)
    }

    /// Plain clamping: the rate limit around `previous` (rad/s), then the saturator.
    pub fn clamp(&self, requested: f64, previous: f64) -> (f64, LimitFlags) {
        let mut flags = LimitFlags::default();
        let mut u = requested;
        let (lo, hi) = (previous - self.max_step, previous + self.max_step);
        if u < lo || u > hi {
            u = u.clamp(lo, hi);
            flags.rate = true;
        }
        if u.abs() > self.max_speed {
            u = u.clamp(-self.max_speed, self.max_speed);
            flags.saturated = true;
        }
        (u, flags)
    }

    /// Plain clamping, then the workspace guard for a flipper group whose angles span
    /// `[lowest, highest]` (rad) inside the workspace `[lower, upper]` (rad). The guard wins
    /// over the rate limit (safety first).
    pub fn apply(
        &self,
        requested: f64,
        previous: f64,
        (lowest, highest): (f64, f64),
        (lower, upper): (f64, f64),
    ) -> (f64, LimitFlags) {
        let (mut u, mut flags) = self.clamp(requested, previous);
        if self.guard {
            let hi = self.stopping_speed(upper - highest);
            let lo = -self.stopping_speed(lowest - lower);
            if u > hi || u < lo {
                u = u.clamp(lo, hi);
                flags.workspace = true;
            }
        }
        (u, flags)
    }

    /// [`Limiter::apply`] on every input of a layout with `inputs` inputs.
    pub fn apply_all(
        &self,
        inputs: usize,
        requested: &Joints,
        previous: &Joints,
        span: (&Joints, &Joints),
        workspace: (&Joints, &Joints),
    ) -> (Joints, [LimitFlags; 2]) {
        let mut u = Joints::zeros();
        let mut flags = [LimitFlags::default(); 2];
        for j in 0..inputs {
            (u[j], flags[j]) = self.apply(
                requested[j],
                previous[j],
                (span.0[j], span.1[j]),
                (workspace.0[j], workspace.1[j]),
            );
        }
        (u, flags)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limiter(max_step: f64) -> Limiter {
        Limiter {
            max_speed: 0.24,
            max_step,
            sample_time: 0.05,
            guard: true,
        }
    }

    #[test]
    fn clamp_applies_rate_then_saturation() {
        let l = limiter(0.01);
        assert_eq!(l.clamp(0.5, 0.0).0, 0.01);
        assert_eq!(l.clamp(0.5, 0.235).0, 0.24);
        let (u, f) = l.clamp(0.1, 0.1);
        assert_eq!(u, 0.1);
        assert!(!f.any());
    }

    #[test]
    fn guarded_braking_never_crosses_the_limit() {
        // Drive at full speed toward the upper limit and brake only when the guard demands it.
        for max_step in [0.002, 0.01, 0.05, f64::INFINITY] {
            let l = limiter(max_step);
            let (lower, upper) = (-1.0, 1.0);
            let (mut theta, mut u) = (0.0, 0.0);
            for _ in 0..2000 {
                let (next, _) = l.apply(1.0, u, (theta, theta), (lower, upper));
                assert!((next - u).abs() <= max_step + 1e-12, "rate limit broken");
                u = next;
                theta += l.sample_time * u;
                assert!(
                    theta <= upper + 1e-12,
                    "crossed the limit at step {max_step}"
                );
            }
            assert!(upper - theta < 0.01, "stopped too early: {theta}");
        }
    }

    #[test]
    fn outside_the_workspace_only_moves_back() {
        let l = limiter(f64::INFINITY);
        assert_eq!(l.apply(0.2, 0.0, (1.2, 1.2), (-1.0, 1.0)).0, 0.0);
        assert_eq!(l.apply(-0.2, 0.0, (1.2, 1.2), (-1.0, 1.0)).0, -0.2);
    }
}
