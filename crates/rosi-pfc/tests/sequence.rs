//! The obstacle negotiation sequence on synthetic data, closed with the PFC on the kinematic plant.

// Test and bench code outside #[test] functions: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::{DT, Noise, Plant};
use rosi_kinematics::{FlipperAngles, RobotGeometry};
use rosi_pfc::{
    Cause, Decision, FaultCause, FlipperAction, Layout, Pfc, PfcConfig, ProcessModel, Sequence,
    SequenceConfig, SequenceInput, Setpoint, State,
};

const NS: u64 = 1_000_000_000;

fn ns(t: f64) -> u64 {
    (t * NS as f64).round() as u64
}

/// Body pitch of a step climb (REP 103): level approach, nose up while the front climbs the edge,
/// level on top of the flippers, nose down as the rear climbs the edge, level again. At the
/// 0.13 m/s of `climb` the nose drops 0.95 m past where B began (0.87-1.02 m in simulation).
fn climb_pitch(t: f64) -> f64 {
    let deg: f64 = match t {
        t if t < 3.0 => 0.0,
        t if t < 5.0 => -12.0,
        t if t < 10.5 => 0.0,
        t if t < 12.5 => 10.0,
        _ => 0.0,
    };
    deg.to_radians()
}

/// A sequence of `config` for ROSI's model.
fn sequence(config: SequenceConfig) -> Sequence {
    Sequence::new(config, &RobotGeometry::rosi()).unwrap()
}

/// Runs the sequence and the PFC together for `seconds` on `pitch(t)` plus noise of `sigma_deg`.
fn climb(config: SequenceConfig, sigma_deg: f64, seconds: f64) -> (Sequence, Vec<State>) {
    let model = ProcessModel::rosi(Layout::Single);
    let mut seq = sequence(config);
    let mut pfc = Pfc::new(PfcConfig::default(), model.clone()).unwrap();
    let mut plant = Plant::new(model.clone(), -1.2);
    let mut noise = Noise::new(7);
    let mut states = Vec::new();
    for k in 0..(seconds / DT) as usize {
        let t = k as f64 * DT;
        let input = SequenceInput {
            stamp_ns: ns(t),
            pitch: climb_pitch(t) + sigma_deg.to_radians() * noise.normal(),
            angles: plant.angles,
            valid: true,
            lift: f64::NAN,
            // Driving at the thesis' 0.13 m/s.
            travelled: 0.13 * t,
        };
        let decision = seq.update(ns(t), &input);
        states.push(decision.state);
        assert!(decision.traction_allowed);
        let FlipperAction::Track(p) = decision.flippers else {
            panic!("no fault expected");
        };
        let c = pfc
            .step(&plant.measure(), &Setpoint::lift(p.lift, p.alpha))
            .unwrap();
        plant.apply(&c);
    }
    (seq, states)
}

#[test]
fn a_step_climb_goes_a_b_c_d_a() {
    for sigma in [0.0, 1.0] {
        let (seq, _) = climb(SequenceConfig::thesis_step(), sigma, 30.0);
        let path: Vec<(State, State)> = seq.transitions().iter().map(|t| (t.from, t.to)).collect();
        assert_eq!(
            path,
            [
                (State::A, State::B),
                (State::B, State::C),
                (State::C, State::D),
                (State::D, State::A)
            ],
            "noise {sigma} deg"
        );
        let t = seq.transitions();
        assert!(matches!(t[0].cause, Cause::NoseUp { .. }));
        assert!(matches!(t[1].cause, Cause::Level { .. }));
        assert!(matches!(t[2].cause, Cause::NoseDown { .. }));
        assert!(matches!(t[3].cause, Cause::Level { .. }));
        // Debounced: B is entered 0.2 s after the nose rose at 3 s.
        let b_at = t[0].at_ns as f64 / NS as f64;
        assert!((3.2..3.3).contains(&b_at), "B at {b_at} s");
        println!(
            "noise {sigma} deg: transitions at {:?} s",
            t.iter().map(|t| t.at_ns as f64 / 1e9).collect::<Vec<_>>()
        );
    }
}

#[test]
fn the_rail_preset_also_completes() {
    let (seq, states) = climb(SequenceConfig::thesis_rail(), 0.5, 30.0);
    assert_eq!(seq.transitions().len(), 4);
    assert_eq!(states.last(), Some(&State::A));
}

fn level_noise(config: SequenceConfig, start_angles: f64, seconds: f64) -> usize {
    let mut seq = sequence(config);
    let mut noise = Noise::new(11);
    for k in 0..(seconds / DT) as usize {
        let now = ns(k as f64 * DT);
        let input = SequenceInput {
            stamp_ns: now,
            pitch: 1f64.to_radians() * noise.normal(),
            angles: FlipperAngles::repeat(start_angles),
            valid: true,
            lift: f64::NAN,
            travelled: 0.0,
        };
        seq.update(now, &input);
    }
    seq.transitions().len()
}

#[test]
fn one_degree_of_pitch_noise_does_not_change_the_state() {
    // 1 deg standard deviation for two minutes, flippers up (state A stays A).
    assert_eq!(level_noise(SequenceConfig::thesis_step(), -0.4, 120.0), 0);
    assert_eq!(level_noise(SequenceConfig::thesis_rail(), -0.4, 120.0), 0);
    // Without debounce the same noise crosses the 3 deg thresholds: the filter matters.
    let mut raw = SequenceConfig::thesis_step();
    raw.debounce = 0.0;
    raw.hysteresis_deg = 0.0;
    assert!(level_noise(raw, -0.4, 120.0) > 0);
}

/// A valid input stamped `t` (s): pitch `pitch_deg` (REP 103), flipper `angles` (rad, module
/// order), `lift` (m; NaN where the test does not use it) and `travelled` (m).
fn input(
    t: f64,
    pitch_deg: f64,
    angles: FlipperAngles,
    lift: f64,
    travelled: f64,
) -> SequenceInput {
    SequenceInput {
        stamp_ns: ns(t),
        pitch: pitch_deg.to_radians(),
        angles,
        valid: true,
        lift,
        travelled,
    }
}

/// Advances `*t` by `periods` control periods, feeding `seq` at each the input `make(seq, t)`
/// gives (the sequence as it is before the update, the period's time); returns the last
/// decision.
fn feed_with(
    seq: &mut Sequence,
    t: &mut f64,
    periods: usize,
    make: impl Fn(&Sequence, f64) -> SequenceInput,
) -> Decision {
    for _ in 0..periods {
        *t += DT;
        let input = make(seq, *t);
        seq.update(ns(*t), &input);
    }
    seq.decision()
}

/// Feeds `seq` a constant `pitch_deg` and flipper `angles` for `seconds`, from `*t` on.
fn feed(seq: &mut Sequence, t: &mut f64, pitch_deg: f64, angles: FlipperAngles, seconds: f64) {
    feed_with(seq, t, (seconds / DT) as usize, |_, t| {
        input(t, pitch_deg, angles, f64::NAN, 0.0)
    });
}

#[test]
fn hysteresis_keeps_b_until_clearly_level() {
    let mut seq = sequence(SequenceConfig::thesis_step());
    let mut t = 0.0;
    let (up, down) = (FlipperAngles::repeat(-0.4), FlipperAngles::repeat(0.6));
    feed(&mut seq, &mut t, -5.0, up, 1.0);
    assert_eq!(seq.state(), State::B);
    // Inside the threshold but within the 1 deg hysteresis band: not level yet.
    feed(&mut seq, &mut t, -2.5, down, 2.0);
    assert_eq!(seq.state(), State::B);
    feed(&mut seq, &mut t, -1.5, down, 1.0);
    assert_eq!(seq.state(), State::C);
    // A short spike past the positive threshold is debounced away.
    feed(&mut seq, &mut t, 6.0, down, 0.1);
    feed(&mut seq, &mut t, 0.0, down, 1.0);
    assert_eq!(seq.state(), State::C);
}

#[test]
fn a_pitch_swinging_from_nose_up_to_nose_down_faster_than_the_debounce_goes_on_to_c_and_d() {
    let mut seq = sequence(SequenceConfig::thesis_step());
    let mut t = 0.0;
    let (up, down) = (FlipperAngles::repeat(-0.4), FlipperAngles::repeat(0.8));
    feed(&mut seq, &mut t, -5.0, up, 1.0);
    feed(&mut seq, &mut t, -5.0, down, 1.0);
    assert_eq!(seq.state(), State::B);
    // Level for 0.1 s, less than the 0.2 s debounce, then nose down (past the positive
    // threshold and short of it, within the hysteresis).
    feed(&mut seq, &mut t, 0.0, down, 0.1);
    feed(&mut seq, &mut t, 2.5, down, 0.1);
    feed(&mut seq, &mut t, 8.0, down, 0.15);
    assert_eq!(seq.state(), State::C);
    let to_c = seq.transitions()[1];
    assert!(
        matches!(to_c.cause, Cause::NoseDown { pitch } if pitch == 8f64.to_radians()),
        "{to_c:?}"
    );
    feed(&mut seq, &mut t, 8.0, down, 0.3);
    assert_eq!(seq.state(), State::D);
    // With the flippers still up the nose down is not a climb over the edge: B holds.
    let mut seq = sequence(SequenceConfig::thesis_step());
    feed(&mut seq, &mut t, -5.0, up, 1.0);
    feed(&mut seq, &mut t, 8.0, up, 1.0);
    assert_eq!(seq.state(), State::B);
}

/// Flipper angles given in degrees, module order.
fn deg(a: [f64; 4]) -> FlipperAngles {
    FlipperAngles::from(a.map(f64::to_radians))
}

#[test]
fn the_flipper_conditions_read_the_mean_angle_of_unequal_flippers() {
    let mut seq = sequence(SequenceConfig::thesis_step());
    let mut t = 0.0;
    feed(&mut seq, &mut t, -5.0, deg([-20.0; 4]), 1.0);
    assert_eq!(seq.state(), State::B);
    // Level, the front flippers lagging below horizontal: the mean (+5 deg) is down.
    let lagging = deg([-5.0, 15.0, -5.0, 15.0]);
    feed(&mut seq, &mut t, 0.0, lagging, 1.0);
    assert_eq!(seq.state(), State::C);
    feed(&mut seq, &mut t, 6.0, lagging, 1.0);
    assert_eq!(seq.state(), State::D);
    // Lowered, one rear flipper still 3 deg down (the simulated inspection's end of D): up.
    feed(&mut seq, &mut t, 0.0, deg([-48.0, 3.0, -37.0, -2.0]), 1.0);
    assert_eq!(seq.state(), State::A);
    let path: Vec<State> = seq.transitions().iter().map(|t| t.to).collect();
    assert_eq!(path, [State::B, State::C, State::D, State::A]);
}

#[test]
fn d_waits_until_every_flipper_is_off_the_floor_under_the_wheels() {
    let floor = RobotGeometry::rosi()
        .flipper_floor_angle(rosi_kinematics::ModuleId::RearRight)
        .unwrap()
        .to_degrees();
    let mut seq = sequence(SequenceConfig::thesis_step());
    let mut t = 0.0;
    feed(&mut seq, &mut t, -5.0, deg([20.0; 4]), 1.0);
    feed(&mut seq, &mut t, 0.0, deg([20.0; 4]), 1.0);
    feed(&mut seq, &mut t, 6.0, deg([20.0; 4]), 1.0);
    assert_eq!(seq.state(), State::D);
    // Level, the front raised and the loaded rear pair still pressing behind the edge (the
    // auto step run of seed 75): the mean (-5 deg) is up, but the rear wheels are in the air.
    let rear_down = deg([-30.0, 20.0, -30.0, 20.0]);
    feed(&mut seq, &mut t, 0.0, rear_down, 2.0);
    assert_eq!(seq.state(), State::D);
    // One rear flipper half a degree past its floor angle still holds D; both half a degree
    // short of it, D ends.
    feed(
        &mut seq,
        &mut t,
        0.0,
        deg([-30.0, floor + 0.5, -30.0, floor - 0.5]),
        2.0,
    );
    assert_eq!(seq.state(), State::D);
    feed(
        &mut seq,
        &mut t,
        0.0,
        deg([-30.0, floor - 0.5, -30.0, floor - 0.5]),
        1.0,
    );
    assert_eq!(seq.state(), State::A);
}

fn faulted(mutate: impl Fn(&mut SequenceInput, &mut u64)) -> (Sequence, FaultCause) {
    let mut seq = sequence(SequenceConfig::thesis_step());
    let good = |now: u64| SequenceInput {
        stamp_ns: now,
        pitch: 0.0,
        angles: FlipperAngles::repeat(-0.4),
        valid: true,
        lift: f64::NAN,
        travelled: 0.0,
    };
    for k in 0..10u64 {
        let now = k * ns(DT);
        assert_eq!(seq.update(now, &good(now)).state, State::A);
    }
    let mut now = 10 * ns(DT);
    let mut input = good(now);
    mutate(&mut input, &mut now);
    let d = seq.update(now, &input);
    assert_eq!(d.state, State::Fault);
    assert_eq!(d.flippers, FlipperAction::Hold);
    assert!(!d.traction_allowed);
    let last = *seq.transitions().last().unwrap();
    let Cause::Fault(cause) = last.cause else {
        panic!("fault without a fault cause: {last:?}");
    };
    // Good data does not leave Fault; only a reset does.
    now += ns(DT);
    assert_eq!(seq.update(now, &good(now)).state, State::Fault);
    seq.reset(now);
    assert_eq!(seq.state(), State::A);
    assert_eq!(seq.transitions().last().unwrap().cause, Cause::Reset);
    now += ns(DT);
    assert_eq!(seq.update(now, &good(now)).state, State::A);
    (seq, cause)
}

#[test]
fn nan_stale_invalid_and_out_of_range_data_fault() {
    let (_, c) = faulted(|i, _| i.pitch = f64::NAN);
    assert_eq!(c, FaultCause::NonFinitePitch);
    let (_, c) = faulted(|i, _| i.angles[3] = f64::NAN);
    assert!(matches!(c, FaultCause::NonFiniteAngle { module } if module.number() == 4));
    let (_, c) = faulted(|i, _| i.valid = false);
    assert_eq!(c, FaultCause::InvalidData);
    // Data older than 3 periods (0.15 s).
    let (_, c) = faulted(|i, now| i.stamp_ns = *now - ns(0.16));
    assert!(
        matches!(c, FaultCause::Stale { age_ns, limit_ns } if age_ns == ns(0.16) && limit_ns == ns(0.15))
    );
    // Module 2 beyond its upper joint limit by more than the 1 degree tolerance.
    let upper = ProcessModel::rosi(Layout::Single).kinematics().limits()[1].upper;
    let (_, c) = faulted(|i, _| i.angles[1] = upper + 1.1f64.to_radians());
    assert!(matches!(c, FaultCause::FlipperOutOfLimits { module, .. } if module.number() == 2));
}

#[test]
fn a_flipper_resting_on_its_limit_is_not_a_fault() {
    let model = ProcessModel::rosi(Layout::Single);
    let limits = *model.kinematics().limits();
    let mut seq = sequence(SequenceConfig::thesis_step());
    // Readings scattered within the tolerance either side of the upper limit.
    for k in 0..40u64 {
        let now = k * ns(DT);
        let wobble: f64 = if k % 2 == 0 { 0.9 } else { -0.5 };
        let input = SequenceInput {
            stamp_ns: now,
            pitch: 0.0,
            angles: FlipperAngles::repeat(limits[0].upper + wobble.to_radians()),
            valid: true,
            lift: f64::NAN,
            travelled: 0.0,
        };
        assert_ne!(seq.update(now, &input).state, State::Fault, "at tick {k}");
    }
}

#[test]
fn data_exactly_three_periods_old_is_not_stale() {
    let mut seq = sequence(SequenceConfig::thesis_step());
    let now = ns(1.0);
    let input = SequenceInput {
        stamp_ns: now - ns(0.15),
        pitch: 0.0,
        angles: FlipperAngles::repeat(-0.4),
        valid: true,
        lift: f64::NAN,
        travelled: 0.0,
    };
    assert_eq!(seq.update(now, &input).state, State::A);
}

/// Feeds ten periods of `pitch_deg`, lift `lift` (m) and distance `travelled` (m), starting at
/// `*t`, the flippers raised (-0.3 rad) in A and down (1 rad) after it.
fn feed_rail(seq: &mut Sequence, t: &mut f64, pitch_deg: f64, lift: f64, travelled: f64) {
    feed_with(seq, t, 10, |seq, t| {
        let angle = if seq.state() == State::A { -0.3 } else { 1.0 };
        input(t, pitch_deg, FlipperAngles::repeat(angle), lift, travelled)
    });
}

#[test]
fn the_rail_preset_creeps_until_lifted_and_descends_only_past_the_edge() {
    let config = SequenceConfig::thesis_rail();
    let creep = config.states.b.creep.expect("the rail preset creeps in B");
    let past = config.descend_after_m.expect("the rail preset gates D");
    let mut seq = sequence(config.clone());
    let mut t = 0.0;
    // Approach: no speed limit.
    feed_rail(&mut seq, &mut t, 0.0, 0.3, 0.0);
    assert_eq!(seq.decision().speed_limit, None);
    // Nose up at the edge (travelled 1.0 m): B creeps while the lift is low.
    feed_rail(&mut seq, &mut t, -6.0, 0.35, 1.0);
    assert_eq!(seq.state(), State::B);
    assert_eq!(seq.decision().speed_limit, Some(creep.speed));
    // Lifted within `within` of the reference: the limit ends and stays ended.
    let lifted = config.states.b.lift - creep.within * 0.5;
    feed_rail(&mut seq, &mut t, -6.0, lifted, 1.1);
    assert_eq!(seq.decision().speed_limit, None);
    feed_rail(&mut seq, &mut t, -6.0, 0.5, 1.2);
    assert_eq!(seq.decision().speed_limit, None);
    // Level on the flippers: C.
    feed_rail(&mut seq, &mut t, 0.0, lifted, 1.3);
    assert_eq!(seq.state(), State::C);
    // The front drops past the rail before the body has gone `past`: no descent.
    feed_rail(&mut seq, &mut t, 6.0, lifted, 1.0 + past * 0.8);
    assert_eq!(seq.state(), State::C);
    // The rear climbs the rail after `past`: D.
    feed_rail(&mut seq, &mut t, 6.0, lifted, 1.0 + past + 0.05);
    assert_eq!(seq.state(), State::D);
    // The step has the creep (a lower step tips the nose up nearer its face) and no
    // earliest descent (a step's far side is a drop, which the pitch alone tells).
    let step = SequenceConfig::thesis_step();
    assert!(step.descend_after_m.is_none());
    assert!(step.descend_at_latest_m.is_some());
    assert!(step.states.b.creep.is_some() && step.states.c.creep.is_some());
    assert!(step.states.a.creep.is_none() && step.states.d.creep.is_none());
}

/// Both presets: a robot held level at the edge (the rear flippers' tracks slipping on it)
/// descends once it has driven `descend_at_latest_m` since B began, and not before; a nose
/// that drops earlier descends as in the thesis (on the rail, past `descend_after_m`).
#[test]
fn a_robot_held_level_at_the_edge_descends_at_the_latest_distance() {
    for config in [SequenceConfig::thesis_step(), SequenceConfig::thesis_rail()] {
        let latest = config
            .descend_at_latest_m
            .expect("the presets descend at the latest");
        let earliest = config.descend_after_m.unwrap_or(0.0);
        let lifted = config.states.c.lift;
        let in_c = |t: &mut f64| {
            let mut seq = sequence(config.clone());
            feed_rail(&mut seq, t, 0.0, 0.3, 0.0);
            // Nose up with 1.0 m travelled: B, then level on the flippers: C.
            feed_rail(&mut seq, t, -6.0, lifted, 1.0);
            feed_rail(&mut seq, t, 0.0, lifted, 1.1);
            assert_eq!(seq.state(), State::C);
            seq
        };
        let mut t = 0.0;
        let mut held = in_c(&mut t);
        feed_rail(&mut held, &mut t, 0.0, lifted, 1.0 + latest - 0.01);
        assert_eq!(held.state(), State::C, "{latest} m not yet driven");
        feed_rail(&mut held, &mut t, 0.0, lifted, 1.0 + latest + 0.01);
        assert_eq!(held.state(), State::D);
        let last = held.transitions().last().unwrap();
        assert!(matches!(last.cause, Cause::RearAtEdge { .. }), "{last:?}");
        let mut dropped = in_c(&mut t);
        feed_rail(&mut dropped, &mut t, 6.0, lifted, 1.0 + earliest + 0.05);
        assert_eq!(dropped.state(), State::D);
        let last = dropped.transitions().last().unwrap();
        assert!(matches!(last.cause, Cause::NoseDown { .. }), "{last:?}");
    }
}

/// The rail preset's rear climb: from `rear_climb.after_m` past the edge (here in C, the
/// robot level on the rail by then) the decision asks for the rear flippers at
/// `rear_climb.angle_deg`, turned at the gain's speed within the speed limit, until C ends (no
/// `for_m`); the step preset has none, and a drop seen ahead starts none.
#[test]
fn the_rail_preset_turns_the_rear_flippers_from_the_rear_climb_distance_in_c() {
    let config = SequenceConfig::thesis_rail();
    let climb = config.rear_climb.expect("the rail preset has a rear climb");
    let target = climb.angle_deg.to_radians();
    let lifted = config.states.c.lift;
    let mut seq = sequence(config.clone());
    let mut t = 0.0;
    feed_rail(&mut seq, &mut t, 0.0, 0.3, 0.0);
    feed_rail(&mut seq, &mut t, -6.0, lifted, 1.0);
    assert_eq!(seq.state(), State::B);
    assert_eq!(seq.decision().rear_angle, None);
    feed_rail(&mut seq, &mut t, 0.0, lifted, 1.0 + climb.after_m - 0.01);
    assert_eq!(seq.state(), State::C);
    assert_eq!(seq.decision().rear_angle, None, "not yet driven");
    assert_eq!(seq.decision().rear_speed(1.1, 0.1, 0.24), None);
    feed_rail(&mut seq, &mut t, 0.0, lifted, 1.0 + climb.after_m + 0.01);
    let decision = seq.decision();
    assert_eq!(
        (decision.state, decision.rear_angle),
        (State::C, Some(target))
    );
    // At 63 deg the rear flippers raise at the limit; near the angle, proportionally.
    assert_eq!(decision.rear_speed(1.1, 0.1, 0.24), Some(-0.24));
    assert_eq!(decision.rear_speed(target - 1.0, 0.1, -0.24), Some(0.24));
    let near = decision.rear_speed(target + 0.05, 0.1, 0.24).unwrap();
    assert!(
        (near + rosi_pfc::REAR_CLIMB_GAIN * 0.05).abs() < 1e-12,
        "{near}"
    );
    assert_eq!(decision.rear_speed(target, 0.1, 0.24), Some(0.0));
    // Latched through C (backing off a little does not end it), it ends with C.
    feed_rail(&mut seq, &mut t, 0.0, lifted, 1.0 + climb.after_m - 0.05);
    assert_eq!(seq.decision().rear_angle, Some(target));
    feed_rail(
        &mut seq,
        &mut t,
        6.0,
        lifted,
        1.0 + config.descend_after_m.unwrap() + 0.1,
    );
    assert_eq!(seq.state(), State::D);
    assert_eq!(seq.decision().rear_angle, None);
    assert!(SequenceConfig::thesis_step().rear_climb.is_none());
    // A drop seen ahead: C however far past its edge, no rear climb.
    let mut drop = SequenceConfig::drop_table();
    drop.rear_climb = Some(climb);
    let mut seq = sequence(drop);
    feed_rail(&mut seq, &mut t, 0.0, 0.25, 0.0);
    seq.expect_drop(ns(t), 0.0, 1.0);
    feed_rail(&mut seq, &mut t, 0.0, 0.75, 0.1);
    assert_eq!(seq.state(), State::C);
    feed_rail(&mut seq, &mut t, 0.0, 0.75, 1.0 + climb.after_m * 0.5);
    assert_eq!(seq.decision().rear_angle, None);
}

/// Feeds ten periods of `pitch_deg` (REP 103) and `travelled` (m) with the front flippers at
/// `front` and the rear ones at `rear` (rad), the lift at the reference of the state.
fn feed_angles(
    seq: &mut Sequence,
    t: &mut f64,
    pitch_deg: f64,
    travelled: f64,
    front: f64,
    rear: f64,
) {
    let angles = FlipperAngles::from([front, rear, front, rear]);
    feed_with(seq, t, 10, |seq, t| {
        input(t, pitch_deg, angles, seq.config().states.b.lift, travelled)
    });
}

/// The high-step preset's rear climb: it begins in B (`in_b`), where the robot on a step too
/// high for the step table is still nose up at `after_m`; `for_m` later the rear flippers turn back
/// to the front ones (on top of their speed), and within the tolerance they follow the
/// flipper action again, until C ends, the climb not begun again.
#[test]
fn the_high_step_preset_climbs_in_b_and_then_rejoins_the_front_flippers() {
    let config = SequenceConfig::high_step();
    let climb = config
        .rear_climb
        .expect("the high-step preset has a rear climb");
    let for_m = climb
        .for_m
        .expect("and its rear flippers rejoin the front ones");
    let target = climb.angle_deg.to_radians();
    let mut seq = sequence(config);
    let mut t = 0.0;
    feed_angles(&mut seq, &mut t, 0.0, 0.0, -0.4, -0.4);
    feed_angles(&mut seq, &mut t, -6.0, 1.0, 0.9, 0.9);
    assert_eq!(seq.state(), State::B);
    feed_angles(&mut seq, &mut t, -6.0, 1.0 + climb.after_m - 0.01, 0.9, 0.9);
    assert_eq!(seq.decision().rear_angle, None);
    feed_angles(&mut seq, &mut t, -6.0, 1.0 + climb.after_m + 0.01, 0.9, 0.9);
    let d = seq.decision();
    assert_eq!(
        (d.state, d.rear_angle, d.rear_rejoining),
        (State::B, Some(target), false)
    );
    assert!(d.rear_climbing());
    // The front flippers' speed does not move the climbing rear ones.
    assert_eq!(d.rear_speed(target, 0.2, 0.24), Some(0.0));
    let rear_at = 1.0 + climb.after_m + for_m;
    feed_angles(&mut seq, &mut t, -6.0, rear_at - 0.01, 0.95, target);
    assert_eq!(seq.decision().rear_angle, Some(target));
    // Rejoining: toward the front's mean angle, on top of the front's speed.
    feed_angles(&mut seq, &mut t, -9.0, rear_at + 0.01, 0.95, target);
    let d = seq.decision();
    assert_eq!(
        (d.state, d.rear_angle, d.rear_rejoining),
        (State::B, Some(0.95), true)
    );
    assert!(!d.rear_climbing(), "rejoining");
    assert_eq!(d.rear_speed(target, 0.05, 0.24), Some(0.24));
    let near = d.rear_speed(0.94, 0.05, 0.24).unwrap();
    assert!(
        (near - (0.05 + rosi_pfc::REAR_CLIMB_GAIN * 0.01)).abs() < 1e-12,
        "{near}"
    );
    // The front has moved on: the target follows it.
    feed_angles(&mut seq, &mut t, -9.0, rear_at + 0.1, 0.97, 0.9);
    assert_eq!(seq.decision().rear_angle, Some(0.97));
    // Within the tolerance: rejoined, following the action again, however far it drives.
    let within = 0.9 * rosi_pfc::REAR_REJOIN_TOLERANCE_DEG.to_radians();
    feed_angles(&mut seq, &mut t, -9.0, rear_at + 0.2, 0.97, 0.97 - within);
    let d = seq.decision();
    assert_eq!(
        (d.state, d.rear_angle, d.rear_rejoining),
        (State::B, None, false)
    );
    assert!(!d.rear_climbing(), "rejoined");
    assert_eq!(d.rear_speed(0.9, 0.05, 0.24), None);
    // Level with the four together: C, and at once D (past the latest descent's 1.2 m).
    feed_angles(&mut seq, &mut t, 0.0, rear_at + 0.3, 0.97, 0.97);
    let path: Vec<(State, State)> = seq.transitions().iter().map(|x| (x.from, x.to)).collect();
    assert_eq!(
        path,
        [
            (State::A, State::B),
            (State::B, State::C),
            (State::C, State::D)
        ]
    );
    assert_eq!(seq.decision().rear_angle, None);
    // Without `in_b` (the rail's), no climb in B however far past `after_m`.
    let mut rail = sequence(SequenceConfig::thesis_rail());
    feed_angles(&mut rail, &mut t, 0.0, 0.0, -0.4, -0.4);
    feed_angles(&mut rail, &mut t, -6.0, 1.0, 0.9, 0.9);
    feed_angles(&mut rail, &mut t, -6.0, 3.0, 0.9, 0.9);
    assert_eq!((rail.state(), rail.decision().rear_angle), (State::B, None));
}

/// Feeds ten periods of `pitch_deg` (REP 103), `lift` (m) and flipper `angles` (rad, module
/// order), driving on from 1 m; returns the last decision.
fn feed_lift(
    seq: &mut Sequence,
    t: &mut f64,
    pitch_deg: f64,
    lift: f64,
    angles: [f64; 4],
) -> Decision {
    let angles = FlipperAngles::from(angles);
    feed_with(seq, t, 10, |_, t| {
        input(t, pitch_deg, angles, lift, 1.0 + 0.13 * t)
    })
}

/// Levelling, the step preset's: in B, once the lift has come within `within` of B's
/// reference, front and rear flippers turn apart in proportion to the pitch, nose up raising
/// the front ones and lowering the rear ones, none further toward a joint limit it is near;
/// not before, not in C, not with a table without it, not for a drop seen ahead.
#[test]
fn levelling_turns_front_and_rear_flippers_apart_in_b_once_the_body_is_lifted() {
    use rosi_kinematics::ModuleId;
    let config = SequenceConfig::thesis_step();
    let level = config.levelling.expect("the step preset levels");
    let reference = config.states.b.lift;
    let (low, high) = (
        reference - level.within - 0.01,
        reference - level.within + 0.01,
    );
    let mut seq = sequence(config.clone());
    let mut t = 0.0;
    assert_eq!(
        feed_lift(&mut seq, &mut t, 0.0, 0.25, [-0.4; 4]).level_speeds,
        None
    );
    let d = feed_lift(&mut seq, &mut t, -7.0, low, [0.8; 4]);
    assert_eq!(
        (d.state, d.level_speeds),
        (State::B, None),
        "not lifted yet"
    );
    let d = feed_lift(&mut seq, &mut t, -7.0, high, [0.8; 4]);
    let front = level.gain * (-7.0f64).to_radians();
    assert!(front < 0.0, "nose up raises the front flippers");
    let want = ModuleId::ALL.map(|m| match m {
        ModuleId::FrontRight | ModuleId::FrontLeft => front,
        ModuleId::RearRight | ModuleId::RearLeft => -front,
    });
    assert_eq!(d.level_speeds, Some(want));
    // Begun, it goes on though the lift dips, in proportion to the pitch.
    let d = feed_lift(&mut seq, &mut t, -3.5, low - 0.2, [0.8; 4]);
    assert_eq!(d.level_speeds, Some(want.map(|s| s / 2.0)));
    // Rear flippers near their upper limit are pushed no further; the front ones still rise.
    let upper = RobotGeometry::rosi().modules[ModuleId::RearRight.index()]
        .flipper_limits
        .upper;
    let margin = rosi_pfc::LEVELLING_LIMIT_MARGIN_DEG.to_radians();
    let near = upper - margin + 0.001;
    let d = feed_lift(&mut seq, &mut t, -3.5, high, [0.5, near, 0.5, near]);
    let speeds = d.level_speeds.expect("still levelling");
    assert_eq!([speeds[1], speeds[3]], [0.0, 0.0]);
    assert_eq!([speeds[0], speeds[2]], [front / 2.0, front / 2.0]);
    // Level: C, where the flippers keep their difference and the law drives them alike.
    let d = feed_lift(&mut seq, &mut t, 0.0, reference, [0.5, 1.0, 0.5, 1.0]);
    assert_eq!((d.state, d.level_speeds), (State::C, None));
    // The high-step table has none.
    let mut high_step = sequence(SequenceConfig::high_step());
    feed_lift(&mut high_step, &mut t, 0.0, 0.25, [-0.4; 4]);
    let d = feed_lift(&mut high_step, &mut t, -7.0, reference, [0.8; 4]);
    assert_eq!((d.state, d.level_speeds), (State::B, None));
    // A drop seen ahead: the body lifted in B, however pitched, not levelled.
    let mut drop = sequence(config);
    feed_lift(&mut drop, &mut t, 0.0, 0.25, [-0.4; 4]);
    drop.expect_drop(ns(t), 1.0 + 0.13 * t, 0.5);
    let d = feed_lift(&mut drop, &mut t, -7.0, reference, [0.8; 4]);
    assert_eq!((d.state, d.level_speeds), (State::B, None));
}

/// A rear climb in B stops levelling while it turns the rear flippers.
#[test]
fn levelling_waits_while_a_rear_climb_turns_the_rear_flippers() {
    let mut config = SequenceConfig::high_step();
    let climb = config.rear_climb.expect("the high-step preset climbs in B");
    config.levelling = SequenceConfig::thesis_step().levelling;
    let reference = config.states.b.lift;
    let mut seq = sequence(config);
    let mut t = 0.0;
    feed_angles(&mut seq, &mut t, 0.0, 0.0, -0.4, -0.4);
    feed_angles(&mut seq, &mut t, -6.0, 1.0, 0.9, 0.9);
    feed_angles(&mut seq, &mut t, -6.0, 1.0 + climb.after_m - 0.01, 0.9, 0.9);
    let d = seq.decision();
    assert_eq!((d.state, d.rear_angle), (State::B, None));
    assert!(d.level_speeds.is_some(), "lifted to {reference}: levelling");
    feed_angles(&mut seq, &mut t, -6.0, 1.0 + climb.after_m + 0.01, 0.9, 0.9);
    let d = seq.decision();
    assert!(d.rear_angle.is_some());
    assert_eq!(d.level_speeds, None);
}

#[test]
fn a_bad_rear_climb_is_refused_naming_the_field() {
    let limits = *ProcessModel::rosi(Layout::Single).kinematics().limits();
    let with = |after_m: f64, angle_deg: f64| {
        let mut c = SequenceConfig::thesis_rail();
        c.rear_climb = Some(rosi_pfc::RearClimb {
            after_m,
            angle_deg,
            for_m: None,
            in_b: false,
        });
        c
    };
    for for_m in [0.0, -0.5, f64::NAN, f64::INFINITY] {
        let mut c = SequenceConfig::high_step();
        c.rear_climb = c.rear_climb.map(|r| rosi_pfc::RearClimb {
            for_m: Some(for_m),
            ..r
        });
        let e = c.validate("sequence").unwrap_err().to_string();
        assert!(e.contains("sequence.rear_climb.for_m"), "{for_m}: {e}");
    }
    for (after, angle) in [
        (0.0, 25.0),
        (f64::NAN, 25.0),
        (0.9, 90.0),
        (0.9, f64::INFINITY),
    ] {
        let e = with(after, angle)
            .validate("sequence")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("sequence.rear_climb."),
            "{after} m, {angle} deg: {e}"
        );
    }
    // Valid alone, but beyond ROSI's +-70 deg: refused by the sequence and by a retune.
    let beyond = with(0.9, 75.0);
    beyond.validate("sequence").unwrap();
    let e = Sequence::new(beyond.clone(), &RobotGeometry::rosi())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("sequence.rear_climb.angle_deg") && e.contains("75"),
        "{e}"
    );
    let mut seq = sequence(SequenceConfig::thesis_rail());
    let e = seq.retune(beyond.clone()).unwrap_err().to_string();
    assert!(e.contains("joint limits"), "{e}");
    assert_eq!(seq.config(), &SequenceConfig::thesis_rail());
    let e = beyond
        .validate_with_limits("choice.rail", &limits)
        .unwrap_err()
        .to_string();
    assert!(e.contains("choice.rail.rear_climb.angle_deg"), "{e}");
    // The same table chosen from the laser: the choice's tables are checked the same way.
    let choosing = rosi_pfc::ChoiceConfig {
        rail: beyond.clone(),
        ..rosi_pfc::ChoiceConfig::default()
    };
    choosing.validate("choice").unwrap();
    let e = choosing
        .validate_with_limits("choice", &limits)
        .unwrap_err()
        .to_string();
    assert!(e.contains("choice.rail.rear_climb.angle_deg"), "{e}");
    rosi_pfc::ChoiceConfig::default()
        .validate_with_limits("choice", &limits)
        .unwrap();
    with(0.9, -70.0)
        .validate_with_limits("sequence", &limits)
        .unwrap();
}

#[test]
fn bad_creep_and_descent_settings_are_rejected_naming_the_field() {
    let mut c = SequenceConfig::thesis_rail();
    c.descend_after_m = Some(-1.0);
    let e = c.validate("sequence").unwrap_err().to_string();
    assert!(e.contains("sequence.descend_after_m"), "{e}");
    for latest in [0.0, f64::NAN, 0.8] {
        let mut c = SequenceConfig::thesis_rail();
        c.descend_at_latest_m = Some(latest);
        let e = c.validate("sequence").unwrap_err().to_string();
        assert!(e.contains("sequence.descend_at_latest_m"), "{latest}: {e}");
    }
    let mut c = SequenceConfig::thesis_rail();
    c.descend_at_latest_m = Some(0.9);
    c.validate("sequence")
        .expect("the latest descent may equal the earliest");
    let mut c = SequenceConfig::thesis_rail();
    c.states.c.creep = Some(rosi_pfc::Creep {
        speed: 0.0,
        within: 0.1,
    });
    let e = c.validate("sequence").unwrap_err().to_string();
    assert!(e.contains("sequence.states.C.creep.speed"), "{e}");
    for (gain, within, field) in [
        (0.0, 0.1, "levelling.gain"),
        (f64::NAN, 0.1, "levelling.gain"),
        (1.0, -0.1, "levelling.within"),
    ] {
        let mut c = SequenceConfig::thesis_step();
        c.levelling = Some(rosi_pfc::Levelling { gain, within });
        let e = c.validate("sequence").unwrap_err().to_string();
        assert!(e.contains(&format!("sequence.{field}")), "{e}");
    }
}

/// A sequence on the rail table level in A for 0.5 s, flippers up (-0.3 rad): it, the time
/// reached, s, and the angles.
fn level_in_a() -> (Sequence, f64, FlipperAngles) {
    let mut seq = sequence(SequenceConfig::thesis_rail());
    let mut t = 0.0;
    let up = FlipperAngles::from([-0.3; 4]);
    feed(&mut seq, &mut t, 0.0, up, 0.5);
    (seq, t, up)
}

#[test]
fn a_retuned_table_is_in_force_from_the_next_update_and_a_bad_one_is_refused() {
    let (mut seq, mut t, up) = level_in_a();
    let lift = |seq: &Sequence| match seq.decision().flippers {
        FlipperAction::Track(p) => p.lift,
        FlipperAction::Hold => f64::NAN,
    };
    assert_eq!(lift(&seq), 0.30);
    // Nose up, not yet for the debounce: the pending transition survives the retune.
    feed(&mut seq, &mut t, -6.0, up, 0.1);
    seq.retune(SequenceConfig::thesis_step()).unwrap();
    assert_eq!(seq.state(), State::A);
    assert_eq!(lift(&seq), 0.25);
    // Four more periods: 0.25 s since the nose rose (a restarted debounce would be 0.15 s).
    feed(&mut seq, &mut t, -6.0, up, 0.2);
    assert_eq!(seq.state(), State::B);
    assert_eq!(lift(&seq), 0.78);
    let mut bad = SequenceConfig::thesis_rail();
    bad.states.b.lift = -1.0;
    assert!(seq.retune(bad).is_err());
    assert_eq!(seq.config(), &SequenceConfig::thesis_step());
}

#[test]
fn a_halt_latches_fault_with_its_cause_until_reset() {
    let (mut seq, mut t, up) = level_in_a();
    let cause = FaultCause::ObstacleTooHigh {
        class: rosi_pfc::ObstacleClass::Rail,
        height: 0.3,
        limit: 0.24,
    };
    seq.halt(ns(t), cause);
    assert_eq!(seq.state(), State::Fault);
    let decision = seq.decision();
    assert!(!decision.traction_allowed && decision.flippers == FlipperAction::Hold);
    // Good data does not leave Fault, a second halt records nothing; a reset does.
    feed(&mut seq, &mut t, 0.0, up, 0.5);
    seq.halt(ns(t), cause);
    assert_eq!(seq.state(), State::Fault);
    let last = seq.transitions().last().unwrap();
    assert_eq!((last.to, last.cause), (State::Fault, Cause::Fault(cause)));
    assert_eq!(seq.transitions().len(), 1);
    seq.reset(ns(t));
    assert_eq!(seq.state(), State::A);
}

#[test]
fn a_drop_seen_ahead_lifts_the_body_before_it_and_descends_past_its_edge() {
    let config = SequenceConfig::drop_table();
    let past = config.descend_after_m.expect("the drop table gates D");
    let mut seq = sequence(config.clone());
    let mut t = 0.0;
    feed_rail(&mut seq, &mut t, 0.0, 0.25, 0.0);
    // Non-finite sightings are ignored; a drop 1.2 m ahead at 0.1 m travelled: B at once.
    seq.expect_drop(ns(t), 0.1, f64::NAN);
    seq.expect_drop(ns(t), f64::INFINITY, 1.2);
    assert_eq!(seq.state(), State::A);
    seq.expect_drop(ns(t), 0.1, 1.2);
    assert_eq!(seq.state(), State::B);
    let last = *seq.transitions().last().unwrap();
    assert_eq!(last.cause, Cause::DropAhead { distance: 1.2 });
    assert_eq!(seq.decision().speed_limit, Some(0.07));
    // Another sighting outside A changes nothing.
    seq.expect_drop(ns(t), 0.2, 0.5);
    assert_eq!(seq.transitions().len(), 1);
    // Lifted level on flat floor: C.
    feed_rail(&mut seq, &mut t, 0.0, 0.75, 0.5);
    assert_eq!(seq.state(), State::C);
    // The front tips go down the edge (nose down) before base_link is `past` beyond it
    // (the edge is at 1.3 m travelled): still C.
    feed_rail(&mut seq, &mut t, 8.0, 0.75, 1.3 + past - 0.05);
    assert_eq!(seq.state(), State::C);
    // `past` beyond the edge: D, level or not (here level: the rear tips already down).
    feed_rail(&mut seq, &mut t, 0.0, 0.75, 1.3 + past + 0.01);
    assert_eq!(seq.state(), State::D);
    assert!(matches!(
        seq.transitions().last().unwrap().cause,
        Cause::PastDrop { .. }
    ));
    // Flippers up, level: A, and the next obstacle is the pitch's again (a rail's nose-up
    // edge starts B, and C waits for `past` from there).
    feed(&mut seq, &mut t, 0.0, FlipperAngles::repeat(-0.3), 0.5);
    assert_eq!(seq.state(), State::A);
    feed_rail(&mut seq, &mut t, -6.0, 0.3, 3.0);
    assert_eq!(seq.state(), State::B);
    feed_rail(&mut seq, &mut t, 0.0, 0.75, 3.1);
    feed_rail(&mut seq, &mut t, 0.0, 0.75, 3.0 + past + 0.1);
    assert_eq!(seq.state(), State::C, "level: no nose-down descent");
}
