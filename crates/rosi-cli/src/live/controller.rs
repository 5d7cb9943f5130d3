//! The controller node free-running against the wall clock, as on the real robot.
//!
//! In simulation the controller is a lock-step participant ([`crate::sim::controller`]); on
//! the robot nothing waits for it. [`FreeRunning`] steps the same [`ControllerCore`] once per
//! sample time on the latest telemetry, and holds the robot (zero speeds, the core not
//! stepped) while the flipper positions or the IMU are missing or older than the staleness
//! limit, so stale data never becomes a command. [`run_node`] wraps it on the bus, paced by
//! the monotonic clock of the robot's bus stamps ([`rosi_driver::clock`]).

use crate::sim::controller::{ControlInput, ControlOutput, ControllerCore, ControllerLog};
use crate::sim::report::TableEntry;
use crate::sim::table_choice::{ScanInput, TableRecord};
use rosi_bus::{
    Bus, BusError, ControllerStatus, FlipperCommand, Header, Imu, JointState, LaserScan,
    TractionCommand,
};
use rosi_driver::clock::monotonic_ns;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Why the controller holds the robot in a period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hold {
    /// No flipper positions or no IMU reading received yet.
    NoTelemetry,
    /// The latest flipper positions or IMU reading is older than the staleness limit.
    StaleTelemetry,
}

impl std::fmt::Display for Hold {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Hold::NoTelemetry => "no telemetry received yet",
            Hold::StaleTelemetry => "telemetry is stale",
        })
    }
}

/// The free-running controller without its bus: the core, the latest telemetry and the
/// staleness limit.
#[derive(Debug)]
pub struct FreeRunning {
    core: ControllerCore,
    joints: Option<JointState>,
    imu: Option<Imu>,
    stale_after_ns: u64,
}

impl FreeRunning {
    /// Runs `core`, holding while telemetry is older than `stale_after`.
    pub fn new(core: ControllerCore, stale_after: Duration) -> Self {
        Self {
            core,
            joints: None,
            imu: None,
            stale_after_ns: u64::try_from(stale_after.as_nanos()).unwrap_or(u64::MAX),
        }
    }

    /// Takes a flipper-position reading (stamped on the bus clock when it was taken:
    /// `rosi_driver::stamp`).
    pub fn joints(&mut self, joints: JointState) {
        self.joints = Some(joints);
    }

    /// Takes an IMU reading (stamped on the bus clock when it was taken).
    pub fn imu(&mut self, imu: Imu) {
        self.imu = Some(imu);
    }

    /// One period at `now_ns` (bus clock): the core's output on fresh telemetry, or why it
    /// holds.
    pub fn period(&mut self, now_ns: u64) -> Result<ControlOutput, Hold> {
        let (Some(joints), Some(imu)) = (self.joints, self.imu) else {
            return Err(Hold::NoTelemetry);
        };
        let age = |stamp: u64| now_ns.saturating_sub(stamp);
        if age(joints.header.stamp_ns) > self.stale_after_ns
            || age(imu.header.stamp_ns) > self.stale_after_ns
        {
            return Err(Hold::StaleTelemetry);
        }
        Ok(self.core.update(&ControlInput {
            now_ns,
            joints,
            imu,
            pose: None,
        }))
    }

    /// Takes a 2D laser scan for the table choice (ignored without `[choice]`).
    pub fn scan(&mut self, scan: &LaserScan) {
        self.core.observe_scan(scan);
    }

    /// Whether the controller reads the 2D laser (`[choice]`).
    pub fn reads_laser(&self) -> bool {
        self.core.reads_laser()
    }

    /// The changes of the sequence table so far, oldest first.
    pub fn tables(&self) -> &[TableRecord] {
        self.core.tables()
    }

    /// When each rear climb so far began, ns (monotonic clock), oldest first.
    pub fn rear_climbs(&self) -> &[u64] {
        self.core.rear_climbs()
    }

    /// When each levelling of the body so far began, ns (monotonic clock), oldest first.
    pub fn levellings(&self) -> &[u64] {
        self.core.levellings()
    }

    /// The controller's log so far.
    pub fn log(&self) -> ControllerLog {
        self.core.log()
    }
}

/// Counters of a free run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FreeRunStats {
    /// Periods run.
    pub periods: u64,
    /// Periods held for missing or stale telemetry.
    pub held: u64,
    /// Periods that started more than one period late (the loop then resynchronises).
    pub overruns: u64,
}

/// Runs `controller` on `bus` every `period` until `stop` is set, then publishes zero speeds
/// once; returns the controller's log and the counters.
pub fn run_node(
    bus: &Bus,
    mut controller: FreeRunning,
    period: Duration,
    stop: &AtomicBool,
) -> Result<(ControllerLog, FreeRunStats), BusError> {
    let mut joints_in = bus.subscriber::<JointState>()?;
    let mut imu_in = bus.subscriber::<Imu>()?;
    let mut scans_in = ScanInput::new(bus, controller.reads_laser())?;
    let mut tables_logged = 0;
    let mut climbs_logged = 0;
    let mut levellings_logged = 0;
    let mut flippers_out = bus.publisher::<FlipperCommand>()?;
    let mut traction_out = bus.publisher::<TractionCommand>()?;
    let mut status_out = bus.publisher::<ControllerStatus>()?;
    let mut stats = FreeRunStats::default();
    let mut hold: Option<Hold> = None;
    let mut next = Instant::now();
    while !stop.load(Ordering::SeqCst) {
        if let Some(m) = joints_in.receive_latest()? {
            controller.joints(*m);
        }
        if let Some(m) = imu_in.receive_latest()? {
            controller.imu(*m);
        }
        if let Some(m) = scans_in.latest()? {
            controller.scan(&m);
        }
        let now_ns = monotonic_ns();
        let out = controller.period(now_ns);
        for record in &controller.tables()[tables_logged..] {
            log::info!("sequence table: {}", TableEntry::from(record));
        }
        tables_logged = controller.tables().len();
        if controller.rear_climbs().len() > climbs_logged {
            climbs_logged = controller.rear_climbs().len();
            log::info!("rear climb: the rear flippers turn to the table's rear_climb angle");
        }
        if controller.levellings().len() > levellings_logged {
            levellings_logged = controller.levellings().len();
            log::info!("levelling: front and rear flippers turn apart to level the body in B");
        }
        stats.periods += 1;
        let header = Header::at(now_ns);
        let (flipper, wheel) = match &out {
            Ok(o) => (o.flipper_speeds, o.wheel_speeds),
            Err(_) => ([0.0; 4], [0.0; 4]),
        };
        match (&out, hold) {
            (Err(h), Some(prev)) if *h == prev => {}
            (Err(h), _) => log::warn!("controller holds the robot: {h}"),
            (Ok(_), Some(_)) => log::info!("controller running on fresh telemetry"),
            (Ok(_), None) => {}
        }
        hold = out.as_ref().err().copied();
        stats.held += u64::from(hold.is_some());
        flippers_out.publish(&FlipperCommand {
            header,
            speed: flipper,
        })?;
        traction_out.publish(&TractionCommand {
            header,
            speed: wheel,
        })?;
        if let Ok(o) = &out {
            status_out.publish(&o.status(header))?;
        }
        next += period;
        let now = Instant::now();
        if now > next + period {
            stats.overruns += 1;
            next = now;
        }
        std::thread::sleep(next.saturating_duration_since(now));
    }
    let header = Header::at(monotonic_ns());
    flippers_out.publish(&FlipperCommand {
        header,
        speed: [0.0; 4],
    })?;
    traction_out.publish(&TractionCommand {
        header,
        speed: [0.0; 4],
    })?;
    Ok((controller.log(), stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::controller::ControllerKind;
    use crate::sim::mission::Mission;
    use rosi_kinematics::RobotGeometry;
    use rosi_pfc::{Config, SequenceConfig};

    fn controller() -> FreeRunning {
        let config = Config::with_sequence(SequenceConfig::thesis_step());
        let core = ControllerCore::new(
            ControllerKind::Pfc,
            &config,
            &RobotGeometry::rosi(),
            Mission::Straight { speed: 0.1 },
        )
        .expect("the default configuration is valid");
        FreeRunning::new(core, Duration::from_millis(100))
    }

    fn telemetry(stamp_ns: u64, seq: u64) -> (JointState, Imu) {
        let header = Header { stamp_ns, seq };
        let mut joints = JointState {
            header,
            ..JointState::default()
        };
        joints.flippers.position = [0.5; 4];
        let imu = Imu {
            header,
            ..Imu::default()
        };
        (joints, imu)
    }

    #[test]
    fn holds_without_telemetry_and_drives_on_fresh_telemetry() {
        let mut c = controller();
        assert_eq!(c.period(1_000_000_000).err(), Some(Hold::NoTelemetry));
        let (joints, imu) = telemetry(1_000_000_000, 1);
        c.joints(joints);
        assert_eq!(
            c.period(1_000_000_000).err(),
            Some(Hold::NoTelemetry),
            "no IMU yet"
        );
        c.imu(imu);
        let out = c.period(1_050_000_000).expect("fresh telemetry");
        assert!(
            out.wheel_speeds.iter().all(|&w| w > 0.0),
            "drives forward: {out:?}"
        );
    }

    #[test]
    fn holds_on_stale_telemetry_and_resumes_on_fresh() {
        let mut c = controller();
        let (joints, imu) = telemetry(1_000_000_000, 1);
        c.joints(joints);
        c.imu(imu);
        assert!(c.period(1_100_000_000).is_ok(), "100 ms old is still fresh");
        assert_eq!(c.period(1_100_000_001).err(), Some(Hold::StaleTelemetry));
        // A fresh joint reading alone is not enough: the IMU is stale too.
        let (joints, imu) = telemetry(2_000_000_000, 2);
        c.joints(joints);
        assert_eq!(c.period(2_000_000_000).err(), Some(Hold::StaleTelemetry));
        c.imu(imu);
        assert!(c.period(2_000_000_000).is_ok());
    }
}
