//! A bounded history of stamped readings (IMU orientations, wheel speeds), oldest first, for
//! looking a reading up at a LiDAR revolution's time.

use std::collections::VecDeque;

/// Readings with their stamps (ns), oldest first, none older than the span before the newest.
#[derive(Debug, Clone, PartialEq)]
pub struct History<T> {
    samples: VecDeque<(u64, T)>,
    span_ns: u64,
}

impl<T> History<T> {
    /// An empty history that keeps `span_ns` behind its newest reading.
    pub fn new(span_ns: u64) -> Self {
        Self {
            samples: VecDeque::new(),
            span_ns,
        }
    }

    /// Appends `value` at `stamp_ns` and forgets the readings older than the span; a stamp
    /// not after the newest is ignored (returns `false`).
    pub fn push(&mut self, stamp_ns: u64, value: T) -> bool {
        if self.samples.back().is_some_and(|&(t, _)| t >= stamp_ns) {
            return false;
        }
        self.samples.push_back((stamp_ns, value));
        while self
            .samples
            .front()
            .is_some_and(|&(t, _)| t + self.span_ns < stamp_ns)
        {
            self.samples.pop_front();
        }
        true
    }

    /// The readings, oldest first.
    pub fn samples(&self) -> &VecDeque<(u64, T)> {
        &self.samples
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_span_in_stamp_order() {
        let mut h = History::new(10);
        assert!(h.push(5, 'a'));
        assert!(!h.push(5, 'b'));
        assert!(!h.push(3, 'c'));
        assert!(h.push(15, 'd'));
        assert!(h.push(16, 'e'));
        let kept: Vec<_> = h.samples().iter().copied().collect();
        assert_eq!(kept, [(15, 'd'), (16, 'e')]);
    }
}
