//! The wheel odometry's travelled distance between two times, from the forward speeds the
//! encoders gave (the translation part of the 3D odometry's measured prior).

use crate::history::History;

/// Speeds older than this before the newest are forgotten, ns.
const HISTORY_NS: u64 = 2_000_000_000;

/// Forward speeds of `base_link` (m/s) at their stamps (ns), oldest first.
#[derive(Debug, Clone, PartialEq)]
pub struct ForwardSpeeds {
    samples: History<f64>,
    /// A time at most this after the newest sample (or before the oldest) still gets that
    /// sample's speed, ns.
    hold_ns: u64,
}

impl ForwardSpeeds {
    /// An empty history whose newest speed holds for `hold_ns` after its stamp and whose oldest
    /// for `hold_ns` before it (the encoders and the LiDAR are not sampled together).
    pub fn new(hold_ns: u64) -> Self {
        Self {
            samples: History::new(HISTORY_NS),
            hold_ns,
        }
    }

    /// Records `speed` (m/s) at `stamp_ns`; a non-finite speed or a stamp not after the newest
    /// is ignored.
    pub fn push(&mut self, stamp_ns: u64, speed: f64) {
        if speed.is_finite() {
            self.samples.push(stamp_ns, speed);
        }
    }

    /// The distance travelled from `from_ns` to `to_ns` (m, signed), the speed linear between
    /// samples and held beyond the oldest and the newest; `None` unless the samples cover the
    /// interval (the oldest at most the hold after `from_ns`, the newest at most the hold
    /// before `to_ns`).
    pub fn distance(&self, from_ns: u64, to_ns: u64) -> Option<f64> {
        let samples = self.samples.samples();
        let (&(first, v_first), &(last, _)) = (samples.front()?, samples.back()?);
        if from_ns > to_ns
            || first > from_ns.saturating_add(self.hold_ns)
            || to_ns > last.saturating_add(self.hold_ns)
        {
            return None;
        }
        let speed_at = |t: u64| {
            let k = samples.partition_point(|&(s, _)| s <= t);
            let Some(&(ta, va)) = k.checked_sub(1).and_then(|i| samples.get(i)) else {
                return v_first;
            };
            match samples.get(k) {
                Some(&(tb, vb)) => va + (vb - va) * (t - ta) as f64 / (tb - ta) as f64,
                None => va,
            }
        };
        // Trapezoids between the interval's ends and every sample inside it.
        let inside = samples
            .iter()
            .map(|&(t, _)| t)
            .filter(|&t| t > from_ns && t < to_ns);
        let mut total = 0.0;
        let mut previous = (from_ns, speed_at(from_ns));
        for t in inside.chain(std::iter::once(to_ns)) {
            let v = speed_at(t);
            total += 0.5 * (previous.1 + v) * (t - previous.0) as f64 * 1e-9;
            previous = (t, v);
        }
        Some(total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn integrates_a_ramp_exactly_and_holds_the_last_speed() {
        let mut w = ForwardSpeeds::new(50 * MS);
        // 0.1 m/s at 0 rising to 0.3 m/s at 100 ms, then constant.
        w.push(0, 0.1);
        w.push(100 * MS, 0.3);
        w.push(150 * MS, 0.3);
        let d = w.distance(20 * MS, 120 * MS).expect("covered");
        // Ramp 20..100 ms: mean of 0.14 and 0.3 over 80 ms; then 0.3 over 20 ms.
        assert!(
            (d - (0.5 * (0.14 + 0.3) * 0.08 + 0.3 * 0.02)).abs() < 1e-12,
            "{d}"
        );
        // Held for 50 ms after the newest sample, not longer.
        let held = w.distance(150 * MS, 200 * MS).expect("held");
        assert!((held - 0.3 * 0.05).abs() < 1e-12, "{held}");
        assert_eq!(w.distance(150 * MS, 201 * MS), None);
        // Up to the hold before the oldest sample: its speed; further, or backwards: not
        // covered.
        let mut late = ForwardSpeeds::new(5 * MS);
        late.push(10 * MS, 0.1);
        let early = late.distance(5 * MS, 15 * MS).expect("held before");
        assert!((early - 0.1 * 0.01).abs() < 1e-12, "{early}");
        assert_eq!(late.distance(4 * MS, 15 * MS), None);
        assert_eq!(w.distance(100 * MS, 50 * MS), None);
    }

    #[test]
    fn bad_samples_are_ignored() {
        let mut w = ForwardSpeeds::new(0);
        w.push(10, 1.0);
        w.push(10, 5.0);
        w.push(5, 5.0);
        w.push(20, f64::NAN);
        assert_eq!(w.samples.samples().len(), 1);
        assert_eq!(ForwardSpeeds::new(0).distance(0, 1), None);
    }
}
