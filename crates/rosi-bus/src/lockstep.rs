//! The simulation clock: lock-step (every participant answers each tick before the next) or
//! free-running against the wall clock.
//!
//! Lock-step protocol, per tick k:
//! 1. the clock owner publishes its data for tick k (for example sensor messages stamped with
//!    the tick's time), then the [`Clock`] tick k;
//! 2. each participant receives tick k ([`ClockParticipant::next_tick`]), reads its inputs,
//!    publishes its outputs, then acknowledges ([`ClockParticipant::ack`]) on its own topic
//!    `clock_ack/<name>`;
//! 3. the owner's [`ClockOwner::tick`] returns once every participant acknowledged tick k;
//!    their outputs are then already queued in the owner's subscribers (a message is delivered
//!    when it is sent, before the acknowledgement).
//!
//! Nothing depends on timing, so a run is identical however loaded the machine is, and a
//! stall of the whole process (a paused virtual machine, SIGSTOP) does not time its waits out
//! ([`Deadline`]). Before the
//! first tick every participant announces itself ([`ClockParticipant::join`], after creating
//! its other ports) and the owner waits for all ([`ClockOwner::wait_for_participants`]).

use crate::bus::Bus;
use crate::deadline::Deadline;
use crate::error::BusError;
use crate::liveness::Liveness;
use crate::messages::{Clock, ClockAck, Header};
use crate::publisher::Publisher;
use crate::subscriber::Subscriber;
use crate::waitset::{Waitable, Waiter};
use std::time::{Duration, Instant};

/// How often a blocked wait checks that its peers are still alive. It is also how long a
/// participant takes to notice that the owner finished (a replay's last 20 ms), so it is kept
/// short; a check costs a scan for dead nodes, a few microseconds.
const LIVENESS_PERIOD: Duration = Duration::from_millis(20);

/// The topic of `participant`'s acknowledgements.
fn ack_topic(participant: &str) -> String {
    format!("{}/{participant}", <ClockAck as crate::Message>::TOPIC)
}

/// A lock-step participant as the owner sees it.
#[derive(Debug)]
struct Member {
    name: String,
    acks: Subscriber<ClockAck>,
    /// Joined, and acknowledged the last tick sent.
    ready: bool,
}

/// The owner of the clock (the simulator, or a replay).
#[derive(Debug)]
pub struct ClockOwner {
    clock: Publisher<Clock>,
    members: Vec<Member>,
    waiter: Waiter,
    /// Free-running: the wall-clock time of tick 0, once it was sent.
    free_running: Option<Option<Instant>>,
    tick: u64,
    time_ns: u64,
    step_ns: u64,
    timeout: Duration,
}

impl ClockOwner {
    /// A lock-step clock of period `step_ns` whose ticks wait for the named participants.
    /// A participant that stays silent for `timeout` (and the [`GRACE`](crate::GRACE) after) is
    /// an error (so is one that dies).
    pub fn lock_step(
        bus: &Bus,
        participants: &[&str],
        step_ns: u64,
        timeout: Duration,
    ) -> Result<Self, BusError> {
        // The clock before the acknowledgements' subscribers: a participant that sees its
        // subscriber (joining) then sees the clock too, and knows the owner gone once the
        // clock goes, even before the first tick.
        let clock = bus.publisher()?;
        let members = participants
            .iter()
            .map(|&name| {
                Ok(Member {
                    name: name.to_owned(),
                    acks: bus.subscriber_on(&ack_topic(name))?,
                    ready: false,
                })
            })
            .collect::<Result<Vec<_>, BusError>>()?;
        Self::new(clock, members, None, step_ns, timeout)
    }

    /// A free-running clock: [`tick`](Self::tick) publishes on the wall clock every `step_ns`
    /// (counted from the first tick) and waits for nobody (the real robot, or a simulation in
    /// real time).
    pub fn free_running(bus: &Bus, step_ns: u64) -> Result<Self, BusError> {
        Self::new(
            bus.publisher()?,
            Vec::new(),
            Some(None),
            step_ns,
            Duration::MAX,
        )
    }

    fn new(
        clock: Publisher<Clock>,
        members: Vec<Member>,
        free_running: Option<Option<Instant>>,
        step_ns: u64,
        timeout: Duration,
    ) -> Result<Self, BusError> {
        Ok(Self {
            clock,
            members,
            waiter: Waiter::new()?,
            free_running,
            tick: 0,
            time_ns: 0,
            step_ns,
            timeout,
        })
    }

    /// Waits until every participant has joined (lock-step only; returns at once otherwise).
    pub fn wait_for_participants(&mut self) -> Result<(), BusError> {
        self.collect(None, |member, ack| {
            if ack.tick == ClockAck::HELLO {
                member.ready = true;
            }
            Ok(())
        })?;
        Ok(())
    }

    /// Publishes the next tick and, in lock-step, returns once every participant acknowledged
    /// it; in free-running mode it first sleeps until the tick's wall-clock time.
    pub fn tick(&mut self) -> Result<Clock, BusError> {
        if let Some(first_tick) = &mut self.free_running {
            let start = *first_tick.get_or_insert_with(Instant::now);
            let due = Duration::from_nanos(self.time_ns);
            if let Some(sleep) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(sleep);
            }
        }
        let clock = Clock {
            header: Header::at(self.time_ns),
            tick: self.tick,
            step_ns: self.step_ns,
        };
        if let Some(member) = self.members.iter().find(|m| !m.ready) {
            return Err(BusError::Protocol(format!(
                "participant {} has not joined; call wait_for_participants first",
                member.name
            )));
        }
        for member in &mut self.members {
            member.ready = false;
        }
        self.clock.publish(&clock)?;
        let tick = self.tick;
        self.collect(Some(tick), |member, ack| match ack.tick {
            t if t == tick => {
                member.ready = true;
                Ok(())
            }
            ClockAck::HELLO => Ok(()),
            t => Err(BusError::Protocol(format!(
                "participant {} acknowledged tick {t} during tick {tick}",
                member.name
            ))),
        })?;
        self.tick += 1;
        self.time_ns += self.step_ns;
        Ok(clock)
    }

    /// Receives acknowledgements, handing each to `on_ack`, until every member is `ready`:
    /// those of `tick`, or with `None` the participants' joining (named so in the errors).
    fn collect(
        &mut self,
        tick: Option<u64>,
        mut on_ack: impl FnMut(&mut Member, &ClockAck) -> Result<(), BusError>,
    ) -> Result<(), BusError> {
        let mut deadline = Deadline::new(self.timeout);
        loop {
            for member in &mut self.members {
                while let Some(ack) = member.acks.receive()? {
                    on_ack(member, &ack)?;
                    deadline.progress();
                }
            }
            let Some(pending) = self.members.iter().position(|m| !m.ready) else {
                return Ok(());
            };
            let sources: Vec<&dyn Waitable> = self
                .members
                .iter()
                .filter(|m| !m.ready)
                .map(|m| &m.acks as &dyn Waitable)
                .collect();
            if !self.waiter.wait(&sources, LIVENESS_PERIOD)?.is_empty() {
                continue;
            }
            // Nothing for a while: are the silent participants still there?
            let awaited = || match tick {
                Some(tick) => format!("acknowledgement of tick {tick}"),
                None => "joining".to_owned(),
            };
            for member in self.members.iter_mut().filter(|m| !m.ready) {
                if member.acks.liveness(Duration::MAX) == Liveness::Gone {
                    return Err(BusError::Gone {
                        what: format!("lock-step participant {} ({})", member.name, awaited()),
                    });
                }
            }
            if deadline.expired() {
                return Err(BusError::Timeout {
                    what: format!("participant {}'s {}", self.members[pending].name, awaited()),
                    timeout: self.timeout,
                });
            }
        }
    }
}

/// A component that takes part in the lock-step clock (controller, odometry, recorder).
#[derive(Debug)]
pub struct ClockParticipant {
    name: String,
    clock: Subscriber<Clock>,
    acks: Publisher<ClockAck>,
    timeout: Duration,
    /// The last tick received.
    last_tick: Option<u64>,
}

impl ClockParticipant {
    /// Joins the clock as `name`: waits up to `timeout` for the owner, then announces itself.
    /// Create every other port of the component before, so none misses the first tick's data.
    /// Later waits fail if the owner stays silent for `timeout` or dies.
    pub fn join(bus: &Bus, name: &str, timeout: Duration) -> Result<Self, BusError> {
        let mut clock = bus.subscriber()?;
        let mut acks = bus.publisher_on(&ack_topic(name))?;
        acks.wait_for_subscribers(1, timeout)?;
        // The owner's clock is there (made before the subscriber just seen), and an owner
        // that waits for its participants keeps it until it has this announcement: noting it
        // now makes its going away `Gone` at the next wait, even before the first tick. Else
        // a participant that never waited long for a tick, or whose owner failed before
        // ticking, waited out its timeout.
        clock.liveness(Duration::MAX);
        acks.publish(&ClockAck {
            header: Header::default(),
            tick: ClockAck::HELLO,
        })?;
        Ok(Self {
            name: name.to_owned(),
            clock,
            acks,
            timeout,
            last_tick: None,
        })
    }

    /// The participant's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Waits for the next tick.
    pub fn next_tick(&mut self) -> Result<Clock, BusError> {
        let mut deadline = Deadline::new(self.timeout);
        loop {
            if let Some(clock) = self.clock.wait(LIVENESS_PERIOD)? {
                self.last_tick = Some(clock.tick);
                return Ok(*clock);
            }
            if self.clock.liveness(Duration::MAX) == Liveness::Gone {
                return Err(BusError::Gone {
                    what: "clock owner".to_owned(),
                });
            }
            if deadline.expired() {
                let awaited = match self.last_tick {
                    Some(tick) => format!("tick {}", tick + 1),
                    None => "the first tick".to_owned(),
                };
                return Err(BusError::Timeout {
                    what: format!("clock {awaited} for {}", self.name),
                    timeout: self.timeout,
                });
            }
        }
    }

    /// Acknowledges `clock`: everything for this tick has been published.
    pub fn ack(&mut self, clock: &Clock) -> Result<(), BusError> {
        self.acks.publish(&ClockAck {
            header: Header::at(clock.header.stamp_ns),
            tick: clock.tick,
        })
    }
}
