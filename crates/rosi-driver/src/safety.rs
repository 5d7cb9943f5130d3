//! The last line of safety: every speed the driver sends passes through [`Limits`].
//!
//! A flipper speed is clamped to the speed limit and, given the arm's measured angle, to the
//! speed that cannot carry the arm past an angle limit within `horizon` (the watchdog
//! timeout: the longest a command can stand before the driver replaces it). A wheel speed is
//! clamped to its limit. Anything not finite becomes zero. All in the project's convention.

use std::time::Duration;

/// Speed and angle limits, project convention (flipper angle `theta` below the outward
/// horizontal; positive speeds push the tip down, drive forward).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lowest flipper angle, rad.
    pub flipper_lower: f64,
    /// Highest flipper angle, rad.
    pub flipper_upper: f64,
    /// Largest flipper speed magnitude, rad/s.
    pub flipper_speed: f64,
    /// Largest wheel speed magnitude, rad/s.
    pub wheel_speed: f64,
}

/// Speeds after the limits, and whether any was changed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limited {
    /// The speeds to send, module order, rad/s.
    pub speed: [f64; 4],
    /// Whether at least one speed was reduced (or was not finite).
    pub limited: bool,
}

impl Limits {
    /// The flipper speeds (rad/s) that respect the limits, for arms at `angle` (rad): each at
    /// most the speed limit and at most what keeps `angle + speed * horizon` within
    /// `[flipper_lower, flipper_upper]` (zero, never reversing, at or past a limit). An
    /// unknown (non-finite) angle or speed gives zero.
    pub fn flipper_speeds(&self, speed: [f64; 4], angle: [f64; 4], horizon: Duration) -> Limited {
        let h = horizon.as_secs_f64().max(f64::EPSILON);
        let mut limited = false;
        let speed = std::array::from_fn(|i| {
            let (v, theta) = (speed[i], angle[i]);
            let safe = if v.is_finite() && theta.is_finite() {
                let up = ((self.flipper_upper - theta) / h).max(0.0);
                let down = ((self.flipper_lower - theta) / h).min(0.0);
                v.clamp(-self.flipper_speed, self.flipper_speed)
                    .clamp(down, up)
            } else {
                0.0
            };
            limited |= safe != v;
            safe
        });
        Limited { speed, limited }
    }

    /// The wheel speeds (rad/s) clamped to `wheel_speed`; non-finite speeds give zero.
    pub fn wheel_speeds(&self, speed: [f64; 4]) -> Limited {
        let mut limited = false;
        let speed = speed.map(|v| {
            let safe = if v.is_finite() {
                v.clamp(-self.wheel_speed, self.wheel_speed)
            } else {
                0.0
            };
            limited |= safe != v;
            safe
        });
        Limited { speed, limited }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: Limits = Limits {
        flipper_lower: -1.0,
        flipper_upper: 2.0,
        flipper_speed: 0.5,
        wheel_speed: 7.0,
    };
    const H: Duration = Duration::from_millis(100);

    #[test]
    fn speeds_within_limits_pass_unchanged() {
        let out = LIMITS.flipper_speeds([0.1, -0.2, 0.5, -0.5], [0.5; 4], H);
        assert_eq!(out.speed, [0.1, -0.2, 0.5, -0.5]);
        assert!(!out.limited);
        let out = LIMITS.wheel_speeds([1.0, -7.0, 0.0, 6.9]);
        assert_eq!(out.speed, [1.0, -7.0, 0.0, 6.9]);
        assert!(!out.limited);
    }

    #[test]
    fn speeds_above_the_limit_are_clamped_with_their_sign() {
        let out = LIMITS.flipper_speeds([3.0, -3.0, 0.0, 0.0], [0.5; 4], H);
        assert_eq!(out.speed, [0.5, -0.5, 0.0, 0.0]);
        assert!(out.limited);
        let out = LIMITS.wheel_speeds([10.0, -10.0, 1.0, 1.0]);
        assert_eq!(out.speed, [7.0, -7.0, 1.0, 1.0]);
        assert!(out.limited);
    }

    #[test]
    fn no_speed_drives_a_flipper_past_an_angle_limit() {
        // At the upper limit: pushing further is stopped, moving back is allowed.
        let out = LIMITS.flipper_speeds([0.5, -0.5, 0.5, -0.5], [2.0, 2.0, -1.0, -1.0], H);
        assert_eq!(out.speed, [0.0, -0.5, 0.5, 0.0]);
        // Past a limit (overshoot): still no speed further out, never a reversal forced.
        let out = LIMITS.flipper_speeds([0.5, -0.5, 0.0, 0.0], [2.1, -1.1, 0.0, 0.0], H);
        assert_eq!(out.speed, [0.0, 0.0, 0.0, 0.0]);
        // Close to the limit: only what stays within it for the horizon.
        let out = LIMITS.flipper_speeds([0.5, 0.0, 0.0, -0.5], [1.98, 0.0, 0.0, -0.99], H);
        assert!((out.speed[0] - 0.2).abs() < 1e-9, "{:?}", out.speed);
        assert!((out.speed[3] + 0.1).abs() < 1e-9, "{:?}", out.speed);
        for (v, theta) in out.speed.iter().zip([1.98, 0.0, 0.0, -0.99]) {
            let end = theta + v * H.as_secs_f64();
            assert!((LIMITS.flipper_lower - 1e-12..=LIMITS.flipper_upper + 1e-12).contains(&end));
        }
    }

    #[test]
    fn non_finite_inputs_give_zero() {
        let out = LIMITS.flipper_speeds(
            [f64::NAN, 0.3, f64::INFINITY, 0.1],
            [0.0, f64::NAN, 0.0, 0.0],
            H,
        );
        assert_eq!(out.speed, [0.0, 0.0, 0.0, 0.1]);
        assert!(out.limited);
        assert_eq!(
            LIMITS
                .wheel_speeds([f64::NAN, f64::NEG_INFINITY, 1.0, 2.0])
                .speed,
            [0.0, 0.0, 1.0, 2.0]
        );
    }
}
