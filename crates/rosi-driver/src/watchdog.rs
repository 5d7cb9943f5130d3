//! The watchdog: zero speeds when telemetry or controller commands are stale.
//!
//! The watchdog of one command stream (flipper speeds, or wheel speeds) tracks when telemetry
//! and commands last arrived. Commands pass while both are younger than the timeout. Once it
//! stops, it says why ([`StopReason`]) and passes again only when fresh telemetry *and* a
//! command issued after the stop have arrived, so a command decided on stale data is never
//! replayed.

use std::time::{Duration, Instant};

/// Why the watchdog holds the speeds at zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// No telemetry has arrived yet.
    NoTelemetry,
    /// No controller command has arrived yet.
    NoCommand,
    /// The last telemetry is older than the timeout.
    TelemetryStale {
        /// Its age.
        age: Duration,
    },
    /// The last controller command is older than the timeout.
    CommandStale {
        /// Its age.
        age: Duration,
    },
    /// Telemetry or commands went stale and have not both been renewed since.
    AwaitingFreshData,
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NoTelemetry => write!(f, "no telemetry yet"),
            Self::NoCommand => write!(f, "no controller command yet"),
            Self::TelemetryStale { age } => write!(f, "telemetry is {} ms old", age.as_millis()),
            Self::CommandStale { age } => {
                write!(f, "controller command is {} ms old", age.as_millis())
            }
            Self::AwaitingFreshData => write!(f, "waiting for fresh telemetry and command"),
        }
    }
}

/// The watchdog's verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gate {
    /// Commands may be sent.
    Pass,
    /// Send zero speeds.
    Stop(StopReason),
}

/// The watchdog of one command stream.
#[derive(Debug, Clone)]
pub struct Watchdog {
    timeout: Duration,
    telemetry: Option<Instant>,
    command: Option<Instant>,
    stopped_at: Option<Instant>,
}

impl Watchdog {
    /// A watchdog with the given staleness timeout; it starts stopped (no data yet).
    pub fn new(timeout: Duration) -> Self {
        Self {
            timeout,
            telemetry: None,
            command: None,
            stopped_at: None,
        }
    }

    /// The timeout.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// Telemetry arrived at `now`.
    pub fn telemetry(&mut self, now: Instant) {
        self.telemetry = Some(now);
    }

    /// A controller command arrived at `now`.
    pub fn command(&mut self, now: Instant) {
        self.command = Some(now);
    }

    /// The verdict at `now`.
    pub fn check(&mut self, now: Instant) -> Gate {
        let (Some(telemetry), Some(command)) = (self.telemetry, self.command) else {
            return Gate::Stop(if self.telemetry.is_none() {
                StopReason::NoTelemetry
            } else {
                StopReason::NoCommand
            });
        };
        let telemetry_age = now.saturating_duration_since(telemetry);
        let command_age = now.saturating_duration_since(command);
        let stale = if telemetry_age > self.timeout {
            Some(StopReason::TelemetryStale { age: telemetry_age })
        } else if command_age > self.timeout {
            Some(StopReason::CommandStale { age: command_age })
        } else {
            None
        };
        if let Some(reason) = stale {
            self.stopped_at.get_or_insert(now);
            return Gate::Stop(reason);
        }
        match self.stopped_at {
            Some(at) if telemetry <= at || command <= at => {
                Gate::Stop(StopReason::AwaitingFreshData)
            }
            _ => {
                self.stopped_at = None;
                Gate::Pass
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: Duration = Duration::from_millis(100);

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    #[test]
    fn stopped_until_both_streams_arrive() {
        let t0 = Instant::now();
        let mut w = Watchdog::new(T);
        assert_eq!(w.check(t0), Gate::Stop(StopReason::NoTelemetry));
        w.telemetry(t0);
        assert_eq!(w.check(t0), Gate::Stop(StopReason::NoCommand));
        w.command(t0 + ms(1));
        assert_eq!(w.check(t0 + ms(1)), Gate::Pass);
    }

    #[test]
    fn stale_telemetry_or_commands_stop_and_say_why() {
        let t0 = Instant::now();
        let mut w = Watchdog::new(T);
        w.telemetry(t0);
        w.command(t0);
        assert_eq!(w.check(t0 + ms(100)), Gate::Pass);
        w.command(t0 + ms(100));
        assert_eq!(
            w.check(t0 + ms(101)),
            Gate::Stop(StopReason::TelemetryStale { age: ms(101) })
        );
        let mut w = Watchdog::new(T);
        w.telemetry(t0 + ms(150));
        w.command(t0);
        assert_eq!(
            w.check(t0 + ms(160)),
            Gate::Stop(StopReason::CommandStale { age: ms(160) })
        );
    }

    #[test]
    fn resumes_only_when_both_are_fresh_after_the_stop() {
        let t0 = Instant::now();
        let mut w = Watchdog::new(T);
        w.telemetry(t0);
        w.command(t0 + ms(90));
        assert!(matches!(
            w.check(t0 + ms(120)),
            Gate::Stop(StopReason::TelemetryStale { .. })
        ));
        // Telemetry comes back, but the last command predates the stop: still stopped.
        w.telemetry(t0 + ms(130));
        assert_eq!(
            w.check(t0 + ms(131)),
            Gate::Stop(StopReason::AwaitingFreshData)
        );
        // The command stream goes stale meanwhile: the reason says so.
        assert!(matches!(
            w.check(t0 + ms(195)),
            Gate::Stop(StopReason::CommandStale { .. })
        ));
        w.command(t0 + ms(200));
        assert_eq!(w.check(t0 + ms(200)), Gate::Pass);
        // And it keeps passing while data flows.
        w.telemetry(t0 + ms(250));
        w.command(t0 + ms(260));
        assert_eq!(w.check(t0 + ms(300)), Gate::Pass);
    }

    #[test]
    fn reasons_read_well() {
        let text = StopReason::TelemetryStale { age: ms(130) }.to_string();
        assert_eq!(text, "telemetry is 130 ms old");
    }
}
