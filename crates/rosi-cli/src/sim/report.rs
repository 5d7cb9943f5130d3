//! The success criteria of a run, evaluated at every physics step, and the report.
//!
//! An obstacle run (`step`, `rail`, `drop`) succeeds when the chassis centre has reached 1 m
//! beyond the obstacle (the far side of the rail; the edge of the step it climbs or of the
//! drop), the robot has come to rest on its four wheels past the obstacle (every wheel centre
//! past it, on the step's top, each wheel pressing on the ground for 0.2 s: the negotiation is
//! over, the robot no longer on its flippers), the chassis box never touches the obstacle,
//! |roll| stays below 20 deg and |pitch| below 45 deg, all within 60 s of simulated time. The
//! rest may come before the finish line: with `--preset auto` the robot on the step's plateau
//! lifts itself again for the plateau's far end, the drop its laser sees. A `flat` run must
//! drive 2 m, and rest on its wheels. The inspection task must come within 0.2 m of the
//! inspection point and then back within 0.3 m of the start, resting on its wheels there,
//! within 600 s, with the same attitude and contact conditions.

use crate::sim::controller::ControllerLog;
use crate::sim::table_choice::TableRecord;
use rosi_pfc::{Cause, FaultCause, ObstacleClass, Sighting, State, TableChange, Transition};
use rosi_sim::FlipperDrive;
use serde::Serialize;

/// Largest admissible |roll|, degrees.
pub const MAX_ROLL_DEG: f64 = 20.0;
/// Largest admissible |pitch|, degrees.
pub const MAX_PITCH_DEG: f64 = 45.0;
/// Time limit of an obstacle or flat run, s of simulated time.
pub const TIME_LIMIT_S: f64 = 60.0;
/// Time limit of the inspection task, s of simulated time.
pub const INSPECTION_TIME_LIMIT_S: f64 = 600.0;
/// How far beyond the obstacle the chassis centre must get, m.
pub const BEYOND_OBSTACLE_M: f64 = 1.0;
/// How far a flat run drives, m.
pub const FLAT_DISTANCE_M: f64 = 2.0;
/// Tolerance on reaching the inspection point, m.
pub const INSPECTION_TOLERANCE_M: f64 = 0.2;
/// Tolerance on returning to the start, m.
pub const HOME_TOLERANCE_M: f64 = 0.3;
/// How long all four wheels must stay on the ground for the robot to rest on them, s (four
/// control periods, the sequence's debounce: a moment when all four touch does not count).
/// With `--preset auto` the robot on the step's plateau rests 0.37-0.47 s before it lifts
/// itself for the plateau's far end.
pub const ON_WHEELS_S: f64 = 0.2;
/// Longest a wheel on the ground may go without pressing on it, s (a control period).
/// Rapier's contacts of a rigid four-wheel stance come and go: driving on flat ground a wheel
/// misses up to 4 physics steps (0.02 s) in a row (rosi-sim's `tests/wheels_on_ground.rs`).
pub const WHEEL_GAP_S: f64 = 0.05;

/// What a run must achieve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// Get the chassis centre past `finish_x` (m, world x), driving in +x, and rest on the
    /// four wheels with every wheel centre in `rest_x`.
    Cross {
        /// x the chassis centre must reach, m.
        finish_x: f64,
        /// World x range (from, to; m) of the wheel centres resting past the obstacle: on the
        /// step's top, beyond the rail or the drop (anywhere on flat ground).
        rest_x: (f64, f64),
    },
    /// Reach `point` then come back to `home` (x, y in m).
    Inspect {
        /// The inspection point.
        point: (f64, f64),
        /// The start.
        home: (f64, f64),
    },
}

impl Goal {
    fn time_limit_s(&self) -> f64 {
        match self {
            Goal::Cross { .. } => TIME_LIMIT_S,
            Goal::Inspect { .. } => INSPECTION_TIME_LIMIT_S,
        }
    }
}

/// The robot as the evaluator sees it after a physics step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Simulated time, s.
    pub t: f64,
    /// Chassis centre (base_link) position, world, m.
    pub position: [f64; 3],
    /// Roll and pitch of base_link, rad.
    pub roll: f64,
    /// Pitch of base_link, rad (REP 103, positive nose down).
    pub pitch: f64,
    /// Distance between the chassis box and the nearest obstacle, m (infinite without one).
    pub clearance: f64,
    /// Whether an obstacle pushed on the chassis box in the last step (rosi-sim's
    /// `chassis_touches_obstacle`; not a contact rapier only predicts).
    pub touching: bool,
    /// Which wheels pressed on the ground or an obstacle in the last step, module order
    /// (rosi-sim's `wheels_on_ground`).
    pub wheels: [bool; 4],
    /// World x of the wheel centres, m, module order.
    pub wheel_x: [f64; 4],
}

/// Accumulates the success criteria over a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluator {
    goal: Goal,
    max_roll: f64,
    max_pitch: f64,
    max_u: f64,
    min_clearance: f64,
    first_contact: Option<f64>,
    attitude_exceeded: Option<f64>,
    reached: Option<f64>,
    /// When the goal's position was first reached (past the finish line; back at the start).
    arrived: Option<f64>,
    /// When each wheel last pressed on the ground, s.
    wheel_pressed: [Option<f64>; 4],
    /// Since when all four wheels have been on the ground in the rest zone (each pressing
    /// within [`WHEEL_GAP_S`]).
    on_wheels_since: Option<f64>,
    /// When the robot first came to rest on its wheels ([`ON_WHEELS_S`] on them) past the
    /// obstacle (a crossing) or at the start after the point (the inspection).
    rested: Option<f64>,
    closest_to_point: f64,
    halted: bool,
    last: Option<Observation>,
}

impl Evaluator {
    /// An evaluator of `goal`.
    pub fn new(goal: Goal) -> Self {
        Self {
            goal,
            max_roll: 0.0,
            max_pitch: 0.0,
            max_u: 0.0,
            min_clearance: f64::INFINITY,
            first_contact: None,
            attitude_exceeded: None,
            reached: None,
            arrived: None,
            wheel_pressed: [None; 4],
            on_wheels_since: None,
            rested: None,
            closest_to_point: f64::INFINITY,
            halted: false,
            last: None,
        }
    }

    /// Takes the state after a physics step.
    pub fn observe(&mut self, o: &Observation) {
        self.max_roll = self.max_roll.max(o.roll.abs());
        self.max_pitch = self.max_pitch.max(o.pitch.abs());
        self.min_clearance = self.min_clearance.min(o.clearance);
        if (o.touching || o.clearance <= 0.0) && self.first_contact.is_none() {
            self.first_contact = Some(o.t);
        }
        if (o.roll.abs() >= MAX_ROLL_DEG.to_radians()
            || o.pitch.abs() >= MAX_PITCH_DEG.to_radians())
            && self.attitude_exceeded.is_none()
        {
            self.attitude_exceeded = Some(o.t);
        }
        let resting = self.observe_wheels(o);
        let [x, y, _] = o.position;
        let arrived = match self.goal {
            Goal::Cross { finish_x, .. } => x >= finish_x,
            Goal::Inspect { point, home } => {
                let to_point = (x - point.0).hypot(y - point.1);
                self.closest_to_point = self.closest_to_point.min(to_point);
                if to_point <= INSPECTION_TOLERANCE_M && self.reached.is_none() {
                    self.reached = Some(o.t);
                }
                self.reached.is_some() && (x - home.0).hypot(y - home.1) <= HOME_TOLERANCE_M
            }
        };
        if arrived && self.arrived.is_none() {
            self.arrived = Some(o.t);
        }
        // Crossing: at rest past the obstacle at some time, and past the finish line. The
        // inspection's return: at rest at the start, after the point.
        let at_rest = match self.goal {
            Goal::Cross { .. } => resting,
            Goal::Inspect { .. } => resting && arrived,
        };
        if at_rest && self.rested.is_none() {
            self.rested = Some(o.t);
        }
        self.last = Some(*o);
    }

    /// Takes the wheels' contacts of `o`; returns whether the robot rests on its four wheels:
    /// each pressing within [`WHEEL_GAP_S`], in a crossing's rest zone, for [`ON_WHEELS_S`].
    fn observe_wheels(&mut self, o: &Observation) -> bool {
        for (pressed, &pressing) in self.wheel_pressed.iter_mut().zip(&o.wheels) {
            if pressing {
                *pressed = Some(o.t);
            }
        }
        let (from, to) = match self.goal {
            Goal::Cross { rest_x, .. } => rest_x,
            Goal::Inspect { .. } => (f64::NEG_INFINITY, f64::INFINITY),
        };
        let on_wheels = self
            .wheel_pressed
            .iter()
            .all(|p| p.is_some_and(|t| o.t - t <= WHEEL_GAP_S + 1e-9))
            && o.wheel_x.iter().all(|x| (from..=to).contains(x));
        self.on_wheels_since = match (on_wheels, self.on_wheels_since) {
            (false, _) => None,
            (true, since) => since.or(Some(o.t)),
        };
        self.on_wheels_since
            .is_some_and(|since| o.t - since >= ON_WHEELS_S - 1e-9)
    }

    /// Takes the flipper command of a control period, rad/s.
    pub fn observe_command(&mut self, speeds: &[f64; 4]) {
        self.max_u = speeds.iter().fold(self.max_u, |m, u| m.max(u.abs()));
    }

    /// Takes note that the controller halted for good (its sequence latched Fault, which
    /// holds the flippers and stops the tracks until a reset no one sends in simulation).
    pub fn observe_halt(&mut self) {
        self.halted = true;
    }

    /// When the goal was reached: the later of the first arrival and the first rest on the
    /// wheels (the inspection's rest comes at the start, so after the arrival).
    fn cleared(&self) -> Option<f64> {
        Some(self.arrived?.max(self.rested?))
    }

    /// Whether the run is over: the goal reached, the attitude limits exceeded, the controller
    /// halted, or out of time.
    pub fn done(&self) -> bool {
        let t = self.last.map_or(0.0, |o| o.t);
        self.cleared().is_some()
            || self.attitude_exceeded.is_some()
            || self.halted
            || t >= self.goal.time_limit_s()
    }

    /// The reasons the run failed (empty on success), given the controller's `log`.
    fn failures(&self, log: &ControllerLog) -> Vec<String> {
        let mut reasons = Vec::new();
        let last = self.last;
        if let Some(t) = self.first_contact {
            reasons.push(format!("the chassis touched the obstacle at {t:.2} s"));
        }
        if let Some(t) = self.attitude_exceeded {
            reasons.push(format!(
                "attitude limit exceeded at {t:.2} s (max |roll| {:.1} deg, max |pitch| {:.1} deg; limits {MAX_ROLL_DEG} / {MAX_PITCH_DEG} deg)",
                self.max_roll.to_degrees(),
                self.max_pitch.to_degrees()
            ));
        }
        if self.cleared().is_none() {
            let t = last.map_or(0.0, |o| o.t);
            let x = last.map_or(0.0, |o| o.position[0]);
            reasons.push(match (self.arrived, self.goal) {
                (Some(arrived), goal) => {
                    let past = match goal {
                        Goal::Cross { .. } => " past the obstacle",
                        Goal::Inspect { .. } => "",
                    };
                    format!(
                        "the robot reached its goal at {arrived:.2} s but did not rest on its four wheels{past} (for {ON_WHEELS_S} s) by the end at {t:.1} s"
                    )
                }
                (None, Goal::Cross { finish_x, .. }) => format!(
                    "the chassis centre did not reach x = {finish_x:.2} m (1 m beyond the obstacle): it ended at x = {x:.2} m after {t:.1} s"
                ),
                (None, Goal::Inspect { .. }) if self.reached.is_none() => format!(
                    "did not reach the inspection point (closest {:.2} m) in {t:.1} s",
                    self.closest_to_point
                ),
                (None, Goal::Inspect { .. }) => format!("did not return to the start in {t:.1} s"),
            });
        }
        if let Some(fault) = log.transitions.iter().find(|t| t.to == State::Fault) {
            reasons.push(format!(
                "the sequence faulted at {:.2} s: {}",
                secs(fault.at_ns),
                cause_text(&fault.cause)
            ));
        }
        reasons
    }

    /// The report of the run, with the controller's `log` and the run's `setup`.
    pub fn report(&self, setup: Setup, log: &ControllerLog) -> Report {
        let failures = self.failures(log);
        let last = self.last;
        Report {
            setup,
            success: failures.is_empty(),
            failures,
            time_to_clear_s: self.cleared(),
            reached_goal_s: self.arrived,
            at_rest_s: self.rested,
            sim_time_s: last.map_or(0.0, |o| o.t),
            timeline: log.transitions.iter().map(TimelineEntry::from).collect(),
            tables: log.tables.iter().map(TableEntry::from).collect(),
            rear_climbs_s: log.rear_climbs.iter().map(|&ns| secs(ns)).collect(),
            levellings_s: log.levellings.iter().map(|&ns| secs(ns)).collect(),
            unreadable_scans: log.unreadable_scans,
            max_abs_pitch_deg: self.max_pitch.to_degrees(),
            max_abs_roll_deg: self.max_roll.to_degrees(),
            max_abs_u_rad_s: self.max_u,
            min_clearance_m: self.min_clearance.is_finite().then_some(self.min_clearance),
            first_contact_s: self.first_contact,
            final_position_m: last.map_or([0.0; 3], |o| o.position),
            inspection: match self.goal {
                Goal::Inspect { .. } => Some(InspectionResult {
                    closest_to_point_m: self.closest_to_point,
                    reached_point_s: self.reached,
                    returned_s: self.cleared(),
                }),
                Goal::Cross { .. } => None,
            },
            qp_fallbacks: log.qp_fallbacks,
            step_errors: log.step_errors,
            odometry: None,
        }
    }
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

fn secs(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

/// How an obstacle of `class` measures: a drop is deep, the others high.
fn extent(class: ObstacleClass) -> &'static str {
    match class {
        ObstacleClass::Drop => "deep",
        ObstacleClass::Step | ObstacleClass::HighStep | ObstacleClass::Rail => "high",
    }
}

/// A person's wording of a transition cause.
fn cause_text(cause: &Cause) -> String {
    match cause {
        Cause::NoseUp { pitch } => format!("nose up, pitch {:.1} deg", pitch.to_degrees()),
        Cause::NoseDown { pitch } => format!("nose down, pitch {:.1} deg", pitch.to_degrees()),
        Cause::Level { pitch } => format!("level, pitch {:.1} deg", pitch.to_degrees()),
        Cause::DropAhead { distance } => format!("drop seen {distance:.2} m ahead"),
        Cause::PastDrop { pitch } => {
            format!("past the drop, pitch {:.1} deg", pitch.to_degrees())
        }
        Cause::RearAtEdge { pitch } => {
            format!("rear at the edge, pitch {:.1} deg", pitch.to_degrees())
        }
        Cause::Reset => "reset".to_owned(),
        Cause::Fault(f) => match f {
            FaultCause::NonFinitePitch => "non-finite pitch".to_owned(),
            FaultCause::NonFiniteAngle { module } => {
                format!("non-finite angle of module {}", module.number())
            }
            FaultCause::InvalidData => "no valid sensor data".to_owned(),
            FaultCause::Stale { age_ns, limit_ns } => format!(
                "stale data ({:.3} s old, limit {:.3} s)",
                secs(*age_ns),
                secs(*limit_ns)
            ),
            FaultCause::ObstacleTooHigh {
                class,
                height,
                limit,
            } => {
                let kind = match class {
                    ObstacleClass::Drop => "drop",
                    ObstacleClass::Step | ObstacleClass::HighStep | ObstacleClass::Rail => {
                        "obstacle"
                    }
                };
                format!(
                    "the {kind} ahead is {height:.3} m {}, beyond the {limit:.2} m its table is made for: stopped before it",
                    extent(*class)
                )
            }
            FaultCause::FlipperOutOfLimits { module, angle } => format!(
                "flipper {} out of its limits at {:.1} deg",
                module.number(),
                angle.to_degrees()
            ),
        },
    }
}

/// The parameters of a run, as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Setup {
    /// Scenario name.
    pub scenario: String,
    /// Controller name (`pfc`, `qp`).
    pub controller: String,
    /// Noise seed.
    pub seed: u64,
    /// Forward (negotiation) speed, m/s.
    pub speed_m_s: f64,
    /// Obstacle height, m (0 on flat ground).
    pub obstacle_height_m: f64,
    /// x of the obstacle (near face of the step, centre line of the rail), m.
    pub obstacle_x_m: f64,
    /// Ground friction coefficient.
    pub friction: f64,
    /// Standard deviation of the IMU orientation noise, degrees.
    pub imu_noise_deg: f64,
    /// IMU mounting error (a constant attitude bias), roll and pitch, degrees.
    pub imu_bias_deg: [f64; 2],
    /// How the simulated flippers follow their commands ([`FlipperDrive::name`]).
    pub flipper_drive: String,
}

/// One transition of the sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimelineEntry {
    /// Simulated time, s.
    pub t_s: f64,
    /// Previous state.
    pub from: String,
    /// New state.
    pub to: String,
    /// Why.
    pub cause: String,
}

impl From<&Transition> for TimelineEntry {
    fn from(t: &Transition) -> Self {
        Self {
            t_s: secs(t.at_ns),
            from: format!("{:?}", t.from),
            to: format!("{:?}", t.to),
            cause: cause_text(&t.cause),
        }
    }
}

/// The table in force after a change, as the report names it (serialised as its name).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableName {
    /// The table of an obstacle of this kind, chosen for it.
    Chosen(ObstacleClass),
    /// The default, past an obstacle.
    Default,
    /// None: the obstacle is higher than its table is made for, and the robot stops.
    Refused,
}

impl TableName {
    /// The name used in the report: the obstacle kind's, `default` or `refused`.
    pub fn name(self) -> &'static str {
        match self {
            TableName::Chosen(class) => class.name(),
            TableName::Default => "default",
            TableName::Refused => "refused",
        }
    }
}

impl Serialize for TableName {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

/// One change of the sequence table (`--preset auto`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TableEntry {
    /// Simulated time, s.
    pub t_s: f64,
    /// The table now in force.
    pub table: TableName,
    /// What the laser saw (none for a return to the default).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obstacle: Option<SightingEntry>,
    /// The highest obstacle of its kind the table is made for, m (when refused).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limit_m: Option<f64>,
}

/// The obstacle the table choice decided on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SightingEntry {
    /// Its kind: `step`, `rail` or `drop`.
    pub kind: ObstacleClass,
    /// Distance of its near edge ahead of base_link in the deciding scan, m.
    pub distance_m: f64,
    /// Its height (a drop's depth), the mean over the agreeing scans, m.
    pub height_m: f64,
}

impl From<&TableRecord> for TableEntry {
    fn from(r: &TableRecord) -> Self {
        let seen = |s: &Sighting| SightingEntry {
            kind: s.class,
            distance_m: s.distance,
            height_m: s.height,
        };
        let (table, obstacle, limit_m) = match &r.change {
            TableChange::Chose(s) => (TableName::Chosen(s.class), Some(seen(s)), None),
            TableChange::Released => (TableName::Default, None, None),
            TableChange::Refused { sighting, limit } => {
                (TableName::Refused, Some(seen(sighting)), Some(*limit))
            }
        };
        Self {
            t_s: secs(r.at_ns),
            table,
            obstacle,
            limit_m,
        }
    }
}

impl std::fmt::Display for TableEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} at {:.2} s", self.table.name(), self.t_s)?;
        if let Some(o) = &self.obstacle {
            let (kind, extent) = (o.kind.name(), extent(o.kind));
            write!(f, " ({kind} {:.3} m {extent}", o.height_m)?;
            if let Some(limit) = self.limit_m {
                write!(f, ", above the table's {limit:.2} m")?;
            }
            write!(f, ", {:.2} m ahead)", o.distance_m)?;
        }
        Ok(())
    }
}

/// The inspection task's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InspectionResult {
    /// Closest approach of the chassis centre to the inspection point, m.
    pub closest_to_point_m: f64,
    /// When the robot came within tolerance of the inspection point, s.
    pub reached_point_s: Option<f64>,
    /// When it was back within tolerance of the start, s.
    pub returned_s: Option<f64>,
}

/// The report of one run: the same figures for a person ([`Report::summary`]) and as JSON.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The run's parameters.
    #[serde(flatten)]
    pub setup: Setup,
    /// Whether every criterion held.
    pub success: bool,
    /// Why not, one sentence per failed criterion.
    pub failures: Vec<String>,
    /// Simulated time at which the goal was reached, its position and the rest on the wheels
    /// both, s.
    pub time_to_clear_s: Option<f64>,
    /// Simulated time at which the chassis centre first reached the goal's position (past the
    /// finish line; back at the start), at rest or not, s.
    pub reached_goal_s: Option<f64>,
    /// Simulated time at which the robot first came to rest on its four wheels: past the
    /// obstacle in a crossing, back at the start in the inspection, s.
    pub at_rest_s: Option<f64>,
    /// Simulated duration of the run, s.
    pub sim_time_s: f64,
    /// The sequence's state changes.
    pub timeline: Vec<TimelineEntry>,
    /// The changes of the sequence table (`--preset auto`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub tables: Vec<TableEntry>,
    /// When the rear flippers began a rear climb (`rear_climb` of the table), s.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub rear_climbs_s: Vec<f64>,
    /// When the body's levelling in B began (`levelling` of the table), s.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub levellings_s: Vec<f64>,
    /// Laser scans on the approach (state A) the table choice could not profile
    /// (`--preset auto`).
    #[serde(skip_serializing_if = "is_zero")]
    pub unreadable_scans: u64,
    /// Largest |pitch| of the chassis, degrees.
    pub max_abs_pitch_deg: f64,
    /// Largest |roll| of the chassis, degrees.
    pub max_abs_roll_deg: f64,
    /// Largest |flipper speed command|, rad/s.
    pub max_abs_u_rad_s: f64,
    /// Smallest distance between the chassis box and an obstacle, m (none without obstacles).
    pub min_clearance_m: Option<f64>,
    /// First contact of the chassis with an obstacle, s.
    pub first_contact_s: Option<f64>,
    /// Final position of the chassis centre, m.
    pub final_position_m: [f64; 3],
    /// The inspection task's figures.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inspection: Option<InspectionResult>,
    /// Control periods in which the constrained controller fell back to PFC.
    pub qp_fallbacks: u64,
    /// Control periods in which the control law refused the measurement (flippers held).
    pub step_errors: u64,
    /// The 3D odometry's figures, when it ran (`--odom`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub odometry: Option<crate::sim::odometry::OdometryResult>,
}

impl Report {
    /// The report as one line of JSON.
    pub fn to_json(&self) -> String {
        // A report holds only strings, numbers and options: serialising it cannot fail.
        serde_json::to_string(self).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
    }

    /// The report for a person, several lines.
    pub fn summary(&self) -> String {
        let s = &self.setup;
        let mut out = format!(
            "{} with {}: {}\n",
            s.scenario,
            s.controller,
            if self.success { "SUCCESS" } else { "FAILURE" }
        );
        out += &format!(
            "  seed {}, speed {:.3} m/s, obstacle {:.3} m at x = {:.2} m, friction {:.2}\n",
            s.seed, s.speed_m_s, s.obstacle_height_m, s.obstacle_x_m, s.friction
        );
        if s.flipper_drive != FlipperDrive::default().name() {
            out += &format!("  flipper drive: {}\n", s.flipper_drive);
        }
        for f in &self.failures {
            out += &format!("  failed: {f}\n");
        }
        match self.time_to_clear_s {
            Some(t) => {
                out += &format!("  time to clear: {t:.2} s");
                if let (Some(line), Some(rest)) = (self.reached_goal_s, self.at_rest_s) {
                    out += &format!(
                        " (at the goal at {line:.2} s, at rest on the wheels from {rest:.2} s)"
                    );
                }
                out += "\n";
            }
            None => out += &format!("  not cleared after {:.2} s\n", self.sim_time_s),
        }
        out += "  states:";
        out += " A at 0.00 s";
        for e in &self.timeline {
            out += &format!(", {} at {:.2} s ({})", e.to, e.t_s, e.cause);
        }
        out += "\n";
        for (what, times) in [
            ("levelling", &self.levellings_s),
            ("rear climb", &self.rear_climbs_s),
        ] {
            if !times.is_empty() {
                let at: Vec<String> = times.iter().map(|t| format!("{t:.2} s")).collect();
                out += &format!("  {what} at {}\n", at.join(", "));
            }
        }
        if !self.tables.is_empty() {
            let tables: Vec<String> = self.tables.iter().map(ToString::to_string).collect();
            out += &format!("  tables: {}\n", tables.join(", "));
        }
        if self.unreadable_scans > 0 {
            out += &format!(
                "  {} laser scans on the approach could not be profiled\n",
                self.unreadable_scans
            );
        }
        out += &format!(
            "  max |pitch| {:.1} deg, max |roll| {:.1} deg, max |u| {:.3} rad/s\n",
            self.max_abs_pitch_deg, self.max_abs_roll_deg, self.max_abs_u_rad_s
        );
        match self.min_clearance_m {
            Some(c) => out += &format!("  minimum chassis-obstacle clearance {c:.3} m\n"),
            None => out += "  no obstacle\n",
        }
        if let Some(i) = &self.inspection {
            out += &format!(
                "  inspection point: closest {:.3} m{}\n",
                i.closest_to_point_m,
                i.reached_point_s
                    .map_or(String::new(), |t| format!(", reached at {t:.1} s"))
            );
        }
        if self.qp_fallbacks > 0 {
            out += &format!("  QP fell back to PFC {} times\n", self.qp_fallbacks);
        }
        if let Some(o) = &self.odometry {
            out += &o.summary();
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A step's edge at x = 1.2 m, its top 2.5 m long: the finish line 1 m past the edge.
    fn cross() -> Goal {
        Goal::Cross {
            finish_x: 2.2,
            rest_x: (1.2, 3.7),
        }
    }

    /// The chassis centre at `x` (m) at `t` (s), level, on its four wheels 0.3 m ahead of and
    /// behind it.
    fn at(t: f64, x: f64) -> Observation {
        Observation {
            t,
            position: [x, 0.0, 0.3],
            roll: 0.0,
            pitch: 0.0,
            clearance: 0.5,
            touching: false,
            wheels: [true; 4],
            wheel_x: [x + 0.3, x + 0.3, x - 0.3, x - 0.3],
        }
    }

    fn on_flippers(t: f64, x: f64) -> Observation {
        Observation {
            wheels: [false; 4],
            ..at(t, x)
        }
    }

    fn setup() -> Setup {
        Setup {
            scenario: "step".to_owned(),
            controller: "pfc".to_owned(),
            seed: 0,
            speed_m_s: 0.11,
            obstacle_height_m: 0.14,
            obstacle_x_m: 1.2,
            friction: 0.9,
            imu_noise_deg: 0.0,
            imu_bias_deg: [0.0; 2],
            flipper_drive: "motor".to_owned(),
        }
    }

    #[test]
    fn crossing_the_finish_line_at_rest_on_the_wheels_untouched_and_level_succeeds() {
        let mut e = Evaluator::new(cross());
        e.observe(&at(1.0, 1.6));
        e.observe(&at(1.5, 2.0));
        assert!(!e.done(), "at rest past the edge, short of the line");
        e.observe(&at(2.0, 2.21));
        assert!(e.done());
        let r = e.report(setup(), &ControllerLog::default());
        assert!(r.success, "{r:?}");
        assert_eq!(r.time_to_clear_s, Some(2.0));
        assert_eq!((r.reached_goal_s, r.at_rest_s), (Some(2.0), Some(1.5)));
        assert_eq!(r.min_clearance_m, Some(0.5));
    }

    #[test]
    fn at_rest_before_the_finish_line_counts_when_the_robot_lifts_itself_again() {
        // The plateau's far end seen as a drop: the robot on its flippers again at the line.
        let mut e = Evaluator::new(cross());
        e.observe(&at(10.0, 1.6));
        e.observe(&at(10.5, 1.8));
        e.observe(&on_flippers(11.0, 2.0));
        assert!(!e.done());
        e.observe(&on_flippers(12.0, 2.25));
        assert!(e.done());
        let r = e.report(setup(), &ControllerLog::default());
        assert!(r.success, "{r:?}");
        assert_eq!((r.time_to_clear_s, r.at_rest_s), (Some(12.0), Some(10.5)));
    }

    #[test]
    fn past_the_finish_line_the_run_goes_on_until_the_robot_rests_on_its_wheels() {
        let mut e = Evaluator::new(cross());
        e.observe(&on_flippers(20.0, 2.3));
        assert!(!e.done(), "still on the flippers");
        e.observe(&at(20.1, 2.31));
        e.observe(&at(20.25, 2.32));
        assert!(!e.done(), "on the wheels for 0.15 s");
        e.observe(&at(20.3, 2.33));
        assert!(e.done());
        let r = e.report(setup(), &ControllerLog::default());
        assert!(r.success, "{r:?}");
        assert_eq!(r.time_to_clear_s, Some(20.3));
        assert_eq!(r.reached_goal_s, Some(20.0));
        let summary = r.summary();
        assert!(
            summary.contains("at the goal at 20.00 s, at rest on the wheels from 20.30 s"),
            "{summary}"
        );
    }

    #[test]
    fn wheels_short_of_the_obstacle_are_not_at_rest_past_it() {
        let mut e = Evaluator::new(cross());
        // The rear wheels 0.1 m short of the edge, the front ones on the step.
        for i in 0..=50 {
            e.observe(&at(0.1 * f64::from(i), 1.4));
        }
        assert_eq!(e.rested, None);
        // Past the line on the flippers: never at rest past the step.
        e.observe(&on_flippers(TIME_LIMIT_S, 2.3));
        let r = e.report(setup(), &ControllerLog::default());
        assert!(!r.success);
        assert_eq!((r.time_to_clear_s, r.at_rest_s), (None, None));
        assert_eq!(r.failures.len(), 1, "{:?}", r.failures);
        assert!(
            r.failures[0].contains("did not rest on its four wheels past the obstacle"),
            "{:?}",
            r.failures
        );
    }

    #[test]
    fn a_wheel_missing_a_few_steps_stays_on_the_ground_and_one_off_for_longer_does_not() {
        let rear_right_missing = |t| Observation {
            wheels: [true, true, true, false],
            ..at(t, 2.5)
        };
        let mut e = Evaluator::new(cross());
        e.observe(&at(0.0, 2.5));
        for t in [0.02, 0.04] {
            e.observe(&rear_right_missing(t));
        }
        e.observe(&at(0.1, 2.5));
        for t in [0.11, 0.13, 0.15] {
            e.observe(&rear_right_missing(t));
        }
        e.observe(&at(0.2, 2.5));
        assert_eq!(e.cleared(), Some(0.2), "on the wheels since 0.0 s");

        let mut e = Evaluator::new(cross());
        e.observe(&at(0.0, 2.5));
        for i in 1..=6 {
            e.observe(&rear_right_missing(0.01 * f64::from(i)));
        }
        e.observe(&at(0.07, 2.5));
        e.observe(&at(0.2, 2.5));
        assert!(
            !e.done(),
            "off the ground for 0.06 s: on the wheels only since 0.07 s"
        );
        e.observe(&at(0.27, 2.5));
        assert_eq!(e.cleared(), Some(0.27));
    }

    #[test]
    fn a_touch_of_the_chassis_fails_even_when_the_line_is_crossed() {
        let mut e = Evaluator::new(cross());
        e.observe(&Observation {
            touching: true,
            clearance: 0.0,
            ..at(1.5, 1.0)
        });
        e.observe(&at(2.0, 2.5));
        e.observe(&at(2.5, 2.6));
        let r = e.report(setup(), &ControllerLog::default());
        assert!(!r.success);
        assert_eq!(r.first_contact_s, Some(1.5));
        assert!(r.failures[0].contains("touched"), "{:?}", r.failures);
    }

    #[test]
    fn a_roll_beyond_the_limit_ends_and_fails_the_run() {
        let mut e = Evaluator::new(cross());
        e.observe(&Observation {
            roll: 21f64.to_radians(),
            ..at(3.0, 1.0)
        });
        assert!(e.done());
        let r = e.report(setup(), &ControllerLog::default());
        assert!(!r.success);
        assert!(r.failures.iter().any(|f| f.contains("attitude")), "{r:?}");
    }

    #[test]
    fn a_halted_controller_ends_the_run() {
        let mut e = Evaluator::new(cross());
        e.observe(&at(5.0, 1.0));
        assert!(!e.done());
        e.observe_halt();
        assert!(e.done());
        assert!(!e.report(setup(), &ControllerLog::default()).success);
    }

    #[test]
    fn running_out_of_time_fails_with_the_final_position() {
        let mut e = Evaluator::new(cross());
        e.observe(&at(TIME_LIMIT_S, 1.4));
        assert!(e.done());
        let r = e.report(setup(), &ControllerLog::default());
        assert!(!r.success);
        assert!(r.failures[0].contains("x = 2.20 m"), "{:?}", r.failures);
        assert!(r.failures[0].contains("x = 1.40 m"), "{:?}", r.failures);
    }

    #[test]
    fn the_inspection_needs_the_point_before_the_return() {
        let mut e = Evaluator::new(Goal::Inspect {
            point: (5.0, 0.0),
            home: (0.0, 0.0),
        });
        e.observe(&at(1.0, 0.1));
        assert!(!e.done(), "home before the point does not count");
        e.observe(&at(50.0, 4.9));
        // Back home, but on the flippers: not yet.
        e.observe(&on_flippers(100.0, 0.2));
        e.observe(&at(100.1, 0.2));
        assert!(!e.done(), "on the wheels at home for 0.0 s");
        e.observe(&at(100.3, 0.2));
        assert!(e.done());
        let r = e.report(setup(), &ControllerLog::default());
        assert!(r.success, "{r:?}");
        assert_eq!(r.inspection.and_then(|i| i.reached_point_s), Some(50.0));
        assert_eq!(
            (r.reached_goal_s, r.at_rest_s, r.time_to_clear_s),
            (Some(100.0), Some(100.3), Some(100.3))
        );
    }
}
