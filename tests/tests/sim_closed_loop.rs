//! End-to-end: `rosi-cli sim` runs (the sim node and the controller node over rosi-bus in
//! lock-step) meet the success criteria of issue 6, read back from the JSON report.

// Tests fail by panicking.
#![allow(clippy::panic)]

use rosi_cli::sim::{ControllerKind, RunConfig, run, sweep};
use rosi_pfc::{Config, SequenceConfig};
use rosi_sim::ScenarioKind;
use serde_json::Value;

/// Runs `scenario` with `controller` and returns the JSON report, parsed, and as text.
fn report(scenario: ScenarioKind, controller: ControllerKind, seed: u64) -> (Value, String) {
    report_of(&RunConfig {
        seed,
        ..RunConfig::new(scenario, controller)
    })
}

/// Runs `config` and returns the JSON report, parsed, and as text.
fn report_of(config: &RunConfig) -> (Value, String) {
    let outcome = run(config, &mut |_| {}).expect("the run is carried out");
    let json = outcome.report.to_json();
    (
        serde_json::from_str(&json).expect("the report is JSON"),
        json,
    )
}

/// The report of `base` run with the step table as `change` leaves it (a rule taken out).
fn report_with_step_table(base: &RunConfig, change: impl FnOnce(&mut SequenceConfig)) -> Value {
    let mut table = SequenceConfig::thesis_step();
    change(&mut table);
    let config = RunConfig {
        config: Some(Config::with_sequence(table)),
        ..base.clone()
    };
    report_of(&config).0
}

fn number(report: &Value, field: &str) -> f64 {
    report[field]
        .as_f64()
        .unwrap_or_else(|| panic!("{field} is a number in {report}"))
}

/// The states a run's sequence went to, in order.
fn states_of(report: &Value) -> Vec<&str> {
    report["timeline"]
        .as_array()
        .expect("a timeline")
        .iter()
        .filter_map(|e| e["to"].as_str())
        .collect()
}

/// The obstacle criteria: 1 m beyond the obstacle and back on the four wheels within 60 s, no
/// chassis contact, |roll| < 20 deg, |pitch| < 45 deg.
fn assert_crossed(report: &Value) {
    assert_eq!(report["success"], Value::Bool(true), "{report}");
    assert_eq!(report["failures"], Value::Array(vec![]), "{report}");
    assert!(number(report, "time_to_clear_s") <= 60.0, "{report}");
    assert!(
        number(report, "reached_goal_s") <= number(report, "time_to_clear_s"),
        "{report}"
    );
    assert!(number(report, "min_clearance_m") > 0.0, "{report}");
    assert!(report["first_contact_s"].is_null(), "{report}");
    assert!(number(report, "max_abs_roll_deg") < 20.0, "{report}");
    assert!(number(report, "max_abs_pitch_deg") < 45.0, "{report}");
    // The sequence went through B, C and D: it really negotiated the obstacle.
    let states = states_of(report);
    for state in ["B", "C", "D"] {
        assert!(states.contains(&state), "no state {state} in {report}");
    }
}

#[test]
fn step_is_climbed_with_pfc_and_the_same_seed_gives_the_same_report() {
    let (first, first_text) = report(ScenarioKind::Step, ControllerKind::Pfc, 7);
    assert_crossed(&first);
    let x = number(&first, "obstacle_x_m");
    let end = first["final_position_m"][0].as_f64().expect("final x");
    assert!(end >= x + 1.0, "{first}");
    let (_, second_text) = report(ScenarioKind::Step, ControllerKind::Pfc, 7);
    assert_eq!(first_text, second_text);
}

#[test]
fn step_is_climbed_with_qp() {
    assert_crossed(&report(ScenarioKind::Step, ControllerKind::Qp, 3).0);
}

#[test]
fn a_rail_higher_than_the_lifted_chassis_bottom_is_reported_as_a_failure_with_reasons() {
    // 0.36 m: the rail table's B and C lift (0.86) holds the chassis bottom 0.33 m up. (With
    // the servo drive a 0.30 m rail is crossed, 0.9 cm clear; 0.32 m touches.)
    let config = RunConfig {
        height: Some(0.36),
        ..RunConfig::new(ScenarioKind::Rail, ControllerKind::Pfc)
    };
    let outcome = run(&config, &mut |_| {}).expect("the run is carried out");
    let report: Value =
        serde_json::from_str(&outcome.report.to_json()).expect("the report is JSON");
    assert_eq!(report["success"], Value::Bool(false), "{report}");
    assert!(number(&report, "obstacle_height_m") == 0.36, "{report}");
    let failures = report["failures"].as_array().expect("failures");
    assert!(!failures.is_empty(), "{report}");
    assert!(
        failures
            .iter()
            .filter_map(Value::as_str)
            .any(|f| f.contains("did not reach") || f.contains("touched")),
        "{report}"
    );
}

#[test]
fn rail_is_crossed_at_the_thesis_speed_with_both_controllers() {
    for controller in [ControllerKind::Pfc, ControllerKind::Qp] {
        let (r, _) = report(ScenarioKind::Rail, controller, 1);
        assert_crossed(&r);
        assert_eq!(number(&r, "speed_m_s"), 0.13, "{r}");
    }
}

#[test]
fn the_inspection_task_reaches_the_point_and_returns_with_both_controllers() {
    for controller in [ControllerKind::Pfc, ControllerKind::Qp] {
        let (r, _) = report(ScenarioKind::Inspection, controller, 2);
        assert_eq!(r["success"], Value::Bool(true), "{r}");
        assert!(r["first_contact_s"].is_null(), "{r}");
        assert!(number(&r, "max_abs_roll_deg") < 20.0, "{r}");
        let i = &r["inspection"];
        assert!(number(i, "closest_to_point_m") <= 0.2, "{r}");
        assert!(
            number(i, "returned_s") > number(i, "reached_point_s"),
            "{r}"
        );
        // The rail is crossed twice: out and back.
        let b_entries = r["timeline"]
            .as_array()
            .expect("a timeline")
            .iter()
            .filter(|e| e["to"] == "B")
            .count();
        assert_eq!(b_entries, 2, "{r}");
    }
}

/// Cases of `sim --scenario step --sweep 100` (0.12 m at 0.088 and 0.107 m/s, 0.19 m at
/// 0.122 m/s) that failed 0.3-0.4 s after B before the step preset crept in B and C. They were
/// not contacts: until 2026-12-18 the simulator counted rapier's predicted contacts, within
/// 2 cm, as touches; they pass 1.8-3.2 cm from the edge, with the creep or without. Each must
/// still cross.
#[test]
fn steps_the_old_contact_test_failed_are_crossed() {
    let base = RunConfig::new(ScenarioKind::Step, ControllerKind::Pfc);
    for seed in [23, 32, 64] {
        assert_crossed(&report_of(&sweep::case(&base, seed)).0);
    }
}

/// Cases of `sim --scenario step --sweep 100` (0.196 m at friction 0.63, 0.191 m at 0.68) in
/// which the rear flippers' tracks slip on the step's edge: the robot stays there level on its
/// flippers. Waiting for the nose to drop (the thesis), it is not 1 m past the step within the
/// 60 s; descending 1.2 m past the edge (`descend_at_latest_m`) sets the rear wheels on the
/// edge, which they climb. (With `--flipper-drive motor`, whose loaded flippers give way, the
/// levelled robot climbs these edges on its rear flippers; without the latest descent the
/// sweep cleared 91 of 100.)
#[test]
fn a_step_whose_edge_the_rear_tracks_slip_on_is_climbed_on_the_rear_wheels() {
    let base = RunConfig::new(ScenarioKind::Step, ControllerKind::Pfc);
    for seed in [3, 8] {
        let varied = sweep::case(&base, seed);
        let (report, _) = report_of(&varied);
        assert_crossed(&report);
        let timeline = report["timeline"].as_array().expect("a timeline");
        let descent = timeline.iter().find(|e| e["to"] == "D").expect("a descent");
        let cause = descent["cause"].as_str().expect("a cause");
        assert!(cause.starts_with("rear at the edge"), "{report}");
        let waited = report_with_step_table(&varied, |t| t.descend_at_latest_m = None);
        assert_eq!(waited["success"], Value::Bool(false), "{waited}");
        assert!(waited["first_contact_s"].is_null(), "{waited}");
        assert!(waited["time_to_clear_s"].is_null(), "{waited}");
    }
}

/// The 0.14 m step at friction 0.4 with stiff flippers (the servo drive): with the four
/// flippers at one angle the robot, front on the step and rear flippers on the floor, stays
/// pitched nose up (about 7 deg), its rear flippers' undersides on the edge, and B, which
/// waits for level, never ends. The step table's levelling turns the rear flippers down and
/// the front ones up until the body is level: B ends, the rear flippers some 20 deg steeper
/// than the front ones (more than 10 here), and the robot crosses.
#[test]
fn a_step_at_low_friction_is_crossed_with_stiff_flippers_by_levelling_the_body_in_b() {
    use rosi_kinematics::ModuleId;
    let levelled = RunConfig {
        friction: Some(0.4),
        ..RunConfig::new(ScenarioKind::Step, ControllerKind::Pfc)
    };
    let outcome = run(&levelled, &mut |_| {}).expect("the run is carried out");
    let report: Value = serde_json::from_str(&outcome.report.to_json()).expect("JSON");
    assert_crossed(&report);
    // The levelling began once in B (the lift near its reference), before C.
    let began = report["levellings_s"].as_array().expect("a levelling");
    assert_eq!(began.len(), 1, "{report}");
    let at = began[0].as_f64().expect("a time");
    let timeline = report["timeline"].as_array().expect("a timeline");
    assert_eq!(timeline[1]["to"], "C", "{report}");
    assert!(
        number(&timeline[0], "t_s") < at && at < number(&timeline[1], "t_s"),
        "{report}"
    );
    let c = outcome
        .samples
        .iter()
        .find(|s| s.state == Some(rosi_bus::NegotiationState::C))
        .expect("a C");
    let mean = |a: ModuleId, b: ModuleId| (c.flippers[a.index()] + c.flippers[b.index()]) / 2.0;
    let front = mean(ModuleId::FrontRight, ModuleId::FrontLeft);
    let rear = mean(ModuleId::RearRight, ModuleId::RearLeft);
    assert!(
        (rear - front).to_degrees() > 10.0,
        "front {front} rad, rear {rear} rad at {} s",
        c.t
    );
    let failed = report_with_step_table(&levelled, |t| t.levelling = None);
    assert_eq!(failed["success"], Value::Bool(false), "{failed}");
    assert_eq!(states_of(&failed), ["B"], "left nose up: {failed}");
    assert!(failed.get("levellings_s").is_none(), "{failed}");
}

/// Oily rails of `sim --scenario rail --friction 0.3 --sweep 100` (seed 5: 0.189 m at
/// 0.129 m/s; seed 9: 0.189 m at 0.097 m/s) on whose near corner the rear flippers' tracks
/// slip, at the lift's 60-70 deg. The rail table's rear climb turns them to 25 deg, and they
/// climb it, with either controller; without it the robot stood at the rail until the latest
/// descent lowered the chassis onto it.
#[test]
fn an_oily_rail_the_rear_tracks_slip_on_is_climbed_with_the_rear_flippers_turned() {
    let mut without = SequenceConfig::thesis_rail();
    let climb = without
        .rear_climb
        .take()
        .expect("the rail table has a rear climb");
    for (seed, controller) in [(5, ControllerKind::Pfc), (9, ControllerKind::Qp)] {
        let base = RunConfig {
            friction: Some(0.3),
            ..RunConfig::new(ScenarioKind::Rail, controller)
        };
        let varied = sweep::case(&base, seed);
        let (report, _) = report_of(&varied);
        assert_crossed(&report);
        // The climb began in C, 1 m past the edge: after B began, before D.
        let climbs = report["rear_climbs_s"].as_array().expect("a rear climb");
        assert_eq!(climbs.len(), 1, "{report}");
        let at = climbs[0].as_f64().expect("a time");
        let timeline = report["timeline"].as_array().expect("a timeline");
        let b = number(&timeline[0], "t_s");
        let d = number(&timeline[2], "t_s");
        assert_eq!(timeline[2]["to"], "D", "{report}");
        assert!(b < at && at < d, "{report}");
        let speed = number(&report, "speed_m_s");
        assert!(at - b > 0.8 * climb.after_m / speed, "{report}");
        let stood = RunConfig {
            config: Some(Config::with_sequence(without.clone())),
            ..varied
        };
        let (failed, _) = report_of(&stood);
        assert_eq!(failed["success"], Value::Bool(false), "{failed}");
        assert!(!failed["first_contact_s"].is_null(), "{failed}");
        assert!(failed.get("rear_climbs_s").is_none(), "{failed}");
    }
}

/// `--preset auto`: the controller chooses the step's or the rail's table from the 2D laser's
/// profile of the obstacle ahead. Cases of `sim --friction 0.3 --sweep 100` that the other
/// obstacle's table fails (checked here too): rail seed 1 (0.176 m) with the step table lowers
/// the chassis onto the rail; step seed 3 (0.196 m) with the rail table sets the chassis on the
/// step's edge. (At the varied friction either table crosses both obstacles, 100 of 100.)
#[test]
fn the_table_chosen_from_the_laser_crosses_what_the_other_table_fails() {
    use rosi_cli::live::Preset;
    use rosi_sim::RAIL_HEAD_WIDTH;
    for (scenario, seed, table, wrong) in [
        (ScenarioKind::Rail, 1, "rail", Preset::Step),
        (ScenarioKind::Step, 3, "step", Preset::Rail),
    ] {
        let base = RunConfig {
            friction: Some(0.3),
            ..RunConfig::new(scenario, ControllerKind::Pfc)
        };
        let varied = sweep::case(&base, seed);
        let wrong_table = RunConfig {
            config: Some(wrong.config()),
            ..varied.clone()
        };
        let (failed, _) = report_of(&wrong_table);
        assert_eq!(failed["success"], Value::Bool(false), "{failed}");
        let auto = RunConfig {
            config: Some(Preset::Auto.config()),
            ..varied
        };
        let outcome = run(&auto, &mut |_| {}).expect("the run is carried out");
        let report: Value = serde_json::from_str(&outcome.report.to_json()).expect("JSON");
        assert_crossed(&report);
        let tables = report["tables"].as_array().expect("table changes");
        let (chosen, released) = (&tables[0], &tables[1]);
        // On the step's top the laser may then see its far end (2.5 m on): a drop, the next
        // obstacle.
        let next: Vec<&Value> = tables[2..].iter().map(|t| &t["table"]).collect();
        assert!(
            next.is_empty() || (scenario == ScenarioKind::Step && next == ["drop"]),
            "{report}"
        );
        assert_eq!(chosen["table"], table, "{report}");
        assert_eq!(chosen["obstacle"]["kind"], table, "{report}");
        assert_eq!(released["table"], "default", "{report}");
        // Chosen on the approach, before the nose rose at the edge; released past it.
        let t = number(chosen, "t_s");
        let timeline = report["timeline"].as_array().expect("a timeline");
        assert!(t < number(&timeline[0], "t_s"), "{report}");
        assert!(
            number(released, "t_s") > number(&timeline[3], "t_s"),
            "{report}"
        );
        // What the laser saw: the obstacle's height (the mean of five scans) within 1 cm, its
        // near edge (a step's face, a rail's head) in the deciding scan within 4 cm (twice
        // the profile's target: one scan).
        let height = number(&report, "obstacle_height_m");
        assert!(
            (number(&chosen["obstacle"], "height_m") - height).abs() < 0.01,
            "{report}"
        );
        let edge = match scenario {
            ScenarioKind::Rail => outcome.scenario.obstacle_distance - 0.5 * RAIL_HEAD_WIDTH,
            _ => outcome.scenario.obstacle_distance,
        };
        let at = outcome
            .samples
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            .expect("samples");
        let truth = edge - at.position[0];
        println!(
            "{} seed {seed}: {table} table at {t:.2} s, {truth:.3} m ahead; profile {}",
            scenario.name(),
            chosen["obstacle"]
        );
        assert!(
            (number(&chosen["obstacle"], "distance_m") - truth).abs() < 0.04,
            "{truth} m: {report}"
        );
    }
}

/// `--preset auto` on an obstacle of `scenario` `height` m high, above the `limit` m of the
/// table the laser would choose: refused on the approach, the robot stopped before it
/// (Fault), untouched, within 2 s. The report.
fn refused_on_the_approach(scenario: ScenarioKind, height: f64, limit: f64) -> Value {
    use rosi_cli::live::Preset;
    let config = RunConfig {
        height: Some(height),
        config: Some(Preset::Auto.config()),
        ..RunConfig::new(scenario, ControllerKind::Pfc)
    };
    let (report, _) = report_of(&config);
    assert_eq!(report["success"], Value::Bool(false), "{report}");
    let tables = report["tables"].as_array().expect("table changes");
    assert_eq!(tables.len(), 1, "{report}");
    assert_eq!(tables[0]["table"], "refused", "{report}");
    assert_eq!(number(&tables[0], "limit_m"), limit, "{report}");
    assert!(
        (number(&tables[0]["obstacle"], "height_m") - height).abs() < 0.01,
        "{report}"
    );
    let failures = report["failures"].as_array().expect("failures");
    assert!(
        failures
            .iter()
            .any(|f| f.as_str().is_some_and(|f| f.contains("stopped before it"))),
        "{report}"
    );
    assert!(report["first_contact_s"].is_null(), "{report}");
    assert!(number(&report, "sim_time_s") < 2.0, "{report}");
    let timeline = report["timeline"].as_array().expect("a timeline");
    assert_eq!(timeline.len(), 1, "{report}");
    assert_eq!(timeline[0]["to"], "Fault", "{report}");
    report
}

/// `--preset auto` on a rail higher than the rail table is made for (0.30 m, above its
/// 0.24 m): refused on the approach, the robot stopped before it, untouched, where the rail
/// table drives the chassis into it (the test above the one before).
#[test]
fn a_rail_too_high_for_its_table_is_refused_and_the_robot_stops_before_it() {
    let report = refused_on_the_approach(ScenarioKind::Rail, 0.30, 0.24);
    // Stopped on the approach: the chassis front short of the rail's foot.
    assert!(number(&report, "min_clearance_m") > 0.3, "{report}");
}

/// `--preset auto` on steps higher than the step table was first made for: a 0.26 m step
/// (seed 0 of the sweep: 0.127 m/s, friction 0.61), on whose face the step table without its
/// levelling leaves the robot nose up, untouched but stuck. Chosen from the laser, the step
/// table levels the body and climbs it. With the step table's limit at the 0.22 m it had
/// before the levelling, the high-step table is chosen, and climbs it too: its rear climb
/// begins in B, the rear flippers then rejoin the front ones, and the body levels for C and
/// D. A 0.30 m step, above both tables' 0.28 m, is refused before it.
#[test]
fn a_high_step_is_climbed_with_the_table_chosen_from_the_laser() {
    use rosi_cli::live::Preset;
    let base = RunConfig {
        height: Some(0.26),
        ..RunConfig::new(ScenarioKind::Step, ControllerKind::Pfc)
    };
    let varied = sweep::case(&base, 0);
    let failed = report_with_step_table(&varied, |t| t.levelling = None);
    assert_eq!(failed["success"], Value::Bool(false), "{failed}");
    assert!(failed["first_contact_s"].is_null(), "{failed}");
    assert_eq!(states_of(&failed), ["B"], "left nose up: {failed}");
    let chosen = |choosing: Config| {
        let (report, _) = report_of(&RunConfig {
            config: Some(choosing),
            ..varied.clone()
        });
        assert_crossed(&report);
        let tables = report["tables"].as_array().expect("table changes");
        assert!(
            (number(&tables[0]["obstacle"], "height_m") - 0.26).abs() < 0.01,
            "{report}"
        );
        (tables[0]["table"].clone(), report)
    };
    let (table, _) = chosen(Preset::Auto.config());
    assert_eq!(table, "step");
    let mut old_limit = Preset::Auto.config();
    old_limit
        .choice
        .as_mut()
        .expect("auto chooses from the laser")
        .max_step_m = 0.22;
    let (table, report) = chosen(old_limit);
    assert_eq!(table, "high-step", "{report}");
    let timeline = report["timeline"].as_array().expect("a timeline");
    let (b, c) = (number(&timeline[0], "t_s"), number(&timeline[1], "t_s"));
    assert_eq!(
        (&timeline[0]["to"], &timeline[1]["to"]),
        (&Value::from("B"), &Value::from("C"))
    );
    let climbs = report["rear_climbs_s"].as_array().expect("a rear climb");
    assert_eq!(climbs.len(), 1, "{report}");
    let at = climbs[0].as_f64().expect("a time");
    assert!(b < at && at < c, "the climb began in B: {report}");
    refused_on_the_approach(ScenarioKind::Step, 0.30, 0.28);
}

/// The `drop` scenario (a platform's 0.14 m edge across the route; `sim --scenario drop`
/// chooses from the laser by default): the drop is seen on the approach, the body lifted on
/// the flippers before the edge and lowered once past it, the chassis untouched. A fixed table
/// meets the drop only when the nose tips over it, and the chassis lands on the edge (`sim
/// --scenario drop --preset step --sweep 100`: none of 100 crossed; with the laser all 100).
/// A drop deeper than the drop table is made for is refused, the robot stopped before it.
#[test]
fn a_drop_seen_by_the_laser_is_descended_on_the_flippers_untouched() {
    use rosi_cli::live::Preset;
    let base = RunConfig::new(ScenarioKind::Drop, ControllerKind::Pfc);
    let (report, _) = report_of(&base);
    assert_crossed(&report);
    let tables = report["tables"].as_array().expect("table changes");
    assert_eq!(tables[0]["table"], "drop", "{report}");
    assert_eq!(tables[0]["obstacle"]["kind"], "drop", "{report}");
    assert!(
        (number(&tables[0]["obstacle"], "height_m") - 0.14).abs() < 0.01,
        "{report}"
    );
    let timeline = report["timeline"].as_array().expect("a timeline");
    let cause = |i: usize| timeline[i]["cause"].as_str().unwrap_or_default();
    assert_eq!(timeline[0]["to"], "B", "{report}");
    assert!(cause(0).starts_with("drop seen"), "{report}");
    assert_eq!(timeline[2]["to"], "D", "{report}");
    assert!(cause(2).starts_with("past the drop"), "{report}");
    let fixed = RunConfig {
        config: Some(Preset::Step.config()),
        ..base.clone()
    };
    let (report, _) = report_of(&fixed);
    assert_eq!(report["success"], Value::Bool(false), "{report}");
    assert!(report["first_contact_s"].is_number(), "{report}");
    // Deeper than the drop table is made for (0.30 m): refused, stopped before the edge.
    let deep = RunConfig {
        height: Some(0.40),
        ..base
    };
    let (report, _) = report_of(&deep);
    assert_eq!(report["success"], Value::Bool(false), "{report}");
    assert_eq!(report["tables"][0]["table"], "refused", "{report}");
    assert!(
        (number(&report["tables"][0]["obstacle"], "height_m") - 0.40).abs() < 0.01,
        "{report}"
    );
    assert!(report["first_contact_s"].is_null(), "{report}");
    let failures = report["failures"].as_array().expect("failures");
    assert!(
        failures.iter().any(|f| f
            .as_str()
            .is_some_and(|f| f.contains("the drop ahead is") && f.contains("m deep"))),
        "{report}"
    );
}
