//! The obstacle negotiation sequence (Table 4.1, thesis 5.3.1-5.3.2), with debounce, hysteresis
//! and a latched Fault state.
//!
//! States and their rules, in REP 103 pitch (positive nose down, so the thesis' "negative
//! threshold" is the nose lifted by the obstacle edge), with Table 4.1's duplicate B row
//! corrected (DESIGN.md correction 5):
//!
//! | from | to | condition (held for `debounce`) |
//! |---|---|---|
//! | A | B | pitch < theta_nt (nose lifted by the edge) |
//! | A | D | pitch > theta_pt (nose down at a drop: keep the flippers raised) |
//! | B | C | level or nose down (`pitch > theta_nt + hysteresis`) and flippers down (mean angle > `flipper_down_angle`) |
//! | C | D | pitch > theta_pt (nose down past the edge; with `descend_after_m`, that far past it) |
//! | C | D | with `descend_at_latest_m`: that far past the edge, whatever the pitch |
//! | D | A | level, flippers up (mean angle < `flipper_down_angle`) and every flipper off the floor (below its floor angle) |
//!
//! and, beyond the thesis, for a drop seen ahead by the laser ([`Sequence::expect_drop`]):
//!
//! | from | to | condition |
//! |---|---|---|
//! | A | B | a drop seen ahead (at once: the body is lifted before the edge) |
//! | C | D | base_link `descend_after_m` past the drop's edge, whatever the pitch (debounced) |
//!
//! "Level" is `theta_nt + hysteresis < pitch < theta_pt - hysteresis`. The thesis' B to C asks
//! for level; here a pitch beyond it, nose down, counts too: a fast robot with a noisy IMU may
//! swing from nose up to nose down through the band in less than the debounce, and had then
//! stayed in B on its flippers for good (`sim --scenario step --seed 37 --vary`, 0.123 m/s,
//! IMU noise 0.9 deg). From C a nose down then goes on to D as usual. The thesis' flipper
//! condition `theta_f < pi/2` (resp. `> pi/2`) is, in the rosi-kinematics convention, the tips
//! above (below) the pivots, i.e. `theta < 0` (`> 0`): `flipper_down_angle_deg = 0`. The
//! thesis has one flipper angle, as its control law has one input for all four; the four
//! measured angles differ under load (a flipper pressing on a rail lags the others by up to
//! 30 deg in simulation), so the rule reads their mean. Requiring every angle instead once
//! held a robot in D for 35 s on level ground, one rear flipper stuck at +3 deg.
//!
//! The mean alone, though, let D end with the front flippers raised to -30 deg and the loaded
//! rear pair still at +20 deg, pressing behind a step's edge, the rear wheels in the air
//! (`sim --scenario step --preset auto --seed 75 --vary`). So D also waits, beyond the
//! thesis, until every flipper is below its floor angle
//! ([`RobotGeometry::flipper_floor_angle`], 11.5 deg on ROSI): none then reaches the floor
//! the wheels stand on, and on level ground the robot rests on its wheels. The +3 deg flipper
//! above is clear of it.
//!
//! Any state goes to Fault, at once, on a non-finite input, invalid data, data older than
//! `stale_periods` control periods, or a flipper outside its joint limits; and on
//! [`Sequence::halt`] (the table choice refusing an obstacle too high for its table). Fault
//! holds the flippers and stops traction until [`Sequence::reset`].
//!
//! Beyond the thesis, three optional rules (the creep and the latest descent used by both
//! presets, the earliest descent by the rail's): a state with a
//! [`Creep`](crate::Creep) limits the forward speed until the measured lift first comes within
//! `creep.within` of the state's reference, so the body is high enough when the chassis
//! reaches the obstacle; with `descend_after_m`, C goes to D only once the robot has driven
//! that far since A to B, so the front flippers' drop past a rail does not start the descent;
//! and with `descend_at_latest_m`, C goes to D once the robot has driven that far since A to B
//! even if the nose has not dropped: the rear flippers' tracks are then slipping on the edge,
//! and the rear wheels, set down on it, climb it.
//!
//! A fourth, the rear climb ([`RearClimb`](crate::RearClimb), the rail and high-step
//! presets'): in C (and B with `rear_climb.in_b`, the high step's), once the robot has driven
//! `rear_climb.after_m` since A to B, the decision asks for the rear flippers at
//! `rear_climb.angle_deg` ([`Decision::rear_angle`],
//! [`Decision::rear_speed`]) and the lift law drives the front ones alone, until C ends (from
//! B it runs on into C), or with `rear_climb.for_m` until the robot has driven that much
//! farther, when the rear flippers turn back to the front ones ([`Decision::rear_rejoining`])
//! and follow the law again. A node restarts the law's independent model at the measured
//! angles every period of it (the model moves all four flippers by its input). On a rail the
//! robot is level (C) by then; on a step higher than the step table was made for it is still
//! nose up (B), its rear flippers on the step's face, and stays so unless they turn (or the
//! body is levelled, below).
//!
//! A fifth, levelling ([`Levelling`](crate::Levelling), the step and rail presets'): in B,
//! once the lift has come within `levelling.within` of B's reference, the decision adds
//! opposite speeds to the front and rear flippers in proportion to the pitch
//! ([`Decision::level_speeds`]), so that a robot whose front is on the obstacle and whose rear
//! flippers still stand on the floor levels out and B ends as the table has it.

use crate::choice::ObstacleClass;
use crate::config::{SequenceConfig, StateParams};
use crate::error::ConfigError;
use rosi_kinematics::{FlipperAngles, JointLimits, ModuleId, RobotGeometry};

/// A state of the sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum State {
    /// Approach: flippers raised just above the obstacle edge (reference r_h1).
    A,
    /// Nose lifted by the edge: flippers press down to lift the body (r_h2).
    B,
    /// Level on the flippers: keep the body lifted while driving over (r_h2).
    C,
    /// Nose down past the edge: raise the flippers (r_h1).
    D,
    /// Bad input: flippers hold, traction stops, until reset.
    Fault,
}

/// One input sample of the sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SequenceInput {
    /// Time stamp of the data, ns (monotonic clock).
    pub stamp_ns: u64,
    /// Body pitch from the IMU, rad, REP 103 (positive nose down).
    pub pitch: f64,
    /// Measured flipper angles, rad, module order, rosi-kinematics convention.
    pub angles: FlipperAngles,
    /// Whether the sources flagged the data valid.
    pub valid: bool,
    /// Measured lift, m (crate docs, "The controlled output"; NaN if unknown). Read only by
    /// states with a [`Creep`](crate::Creep), which lasts while the lift is unknown.
    pub lift: f64,
    /// Distance driven forward, m, from the wheel encoders (any origin: only differences are
    /// used). Read only with `descend_after_m` or `descend_at_latest_m`.
    pub travelled: f64,
}

/// Why the sequence entered Fault.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultCause {
    /// The pitch is NaN or infinite.
    NonFinitePitch,
    /// A flipper angle is NaN or infinite.
    NonFiniteAngle {
        /// The module.
        module: ModuleId,
    },
    /// The data was flagged invalid.
    InvalidData,
    /// The data is older than the allowed age.
    Stale {
        /// Age of the data at the update, ns.
        age_ns: u64,
        /// Allowed age, ns.
        limit_ns: u64,
    },
    /// A flipper is outside its joint limits.
    FlipperOutOfLimits {
        /// The module.
        module: ModuleId,
        /// Its angle, rad.
        angle: f64,
    },
    /// The obstacle ahead is higher (a drop: deeper) than the table chosen for it is made for
    /// ([`TableChange::Refused`](crate::TableChange::Refused), through [`Sequence::halt`]).
    ObstacleTooHigh {
        /// Its kind.
        class: ObstacleClass,
        /// Its height (a drop's depth), m.
        height: f64,
        /// The highest the table is made for, m.
        limit: f64,
    },
}

/// Why a transition happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cause {
    /// The pitch (rad) stayed below the negative threshold for the debounce time.
    NoseUp {
        /// Pitch at the transition, rad.
        pitch: f64,
    },
    /// The pitch (rad) stayed above the positive threshold for the debounce time; from B to C,
    /// it stayed past the level band, nose down.
    NoseDown {
        /// Pitch at the transition, rad.
        pitch: f64,
    },
    /// The body stayed level with the flippers down (B to C) or up (D to A).
    Level {
        /// Pitch at the transition, rad.
        pitch: f64,
    },
    /// The robot drove `descend_after_m` past the edge of a drop seen ahead (C to D).
    PastDrop {
        /// Pitch at the transition, rad.
        pitch: f64,
    },
    /// The robot drove `descend_at_latest_m` since the nose rose at the edge and the nose has
    /// not dropped (C to D): the rear flippers are at the edge, their tracks slipping on it.
    RearAtEdge {
        /// Pitch at the transition, rad.
        pitch: f64,
    },
    /// A fault.
    Fault(FaultCause),
    /// An explicit reset from Fault.
    Reset,
    /// A drop was seen ahead ([`Sequence::expect_drop`]): lift the body before its edge.
    DropAhead {
        /// Distance from below the base_link origin to the edge when it was seen, m.
        distance: f64,
    },
}

/// Where the edge of the obstacle being negotiated is, in `travelled` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Edge {
    /// The nose rose at it (A to B): `travelled` then.
    Touched(f64),
    /// A drop seen ahead ([`Sequence::expect_drop`]): `travelled` with base_link above it.
    Seen(f64),
}

impl Edge {
    /// `travelled` at the edge, m.
    fn at(self) -> f64 {
        match self {
            Edge::Touched(at) | Edge::Seen(at) => at,
        }
    }
}

/// A recorded state change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// Update time of the change, ns.
    pub at_ns: u64,
    /// Previous state.
    pub from: State,
    /// New state.
    pub to: State,
    /// Why.
    pub cause: Cause,
}

/// What the flippers should do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FlipperAction {
    /// Track a lift reference with this alpha.
    Track(StateParams),
    /// Hold the flippers where they are (zero speed).
    Hold,
}

/// The output of one update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The current state.
    pub state: State,
    /// The flipper action of this state.
    pub flippers: FlipperAction,
    /// Whether the tracks may drive (not in Fault).
    pub traction_allowed: bool,
    /// Forward speed limit, m/s, while a state's [`Creep`](crate::Creep) lasts (`None`: no limit).
    pub speed_limit: Option<f64>,
    /// The angle the rear flippers are to be turned to, rad, while the rear climb lasts
    /// ([`RearClimb`](crate::RearClimb); `None`: they follow the flipper action like the front ones).
    pub rear_angle: Option<f64>,
    /// Whether the rear flippers are turning back to the front ones (the rear climb's
    /// `for_m` is past): [`Decision::rear_angle`] is then the front flippers' mean angle.
    pub rear_rejoining: bool,
    /// The speeds, rad/s, module order, to add to the flipper action's while the body is being
    /// levelled ([`Levelling`](crate::Levelling); `None`: no levelling now). Positive pushes
    /// the tip toward the ground, as every flipper speed.
    pub level_speeds: Option<[f64; 4]>,
}

/// Gain of the rear climb's turn to its angle, 1/s: proportional to the angle still to go,
/// saturated at the flipper speed limit (at 0.24 rad/s, the last 0.12 rad, 7 deg, slow down).
pub const REAR_CLIMB_GAIN: f64 = 2.0;

/// The rear flippers have rejoined the front ones when their mean angles are this close, deg.
pub const REAR_REJOIN_TOLERANCE_DEG: f64 = 1.0;

/// Levelling ([`Levelling`](crate::Levelling)) pushes no flipper nearer than this to a joint
/// limit, deg: the sequence faults past a limit (by `limit_tolerance_deg`), and the lift law
/// moving the four by one input can add a little on top.
pub const LEVELLING_LIMIT_MARGIN_DEG: f64 = 3.0;

impl Decision {
    /// Whether the rear flippers are turning to the rear climb's angle (not rejoining the
    /// front ones): their load is then on the obstacle's edge, not on the ground at their tips.
    pub fn rear_climbing(&self) -> bool {
        self.rear_angle.is_some() && !self.rear_rejoining
    }

    /// The speed, rad/s, that turns a rear flipper now at `angle` (rad) to
    /// [`Decision::rear_angle`]: `REAR_CLIMB_GAIN` times the angle to go, and while it
    /// rejoins the front flippers ([`Decision::rear_rejoining`]) their speed `front_speed`
    /// (rad/s) on top, so that it catches up with them as they move; within `+-max_speed`
    /// (rad/s, the lift law's limit). `None` outside the rear climb. Positive pushes the tip
    /// toward the ground, as every flipper speed.
    pub fn rear_speed(&self, angle: f64, front_speed: f64, max_speed: f64) -> Option<f64> {
        let limit = max_speed.abs();
        let along = if self.rear_rejoining {
            front_speed
        } else {
            0.0
        };
        self.rear_angle
            .map(|target| (along + REAR_CLIMB_GAIN * (target - angle)).clamp(-limit, limit))
    }
}

/// Where the rear flippers are in a rear climb ([`RearClimb`](crate::RearClimb)), in B and C.
#[derive(Debug, Clone, Copy, PartialEq)]
enum RearPhase {
    /// Following the flipper action, as the front ones: the climb is not due yet.
    Follow,
    /// Turned to the climb's angle.
    Climb,
    /// Turning back to the front flippers, whose mean angle was this at the last update, rad.
    Rejoin(f64),
    /// Back with the front flippers, following the flipper action until C ends.
    Rejoined,
}

/// The sequence state machine. Call [`Sequence::update`] every control period.
#[derive(Debug, Clone)]
pub struct Sequence {
    config: SequenceConfig,
    limits: [JointLimits; 4],
    /// Each flipper's floor angle, rad, module order; infinite for one that cannot reach the
    /// floor.
    floor_angles: [f64; 4],
    state: State,
    /// A candidate transition and the time its condition started to hold.
    pending: Option<(State, u64)>,
    /// The nearest the measured lift has come to the state's reference since the state began,
    /// m (infinite before a finite lift): the creep ends, and levelling may begin, within
    /// their `within` of it.
    closest: f64,
    /// The edge of the obstacle being negotiated, from its A to B.
    edge: Option<Edge>,
    /// The rear climb's phase in this B and C.
    rear: RearPhase,
    /// The levelling speeds of the last update ([`Decision::level_speeds`]).
    level_speeds: Option<[f64; 4]>,
    transitions: Vec<Transition>,
}

impl Sequence {
    /// A sequence in state A with `config` for the robot `geometry`: it checks the flipper
    /// angles against their joint limits and ends D only with every flipper below its
    /// [`RobotGeometry::flipper_floor_angle`]. A rear climb's angle outside the rear flippers'
    /// limits is refused.
    pub fn new(config: SequenceConfig, geometry: &RobotGeometry) -> Result<Self, ConfigError> {
        let limits = geometry.modules.map(|m| m.flipper_limits);
        config.validate_with_limits("sequence", &limits)?;
        Ok(Self {
            config,
            limits,
            floor_angles: ModuleId::ALL
                .map(|id| geometry.flipper_floor_angle(id).unwrap_or(f64::INFINITY)),
            state: State::A,
            pending: None,
            closest: f64::INFINITY,
            edge: None,
            rear: RearPhase::Follow,
            level_speeds: None,
            transitions: Vec::new(),
        })
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.state
    }

    /// The configuration.
    pub fn config(&self) -> &SequenceConfig {
        &self.config
    }

    /// Puts the table `config` in force from the next update (a [`TableChoice`] change,
    /// made in state A), keeping the state, a pending transition's debounce and the edge's
    /// position. The joint limits stay.
    ///
    /// [`TableChoice`]: crate::TableChoice
    pub fn retune(&mut self, config: SequenceConfig) -> Result<(), ConfigError> {
        config.validate_with_limits("sequence", &self.limits)?;
        self.config = config;
        Ok(())
    }

    /// Every transition so far, oldest first.
    pub fn transitions(&self) -> &[Transition] {
        &self.transitions
    }

    /// Removes and returns the recorded transitions (for a node that publishes them).
    pub fn take_transitions(&mut self) -> Vec<Transition> {
        std::mem::take(&mut self.transitions)
    }

    /// Latches Fault with `cause` at `now_ns` for a reason found outside the sequence (the
    /// table choice refusing the obstacle ahead); no effect in Fault.
    pub fn halt(&mut self, now_ns: u64, cause: FaultCause) {
        if self.state != State::Fault {
            self.change(now_ns, State::Fault, Cause::Fault(cause));
        }
    }

    /// Starts negotiating a drop seen `distance` m ahead (from below the base_link origin to
    /// its edge, e.g. the laser profile's step down) when the robot had driven `travelled` m:
    /// in state A, goes to B at once ([`Cause::DropAhead`]), so the flippers
    /// lift the body before the edge as over a rail; C goes to D once base_link is
    /// `descend_after_m` past the edge, whatever the pitch (the chassis is then over the
    /// lower floor). No effect in other states, or with a non-finite `distance` or
    /// `travelled`. The table in force should be the drop's ([`ChoiceConfig::drop`]), which
    /// sets `descend_after_m`; without it C goes to D at once.
    ///
    /// [`ChoiceConfig::drop`]: crate::ChoiceConfig::drop
    pub fn expect_drop(&mut self, now_ns: u64, travelled: f64, distance: f64) {
        if self.state == State::A && travelled.is_finite() && distance.is_finite() {
            self.edge = Some(Edge::Seen(travelled + distance));
            self.change(now_ns, State::B, Cause::DropAhead { distance });
        }
    }

    /// Leaves Fault for state A (recorded with [`Cause::Reset`]); no effect in other states.
    /// If the data is still bad, the next update faults again.
    pub fn reset(&mut self, now_ns: u64) {
        if self.state == State::Fault {
            self.change(now_ns, State::A, Cause::Reset);
        }
    }

    /// The decision of the current state.
    pub fn decision(&self) -> Decision {
        let params = self.params();
        let flippers = match params {
            Some(p) => FlipperAction::Track(p),
            None => FlipperAction::Hold,
        };
        let creep = params.and_then(|p| p.creep);
        Decision {
            state: self.state,
            flippers,
            traction_allowed: self.state != State::Fault,
            speed_limit: creep.filter(|c| self.closest > c.within).map(|c| c.speed),
            rear_angle: match (self.rear, self.config.rear_climb) {
                (RearPhase::Climb, Some(c)) => Some(c.angle_deg.to_radians()),
                (RearPhase::Rejoin(front), _) => Some(front),
                _ => None,
            },
            rear_rejoining: matches!(self.rear, RearPhase::Rejoin(_)),
            level_speeds: self.level_speeds,
        }
    }

    /// The parameters of the current state (`None` in Fault).
    fn params(&self) -> Option<StateParams> {
        let s = &self.config.states;
        match self.state {
            State::A => Some(s.a),
            State::B => Some(s.b),
            State::C => Some(s.c),
            State::D => Some(s.d),
            State::Fault => None,
        }
    }

    /// Processes the input sample at time `now_ns` (ns, same clock as the stamps).
    pub fn update(&mut self, now_ns: u64, input: &SequenceInput) -> Decision {
        if self.state == State::Fault {
            return self.decision();
        }
        if let Some(cause) = self.fault(now_ns, input) {
            self.change(now_ns, State::Fault, Cause::Fault(cause));
            return self.decision();
        }
        match self.candidate(input) {
            Some((next, cause)) => {
                let since = match self.pending {
                    Some((s, t)) if s == next => t,
                    _ => now_ns,
                };
                self.pending = Some((next, since));
                let debounce_ns = (self.config.debounce * 1e9) as u64;
                if now_ns.saturating_sub(since) >= debounce_ns {
                    if next == State::B {
                        self.edge = Some(Edge::Touched(input.travelled));
                    }
                    self.change(now_ns, next, cause);
                }
            }
            None => self.pending = None,
        }
        if let Some(p) = self.params() {
            self.closest = self.closest.min((p.lift - input.lift).abs());
        }
        self.rear = self.next_rear(input);
        self.level_speeds = self.next_level_speeds(input);
        self.decision()
    }

    /// The levelling speeds now ([`Levelling`](crate::Levelling)): in B, for an edge the nose
    /// rose at, once the lift has come within `levelling.within` of B's reference, and not
    /// while the rear climb turns the rear flippers.
    fn next_level_speeds(&self, input: &SequenceInput) -> Option<[f64; 4]> {
        let (Some(l), State::B, Some(Edge::Touched(_))) =
            (self.config.levelling, self.state, self.edge)
        else {
            return None;
        };
        if self.closest > l.within || matches!(self.rear, RearPhase::Climb | RearPhase::Rejoin(_)) {
            return None;
        }
        let margin = LEVELLING_LIMIT_MARGIN_DEG.to_radians();
        let front = l.gain * input.pitch;
        Some(ModuleId::ALL.map(|m| {
            let speed = match m {
                ModuleId::FrontRight | ModuleId::FrontLeft => front,
                ModuleId::RearRight | ModuleId::RearLeft => -front,
            };
            let (angle, limits) = (input.angles[m.index()], &self.limits[m.index()]);
            let at_limit = (speed > 0.0 && angle >= limits.upper - margin)
                || (speed < 0.0 && angle <= limits.lower + margin);
            if at_limit { 0.0 } else { speed }
        }))
    }

    /// The rear climb's next phase: in C (or B, with `rear_climb.in_b`), due once the robot
    /// has driven `rear_climb.after_m` since the nose rose at the edge (never without that
    /// setting, or for a drop seen ahead), rejoining the front flippers `for_m` later,
    /// rejoined within [`REAR_REJOIN_TOLERANCE_DEG`] of them; begun in B, it runs on in C.
    fn next_rear(&self, input: &SequenceInput) -> RearPhase {
        let (Some(climb), Some(Edge::Touched(at)), State::B | State::C) =
            (self.config.rear_climb, self.edge, self.state)
        else {
            return RearPhase::Follow;
        };
        let driven = input.travelled - at;
        let a = &input.angles;
        let mean = |x: ModuleId, y: ModuleId| (a[x.index()] + a[y.index()]) / 2.0;
        let front = mean(ModuleId::FrontRight, ModuleId::FrontLeft);
        let rear = mean(ModuleId::RearRight, ModuleId::RearLeft);
        let rejoin_at = climb.for_m.map(|f| climb.after_m + f);
        let may_begin = self.state == State::C || climb.in_b;
        match self.rear {
            RearPhase::Follow if may_begin && driven >= climb.after_m => RearPhase::Climb,
            RearPhase::Climb if rejoin_at.is_some_and(|d| driven >= d) => RearPhase::Rejoin(front),
            RearPhase::Rejoin(_)
                if (rear - front).abs() <= REAR_REJOIN_TOLERANCE_DEG.to_radians() =>
            {
                RearPhase::Rejoined
            }
            RearPhase::Rejoin(_) => RearPhase::Rejoin(front),
            phase => phase,
        }
    }

    /// Whether C may go to D: the robot has driven `descend_after_m` since the edge (always
    /// true without that setting; never with a non-finite distance).
    fn far_enough_past_edge(&self, travelled: f64) -> bool {
        match (self.config.descend_after_m, self.edge.map(Edge::at)) {
            (None, _) => true,
            (Some(d), Some(edge)) => travelled - edge >= d,
            (Some(_), None) => false,
        }
    }

    /// Whether C must go to D whatever the pitch: the robot has driven `descend_at_latest_m`
    /// since the nose rose at the edge (never without that setting, or for a drop seen ahead).
    fn at_latest_descent(&self, travelled: f64) -> bool {
        match (self.config.descend_at_latest_m, self.edge) {
            (Some(latest), Some(Edge::Touched(at))) => travelled - at >= latest,
            _ => false,
        }
    }

    fn fault(&self, now_ns: u64, input: &SequenceInput) -> Option<FaultCause> {
        if !input.pitch.is_finite() {
            return Some(FaultCause::NonFinitePitch);
        }
        for m in ModuleId::ALL {
            if !input.angles[m.index()].is_finite() {
                return Some(FaultCause::NonFiniteAngle { module: m });
            }
        }
        if !input.valid {
            return Some(FaultCause::InvalidData);
        }
        let limit_ns = (self.config.stale_periods * self.config.control_period * 1e9) as u64;
        let age_ns = now_ns.saturating_sub(input.stamp_ns);
        if age_ns > limit_ns {
            return Some(FaultCause::Stale { age_ns, limit_ns });
        }
        let tolerance = self.config.limit_tolerance_deg.to_radians();
        for m in ModuleId::ALL {
            let angle = input.angles[m.index()];
            let limits = &self.limits[m.index()];
            if angle < limits.lower - tolerance || angle > limits.upper + tolerance {
                return Some(FaultCause::FlipperOutOfLimits { module: m, angle });
            }
        }
        None
    }

    /// The transition whose condition holds now, if any.
    fn candidate(&self, input: &SequenceInput) -> Option<(State, Cause)> {
        let c = &self.config;
        let pitch = input.pitch;
        let (pt, nt) = (
            c.positive_threshold_deg.to_radians(),
            c.negative_threshold_deg.to_radians(),
        );
        let hyst = c.hysteresis_deg.to_radians();
        let nose_up = pitch < nt;
        let nose_down = pitch > pt;
        let past_nose_up = pitch > nt + hyst;
        let level = past_nose_up && pitch < pt - hyst;
        let down = c.flipper_down_angle_deg.to_radians();
        // The thesis' single flipper angle theta_f: the four move on one input, so their mean.
        let flipper_angle = input.angles.mean();
        let flippers_down = flipper_angle > down;
        let flippers_up = flipper_angle < down;
        let off_the_floor = input
            .angles
            .iter()
            .zip(&self.floor_angles)
            .all(|(angle, floor)| angle < floor);
        match self.state {
            State::A if nose_up => Some((State::B, Cause::NoseUp { pitch })),
            State::A if nose_down => Some((State::D, Cause::NoseDown { pitch })),
            // No longer nose up: level, or past it when the pitch swung through the level band
            // in less than the debounce (a fast robot, a noisy IMU).
            State::B if past_nose_up && flippers_down => Some((
                State::C,
                if level {
                    Cause::Level { pitch }
                } else {
                    Cause::NoseDown { pitch }
                },
            )),
            // Past a drop seen ahead, the body is over the lower floor whatever its pitch.
            State::C
                if matches!(self.edge, Some(Edge::Seen(_)))
                    && self.far_enough_past_edge(input.travelled) =>
            {
                Some((State::D, Cause::PastDrop { pitch }))
            }
            State::C if self.at_latest_descent(input.travelled) => {
                Some((State::D, Cause::RearAtEdge { pitch }))
            }
            State::C if nose_down && self.far_enough_past_edge(input.travelled) => {
                Some((State::D, Cause::NoseDown { pitch }))
            }
            State::D if level && flippers_up && off_the_floor => {
                Some((State::A, Cause::Level { pitch }))
            }
            _ => None,
        }
    }

    fn change(&mut self, at_ns: u64, to: State, cause: Cause) {
        self.transitions.push(Transition {
            at_ns,
            from: self.state,
            to,
            cause,
        });
        self.state = to;
        self.pending = None;
        self.closest = f64::INFINITY;
        self.level_speeds = None;
        // The rear climb runs on from B into C; it ends with them.
        if !matches!(to, State::B | State::C) {
            self.rear = RearPhase::Follow;
        }
    }
}
