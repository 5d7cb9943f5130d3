//! Choosing the sequence table from the obstacle ahead (the thesis' future work, ch. 6): the
//! laser profile of the obstacle (rosi-odom's `profile`) votes, while the robot approaches in
//! state A, for the step table, the rail table or the drop table ([`ChoiceConfig`]).
//!
//! When the sightings agree on a kind, the mean height (a drop's depth) they measured is
//! checked against what that kind's table is made for (`max_step_m`, `max_rail_m`,
//! `max_drop_m`; a step above `max_step_m` is a high step, for the high-step table up to
//! `max_high_step_m`): above it the obstacle is refused ([`TableChange::Refused`]), and the caller
//! stops the robot before it (the controller of `rosi-cli` latches the sequence's Fault with
//! [`FaultCause::ObstacleTooHigh`](crate::FaultCause::ObstacleTooHigh)). A drop chosen is
//! also where the sequence must start: the caller then calls
//! [`Sequence::expect_drop`](crate::Sequence::expect_drop) with the sighting's distance, as
//! the pitch tells of a drop only once the front is over it.
//!
//! The choice is made once per obstacle and holds while the sequence negotiates it (B, C, D);
//! when the sequence is back in A after D (past the obstacle) or after a reset from Fault, the
//! default table is in force again and the next obstacle is chosen afresh. A sighting of
//! another kind restarts the count; sightings outside the distance window, and profiles of
//! none of the kinds (a rise whose far side is hidden, flat floor), are not counted and do
//! not restart it. If no choice is made before the nose rises at the edge, the default table
//! negotiates the obstacle.
//!
//! ```
//! use rosi_pfc::{ChoiceConfig, ObstacleClass, SequenceConfig, State, TableChoice, TableChange};
//!
//! let mut choice = TableChoice::new(SequenceConfig::thesis_rail(), ChoiceConfig::default())?;
//! let step = rosi_pfc::Sighting { class: ObstacleClass::Step, distance: 1.5, height: 0.14 };
//! for _ in 0..4 {
//!     assert_eq!(choice.update(State::A, Some(step)), None);
//! }
//! assert_eq!(choice.update(State::A, Some(step)), Some(TableChange::Chose(step)));
//! assert_eq!(choice.table(), &SequenceConfig::thesis_step());
//! # Ok::<(), rosi_pfc::ConfigError>(())
//! ```

use crate::config::{ChoiceConfig, SequenceConfig};
use crate::error::ConfigError;
use crate::sequence::State;
use serde::Serialize;

/// The kinds of obstacle the choice tells apart, each with its table (serialised as its
/// [`ObstacleClass::name`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObstacleClass {
    /// The terrain rises and stays up.
    Step,
    /// A step higher than the step table is made for ([`ChoiceConfig::max_step_m`]), for the
    /// high-step table: a sighting is a [`ObstacleClass::Step`], and the agreeing sightings'
    /// mean height makes the choice this.
    HighStep,
    /// The terrain rises and comes back down within a short width (a rail).
    Rail,
    /// The terrain drops and stays down (a step down, the edge of a platform).
    Drop,
}

impl ObstacleClass {
    /// The name used in logs and reports.
    pub fn name(self) -> &'static str {
        match self {
            ObstacleClass::Step => "step",
            ObstacleClass::HighStep => "high-step",
            ObstacleClass::Rail => "rail",
            ObstacleClass::Drop => "drop",
        }
    }
}

/// One sighting of an obstacle in a laser profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sighting {
    /// What it looks like.
    pub class: ObstacleClass,
    /// Distance along the floor from below the base_link origin to its near edge, m.
    pub distance: f64,
    /// Height of its top above the floor, m; for a drop, the depth of the lower floor below
    /// it (positive).
    pub height: f64,
}

/// A change of the table in force, returned by [`TableChoice::update`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TableChange {
    /// The sightings agreed: this kind's table is in force (the deciding sighting).
    Chose(Sighting),
    /// The obstacle is behind (or the sequence was reset): the default table is in force.
    Released,
    /// The sightings agreed on a kind whose table is not made for their height: stop. The
    /// default table stays in force.
    Refused {
        /// The deciding sighting, with the mean height of the agreeing ones.
        sighting: Sighting,
        /// The highest obstacle of that kind the table is made for, m.
        limit: f64,
    },
}

/// Where the choice is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// In A, no choice yet: the current run of agreeing sightings, their count and the sum
    /// of their heights (m).
    Looking(Option<(ObstacleClass, u32, f64)>),
    /// In A, chosen.
    Chosen(ObstacleClass),
    /// In A, the obstacle ahead refused.
    Refused,
    /// Negotiating the obstacle (not in A): whether a kind's table is in force.
    Negotiating(Option<ObstacleClass>),
}

/// The table choice of one run. Call [`TableChoice::update`] every control period with the
/// sequence's state and the sighting of a new laser scan, if there is one. Apply a returned
/// `Chose` or `Released` with `Sequence::retune(choice.table().clone())`, and after a `Chose`
/// of a drop call `Sequence::expect_drop`; on `Refused` stop the robot (`Sequence::halt` with
/// `FaultCause::ObstacleTooHigh`).
#[derive(Debug, Clone)]
pub struct TableChoice {
    default: SequenceConfig,
    config: ChoiceConfig,
    phase: Phase,
}

impl TableChoice {
    /// A choice starting on `default`, with the parameters and tables of `config`.
    pub fn new(default: SequenceConfig, config: ChoiceConfig) -> Result<Self, ConfigError> {
        default.validate("sequence")?;
        config.validate("choice")?;
        Ok(Self {
            default,
            config,
            phase: Phase::Looking(None),
        })
    }

    /// The kind whose table is in force (`None`: the default table).
    pub fn chosen(&self) -> Option<ObstacleClass> {
        match self.phase {
            Phase::Looking(_) | Phase::Refused => None,
            Phase::Chosen(class) => Some(class),
            Phase::Negotiating(class) => class,
        }
    }

    /// The table in force.
    pub fn table(&self) -> &SequenceConfig {
        match self.chosen() {
            None => &self.default,
            Some(ObstacleClass::Step) => &self.config.step,
            Some(ObstacleClass::HighStep) => &self.config.high_step,
            Some(ObstacleClass::Rail) => &self.config.rail,
            Some(ObstacleClass::Drop) => &self.config.drop,
        }
    }

    /// One control period in sequence state `state`, with the sighting of a new scan (`None`:
    /// no new scan, or no obstacle of either kind in it). Returns the change of table, if any.
    pub fn update(&mut self, state: State, sighting: Option<Sighting>) -> Option<TableChange> {
        if state != State::A {
            self.phase = Phase::Negotiating(self.chosen());
            return None;
        }
        if let Phase::Negotiating(chosen) = self.phase {
            self.phase = Phase::Looking(None);
            if chosen.is_some() {
                // One change per period: this period's sighting is not counted.
                return Some(TableChange::Released);
            }
        }
        // Chosen or refused: nothing changes until the sequence leaves A.
        let Phase::Looking(run) = self.phase else {
            return None;
        };
        let s = sighting
            .filter(|s| s.distance >= self.config.beyond_m && s.distance <= self.config.within_m)?;
        let (count, heights) = match run {
            Some((class, n, sum)) if class == s.class => (n + 1, sum + s.height),
            _ => (1, s.height),
        };
        if count < self.config.agree {
            self.phase = Phase::Looking(Some((s.class, count, heights)));
            return None;
        }
        let height = heights / f64::from(count);
        let c = &self.config;
        // A step above the step table's limit is a high step.
        let class = match s.class {
            ObstacleClass::Step if height > c.max_step_m => ObstacleClass::HighStep,
            class => class,
        };
        let sighting = Sighting { class, height, ..s };
        let limit = match class {
            ObstacleClass::Step => c.max_step_m,
            ObstacleClass::HighStep => c.max_high_step_m,
            ObstacleClass::Rail => c.max_rail_m,
            ObstacleClass::Drop => c.max_drop_m,
        };
        // A height that is not a number is refused too.
        if sighting.height > limit || sighting.height.is_nan() {
            self.phase = Phase::Refused;
            Some(TableChange::Refused { sighting, limit })
        } else {
            self.phase = Phase::Chosen(class);
            Some(TableChange::Chose(sighting))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seen(class: ObstacleClass, distance: f64) -> Option<Sighting> {
        Some(Sighting {
            class,
            distance,
            height: 0.14,
        })
    }

    fn choice() -> TableChoice {
        TableChoice::new(SequenceConfig::thesis_rail(), ChoiceConfig::default()).unwrap()
    }

    #[test]
    fn agreeing_sightings_choose_and_a_contrary_one_restarts_the_count() {
        let mut c = choice();
        for _ in 0..4 {
            assert_eq!(c.update(State::A, seen(ObstacleClass::Rail, 1.9)), None);
        }
        // The fifth would decide; a step sighting restarts the count instead.
        assert_eq!(c.update(State::A, seen(ObstacleClass::Step, 1.8)), None);
        for _ in 0..3 {
            assert_eq!(c.update(State::A, seen(ObstacleClass::Rail, 1.7)), None);
        }
        // Periods without a new scan, and a hidden or flat profile, neither count nor restart.
        assert_eq!(c.update(State::A, None), None);
        assert_eq!(c.update(State::A, seen(ObstacleClass::Rail, 1.6)), None);
        assert_eq!(c.chosen(), None);
        assert_eq!(c.table(), &SequenceConfig::thesis_rail());
        // The rail run (four) ends at a step; four steps, and the fifth decides.
        for _ in 0..4 {
            assert_eq!(c.update(State::A, seen(ObstacleClass::Step, 1.5)), None);
        }
        let decisive = Sighting {
            class: ObstacleClass::Step,
            distance: 1.4,
            height: 0.14,
        };
        assert_eq!(
            c.update(State::A, Some(decisive)),
            Some(TableChange::Chose(decisive))
        );
        assert_eq!(c.chosen(), Some(ObstacleClass::Step));
        assert_eq!(c.table(), &SequenceConfig::thesis_step());
        // Chosen: later sightings change nothing.
        for _ in 0..10 {
            assert_eq!(c.update(State::A, seen(ObstacleClass::Rail, 1.0)), None);
        }
        assert_eq!(c.chosen(), Some(ObstacleClass::Step));
    }

    #[test]
    fn only_sightings_inside_the_window_count() {
        let mut c = choice();
        for d in [2.5, 2.01, 0.69, 0.3, f64::NAN, 2.5, 0.5] {
            assert_eq!(c.update(State::A, seen(ObstacleClass::Step, d)), None);
        }
        // Those did not restart the count either: two before, three after them decide.
        let mut c = choice();
        c.update(State::A, seen(ObstacleClass::Step, 2.0));
        c.update(State::A, seen(ObstacleClass::Step, 1.9));
        c.update(State::A, seen(ObstacleClass::Rail, 3.0));
        c.update(State::A, seen(ObstacleClass::Step, 1.8));
        c.update(State::A, seen(ObstacleClass::Step, 1.7));
        assert!(matches!(
            c.update(State::A, seen(ObstacleClass::Step, 0.7)),
            Some(TableChange::Chose(_))
        ));
    }

    #[test]
    fn the_choice_holds_over_the_obstacle_and_is_released_past_it() {
        let mut c = choice();
        for _ in 0..5 {
            c.update(State::A, seen(ObstacleClass::Step, 1.0));
        }
        for state in [State::B, State::C, State::D] {
            // Sightings while negotiating (the obstacle under the robot) change nothing.
            assert_eq!(c.update(state, seen(ObstacleClass::Rail, 1.0)), None);
            assert_eq!(c.table(), &SequenceConfig::thesis_step());
        }
        assert_eq!(c.update(State::A, None), Some(TableChange::Released));
        assert_eq!(c.chosen(), None);
        assert_eq!(c.table(), &SequenceConfig::thesis_rail());
        // The next obstacle is chosen afresh.
        for _ in 0..4 {
            assert_eq!(c.update(State::A, seen(ObstacleClass::Rail, 1.5)), None);
        }
        assert!(matches!(
            c.update(State::A, seen(ObstacleClass::Rail, 1.5)),
            Some(TableChange::Chose(_))
        ));
        assert_eq!(c.chosen(), Some(ObstacleClass::Rail));
    }

    #[test]
    fn without_a_choice_the_default_negotiates_and_nothing_is_released() {
        let mut c = choice();
        c.update(State::A, seen(ObstacleClass::Step, 1.0));
        assert_eq!(c.update(State::B, None), None);
        assert_eq!(c.update(State::Fault, None), None);
        // Back in A (a reset): still the default, and the count starts again.
        assert_eq!(c.update(State::A, None), None);
        for _ in 0..4 {
            assert_eq!(c.update(State::A, seen(ObstacleClass::Step, 1.0)), None);
        }
        assert!(c.update(State::A, seen(ObstacleClass::Step, 1.0)).is_some());
    }

    #[test]
    fn agreeing_sightings_higher_than_the_table_is_made_for_refuse_the_obstacle() {
        let mut c = choice();
        let rail = |height| {
            Some(Sighting {
                class: ObstacleClass::Rail,
                distance: 1.5,
                height,
            })
        };
        // Mean 0.244 m over the five, above the rail table's 0.24 m, though the last is not.
        for h in [0.25, 0.25, 0.24, 0.24] {
            assert_eq!(c.update(State::A, rail(h)), None);
        }
        match c.update(State::A, rail(0.24)) {
            Some(TableChange::Refused { sighting, limit }) => {
                assert!((sighting.height - 0.244).abs() < 1e-12, "{sighting:?}");
                assert_eq!(limit, 0.24);
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(c.chosen(), None);
        assert_eq!(c.table(), &SequenceConfig::thesis_rail());
        assert_eq!(c.update(State::A, rail(0.1)), None, "refused until left A");
        // Stopped (Fault), then reset: seen again, refused again.
        assert_eq!(c.update(State::Fault, None), None);
        let again: Vec<_> = (0..5).map(|_| c.update(State::A, rail(0.3))).collect();
        assert!(
            matches!(again[4], Some(TableChange::Refused { .. })),
            "{again:?}"
        );
        assert_eq!(c.chosen(), None);
        // A step of 0.275 m is within what the step table is made for (0.28 m).
        let mut c = choice();
        for _ in 0..5 {
            c.update(
                State::A,
                Some(Sighting {
                    class: ObstacleClass::Step,
                    distance: 1.0,
                    height: 0.275,
                }),
            );
        }
        assert_eq!(c.chosen(), Some(ObstacleClass::Step));
    }

    /// With the step table's limit below the high step's (0.22 m here; by default both are
    /// 0.28 m and no step gets the high-step table), a step whose sightings' mean is above the
    /// step table's limit gets the high-step table up to its own limit (the sightings
    /// themselves are steps), and is refused above it.
    #[test]
    fn a_step_above_the_step_tables_limit_is_a_high_step_up_to_its_own() {
        let step = |height| {
            Some(Sighting {
                class: ObstacleClass::Step,
                distance: 1.2,
                height,
            })
        };
        let config = ChoiceConfig {
            max_step_m: 0.22,
            ..ChoiceConfig::default()
        };
        let choice = || TableChoice::new(SequenceConfig::thesis_rail(), config.clone()).unwrap();
        let mut by_default =
            TableChoice::new(SequenceConfig::thesis_rail(), ChoiceConfig::default()).unwrap();
        let last = [0.26; 5].map(|h| by_default.update(State::A, step(h)))[4];
        assert!(
            matches!(last, Some(TableChange::Chose(s)) if s.class == ObstacleClass::Step),
            "{last:?}"
        );
        for (heights, want) in [
            (
                [0.22, 0.22, 0.23, 0.22, 0.22],
                Some(ObstacleClass::HighStep),
            ),
            ([0.26; 5], Some(ObstacleClass::HighStep)),
            ([0.28; 5], Some(ObstacleClass::HighStep)),
            ([0.27, 0.28, 0.29, 0.29, 0.29], None),
        ] {
            let mut c = choice();
            let changes: Vec<_> = heights.map(|h| c.update(State::A, step(h))).into();
            assert_eq!(c.chosen(), want, "{heights:?}");
            match (changes[4], want) {
                (Some(TableChange::Chose(s)), Some(ObstacleClass::HighStep)) => {
                    assert_eq!(s.class, ObstacleClass::HighStep);
                    assert_eq!(c.table(), &SequenceConfig::high_step());
                }
                (Some(TableChange::Refused { sighting, limit }), None) => {
                    assert_eq!(sighting.class, ObstacleClass::HighStep);
                    assert!((sighting.height - 0.284).abs() < 1e-12, "{sighting:?}");
                    assert_eq!(limit, config.max_high_step_m);
                }
                other => panic!("{heights:?}: {other:?}"),
            }
        }
        // Past the obstacle the default is back, and the next one is chosen afresh.
        let mut c = choice();
        for _ in 0..5 {
            c.update(State::A, step(0.25));
        }
        assert_eq!(c.update(State::B, None), None);
        assert_eq!(c.table(), &SequenceConfig::high_step());
        assert_eq!(c.update(State::A, None), Some(TableChange::Released));
        assert_eq!(c.table(), &SequenceConfig::thesis_rail());
        // With the high step's limit at the step's, a higher step is refused at the step's.
        let none = ChoiceConfig {
            max_high_step_m: config.max_step_m,
            ..config.clone()
        };
        let mut c = TableChoice::new(SequenceConfig::thesis_rail(), none).unwrap();
        let last = (0..5)
            .map(|_| c.update(State::A, step(0.25)))
            .last()
            .flatten();
        assert!(
            matches!(last, Some(TableChange::Refused { limit, .. }) if limit == config.max_step_m),
            "{last:?}"
        );
    }

    #[test]
    fn drops_choose_the_drop_table_and_one_too_deep_is_refused() {
        let drop = |height| {
            Some(Sighting {
                class: ObstacleClass::Drop,
                distance: 1.2,
                height,
            })
        };
        let mut c = choice();
        for _ in 0..4 {
            assert_eq!(c.update(State::A, drop(0.14)), None);
        }
        assert_eq!(
            c.update(State::A, drop(0.14)),
            Some(TableChange::Chose(drop(0.14).unwrap()))
        );
        assert_eq!(c.chosen(), Some(ObstacleClass::Drop));
        assert_eq!(c.table(), &SequenceConfig::drop_table());
        let max = ChoiceConfig::default().max_drop_m;
        let mut c = choice();
        let refused: Vec<_> = (0..5)
            .map(|_| c.update(State::A, drop(max + 0.01)))
            .collect();
        assert!(
            matches!(refused[4], Some(TableChange::Refused { limit, .. }) if limit == max),
            "{refused:?}"
        );
    }

    #[test]
    fn a_bad_choice_configuration_names_its_field() {
        let bad = |c: ChoiceConfig| match TableChoice::new(SequenceConfig::thesis_rail(), c)
            .unwrap_err()
        {
            ConfigError::Invalid { field, .. } => field,
            other => panic!("{other}"),
        };
        let window = ChoiceConfig {
            beyond_m: 2.5,
            ..ChoiceConfig::default()
        };
        assert_eq!(bad(window), "choice.beyond_m");
        let agree = ChoiceConfig {
            agree: 0,
            ..ChoiceConfig::default()
        };
        assert_eq!(bad(agree), "choice.agree");
        let mut table = ChoiceConfig::default();
        table.rail.debounce = -1.0;
        assert_eq!(bad(table), "choice.rail.debounce");
        let within = ChoiceConfig {
            within_m: f64::NAN,
            ..ChoiceConfig::default()
        };
        assert_eq!(bad(within), "choice.within_m");
        let mut ungated = ChoiceConfig::default();
        ungated.drop.descend_after_m = None;
        assert_eq!(bad(ungated), "choice.drop.descend_after_m");
        let deep = ChoiceConfig {
            max_drop_m: 0.0,
            ..ChoiceConfig::default()
        };
        assert_eq!(bad(deep), "choice.max_drop_m");
        let below = ChoiceConfig {
            max_high_step_m: 0.2,
            ..ChoiceConfig::default()
        };
        assert_eq!(bad(below), "choice.max_high_step_m");
        let mut table = ChoiceConfig::default();
        table.high_step.debounce = f64::NAN;
        assert_eq!(bad(table), "choice.high_step.debounce");
    }
}
