//! The controller's choice of its sequence table from the 2D laser (rosi-pfc's
//! [`TableChoice`] fed by rosi-odom's obstacle profile), with `[choice]` in the controller
//! configuration.
//!
//! Each scan on the bus is profiled from the laser's mount on ROSI; a step up votes for the
//! step table, a bump (a rail) for the rail table, a step down for the drop table (the
//! controller then starts the sequence before the edge, `Sequence::expect_drop`); a rise
//! whose far side is hidden, a flat floor or a scan the profile cannot read (no floor in view,
//! bad beam angles) does not vote. The sighting of the latest scan is used once, in the next
//! control period. An obstacle higher (deeper) than its table is made for is refused: the
//! controller then latches the sequence's Fault (`ObstacleTooHigh`), which stops the robot
//! before it. Scans the profile cannot read are counted on the approach (state A) only: on the
//! obstacle the laser tilts with the body and sees no floor ahead, as expected.

use rosi_bus::{Bus, BusError, LaserScan, Received, Subscriber};
use rosi_kinematics::{Pose, RobotGeometry};
use rosi_odom::profile::{Obstacle, ObstacleKind, ProfileConfig, ProfileError, obstacle_in_scan};
use rosi_pfc::{
    ChoiceConfig, ConfigError, ObstacleClass, SequenceConfig, Sighting, State, TableChange,
    TableChoice,
};

/// The controller node's laser input: a subscriber to `LaserScan` when the controller reads
/// the laser, none otherwise (so that runs without `[choice]` open no laser port).
pub struct ScanInput(Option<Subscriber<LaserScan>>);

impl ScanInput {
    /// Subscribes on `bus` if `wanted`.
    pub fn new(bus: &Bus, wanted: bool) -> Result<Self, BusError> {
        Ok(Self(if wanted {
            Some(bus.subscriber()?)
        } else {
            None
        }))
    }

    /// The latest scan received since the last call, if any.
    pub fn latest(&mut self) -> Result<Option<Received<LaserScan>>, BusError> {
        match &mut self.0 {
            Some(subscriber) => subscriber.receive_latest(),
            None => Ok(None),
        }
    }
}

/// A change of the sequence table, as the controller logs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableRecord {
    /// Update time of the change, ns.
    pub at_ns: u64,
    /// The change (with the deciding sighting and the mean height of the agreeing ones).
    pub change: TableChange,
}

/// The table choice with the laser it reads.
#[derive(Debug, Clone)]
pub struct LaserTableChoice {
    choice: TableChoice,
    /// The laser's mount in base_link.
    mount: Pose,
    profile: ProfileConfig,
    /// The profile of the latest scan not yet used.
    latest: Option<Result<Option<Obstacle>, ProfileError>>,
    /// Scans the profile could not read on the approach.
    unreadable: u64,
}

impl LaserTableChoice {
    /// The choice of `config` starting on `default`, reading the laser mounted as in
    /// `geometry`.
    pub fn new(
        default: SequenceConfig,
        config: ChoiceConfig,
        geometry: &RobotGeometry,
    ) -> Result<Self, ConfigError> {
        Ok(Self {
            choice: TableChoice::new(default, config)?,
            mount: geometry.sensors.laser,
            profile: ProfileConfig::default(),
            latest: None,
            unreadable: 0,
        })
    }

    /// Profiles a new scan, for the next [`LaserTableChoice::update`].
    pub fn observe(&mut self, scan: &LaserScan) {
        self.latest = Some(obstacle_in_scan(scan, &self.mount, &self.profile));
    }

    /// Scans the profile could not read on the approach so far.
    pub fn unreadable(&self) -> u64 {
        self.unreadable
    }

    /// The table in force.
    pub fn table(&self) -> &SequenceConfig {
        self.choice.table()
    }

    /// One control period at `now_ns` in sequence state `state`: the change of table, if any.
    pub fn update(&mut self, now_ns: u64, state: State) -> Option<TableRecord> {
        let obstacle = match self.latest.take() {
            Some(Ok(obstacle)) => obstacle,
            Some(Err(_)) => {
                self.unreadable += u64::from(state == State::A);
                None
            }
            None => None,
        };
        let sighting = obstacle.and_then(|o| {
            let (class, height) = match o.kind {
                ObstacleKind::StepUp => (ObstacleClass::Step, o.height),
                ObstacleKind::Bump => (ObstacleClass::Rail, o.height),
                ObstacleKind::StepDown => (ObstacleClass::Drop, -o.height),
                ObstacleKind::Rise => return None,
            };
            Some(Sighting {
                class,
                distance: o.distance,
                height,
            })
        });
        let change = self.choice.update(state, sighting)?;
        Some(TableRecord {
            at_ns: now_ns,
            change,
        })
    }
}
