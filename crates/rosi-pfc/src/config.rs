//! Typed, validated configuration, loadable from TOML.
//!
//! A file may hold the sections `[pfc]`, `[qp]`, `[sequence]` and `[drive]` ([`Config`]); each section
//! may also be parsed alone. Missing fields take the defaults shown on each field (the thesis'
//! values where it gives them); unknown fields are rejected. Validation errors name the field
//! with its section, e.g. `pfc.alpha`.

use crate::basis::MAX_BASIS;
use crate::compensation::MAX_DEGREE;
use crate::error::ConfigError;
use crate::model::Layout;
use rosi_kinematics::{JointLimits, ModuleId};
use serde::{Deserialize, Serialize};
use std::path::Path;

fn positive(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            format!("must be positive and finite, got {value}"),
        ))
    }
}

fn non_negative(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            format!("must be non-negative and finite, got {value}"),
        ))
    }
}

fn alpha(field: &str, value: f64) -> Result<(), ConfigError> {
    if value > 0.0 && value < 1.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            format!("must lie in (0, 1), got {value}"),
        ))
    }
}

/// Parses `text` as a `T` and checks it with `validate`: each section's `from_toml_str`.
fn parse_validated<T: serde::de::DeserializeOwned>(
    text: &str,
    validate: impl FnOnce(&T) -> Result<(), ConfigError>,
) -> Result<T, ConfigError> {
    let parsed: T = toml::from_str(text)?;
    validate(&parsed)?;
    Ok(parsed)
}

fn read(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// Parameters of the PFC (thesis 4.5, 5.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PfcConfig {
    /// Process layout. Default `single` (the thesis').
    pub layout: Layout,
    /// Sample time dt, s. Default 0.05.
    pub sample_time: f64,
    /// Prediction horizon, s (a whole number of samples). Default 3.0.
    pub horizon: f64,
    /// Number of polynomial basis functions, 1 (step) to 3 (parabola). Default 3.
    pub basis_functions: usize,
    /// Coincidence points, samples after now, strictly increasing, within the horizon.
    /// Default 10 points evenly spread over the horizon (6, 12, ..., 60).
    pub coincidence_points: Vec<usize>,
    /// Default decay factor of the reference trajectory (eq. 4.6), in (0, 1). Default 0.4
    /// (Table 5.1). [`crate::Setpoint`] carries the alpha actually used at each step.
    pub alpha: f64,
    /// Move penalty lambda of eq. 4.7, m^2 per (rad/s)^2. Default 0.
    pub lambda: f64,
    /// Whether the auto-compensation of eq. 4.11-4.13 is applied. Default true.
    pub auto_compensation: bool,
    /// Degree r of the error extrapolation (eq. 4.13), 0 to 2. Default 0.
    pub error_degree: usize,
    /// Saturation of the flipper speed, rad/s (Fig. 4.12). Default 0.24 (thesis 5.3).
    pub max_speed: f64,
    /// Rate limit of the flipper speed, rad/s^2; absent for none. Default none.
    pub rate_limit: Option<f64>,
    /// Whether the joint-workspace guard is applied ([`crate::limits`]). Default true; false
    /// only to study plain clamping.
    pub workspace_guard: bool,
    /// Weight of the pitch error against the lift error in the paired layout, m/rad. Default 0.5.
    pub pitch_weight: f64,
    /// Gauss-Newton passes through the nonlinear prediction per step, 1 to 5. Default 2.
    pub iterations: usize,
}

impl Default for PfcConfig {
    fn default() -> Self {
        Self {
            layout: Layout::Single,
            sample_time: 0.05,
            horizon: 3.0,
            basis_functions: 3,
            coincidence_points: (1..=10).map(|i| 6 * i).collect(),
            alpha: 0.4,
            lambda: 0.0,
            auto_compensation: true,
            error_degree: 0,
            max_speed: 0.24,
            rate_limit: None,
            workspace_guard: true,
            pitch_weight: 0.5,
            iterations: 2,
        }
    }
}

impl PfcConfig {
    /// Parses and validates a `[pfc]` table given as the whole text.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        parse_validated(text, |c: &Self| c.validate("pfc"))
    }

    /// The horizon in samples.
    pub fn horizon_steps(&self) -> usize {
        (self.horizon / self.sample_time).round() as usize
    }

    /// Checks every field; `section` prefixes the field names in errors.
    pub fn validate(&self, section: &str) -> Result<(), ConfigError> {
        let f = |name: &str| format!("{section}.{name}");
        positive(&f("sample_time"), self.sample_time)?;
        positive(&f("horizon"), self.horizon)?;
        let steps = self.horizon / self.sample_time;
        if (steps - steps.round()).abs() > 1e-6 || steps.round() < 1.0 || steps > 10_000.0 {
            return Err(ConfigError::invalid(
                f("horizon"),
                format!("must be 1 to 10000 whole sample times, is {steps} samples"),
            ));
        }
        if !(1..=MAX_BASIS).contains(&self.basis_functions) {
            return Err(ConfigError::invalid(
                f("basis_functions"),
                format!("must be 1 to {MAX_BASIS}, got {}", self.basis_functions),
            ));
        }
        let points = &self.coincidence_points;
        let n = self.horizon_steps();
        if points.len() < self.basis_functions {
            return Err(ConfigError::invalid(
                f("coincidence_points"),
                "needs at least as many points as basis functions",
            ));
        }
        if points.iter().any(|&p| p == 0 || p > n) {
            return Err(ConfigError::invalid(
                f("coincidence_points"),
                format!("every point must lie in 1..={n} (inside the horizon)"),
            ));
        }
        if points.windows(2).any(|w| w[0] >= w[1]) {
            return Err(ConfigError::invalid(
                f("coincidence_points"),
                "must be strictly increasing",
            ));
        }
        alpha(&f("alpha"), self.alpha)?;
        non_negative(&f("lambda"), self.lambda)?;
        if self.error_degree > MAX_DEGREE {
            return Err(ConfigError::invalid(
                f("error_degree"),
                format!("must be 0 to {MAX_DEGREE}, got {}", self.error_degree),
            ));
        }
        positive(&f("max_speed"), self.max_speed)?;
        if let Some(rate) = self.rate_limit {
            positive(&f("rate_limit"), rate)?;
        }
        positive(&f("pitch_weight"), self.pitch_weight)?;
        if !(1..=5).contains(&self.iterations) {
            return Err(ConfigError::invalid(
                f("iterations"),
                format!("must be 1 to 5, got {}", self.iterations),
            ));
        }
        Ok(())
    }
}

/// Parameters of the constrained predictive controller ([`crate::QpController`]). It shares the
/// model, sample time, reference trajectory, compensation and limits of its [`PfcConfig`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QpConfig {
    /// Horizon N, samples. Default 40.
    pub horizon_steps: usize,
    /// Weight of the lift tracking error, 1/m^2. Default 1.0.
    pub lift_weight: f64,
    /// Weight of the pitch tracking error (paired layout), 1/rad^2. Default 0.25.
    pub pitch_weight: f64,
    /// Weight of the input moves `u(i) - u(i-1)`, per (rad/s)^2. Default 1e-4.
    pub move_weight: f64,
    /// Weight of the inputs themselves, per (rad/s)^2 (a small regulariser). Default 1e-7.
    pub speed_weight: f64,
    /// Lowest allowed body pitch relative to the contact plane (paired layout), degrees,
    /// REP 103 (negative is nose up). Default -20.
    pub pitch_min_deg: f64,
    /// Highest allowed body pitch (paired layout), degrees. Default 20.
    pub pitch_max_deg: f64,
    /// Interior-point iteration limit. Default 50.
    pub max_iterations: u32,
}

impl Default for QpConfig {
    fn default() -> Self {
        Self {
            horizon_steps: 40,
            lift_weight: 1.0,
            pitch_weight: 0.25,
            move_weight: 1e-4,
            speed_weight: 1e-7,
            pitch_min_deg: -20.0,
            pitch_max_deg: 20.0,
            max_iterations: 50,
        }
    }
}

impl QpConfig {
    /// Parses and validates a `[qp]` table given as the whole text.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        parse_validated(text, |c: &Self| c.validate("qp"))
    }

    /// Checks every field; `section` prefixes the field names in errors.
    pub fn validate(&self, section: &str) -> Result<(), ConfigError> {
        let f = |name: &str| format!("{section}.{name}");
        if !(1..=1000).contains(&self.horizon_steps) {
            return Err(ConfigError::invalid(
                f("horizon_steps"),
                "must be 1 to 1000",
            ));
        }
        positive(&f("lift_weight"), self.lift_weight)?;
        positive(&f("pitch_weight"), self.pitch_weight)?;
        non_negative(&f("move_weight"), self.move_weight)?;
        positive(&f("speed_weight"), self.speed_weight)?;
        if !(self.pitch_min_deg.is_finite()
            && self.pitch_max_deg.is_finite()
            && self.pitch_min_deg < self.pitch_max_deg
            && self.pitch_max_deg.abs() < 90.0
            && self.pitch_min_deg.abs() < 90.0)
        {
            return Err(ConfigError::invalid(
                f("pitch_min_deg"),
                "pitch bounds must be finite, within (-90, 90) and pitch_min_deg < pitch_max_deg",
            ));
        }
        if self.max_iterations == 0 {
            return Err(ConfigError::invalid(
                f("max_iterations"),
                "must be positive",
            ));
        }
        Ok(())
    }
}

/// The alpha and lift reference of one state of the sequence (Tables 5.2 and 5.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateParams {
    /// Decay factor of the reference trajectory, in (0, 1).
    pub alpha: f64,
    /// Lift reference, m (crate docs, "The controlled output").
    pub lift: f64,
    /// A forward speed limit for this state until the body is lifted (`None`, the thesis'
    /// tables: no limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub creep: Option<Creep>,
}

/// A forward speed limit that holds from the entry into a state until the measured lift first
/// comes within `within` of the state's reference.
///
/// The rail preset's B uses it: at the thesis' 0.24 rad/s flipper saturation the lift rises at
/// most `d cos(theta) 0.24` = 0.108 m/s (0.08 m/s on average from A's to B's reference), so at
/// 0.13 m/s the chassis reaches a 0.18 m rail before the body is high enough above it (the
/// thesis' maximum-height condition). Creeping keeps the flippers' contact with the rail while
/// the body rises, and the sequence of pitch events (nose up on the edge, level on the
/// flippers, nose down past it) stays that of the thesis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Creep {
    /// Forward speed limit, m/s (positive).
    pub speed: f64,
    /// Lift distance from the reference at which the limit ends, m (positive).
    pub within: f64,
}

/// In C (and in B with `in_b`), the rear flippers turned to `angle_deg` once the robot has
/// driven `after_m` since the nose rose at the edge (A to B), the lift law driving the front
/// flippers alone, until C ends (or `for_m` more).
///
/// Some 0.9 m past the edge the rear flippers meet a rail's near corner with the face of
/// their tracks that looks forward and down: at the rail table's lift, the arms at 60-70 deg,
/// it slopes 50-56 deg (the contact normals in simulation). On a grippy rail the tracks climb
/// it and the nose drops (C to D); on an oily one (friction 0.3) they slip, the robot stood
/// there, the encoders counting on, and the latest descent then set the chassis on the rail.
/// The rail preset turns them to 25 deg 1.0 m past the edge, a face shallow enough to climb,
/// the pivots still high enough to carry the chassis over the rail head; where the nose
/// drops first, nothing changes.
///
/// On a step higher than the step table is made for (0.24-0.30 m), the robot is still nose up
/// (B) there: the front on the step, the rear flippers' tips against its face, and it stays
/// so. The high-step preset turns them the same way from B (`in_b`), and the rear climbs onto
/// the step ([`SequenceConfig::high_step`]). On a lower step at low friction the same turn
/// leaves the robot nose up on it (at friction 0.3, 34 of 100 steps of 0.10-0.20 m cleared
/// against 99 with the step table), so the step table has none; and the rail table's climb
/// begins in C only: from B too, the rail table, which negotiates a step where no table was
/// chosen, cleared 100, 100, 79 and 0 of 100 steps at the varied friction and at 0.5, 0.4
/// and 0.3, against 92, 53, 62 and 79 (with `for_m` 0.6 too: 100, 100, 70 and 25).
///
/// From the wheel encoders, as `descend_after_m`; only for an edge the nose rose at (not a
/// drop seen ahead).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RearClimb {
    /// Distance since the nose rose at the edge, m (positive).
    pub after_m: f64,
    /// The rear flippers' angle, degrees, rosi-kinematics convention (positive: tip below the
    /// pivot), within their joint limits (checked by [`Sequence::new`](crate::Sequence::new)).
    pub angle_deg: f64,
    /// Distance beyond `after_m`, m (positive), after which the rear flippers turn back to the
    /// front ones' mean angle and, within
    /// [`REAR_REJOIN_TOLERANCE_DEG`](crate::REAR_REJOIN_TOLERANCE_DEG) of it, follow the
    /// flipper action again. Absent (the rail's): they hold `angle_deg` until C ends, and D
    /// moves all four on. The high-step table needs it: the lift law moves the four flippers
    /// by one input, so the angle between front and rear would stay, the body on the step's
    /// top pitched nose up by it (about 10 deg), and B never level enough for C.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub for_m: Option<f64>,
    /// Whether the climb may begin in B, where the nose is still up (default false: in C
    /// only). Begun in B, it runs on into C.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub in_b: bool,
}

/// In B, once the measured lift first comes within `within` of B's reference, the front and
/// rear flippers turned apart to level the body: each front flipper at `gain` times the pitch
/// (rad/s per rad, REP 103), each rear one at minus that, on top of the lift law's speed.
///
/// With the four flippers at one angle, as the lift law sets them, a robot whose front stands
/// on a step's top and whose rear flippers stand on the floor below is pitched nose up by about
/// the step's height over the distance between the tips (7 deg on a 0.14 m step), and B, which
/// waits for level, cannot end. With a stiff flipper drive (the simulator's servo, its
/// default) it did not: at friction 0.4 no step of the sweep was cleared, the rear flippers'
/// undersides resting on the edge, a belt slope their tracks slip on. The simulator's bare
/// flipper motors (`rosi-cli sim --flipper-drive motor`) gave way under the load instead, the
/// front pair up and the rear pair down, and levelled the robot by accident. Levelling does that on purpose: nose up, the front
/// flippers rise and the rear ones push the rear up, at a differential that leaves the mean
/// angle, and so the lift, to the law. B then ends level as the thesis has it, the rear
/// flippers steeper than the front ones, and C and D keep that difference.
///
/// Only for an edge the nose rose at (not a drop seen ahead), and not while a rear climb turns
/// the rear flippers ([`RearClimb`]). A flipper within
/// [`LEVELLING_LIMIT_MARGIN_DEG`](crate::LEVELLING_LIMIT_MARGIN_DEG) of a joint limit is not
/// pushed further toward it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Levelling {
    /// Flipper speed per pitch, rad/s per rad (1/s, positive).
    pub gain: f64,
    /// Lift distance from B's reference within which levelling begins, m (positive).
    pub within: f64,
}

/// The per-state parameters of states A to D.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateTable {
    /// A: approach, flippers raised just above the obstacle edge.
    #[serde(rename = "A")]
    pub a: StateParams,
    /// B: nose lifted by the edge, flippers press down to lift the body.
    #[serde(rename = "B")]
    pub b: StateParams,
    /// C: level on the flippers, keep the body lifted while driving over.
    #[serde(rename = "C")]
    pub c: StateParams,
    /// D: nose down past the edge, raise the flippers.
    #[serde(rename = "D")]
    pub d: StateParams,
}

/// Parameters of the obstacle negotiation sequence (Table 4.1, 5.2-5.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SequenceConfig {
    /// Control period, s; data older than `stale_periods` periods is stale. Default 0.05.
    #[serde(default = "default_period")]
    pub control_period: f64,
    /// Age, in control periods, beyond which input data is stale. Default 3.
    #[serde(default = "default_stale")]
    pub stale_periods: f64,
    /// theta_pt: body pitch above which the nose is down past the edge (state D), degrees, REP 103
    /// (positive nose down). Must be positive.
    pub positive_threshold_deg: f64,
    /// theta_nt: body pitch below which the nose is lifted by the edge (state B), degrees, REP 103
    /// (negative nose up). Must be negative.
    pub negative_threshold_deg: f64,
    /// Hysteresis, degrees: "level" means strictly inside the thresholds shrunk by this much.
    /// Default 1.0.
    #[serde(default = "default_hysteresis")]
    pub hysteresis_deg: f64,
    /// Time a transition condition must hold without interruption before the state changes, s.
    /// Default 0.2.
    #[serde(default = "default_debounce")]
    pub debounce: f64,
    /// Flipper angle separating "flippers up" (below) from "flippers down" (above), degrees, in
    /// the rosi-kinematics convention: the thesis' `theta_f = pi/2` (arm horizontal) is 0 here.
    /// Default 0.
    #[serde(default)]
    pub flipper_down_angle_deg: f64,
    /// How far past a joint limit a measured flipper angle may read before the sequence
    /// faults, degrees. A flipper resting on its limit is normal; its encoder (and a simulated
    /// joint) reads a little either side of it. Default 1.0.
    #[serde(default = "default_limit_tolerance")]
    pub limit_tolerance_deg: f64,
    /// Distance the robot must have driven since the nose rose at the edge (A to B) before C
    /// may go to D, m; `None` (the thesis): no such condition. Crossing a bump such as a rail
    /// raises two nose-down events: the front flippers dropping past it, then the rear
    /// flippers climbing it. Only the second means the body is past; lowering at the first
    /// sets the chassis on the rail. The distance comes from the wheel encoders
    /// ([`SequenceInput::travelled`](crate::SequenceInput::travelled)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub descend_after_m: Option<f64>,
    /// Distance since the nose rose at the edge (A to B) after which C goes to D whatever the
    /// pitch, m; `None` (the thesis): C waits for the nose to drop. Some 0.85-0.9 m after the
    /// first touch the rear flippers meet the edge; the nose drops as they climb it, unless
    /// their tracks slip on it (low friction, a high edge), which holds the robot there, the
    /// encoders counting on. Raising the flippers then sets the rear wheels on the edge, which
    /// they climb. Not less than `descend_after_m`. From the wheel encoders, as that one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub descend_at_latest_m: Option<f64>,
    /// The rear flippers turned to a shallower angle in C (or B) once the robot has driven
    /// that far past the edge ([`RearClimb`]); `None` (the thesis): the lift law drives all
    /// four.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rear_climb: Option<RearClimb>,
    /// The front and rear flippers turned apart in B to level the body once it is lifted
    /// ([`Levelling`]); `None` (the thesis): the lift law drives all four alike.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub levelling: Option<Levelling>,
    /// Per-state alpha and lift reference.
    pub states: StateTable,
}

fn default_limit_tolerance() -> f64 {
    1.0
}
fn default_period() -> f64 {
    0.05
}
fn default_stale() -> f64 {
    3.0
}
fn default_hysteresis() -> f64 {
    1.0
}
fn default_debounce() -> f64 {
    0.2
}

/// The thesis' step preset (Tables 5.2, 5.3 sim), TOML.
pub const STEP_PRESET: &str = include_str!("../presets/step.toml");
/// The thesis' rail preset (Tables 5.4, 5.5 sim), TOML.
pub const RAIL_PRESET: &str = include_str!("../presets/rail.toml");
/// The drop preset (beyond the thesis: a step down seen ahead by the laser), TOML.
pub const DROP_PRESET: &str = include_str!("../presets/drop.toml");
/// The high-step preset (beyond the thesis: a step higher than the step preset is made for),
/// TOML.
pub const HIGH_STEP_PRESET: &str = include_str!("../presets/high_step.toml");

impl SequenceConfig {
    /// Parses and validates a sequence table given as the whole text.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        parse_validated(text, |c: &Self| c.validate("sequence"))
    }

    /// Reads and validates a sequence file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        Self::from_toml_str(&read(path.as_ref())?)
    }

    /// The thesis' step task (0.14 m step), lift references mapped per the crate docs.
    pub fn thesis_step() -> Self {
        Self::preset(STEP_PRESET)
    }

    /// The thesis' rail task (AS68 rail, 0.18 m), lift references mapped per the crate docs.
    pub fn thesis_rail() -> Self {
        Self::preset(RAIL_PRESET)
    }

    /// A step higher than the step task was made for (beyond the thesis; 0.22-0.28 m): the
    /// step table with the rail's rear climb ([`RearClimb`]) begun in B, which turns the rear
    /// flippers, left against the step's face while the nose is still up, so that the rear
    /// climbs it, and then turns them back to the front ones. Without levelling
    /// ([`Levelling`]). The step table's levelling, since, climbs these steps as well at the
    /// varied friction and better at low friction, and `--preset auto` no longer chooses
    /// this table by default ([`ChoiceConfig::max_step_m`]).
    pub fn high_step() -> Self {
        Self::preset(HIGH_STEP_PRESET)
    }

    /// A drop seen ahead by the laser (beyond the thesis): the step table's lifts, with the
    /// descent `descend_after_m` past the edge (for [`Sequence::expect_drop`]).
    ///
    /// [`Sequence::expect_drop`]: crate::Sequence::expect_drop
    pub fn drop_table() -> Self {
        Self::preset(DROP_PRESET)
    }

    fn preset(text: &str) -> Self {
        // The presets are compiled in and covered by tests; a failure here is a build defect.
        #[allow(clippy::expect_used)]
        Self::from_toml_str(text).expect("shipped sequence preset is valid")
    }

    /// Checks every field; `section` prefixes the field names in errors.
    pub fn validate(&self, section: &str) -> Result<(), ConfigError> {
        let f = |name: &str| format!("{section}.{name}");
        positive(&f("control_period"), self.control_period)?;
        positive(&f("stale_periods"), self.stale_periods)?;
        positive(&f("positive_threshold_deg"), self.positive_threshold_deg)?;
        positive(&f("negative_threshold_deg"), -self.negative_threshold_deg).map_err(|_| {
            ConfigError::invalid(
                f("negative_threshold_deg"),
                format!(
                    "must be negative and finite, got {}",
                    self.negative_threshold_deg
                ),
            )
        })?;
        // A pitch beyond 90 deg is no pitch the body can have: such a threshold is never met,
        // and the sequence would stay in A (a unit slip, radians for degrees, is the likelier
        // cause of one).
        for (name, magnitude) in [
            ("positive_threshold_deg", self.positive_threshold_deg),
            ("negative_threshold_deg", -self.negative_threshold_deg),
        ] {
            if magnitude >= 90.0 {
                return Err(ConfigError::invalid(
                    f(name),
                    format!("must lie within 90 deg of level, got {magnitude} deg away"),
                ));
            }
        }
        non_negative(&f("hysteresis_deg"), self.hysteresis_deg)?;
        if self.hysteresis_deg
            >= self
                .positive_threshold_deg
                .min(-self.negative_threshold_deg)
        {
            return Err(ConfigError::invalid(
                f("hysteresis_deg"),
                "must be smaller than both thresholds' magnitudes",
            ));
        }
        non_negative(&f("debounce"), self.debounce)?;
        non_negative(&f("limit_tolerance_deg"), self.limit_tolerance_deg)?;
        if let Some(d) = self.descend_after_m {
            positive(&f("descend_after_m"), d)?;
        }
        if let Some(latest) = self.descend_at_latest_m {
            positive(&f("descend_at_latest_m"), latest)?;
            if let Some(after) = self.descend_after_m.filter(|&after| latest < after) {
                return Err(ConfigError::invalid(
                    f("descend_at_latest_m"),
                    format!("must not be less than descend_after_m ({after}), got {latest}"),
                ));
            }
        }
        if let Some(climb) = self.rear_climb {
            positive(&f("rear_climb.after_m"), climb.after_m)?;
            if let Some(for_m) = climb.for_m {
                positive(&f("rear_climb.for_m"), for_m)?;
            }
            if !(climb.angle_deg.is_finite() && climb.angle_deg.abs() < 90.0) {
                return Err(ConfigError::invalid(
                    f("rear_climb.angle_deg"),
                    format!("must lie in (-90, 90), got {}", climb.angle_deg),
                ));
            }
        }
        if let Some(l) = self.levelling {
            positive(&f("levelling.gain"), l.gain)?;
            positive(&f("levelling.within"), l.within)?;
        }
        if !(self.flipper_down_angle_deg.is_finite() && self.flipper_down_angle_deg.abs() < 90.0) {
            return Err(ConfigError::invalid(
                f("flipper_down_angle_deg"),
                "must lie in (-90, 90)",
            ));
        }
        let s = &self.states;
        for (name, p) in [("A", s.a), ("B", s.b), ("C", s.c), ("D", s.d)] {
            alpha(&f(&format!("states.{name}.alpha")), p.alpha)?;
            positive(&f(&format!("states.{name}.lift")), p.lift)?;
            if let Some(c) = p.creep {
                positive(&f(&format!("states.{name}.creep.speed")), c.speed)?;
                positive(&f(&format!("states.{name}.creep.within")), c.within)?;
            }
        }
        Ok(())
    }

    /// [`SequenceConfig::validate`], and the rear climb's angle within the rear flippers'
    /// `limits` (module order, e.g. `FlipperKinematics::limits()`).
    pub fn validate_with_limits(
        &self,
        section: &str,
        limits: &[JointLimits; 4],
    ) -> Result<(), ConfigError> {
        self.validate(section)?;
        self.rear_climb_within(section, limits)
    }

    /// Whether the rear climb's angle, if any, lies within the rear flippers' `limits`.
    fn rear_climb_within(
        &self,
        section: &str,
        limits: &[JointLimits; 4],
    ) -> Result<(), ConfigError> {
        let Some(climb) = self.rear_climb else {
            return Ok(());
        };
        let angle = climb.angle_deg.to_radians();
        for m in [ModuleId::RearRight, ModuleId::RearLeft] {
            let l = &limits[m.index()];
            if angle < l.lower || angle > l.upper {
                return Err(ConfigError::invalid(
                    format!("{section}.rear_climb.angle_deg"),
                    format!(
                        "{} deg is outside the {m:?} flipper's joint limits ({:.1}, {:.1}) deg",
                        climb.angle_deg,
                        l.lower.to_degrees(),
                        l.upper.to_degrees()
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Traction parameters of the controller (`[drive]`), beyond the thesis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DriveConfig {
    /// Tip feedforward on the tracks: while a flipper raises with its tip below its pivot, its
    /// module's track runs faster (front) or slower (rear) by the tip's forward speed relative
    /// to the body (the x row of the contact Jacobian, thesis eq. 3.13, times the commanded
    /// flipper rate), so a tip on the ground rolls instead of dragging the body back. Without
    /// it, lowering the body past a rail (state D) pulls the robot back at up to
    /// `lift rate x tan(theta)`. A lowering flipper gets none: its tip is then usually on the
    /// obstacle's edge, not on the ground the correction assumes; nor do the rear flippers in
    /// a rear climb ([`crate::Decision::rear_climbing`]), which turn with a face on the edge.
    /// Default on.
    pub raising_tip_feedforward: bool,
}

impl Default for DriveConfig {
    fn default() -> Self {
        Self {
            raising_tip_feedforward: true,
        }
    }
}

/// Choosing the sequence table from the obstacle ahead (beyond the thesis, whose future work it
/// is; [`crate::choice`]): while in state A, sightings of the laser profile of an obstacle
/// `within_m` to `beyond_m` ahead vote for the step, the rail or the drop table, and `agree`
/// sightings of one kind in a row, with none of another between them, switch the sequence to
/// that kind's table, or refuse the obstacle if their mean height (a drop's depth) is above
/// what that table is made for (`max_step_m`, `max_rail_m`, `max_drop_m`). A step above
/// `max_step_m` gets the high-step table, up to `max_high_step_m`. Until then, and again once
/// the robot is past the obstacle (D to A), the sequence runs [`Config::sequence`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChoiceConfig {
    /// A sighting counts only when the obstacle's near edge is at most this far ahead of the
    /// base_link origin, m. Default 2.0: a rail's head then gets several returns (farther,
    /// one to three), and at 0.13 m/s the robot takes 10 s from there to the edge.
    #[serde(default = "default_within")]
    pub within_m: f64,
    /// ... and at least this far ahead, m. Default 0.7: nearer, the raised front flippers
    /// rest on the obstacle and tilt the laser.
    #[serde(default = "default_beyond")]
    pub beyond_m: f64,
    /// Sightings of one kind in a row that decide. Default 5 (half a second of a 10 Hz laser).
    #[serde(default = "default_agree")]
    pub agree: u32,
    /// The highest step the step table is made for, m: a step the sightings put higher gets
    /// the high-step table up to `max_high_step_m`, and is refused (the robot stops before
    /// it) above. Default 0.28 (since 2026-12-24, session 32), as `max_high_step_m`, so that
    /// no step gets the high-step table: with its levelling ([`Levelling`]) the step table
    /// clears more. `rosi-cli sim --scenario step --height H --sweep 40`: 0.24, 0.26, 0.28
    /// and 0.30 m 40 of 40 each with either flipper drive, the chassis at the least 3.5, 3.5,
    /// 3.2 and 2.4 cm from the step (the high-step table 40, 40, 40 and 39; 3.6, 3.6 and
    /// 3.8 cm at 0.24-0.28 m), and at friction 0.4 0.24 m 40 (the high-step table none);
    /// `--sweep 20` at 0.31, 0.32 and 0.34 m 20, 16 and 16, the rule below giving 0.34 m.
    /// Before the levelling it was 0.22, and `max_rail_m` 0.24: with
    /// `rosi-cli sim --sweep 20 --height H` (speed, friction and IMU varied; 2026-12-18,
    /// session 14) each table clears 20 of 20 there, the chassis at the least 3.5 cm (step)
    /// and 2.0 cm (rail) from the obstacle. Steps: 0.20 m 20 (2.9 cm), 0.22 m 20 (3.5 cm),
    /// 0.23 m 18, 0.24 m 16, 0.25 m 13, 0.26 m 9 of 20, every failure left on the edge.
    /// Rails: 0.20 m 3.3 cm, 0.22 m 2.9 cm, 0.24 m 2.0 cm, 0.26 m 1.1 cm, 0.28 m 0.06 cm (20
    /// of 20 each), 0.29 m none (the chassis on the rail). The limits were set when the
    /// simulator still counted a contact it predicted within 2 cm as a touch, by the highest
    /// height that cleared at least 15 of 20 without one; that rule would now give 0.24 m and
    /// 0.28 m, and they are kept for the margin. An obstacle at the limit itself is refused
    /// when the measured mean comes out above it (`--preset auto --height 0.24 --sweep 20`:
    /// 4 of 20 rails refused, the other 16 cleared; at 0.25 m and 0.28 m every one refused,
    /// none touched).
    #[serde(default = "default_max_step")]
    pub max_step_m: f64,
    /// The highest step the high-step table is made for, m: a step above `max_step_m` and
    /// at most this high gets that table ([`SequenceConfig::high_step`]), a higher one is
    /// refused. Default 0.28, by the rule of `max_step_m` kept with its margin (with the
    /// default `max_step_m`, also 0.28, the high-step table is chosen for no step): with
    /// `rosi-cli sim --scenario step --sweep 20 --height H` and the high-step table
    /// (2026-12-24, session 29), 0.24-0.30 m 20 of 20, the chassis at the least 3.3 cm from
    /// the step (3.9 cm at 0.28 m), 0.31 m 19, 0.32 m 17, 0.34 m 15; over 40 runs 0.28 m 40
    /// and 0.30 m 39. Those frictions are 0.6-1.0; at 0.5 the table clears 0.22-0.26 m (40 of
    /// 40 each) and no 0.28 m step, at 0.4 no step above 0.22 m, every failure left on the
    /// edge (as the step table's on these heights).
    #[serde(default = "default_max_high_step")]
    pub max_high_step_m: f64,
    /// The highest rail the rail table is made for, m (default 0.24; see `max_step_m`).
    #[serde(default = "default_max_rail")]
    pub max_rail_m: f64,
    /// The deepest drop the drop table is made for, m. Default 0.30, by the rule of
    /// `max_step_m` (`rosi-cli sim --scenario drop --sweep 20 --height H` with this limit
    /// lifted): 0.20-0.34 m 20 of 20, the least clearance between the chassis and the
    /// platform's edge 3.7 cm at 0.28 m, 2.8 cm at 0.30 m, 1.7 cm at 0.32 m and 0.5 cm at
    /// 0.34 m (shallower, the 4.9 cm of the chassis above the platform on its wheels). With
    /// the old contact test (see `max_step_m`) 0.32 m had cleared 19 and 0.34 m none.
    #[serde(default = "default_max_drop")]
    pub max_drop_m: f64,
    /// The table for a step up (the step preset if absent).
    #[serde(default = "SequenceConfig::thesis_step")]
    pub step: SequenceConfig,
    /// The table for a step up higher than `max_step_m` (the high-step preset if absent).
    #[serde(default = "SequenceConfig::high_step")]
    pub high_step: SequenceConfig,
    /// The table for a bump such as a rail (the rail preset if absent).
    #[serde(default = "SequenceConfig::thesis_rail")]
    pub rail: SequenceConfig,
    /// The table for a drop (the drop preset if absent): on choosing it the body is lifted
    /// before the edge ([`Sequence::expect_drop`]); its `descend_after_m` must be set.
    ///
    /// [`Sequence::expect_drop`]: crate::Sequence::expect_drop
    #[serde(default = "SequenceConfig::drop_table")]
    pub drop: SequenceConfig,
}

fn default_within() -> f64 {
    2.0
}
fn default_beyond() -> f64 {
    0.7
}
fn default_agree() -> u32 {
    5
}
fn default_max_step() -> f64 {
    0.28
}
fn default_max_high_step() -> f64 {
    0.28
}
fn default_max_rail() -> f64 {
    0.24
}
fn default_max_drop() -> f64 {
    0.3
}

impl Default for ChoiceConfig {
    fn default() -> Self {
        Self {
            within_m: default_within(),
            beyond_m: default_beyond(),
            agree: default_agree(),
            max_step_m: default_max_step(),
            max_high_step_m: default_max_high_step(),
            max_rail_m: default_max_rail(),
            max_drop_m: default_max_drop(),
            step: SequenceConfig::thesis_step(),
            high_step: SequenceConfig::high_step(),
            rail: SequenceConfig::thesis_rail(),
            drop: SequenceConfig::drop_table(),
        }
    }
}

impl ChoiceConfig {
    /// Checks every field; `section` prefixes the field names in errors.
    pub fn validate(&self, section: &str) -> Result<(), ConfigError> {
        let f = |name: &str| format!("{section}.{name}");
        positive(&f("within_m"), self.within_m)?;
        non_negative(&f("beyond_m"), self.beyond_m)?;
        if self.beyond_m >= self.within_m {
            return Err(ConfigError::invalid(
                f("beyond_m"),
                format!(
                    "must be below within_m ({}), got {}",
                    self.within_m, self.beyond_m
                ),
            ));
        }
        if self.agree == 0 {
            return Err(ConfigError::invalid(f("agree"), "must be at least 1"));
        }
        positive(&f("max_step_m"), self.max_step_m)?;
        positive(&f("max_high_step_m"), self.max_high_step_m)?;
        if self.max_high_step_m < self.max_step_m {
            return Err(ConfigError::invalid(
                f("max_high_step_m"),
                format!(
                    "must be at least max_step_m ({}; equal: no high steps), got {}",
                    self.max_step_m, self.max_high_step_m
                ),
            ));
        }
        positive(&f("max_rail_m"), self.max_rail_m)?;
        positive(&f("max_drop_m"), self.max_drop_m)?;
        for (name, table) in self.tables() {
            table.validate(&f(name))?;
        }
        if self.drop.descend_after_m.is_none() {
            return Err(ConfigError::invalid(
                f("drop.descend_after_m"),
                "must be set: the descent of a drop starts that far past its edge",
            ));
        }
        Ok(())
    }

    /// [`ChoiceConfig::validate`], and each table's rear climb within the rear flippers'
    /// `limits` (module order), as [`SequenceConfig::validate_with_limits`]: a table the
    /// sequence is retuned to mid-run must not fail then.
    pub fn validate_with_limits(
        &self,
        section: &str,
        limits: &[JointLimits; 4],
    ) -> Result<(), ConfigError> {
        self.validate(section)?;
        for (name, table) in self.tables() {
            table.rear_climb_within(&format!("{section}.{name}"), limits)?;
        }
        Ok(())
    }

    /// The tables with their field names.
    fn tables(&self) -> [(&'static str, &SequenceConfig); 4] {
        [
            ("step", &self.step),
            ("high_step", &self.high_step),
            ("rail", &self.rail),
            ("drop", &self.drop),
        ]
    }
}

/// A whole controller configuration file: `[pfc]`, `[qp]`, `[sequence]` and `[drive]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// PFC parameters (defaults if absent).
    #[serde(default)]
    pub pfc: PfcConfig,
    /// Constrained controller parameters (defaults if absent).
    #[serde(default)]
    pub qp: QpConfig,
    /// Sequence parameters (the step preset if absent).
    #[serde(default = "SequenceConfig::thesis_step")]
    pub sequence: SequenceConfig,
    /// Traction parameters (defaults if absent).
    #[serde(default)]
    pub drive: DriveConfig,
    /// Choose the sequence table from the obstacle ahead (`[choice]`; `None`, the default:
    /// `sequence` throughout).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub choice: Option<ChoiceConfig>,
}

impl Config {
    /// The default parameters with the sequence table `sequence`.
    pub fn with_sequence(sequence: SequenceConfig) -> Self {
        Self {
            pfc: PfcConfig::default(),
            qp: QpConfig::default(),
            sequence,
            drive: DriveConfig::default(),
            choice: None,
        }
    }

    /// The default parameters choosing the table from the obstacle ahead
    /// ([`ChoiceConfig::default`]), with the rail table until a choice. Each table is worse
    /// on the other's obstacle (`rosi-cli sim --sweep 100`, heights 0.10-0.20 m): the rail
    /// table clears 92 of 100 steps (where the step table clears 100; the failures high steps
    /// at low friction, left on the edge), the step table 99 of 100 rails (the rail table 100;
    /// the failure the chassis lowered onto the rail). Left on the edge is the safer failure.
    pub fn choosing() -> Self {
        Self {
            choice: Some(ChoiceConfig::default()),
            ..Self::with_sequence(SequenceConfig::thesis_rail())
        }
    }

    /// Parses and validates a whole configuration.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        parse_validated(text, |c: &Self| {
            c.pfc.validate("pfc")?;
            c.qp.validate("qp")?;
            c.sequence.validate("sequence")?;
            c.choice
                .as_ref()
                .map_or(Ok(()), |choice| choice.validate("choice"))
        })
    }

    /// Reads and validates a configuration file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        Self::from_toml_str(&read(path.as_ref())?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(e: ConfigError) -> String {
        match e {
            ConfigError::Invalid { field, .. } => field,
            other => panic!("expected an invalid field, got {other}"),
        }
    }

    #[test]
    fn defaults_are_valid_and_match_the_thesis() {
        let c = PfcConfig::default();
        c.validate("pfc").unwrap();
        assert_eq!(c.horizon_steps(), 60);
        assert_eq!(c.coincidence_points.len(), 10);
        QpConfig::default().validate("qp").unwrap();
    }

    #[test]
    fn invalid_values_name_their_field() {
        let cases = [
            ("alpha = 1.0", "pfc.alpha"),
            ("alpha = 0.0", "pfc.alpha"),
            ("coincidence_points = [10, 70]", "pfc.coincidence_points"),
            (
                "coincidence_points = [10, 10, 20]",
                "pfc.coincidence_points",
            ),
            ("basis_functions = 4", "pfc.basis_functions"),
            ("max_speed = -0.1", "pfc.max_speed"),
            ("rate_limit = 0.0", "pfc.rate_limit"),
            ("horizon = 3.01", "pfc.horizon"),
            ("error_degree = 3", "pfc.error_degree"),
        ];
        for (text, field) in cases {
            assert_eq!(
                field_of(PfcConfig::from_toml_str(text).unwrap_err()),
                field,
                "{text}"
            );
        }
        let e = QpConfig::from_toml_str("pitch_min_deg = 5.0\npitch_max_deg = 1.0").unwrap_err();
        assert_eq!(field_of(e), "qp.pitch_min_deg");
        let mut s = SequenceConfig::thesis_step();
        s.states.c.alpha = 1.5;
        assert_eq!(
            field_of(s.validate("sequence").unwrap_err()),
            "sequence.states.C.alpha"
        );
        s = SequenceConfig::thesis_step();
        s.negative_threshold_deg = 2.0;
        assert_eq!(
            field_of(s.validate("sequence").unwrap_err()),
            "sequence.negative_threshold_deg"
        );
        for (positive, negative, field) in [
            (90.0, -3.0, "sequence.positive_threshold_deg"),
            (3.0, -1e19, "sequence.negative_threshold_deg"),
        ] {
            s = SequenceConfig::thesis_step();
            (s.positive_threshold_deg, s.negative_threshold_deg) = (positive, negative);
            assert_eq!(field_of(s.validate("sequence").unwrap_err()), field);
        }
    }

    #[test]
    fn unknown_and_mistyped_keys_are_parse_errors_naming_the_key() {
        let e = PfcConfig::from_toml_str("alpah = 0.5").unwrap_err();
        assert!(matches!(e, ConfigError::Parse(_)));
        assert!(e.to_string().contains("alpah"), "{e}");
        let e = PfcConfig::from_toml_str("layout = \"triple\"").unwrap_err();
        assert!(e.to_string().contains("layout"), "{e}");
    }

    #[test]
    fn a_whole_file_parses() {
        let text = format!(
            "[pfc]\nlayout = \"paired\"\nalpha = 0.6\nrate_limit = 1.0\n[qp]\nhorizon_steps = 30\n[sequence]\n{}",
            RAIL_PRESET
        );
        let c = Config::from_toml_str(&text).unwrap();
        assert_eq!(c.pfc.layout, Layout::Paired);
        assert_eq!(c.qp.horizon_steps, 30);
        assert_eq!(c.sequence, SequenceConfig::thesis_rail());
        assert!(matches!(
            Config::from_file("/nonexistent/rosi.toml"),
            Err(ConfigError::Read { .. })
        ));
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("presets");
        assert_eq!(
            SequenceConfig::from_file(dir.join("step.toml")).unwrap(),
            SequenceConfig::thesis_step()
        );
    }

    #[test]
    fn a_choice_section_parses_with_defaults_round_trips_and_is_checked() {
        let c = Config::from_toml_str(
            "[choice]
within_m = 1.5
",
        )
        .unwrap();
        let choice = c.choice.clone().unwrap();
        assert_eq!(choice.within_m, 1.5);
        assert_eq!(choice.agree, 5);
        assert_eq!(choice.step, SequenceConfig::thesis_step());
        assert_eq!(choice.rail, SequenceConfig::thesis_rail());
        // A recorded configuration is read back exactly, and none is written without one.
        for config in [Config::choosing(), c] {
            let text = toml::to_string(&config).unwrap();
            assert_eq!(Config::from_toml_str(&text).unwrap(), config);
        }
        let plain = toml::to_string(&Config::with_sequence(SequenceConfig::thesis_rail())).unwrap();
        assert!(!plain.contains("choice"), "{plain}");
        // Its fields and tables are validated with the rest.
        for (text, field) in [
            (
                "[choice]
beyond_m = 3.0
",
                "choice.beyond_m",
            ),
            (
                "[choice.step]
positive_threshold_deg = 3.0
negative_threshold_deg = 1.0
states.A = { alpha = 0.5, lift = 0.25 }
states.B = { alpha = 0.5, lift = 0.25 }
states.C = { alpha = 0.5, lift = 0.25 }
states.D = { alpha = 0.5, lift = 0.25 }
",
                "choice.step.negative_threshold_deg",
            ),
        ] {
            assert_eq!(field_of(Config::from_toml_str(text).unwrap_err()), field);
        }
        assert!(matches!(
            Config::from_toml_str(
                "[choice]
agreed = 3
"
            ),
            Err(ConfigError::Parse(_))
        ));
    }
}
