//! Bus stamps of the robot's messages: when each sample was taken, on the bus clock.
//!
//! A ROS 2 driver stamps a message's header with the time its sample was taken, on the wall
//! clock (a laser scan at its first ray, an IMU message at its sample, a LiDAR revolution at
//! its first or its last packet), while the bus runs on `CLOCK_MONOTONIC` ([`crate::clock`]).
//! At each reception the bridge reads both clocks ([`Reception::now`]) and moves the header's
//! stamp across by the message's age on the wall clock:
//! `bus stamp = reception (monotonic) - (reception (wall) - header stamp)`.
//!
//! Stamped at their reception instead (until 2026-12-25), the clouds of a driver that stamps
//! a revolution at its first packet came a revolution (0.1 s at 10 Hz) late against the IMU,
//! whose rotation between two revolutions the odometry takes as its prior, and a message held
//! up on the link looked fresh to the controller, which stops the robot on stale data.
//!
//! A topic whose headers are on another clock (simulated time, a computer whose clock is not
//! synchronised with this one, stamps left at 0) is stamped at reception: [`DECIDE_AFTER`]
//! messages in a row stamped more than [`MAX_AHEAD_S`] ahead of the wall clock or more than
//! [`MAX_AGE_S`] behind it decide so, and until then a topic is stamped at reception too. One
//! message stamped within those bounds decides for the headers, for good: a later message
//! older than [`MAX_AGE_S`] is late (a link that lags, or the wall clock stepped), and its bus
//! stamp says how old it is. A header stamp ahead of the wall clock (another computer's
//! clock a little ahead) is taken as the reception time: a bus stamp never lies after its
//! message's reception.
//!
//! A robot whose sensors' computer is not synchronised with this one, but within those
//! bounds, has every message stamped old by their difference, and the controller holds the
//! robot for stale telemetry; its profile's `[stamps] source = "reception"`
//! ([`StampPolicy::Reception`]) stamps every topic at reception, as before 2026-12-25.

use crate::clock::{monotonic_ns, wall_ns};
use crate::msg::builtin_interfaces::Time;
use serde::Deserialize;

/// The oldest a message's header stamp may be on reception for its topic to count as stamped
/// on this machine's wall clock, and beyond which a message is late, s. A VLP-16 revolution
/// takes 0.05-0.2 s and its cloud comes after it; a second is well past any sensor's own
/// delay, and far below the gap between clocks of different kinds (decades to simulated time).
pub const MAX_AGE_S: f64 = 1.0;

/// How far a header stamp may lie ahead of the wall clock for its topic to count as stamped
/// on it, s: the disagreement of two computers' synchronised clocks (NTP keeps them within
/// milliseconds on a local network).
pub const MAX_AHEAD_S: f64 = 0.1;

/// Messages in a row stamped outside those bounds that put a topic on reception stamps.
pub const DECIDE_AFTER: u32 = 10;

/// Both clocks read at a message's reception, ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reception {
    /// `CLOCK_MONOTONIC`, the bus clock, ns.
    pub monotonic_ns: u64,
    /// The wall clock (since the Unix epoch), ns.
    pub wall_ns: u64,
}

impl Reception {
    /// Both clocks now (read one after the other, well under a microsecond apart).
    pub fn now() -> Self {
        Self {
            monotonic_ns: monotonic_ns(),
            wall_ns: wall_ns(),
        }
    }
}

/// Where a robot profile takes the bus stamps of the robot's messages from (`[stamps] source`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StampPolicy {
    /// Each topic from its headers where they are on this machine's wall clock, else from the
    /// reception ([module docs](self)).
    #[default]
    Auto,
    /// Every topic from the reception.
    Reception,
}

/// Where a topic's bus stamps come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StampSource {
    /// Not decided yet (no message stamped within the bounds, fewer than [`DECIDE_AFTER`]
    /// outside them in a row): stamped at reception meanwhile.
    #[default]
    Undecided,
    /// The headers' stamps, moved to the bus clock.
    Header,
    /// The reception time: the headers are on another clock.
    Reception,
}

/// A decision about a topic's stamps, for the log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decision {
    /// The topic is stamped by its headers from now on; this message was `age_s` old.
    Header {
        /// Age on reception, s (negative: stamped ahead of the wall clock).
        age_s: f64,
    },
    /// The topic is stamped at reception from now on; the last message's header lay `age_s`
    /// behind the wall clock (`None`: not a valid time).
    Reception {
        /// Age on reception, s.
        age_s: Option<f64>,
    },
}

/// The bus stamp of one message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stamped {
    /// Bus stamp, ns (`CLOCK_MONOTONIC`).
    pub stamp_ns: u64,
    /// How long before its reception its header stamps it, s, where that is more than
    /// [`MAX_AGE_S`] (a late message); `None` otherwise.
    pub late_by_s: Option<f64>,
    /// The topic's stamps were decided with this message.
    pub decision: Option<Decision>,
}

/// Stamps the messages of one topic ([module docs](self)).
///
/// ```
/// use rosi_driver::msg::builtin_interfaces::Time;
/// use rosi_driver::stamp::{Reception, StampSource, Stamper};
///
/// let mut imu = Stamper::default();
/// // Sampled 4 ms before its reception, on the wall clock.
/// let at = Reception { monotonic_ns: 50_000_000_000, wall_ns: 1_700_000_000_000_000_000 };
/// let header = Time::from_nanos(at.wall_ns - 4_000_000);
/// assert_eq!(imu.stamp(header, at).stamp_ns, 49_996_000_000);
/// assert_eq!(imu.source(), StampSource::Header);
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct Stamper {
    source: StampSource,
    /// Messages in a row stamped outside the bounds while undecided.
    implausible: u32,
}

impl Stamper {
    /// A topic's stamper under `policy`: undecided, or at reception from the start.
    pub fn new(policy: StampPolicy) -> Self {
        let source = match policy {
            StampPolicy::Auto => StampSource::Undecided,
            StampPolicy::Reception => StampSource::Reception,
        };
        Self {
            source,
            implausible: 0,
        }
    }

    /// Where this topic's stamps come from so far.
    pub fn source(&self) -> StampSource {
        self.source
    }

    /// The bus stamp of a message whose header is stamped `header`, received `at`.
    pub fn stamp(&mut self, header: Time, at: Reception) -> Stamped {
        // The age on the wall clock, ns; `None` for a stamp that is no time.
        let age_ns = header
            .to_nanos()
            .map(|h| i128::from(at.wall_ns) - i128::from(h));
        let plausible = age_ns
            .is_some_and(|age| (-seconds_ns(MAX_AHEAD_S)..=seconds_ns(MAX_AGE_S)).contains(&age));
        let mut decision = None;
        if self.source == StampSource::Undecided {
            if plausible {
                self.source = StampSource::Header;
                decision = age_ns.map(|age| Decision::Header {
                    age_s: age as f64 * 1e-9,
                });
            } else {
                self.implausible += 1;
                if self.implausible >= DECIDE_AFTER {
                    self.source = StampSource::Reception;
                    decision = Some(Decision::Reception {
                        age_s: age_ns.map(|age| age as f64 * 1e-9),
                    });
                }
            }
        }
        let at_reception = Stamped {
            stamp_ns: at.monotonic_ns,
            late_by_s: None,
            decision,
        };
        match (self.source, age_ns) {
            (StampSource::Header, Some(age)) => {
                let behind = u64::try_from(age.max(0)).unwrap_or(u64::MAX);
                Stamped {
                    stamp_ns: at.monotonic_ns.saturating_sub(behind),
                    late_by_s: (age > seconds_ns(MAX_AGE_S)).then_some(age as f64 * 1e-9),
                    decision,
                }
            }
            _ => at_reception,
        }
    }
}

fn seconds_ns(s: f64) -> i128 {
    (s * 1e9) as i128
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;
    /// 2026-12-25, on the wall clock, ns.
    const WALL: u64 = 1_798_156_800 * 1_000 * MS;

    fn at(monotonic_ms: u64) -> Reception {
        Reception {
            monotonic_ns: monotonic_ms * MS,
            wall_ns: WALL + monotonic_ms * MS,
        }
    }

    /// A header stamp `age_ms` before the wall clock of `at(monotonic_ms)`.
    fn aged(monotonic_ms: u64, age_ms: i64) -> Time {
        Time::from_nanos((WALL + monotonic_ms * MS).saturating_add_signed(-age_ms * MS as i64))
    }

    #[test]
    fn headers_on_the_wall_clock_stamp_their_messages_by_their_age() {
        let mut cloud = Stamper::default();
        // A revolution stamped at its first packet, 0.1 s before the cloud arrives.
        let first = cloud.stamp(aged(10_000, 100), at(10_000));
        assert_eq!(first.stamp_ns, 9_900 * MS);
        assert_eq!(first.decision, Some(Decision::Header { age_s: 0.1 }));
        assert_eq!(first.late_by_s, None);
        let next = cloud.stamp(aged(10_100, 103), at(10_100));
        assert_eq!((next.stamp_ns, next.decision), (9_997 * MS, None));
        // Held up on the link for 3 s: late, and its stamp says so.
        let late = cloud.stamp(aged(13_200, 3_000), at(13_200));
        assert_eq!(late.stamp_ns, 10_200 * MS);
        assert_eq!(late.late_by_s, Some(3.0));
        // A stamp ahead of the wall clock is taken as the reception: never after it.
        let ahead = cloud.stamp(aged(13_300, -40), at(13_300));
        assert_eq!(ahead.stamp_ns, 13_300 * MS);
        // Far ahead (the wall clock stepped back) too, once decided.
        assert_eq!(
            cloud.stamp(aged(13_400, -60_000), at(13_400)).stamp_ns,
            13_400 * MS
        );
        assert_eq!(cloud.source(), StampSource::Header);
    }

    #[test]
    fn headers_on_another_clock_put_the_topic_on_reception_stamps() {
        // The header of the k-th message, received at k times 50 ms.
        type Header = fn(u64) -> Time;
        let cases: [(&str, Header); 5] = [
            ("stamps left 0", |_| Time::default()),
            ("simulated time", |k: u64| {
                Time::from_nanos(1_000 * MS + k * 50 * MS)
            }),
            ("a clock an hour behind", |k| aged(k * 50, 3_600_000)),
            ("a clock 0.5 s ahead", |k| aged(k * 50, -500)),
            ("no time", |_| Time {
                sec: -1,
                nanosec: 0,
            }),
        ];
        for (what, header) in cases {
            let mut imu = Stamper::default();
            for k in 1..=u64::from(DECIDE_AFTER) {
                let s = imu.stamp(header(k), at(k * 50));
                assert_eq!(s.stamp_ns, k * 50 * MS, "{what}: at reception meanwhile");
                assert_eq!(s.late_by_s, None, "{what}");
                let decided = k == u64::from(DECIDE_AFTER);
                assert_eq!(
                    matches!(s.decision, Some(Decision::Reception { .. })),
                    decided,
                    "{what} {k}: {s:?}"
                );
                assert_eq!(
                    imu.source(),
                    if decided {
                        StampSource::Reception
                    } else {
                        StampSource::Undecided
                    },
                    "{what}"
                );
            }
            // Decided for good: a stamp on the wall clock later changes nothing.
            let s = imu.stamp(aged(1_000, 5), at(1_000));
            assert_eq!((s.stamp_ns, s.decision), (1_000 * MS, None), "{what}");
        }
    }

    #[test]
    fn a_reception_policy_stamps_at_reception_from_the_first_message() {
        let mut imu = Stamper::new(StampPolicy::Reception);
        let s = imu.stamp(aged(500, 4), at(500));
        assert_eq!((s.stamp_ns, s.decision), (500 * MS, None));
        assert_eq!(imu.source(), StampSource::Reception);
    }

    #[test]
    fn one_stamp_on_the_wall_clock_decides_for_the_headers() {
        let mut scan = Stamper::default();
        // A sample kept from before the bridge joined (5 s old), then fresh ones.
        let old = scan.stamp(aged(100, 5_000), at(100));
        assert_eq!((old.stamp_ns, old.decision), (100 * MS, None));
        let fresh = scan.stamp(aged(200, 30), at(200));
        assert_eq!(fresh.stamp_ns, 170 * MS);
        assert!(matches!(fresh.decision, Some(Decision::Header { .. })));
        // The bounds themselves are on the wall clock.
        let mut edge = Stamper::default();
        edge.stamp(aged(2_000, 1_000), at(2_000));
        assert_eq!(edge.source(), StampSource::Header);
        let mut beyond = Stamper::default();
        beyond.stamp(aged(2_000, 1_001), at(2_000));
        assert_eq!(beyond.source(), StampSource::Undecided);
    }
}
