//! Wheel angles from the track speeds the robot reports.
//!
//! ROSI's traction telemetry (`traction_joints_velocity`) carries speeds only, while the bus
//! [`JointState`](rosi_bus::JointState) carries the wheel angles too: the controller measures
//! the distance driven from them (the sequence's `descend_after_m` and `descend_at_latest_m`,
//! the rear climb's distances, a drop's edge). Without them every such distance stayed 0 on the
//! robot, and over DDS the simulated rail run stayed in C on its flippers for good, past the
//! rail. The bridge integrates the speeds between two traction messages, each speed held until
//! the next message (zero-order hold), for at most [`MAX_HOLD_NS`] across a gap in the
//! telemetry, at the messages' bus stamps ([`crate::stamp`]: their headers' time, or their
//! reception where the headers are on another clock).

/// Longest a reported speed is held across a gap in the traction telemetry, ns (ten periods
/// of ROSI's 40 Hz loop): beyond it the speed is not known, and the angles stop.
pub const MAX_HOLD_NS: u64 = 250_000_000;

/// Integrates the reported wheel speeds into wheel angles (rad, module order, from 0 at the
/// first message).
///
/// ```
/// use rosi_driver::wheel_angles::WheelAngles;
///
/// let mut wheels = WheelAngles::default();
/// wheels.update(0, [1.0; 4]);
/// // 0.1 s at 1 rad/s, then the new speed held from here on.
/// assert_eq!(wheels.update(100_000_000, [2.0; 4]), [0.1; 4]);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WheelAngles {
    angles: [f64; 4],
    /// The last message: its bus stamp, ns, and its speeds, rad/s.
    last: Option<(u64, [f64; 4])>,
}

impl WheelAngles {
    /// Takes the speeds (rad/s, finite, module order) of a traction message stamped `stamp_ns`
    /// (bus clock, ns) and returns the wheel angles then, rad.
    pub fn update(&mut self, stamp_ns: u64, speeds: [f64; 4]) -> [f64; 4] {
        if let Some((then, held)) = self.last {
            let dt = stamp_ns.saturating_sub(then).min(MAX_HOLD_NS) as f64 * 1e-9;
            for (angle, speed) in self.angles.iter_mut().zip(held) {
                *angle += speed * dt;
            }
        }
        self.last = Some((stamp_ns, speeds));
        self.angles
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn speeds_held_between_messages_integrate_to_the_distance_driven() {
        let mut wheels = WheelAngles::default();
        assert_eq!(wheels.update(0, [1.0, 2.0, -1.0, 0.5]), [0.0; 4]);
        // 40 Hz for 2 s at the same speeds: the angles are speed times time.
        let mut angles = [0.0; 4];
        for k in 1..=80 {
            angles = wheels.update(k * 25 * MS, [1.0, 2.0, -1.0, 0.5]);
        }
        for (got, want) in angles.iter().zip([2.0, 4.0, -2.0, 1.0]) {
            assert!((got - want).abs() < 1e-12, "{angles:?}");
        }
        // A speed change counts from its message on.
        wheels.update(2025 * MS, [0.0; 4]);
        let after = wheels.update(3000 * MS, [0.0; 4]);
        assert!((after[0] - 2.025).abs() < 1e-12, "{after:?}");
    }

    #[test]
    fn a_gap_in_the_telemetry_holds_the_speed_for_at_most_max_hold() {
        let mut wheels = WheelAngles::default();
        wheels.update(0, [1.0; 4]);
        let angles = wheels.update(10_000 * MS, [1.0; 4]);
        assert_eq!(angles, [MAX_HOLD_NS as f64 * 1e-9; 4]);
        // A stamp out of order adds nothing.
        assert_eq!(wheels.update(9_000 * MS, [1.0; 4]), angles);
    }
}
