//! The controller node: the obstacle negotiation sequence with PFC or the constrained
//! controller of `rosi-pfc` on the flippers, and the drive of the mission on the tracks.
//!
//! [`ControllerCore`] is the plain part (one [`ControllerCore::update`] per control period,
//! no I/O); [`run_node`] wraps it as a lock-step participant on the bus.

use crate::sim::mission::Mission;
use crate::sim::table_choice::{LaserTableChoice, ScanInput, TableRecord};
use rosi_bus::{
    Bus, BusError, ClockParticipant, ControllerStatus, FlipperCommand, GroundTruth, Header, Imu,
    JointState, LaserScan, NegotiationState, PoseMsg, TractionCommand,
};
use rosi_kinematics::{
    FlipperAngles, FlipperKinematics, ModuleId, Pose, Pose2, RobotGeometry, SideSpeeds, SkidSteer,
};
use rosi_pfc::{
    Command, Config, ConfigError, FaultCause, FlipperAction, Layout, ObstacleClass, Pfc,
    ProcessModel, QpController, Sequence, SequenceInput, Setpoint, State, StepError, TableChange,
    Transition,
};
use std::time::Duration;

/// The lock-step participant name of the controller node.
pub const CONTROLLER_NODE: &str = "controller";

/// Which flipper control law runs under the sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// Predictive Functional Control (thesis 4.4).
    Pfc,
    /// The constrained predictive controller on clarabel.
    Qp,
}

impl ControllerKind {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Pfc => "pfc",
            ControllerKind::Qp => "qp",
        }
    }
}

/// The control law, either kind.
#[derive(Debug)]
enum Law {
    Pfc(Box<Pfc>),
    Qp(Box<QpController>),
}

impl Law {
    /// Restarts the law's independent model at the next measured angles.
    fn reset(&mut self) {
        match self {
            Law::Pfc(pfc) => pfc.reset(),
            Law::Qp(qp) => qp.reset(),
        }
    }

    fn step(
        &mut self,
        m: &rosi_pfc::Measurement,
        sp: &Setpoint,
    ) -> Result<(Command, bool), StepError> {
        match self {
            Law::Pfc(pfc) => pfc.step(m, sp).map(|c| (c, false)),
            Law::Qp(qp) => qp.step(m, sp).map(|c| (c.command, !c.outcome.solved())),
        }
    }
}

/// What the controller read from the bus this period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlInput {
    /// Time of the clock tick, ns.
    pub now_ns: u64,
    /// The latest joint encoder reading (`seq == 0`: none received yet).
    pub joints: JointState,
    /// The latest IMU reading (`seq == 0`: none received yet).
    pub imu: Imu,
    /// The latest ground-truth pose (navigation uses it until odometry feeds back).
    pub pose: Option<Pose2>,
}

/// What the controller commands this period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Flipper speeds, rad/s, module order.
    pub flipper_speeds: [f64; 4],
    /// Wheel speeds, rad/s, module order.
    pub wheel_speeds: [f64; 4],
    /// The sequence state.
    pub state: State,
    /// Lift reference of the state, m (NaN while the flippers hold).
    pub reference: f64,
    /// Measured lift, m (NaN if it could not be measured).
    pub output: f64,
    /// Lift of the controller's independent model, m (NaN while the flippers hold).
    pub predicted: f64,
}

impl ControlOutput {
    /// The `ControllerStatus` message of this period, stamped `header`.
    pub fn status(&self, header: Header) -> ControllerStatus {
        let mut status = ControllerStatus {
            header,
            reference: self.reference,
            output: self.output,
            predicted: self.predicted,
            error: self.reference - self.output,
            command: self.flipper_speeds,
            ..ControllerStatus::default()
        };
        status.set_state(negotiation_state(self.state));
        status
    }
}

/// Everything the controller logs over a run, returned when its node ends.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ControllerLog {
    /// The sequence's transitions, oldest first.
    pub transitions: Vec<Transition>,
    /// Control periods in which the flippers were held because the law refused the data.
    pub step_errors: u64,
    /// Periods in which the constrained controller fell back to the PFC move.
    pub qp_fallbacks: u64,
    /// The changes of the sequence table, oldest first (with `[choice]`).
    pub tables: Vec<TableRecord>,
    /// When a rear climb began (the table's `rear_climb`), ns.
    pub rear_climbs: Vec<u64>,
    /// When the body's levelling in B began (the table's `levelling`), ns.
    pub levellings: Vec<u64>,
    /// Laser scans on the approach (state A) the table choice could not profile (with
    /// `[choice]`).
    pub unreadable_scans: u64,
}

/// The controller without its bus: sequence, flipper control law and mission drive.
#[derive(Debug)]
pub struct ControllerCore {
    model: ProcessModel,
    law: Law,
    sequence: Sequence,
    drive: SkidSteer,
    mission: Mission,
    max_wheel_speed: f64,
    /// The lift law's flipper speed limit, rad/s (also the rear climb's).
    max_flipper_speed: f64,
    /// Whether the last period turned the rear flippers on their own: to the rear climb's
    /// angle or back to the front ones (`Decision::rear_angle`; not `Decision::rear_climbing`,
    /// which is the first of the two).
    rear_apart: bool,
    /// Whether the last period levelled the body.
    levelling: bool,
    raising_tip_feedforward: bool,
    /// The table choice from the laser, with `[choice]`.
    choice: Option<LaserTableChoice>,
    log: ControllerLog,
}

impl ControllerCore {
    /// A controller of `kind` with the parameters of `config` for the robot `geometry`,
    /// driving `mission`.
    pub fn new(
        kind: ControllerKind,
        config: &Config,
        geometry: &RobotGeometry,
        mission: Mission,
    ) -> Result<Self, ConfigError> {
        let model = ProcessModel::new(FlipperKinematics::new(geometry), Layout::Single);
        let limits = *model.kinematics().limits();
        let law = match kind {
            ControllerKind::Pfc => Law::Pfc(Box::new(Pfc::new(config.pfc.clone(), model.clone())?)),
            ControllerKind::Qp => Law::Qp(Box::new(QpController::new(
                config.pfc.clone(),
                config.qp.clone(),
                model.clone(),
            )?)),
        };
        if let Some(c) = &config.choice {
            c.validate_with_limits("choice", &limits)?;
        }
        let choice = config
            .choice
            .clone()
            .map(|c| LaserTableChoice::new(config.sequence.clone(), c, geometry))
            .transpose()?;
        Ok(Self {
            law,
            choice,
            sequence: Sequence::new(config.sequence.clone(), geometry)?,
            drive: SkidSteer::from_geometry(geometry),
            max_wheel_speed: geometry
                .modules
                .iter()
                .map(|m| m.wheel_velocity_limit)
                .fold(f64::INFINITY, f64::min),
            max_flipper_speed: config.pfc.max_speed,
            rear_apart: false,
            levelling: false,
            raising_tip_feedforward: config.drive.raising_tip_feedforward,
            model,
            mission,
            log: ControllerLog::default(),
        })
    }

    /// Takes a 2D laser scan for the table choice (ignored without `[choice]`); the next
    /// [`ControllerCore::update`] uses it.
    pub fn observe_scan(&mut self, scan: &LaserScan) {
        if let Some(choice) = &mut self.choice {
            choice.observe(scan);
        }
    }

    /// Whether the controller reads the 2D laser (`[choice]`).
    pub fn reads_laser(&self) -> bool {
        self.choice.is_some()
    }

    /// The changes of the sequence table so far, oldest first.
    pub fn tables(&self) -> &[TableRecord] {
        &self.log.tables
    }

    /// When each rear climb so far began, ns, oldest first.
    pub fn rear_climbs(&self) -> &[u64] {
        &self.log.rear_climbs
    }

    /// When each levelling of the body so far began, ns, oldest first.
    pub fn levellings(&self) -> &[u64] {
        &self.log.levellings
    }

    /// One control period.
    pub fn update(&mut self, input: &ControlInput) -> ControlOutput {
        let angles = FlipperAngles::from(input.joints.flippers.position);
        let pitch = Pose::from(&PoseMsg {
            position: [0.0; 3],
            orientation: input.imu.orientation,
        })
        .rpy()
        .y;
        if input.joints.header.seq == 0 || input.imu.header.seq == 0 {
            // Nothing received yet (the first period): wait, still.
            return ControlOutput {
                flipper_speeds: [0.0; 4],
                wheel_speeds: [0.0; 4],
                state: self.sequence.state(),
                reference: f64::NAN,
                output: f64::NAN,
                predicted: f64::NAN,
            };
        }
        if let Some(choice) = &mut self.choice
            && let Some(record) = choice.update(input.now_ns, self.sequence.state())
        {
            match record.change {
                TableChange::Refused { sighting, limit } => self.sequence.halt(
                    input.now_ns,
                    FaultCause::ObstacleTooHigh {
                        class: sighting.class,
                        height: sighting.height,
                        limit,
                    },
                ),
                // Tables of the validated configuration: retuning to one cannot fail.
                TableChange::Chose(sighting) => {
                    let _ = self.sequence.retune(choice.table().clone());
                    if sighting.class == ObstacleClass::Drop {
                        let travelled = self.travelled(&input.joints);
                        self.sequence
                            .expect_drop(input.now_ns, travelled, sighting.distance);
                    }
                }
                TableChange::Released => {
                    let _ = self.sequence.retune(choice.table().clone());
                }
            }
            self.log.tables.push(record);
        }
        let measurement = self.model.measure(&angles);
        let output = measurement.as_ref().map_or(f64::NAN, |m| m.lift);
        let decision = self.sequence.update(
            input.now_ns,
            &SequenceInput {
                stamp_ns: input.joints.header.stamp_ns.min(input.imu.header.stamp_ns),
                pitch,
                angles,
                valid: true,
                lift: output,
                travelled: self.travelled(&input.joints),
            },
        );
        // While the rear flippers turn on their own (climbing or rejoining, and once more
        // after), and while levelling turns front and rear apart, the law's model, which moves
        // all four by its input, restarts from the measured angles every period.
        let rear_apart = decision.rear_angle.is_some();
        if rear_apart && !self.rear_apart {
            self.log.rear_climbs.push(input.now_ns);
        }
        let levelling = decision.level_speeds.is_some();
        if levelling && !self.levelling {
            self.log.levellings.push(input.now_ns);
        }
        if rear_apart || levelling || self.rear_apart || self.levelling {
            self.law.reset();
        }
        self.rear_apart = rear_apart;
        self.levelling = levelling;
        let (mut speeds, reference, predicted) = match decision.flippers {
            FlipperAction::Track(p) => {
                let step =
                    measurement.and_then(|m| self.law.step(&m, &Setpoint::lift(p.lift, p.alpha)));
                match step {
                    Ok((command, fallback)) => {
                        self.log.qp_fallbacks += u64::from(fallback);
                        let speeds: [f64; 4] = command.speeds.into();
                        (speeds, p.lift, output - command.model_error[0])
                    }
                    Err(_) => {
                        self.log.step_errors += 1;
                        ([0.0; 4], p.lift, f64::NAN)
                    }
                }
            }
            FlipperAction::Hold => ([0.0; 4], f64::NAN, f64::NAN),
        };
        if let Some(level) = decision.level_speeds {
            let limit = self.max_flipper_speed;
            for (speed, extra) in speeds.iter_mut().zip(level) {
                *speed = (*speed + extra).clamp(-limit, limit);
            }
        }
        // The law's speed of the front flippers, which the rear ones follow as they rejoin.
        let front_speed =
            (speeds[ModuleId::FrontRight.index()] + speeds[ModuleId::FrontLeft.index()]) / 2.0;
        for m in [ModuleId::RearRight, ModuleId::RearLeft] {
            let i = m.index();
            if let Some(u) = decision.rear_speed(angles[i], front_speed, self.max_flipper_speed) {
                speeds[i] = u;
            }
        }
        let (v, omega) = if decision.traction_allowed {
            let (v, omega) = self.mission.command(input.pose.as_ref(), decision.state);
            // A creeping state caps the forward speed; the turn rate scales with it, so the
            // path's curvature is kept.
            match decision.speed_limit {
                Some(limit) if v.abs() > limit => (v.signum() * limit, omega * limit / v.abs()),
                _ => (v, omega),
            }
        } else {
            (0.0, 0.0)
        };
        let limit = self.max_wheel_speed;
        let feedforward = if decision.traction_allowed && self.raising_tip_feedforward {
            self.raising_tip_feedforward(&angles, &speeds, decision.rear_climbing())
        } else {
            [0.0; 4]
        };
        let base = self.drive.wheel_speeds(v, omega).per_module();
        let wheel_speeds = std::array::from_fn(|i| (base[i] + feedforward[i]).clamp(-limit, limit));
        ControlOutput {
            flipper_speeds: speeds,
            wheel_speeds,
            state: decision.state,
            reference,
            output,
            predicted,
        }
    }

    /// The wheel speed, rad/s per module, that keeps each raising flipper's tip from dragging
    /// (`DriveConfig::raising_tip_feedforward`): for a flipper at `angles[i]` > 0 (tip below
    /// the pivot) turning at `speeds[i]` < 0 (raising), the tip moves forward relative to the
    /// body at `dp_x/dtheta * theta_dot` (eq. 3.13); the track belt must run that much faster
    /// for the tip to roll on the ground, `lambda r_eff` per rad/s as for the body speed.
    /// While `rear_climbing` ([`Decision::rear_climbing`]) the rear modules get none: their
    /// flippers turn with a face on the obstacle's edge, and slowing their tracks by a tip
    /// speed that is not there stalls them on it.
    fn raising_tip_feedforward(
        &self,
        angles: &FlipperAngles,
        speeds: &[f64; 4],
        rear_climbing: bool,
    ) -> [f64; 4] {
        let kinematics = self.model.kinematics();
        ModuleId::ALL.map(|m| {
            let i = m.index();
            let on_edge = rear_climbing && !m.is_front();
            if angles[i] > 0.0 && speeds[i] < 0.0 && !on_edge {
                let tip_speed = kinematics.contact_velocity(m, angles[i]).x * speeds[i];
                self.drive.wheel_speeds(tip_speed, 0.0).right
            } else {
                0.0
            }
        })
    }

    /// Distance driven forward, m, from the wheel encoders: the skid-steer forward speed's
    /// integral, `lambda r_eff` times the mean wheel angle (slip makes it overestimate).
    fn travelled(&self, joints: &JointState) -> f64 {
        let [fr, rr, fl, rl] = joints.wheels.position;
        let angles = SideSpeeds {
            right: (fr + rr) / 2.0,
            left: (fl + rl) / 2.0,
        };
        self.drive.body_velocity(angles).0
    }

    /// The log so far, with the sequence's transitions.
    pub fn log(&self) -> ControllerLog {
        ControllerLog {
            transitions: self.sequence.transitions().to_vec(),
            unreadable_scans: self.choice.as_ref().map_or(0, |c| c.unreadable()),
            ..self.log.clone()
        }
    }
}

/// The bus code of a sequence state.
pub fn negotiation_state(state: State) -> NegotiationState {
    match state {
        State::A => NegotiationState::A,
        State::B => NegotiationState::B,
        State::C => NegotiationState::C,
        State::D => NegotiationState::D,
        State::Fault => NegotiationState::Fault,
    }
}

/// Runs `core` as the lock-step participant [`CONTROLLER_NODE`] on `bus` until the clock owner
/// goes away; returns the controller's log.
pub fn run_node(
    bus: &Bus,
    mut core: ControllerCore,
    timeout: Duration,
) -> Result<ControllerLog, BusError> {
    let mut joints_in = bus.subscriber::<JointState>()?;
    let mut imu_in = bus.subscriber::<Imu>()?;
    let mut truth_in = bus.subscriber::<GroundTruth>()?;
    let mut scans_in = ScanInput::new(bus, core.reads_laser())?;
    let mut flippers_out = bus.publisher::<FlipperCommand>()?;
    let mut traction_out = bus.publisher::<TractionCommand>()?;
    let mut status_out = bus.publisher::<ControllerStatus>()?;
    let mut clock = ClockParticipant::join(bus, CONTROLLER_NODE, timeout)?;
    let mut input = ControlInput {
        now_ns: 0,
        joints: JointState::default(),
        imu: Imu::default(),
        pose: None,
    };
    let mut seq = 0;
    loop {
        let tick = match clock.next_tick() {
            Ok(tick) => tick,
            Err(BusError::Gone { .. }) => return Ok(core.log()),
            Err(e) => return Err(e),
        };
        input.now_ns = tick.header.stamp_ns;
        if let Some(m) = joints_in.receive_latest()? {
            input.joints = *m;
        }
        if let Some(m) = imu_in.receive_latest()? {
            input.imu = *m;
        }
        if let Some(m) = truth_in.receive_latest()? {
            input.pose = Some(Pose::from(&m.pose).planar());
        }
        if let Some(m) = scans_in.latest()? {
            core.observe_scan(&m);
        }
        let out = core.update(&input);
        seq += 1;
        let header = Header {
            stamp_ns: input.now_ns,
            seq,
        };
        flippers_out.publish(&FlipperCommand {
            header,
            speed: out.flipper_speeds,
        })?;
        traction_out.publish(&TractionCommand {
            header,
            speed: out.wheel_speeds,
        })?;
        status_out.publish(&out.status(header))?;
        clock.ack(&tick)?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rosi_pfc::SequenceConfig;

    /// The last of `seconds` of control periods of a PFC controller on the rail preset,
    /// driving at 0.1 m/s with every flipper held at `angle` rad and the body pitched
    /// `pitch_deg` (REP 103); `feedforward` switches the tip feedforward.
    fn run(angle: f64, pitch_deg: f64, seconds: f64, feedforward: bool) -> ControlOutput {
        let mut config = Config::with_sequence(SequenceConfig::thesis_rail());
        config.drive.raising_tip_feedforward = feedforward;
        let mut core = ControllerCore::new(
            ControllerKind::Pfc,
            &config,
            &RobotGeometry::rosi(),
            Mission::Straight { speed: 0.1 },
        )
        .expect("a valid configuration");
        let periods = (seconds / 0.05).round() as u64;
        let mut out = None;
        for seq in 1..=periods {
            out = Some(core.update(&period(seq, pitch_deg, angle, 0.0)));
        }
        out.expect("at least one period")
    }

    /// The input of control period `seq` (0.05 s each): the body pitched `pitch_deg`
    /// (REP 103), every flipper at `angle` rad, every wheel at `wheel` rad.
    fn period(seq: u64, pitch_deg: f64, angle: f64, wheel: f64) -> ControlInput {
        let half = pitch_deg.to_radians() / 2.0;
        let header = Header {
            stamp_ns: seq * 50_000_000,
            seq,
        };
        let mut joints = JointState {
            header,
            ..JointState::default()
        };
        joints.flippers.position = [angle; 4];
        joints.wheels.position = [wheel; 4];
        ControlInput {
            now_ns: header.stamp_ns,
            joints,
            imu: Imu {
                header,
                orientation: [0.0, half.sin(), 0.0, half.cos()],
                ..Imu::default()
            },
            pose: None,
        }
    }

    /// Whether every wheel turns at the same speed.
    fn equal(w: [f64; 4]) -> bool {
        w.iter().all(|&x| (x - w[0]).abs() < 1e-12)
    }

    /// The rail table's rear climb in the controller: in C, from `rear_climb.after_m` past the
    /// edge by the wheel encoders, the rear flippers take the climb's speed toward its angle,
    /// the front ones the lift law's, the tracks no tip feedforward, and the log says when it
    /// began.
    #[test]
    fn the_rear_climb_turns_the_rear_flippers_and_leaves_the_front_to_the_lift_law() {
        let config = Config::with_sequence(SequenceConfig::thesis_rail());
        let climb = config
            .sequence
            .rear_climb
            .expect("the rail table has a rear climb");
        let geometry = RobotGeometry::rosi();
        let mut core = ControllerCore::new(
            ControllerKind::Pfc,
            &config,
            &geometry,
            Mission::Straight { speed: 0.1 },
        )
        .expect("a valid configuration");
        // Wheel angle, rad, of a metre driven.
        let per_metre = 1.0
            / SkidSteer::from_geometry(&geometry)
                .body_velocity(SideSpeeds {
                    right: 1.0,
                    left: 1.0,
                })
                .0;
        let mut seq = 0;
        // Half a second of periods at `pitch_deg`, every flipper at `angle` rad, `driven` m.
        let mut feed = |pitch_deg: f64, angle: f64, driven: f64| {
            let mut out = None;
            for _ in 0..10 {
                seq += 1;
                out = Some(core.update(&period(seq, pitch_deg, angle, driven * per_metre)));
            }
            out.expect("ten periods")
        };
        // Approach, nose up at the edge (B), level on the flippers at 1.0 rad (C).
        feed(0.0, -0.3, 0.0);
        feed(-6.0, 1.0, 0.0);
        let before = feed(0.0, 1.0, climb.after_m - 0.05);
        assert_eq!(before.state, State::C);
        let u = before.flipper_speeds;
        assert!(
            u.iter().all(|&x| x == u[0] && x > 0.0),
            "the lift law lowers all: {u:?}"
        );
        let after = feed(0.0, 1.0, climb.after_m + 0.05);
        assert_eq!(after.state, State::C);
        let u = after.flipper_speeds;
        let limit = config.pfc.max_speed;
        for m in ModuleId::ALL {
            let expected = if m.is_front() { u[0] } else { -limit };
            assert_eq!(u[m.index()], expected, "module {}: {u:?}", m.number());
        }
        assert!(u[0] > 0.0, "the front still lowers: {u:?}");
        // The rear ones raise with their tips down, but their load is on the rail's edge: no
        // tip feedforward slows their tracks (the lowering front ones get none either).
        let w = after.wheel_speeds;
        assert!(equal(w) && w[0] > 0.0, "the tracks drive alike: {w:?}");
        let log = core.log();
        assert_eq!(log.rear_climbs.len(), 1, "{log:?}");
        let began = log.transitions.last().expect("C").at_ns;
        assert!(log.rear_climbs[0] > began, "{log:?}");
    }

    #[test]
    fn raising_flippers_with_tips_down_speed_the_front_tracks_and_slow_the_rear() {
        // 40 deg down, level: lift 0.74 m above A's 0.3 m reference, so the flippers raise.
        let theta = 40f64.to_radians();
        let with = run(theta, 0.0, 0.05, true);
        let without = run(theta, 0.0, 0.05, false);
        assert_eq!(with.state, State::A);
        let u = with.flipper_speeds;
        assert!(u.iter().all(|&u| u < 0.0), "raising: {u:?}");
        assert_eq!(u, without.flipper_speeds);
        // Without: every wheel at the body speed. With: each tip's forward speed relative to
        // the body, d sin(theta) |u| at the front (the tip swings back towards the pivot: the
        // body would be dragged back) and the opposite at the rear, over lambda r_eff.
        let geometry = RobotGeometry::rosi();
        let drive = SkidSteer::from_geometry(&geometry);
        let base = drive.wheel_speeds(0.1, 0.0).right;
        assert!(equal(without.wheel_speeds) && (without.wheel_speeds[0] - base).abs() < 1e-12);
        for m in ModuleId::ALL {
            let i = m.index();
            let tip = geometry.flipper_length * theta.sin() * u[i].abs();
            let sign = if m.is_front() { 1.0 } else { -1.0 };
            let expected = base + sign * drive.wheel_speeds(tip, 0.0).right;
            assert!(
                (with.wheel_speeds[i] - expected).abs() < 1e-9,
                "module {}: {} rad/s, expected {expected}",
                m.number(),
                with.wheel_speeds[i]
            );
        }
    }

    #[test]
    fn no_feedforward_with_tips_above_the_pivots_or_while_lowering() {
        // Tips up, level, in A: raising at -10 deg (lift 0.37 m), lowering at -45 deg (0.13 m).
        for theta in [-10f64, -45.0] {
            let out = run(theta.to_radians(), 0.0, 0.05, true);
            assert_eq!(out.state, State::A);
            assert!(
                out.flipper_speeds[0] != 0.0,
                "{theta} deg: the flippers move"
            );
            assert!(
                equal(out.wheel_speeds),
                "{theta} deg: {:?}",
                out.wheel_speeds
            );
        }
        // Tips down (30 deg, lift 0.68 m) lowering towards B's 0.86 m with the nose up.
        let out = run(30f64.to_radians(), -6.0, 1.0, true);
        assert_eq!(out.state, State::B);
        assert!(out.flipper_speeds.iter().all(|&u| u > 0.0), "{out:?}");
        assert!(equal(out.wheel_speeds), "{:?}", out.wheel_speeds);
    }

    /// Telemetry as bad as a broken sensor or driver gives it (NaN, infinities, angles and
    /// wheel turns far out of range, a zero or non-unit quaternion), now and then among good
    /// readings of a climb (nose up, then level, past the rear climb's distance), never
    /// becomes a command that is not finite or exceeds its limit: both laws, the rail table
    /// and the laser's table choice, 120 runs of 150 periods.
    #[test]
    fn bad_telemetry_never_becomes_a_bad_command() {
        let wild = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            -1e9,
            3.0,
            -3.0,
        ];
        let mut state = 0x1234_5678_9abc_def1_u64;
        let mut draw = move |n: usize| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % n as u64) as usize
        };
        let geometry = RobotGeometry::rosi();
        let mut deep = 0;
        for case in 0..120 {
            let kind = [ControllerKind::Pfc, ControllerKind::Qp][case % 2];
            let config = if case % 3 == 0 {
                Config::choosing()
            } else {
                Config::with_sequence(SequenceConfig::thesis_rail())
            };
            let mission = Mission::Straight { speed: 0.1 };
            let mut core =
                ControllerCore::new(kind, &config, &geometry, mission).expect("a valid config");
            // From one bad reading in 20 to one in 2000, so that some runs get far.
            let rarity = [20, 200, 2000][case % 3];
            let mut reached_d = false;
            for seq in 1..=150 {
                let mut bad = || (draw(rarity) == 0).then(|| wild[draw(wild.len())]);
                // Nose up (B), then level (C), driving 0.1 m a period by the encoders.
                let pitch = bad().unwrap_or(if seq < 60 { -6.0 } else { 0.0 });
                let angle = bad().unwrap_or(0.5);
                let wheel = bad().unwrap_or(seq as f64);
                let mut input = period(seq, pitch, angle, wheel);
                if let Some(v) = bad() {
                    input.joints.flippers.position[draw(4)] = v;
                }
                match draw(24) {
                    0 => input.imu.orientation = [0.0; 4],
                    1 => input.imu.orientation[draw(4)] = wild[draw(wild.len())],
                    _ => {}
                }
                let out = core.update(&input);
                reached_d |= out.state == State::D;
                let flippers_ok = out
                    .flipper_speeds
                    .iter()
                    .all(|u| u.abs() <= config.pfc.max_speed + 1e-9);
                let wheels_ok = out
                    .wheel_speeds
                    .iter()
                    .zip(&geometry.modules)
                    .all(|(w, m)| w.abs() <= m.wheel_velocity_limit + 1e-9);
                assert!(
                    flippers_ok && wheels_ok,
                    "case {case} period {seq}: {out:?} from {input:?}"
                );
            }
            deep += usize::from(reached_d && !core.rear_climbs().is_empty());
        }
        // The law, the rear climb and D ran in many of them (60 of 120), not only a fault
        // latched at the first bad reading.
        assert!(deep >= 30, "{deep} runs reached the rear climb and D");
    }
}
