//! `--sweep N`: seeded variations of a scenario run on every core, and their statistics.
//!
//! Case `i` of a sweep from seed `s` uses seed `s + i`; its [`Variation`] is a pure function of
//! that seed, so `rosi-cli sim --seed S --vary` re-runs any one case exactly.

use crate::sim::report::{Report, TableName};
use crate::sim::run::{RunConfig, RunError, run};
use rosi_pfc::ObstacleClass;
use serde::Serialize;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The ranges of a variation (issue 6).
const HEIGHT_M: (f64, f64) = (0.10, 0.20);
const SPEED_M_S: (f64, f64) = (0.08, 0.15);
const FRICTION: (f64, f64) = (0.6, 1.0);
/// Largest IMU orientation noise and mounting bias, degrees.
const IMU_MAX_DEG: f64 = 1.0;
/// How many worst cases a sweep lists.
const WORST_CASES: usize = 5;

/// SplitMix64: a small, well-mixed generator, enough to draw a few parameters from a seed.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    fn uniform(&mut self, (lo, hi): (f64, f64)) -> f64 {
        let unit = (self.next() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * unit
    }
}

/// The varied parameters of one case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Variation {
    /// Obstacle height, m.
    pub height: f64,
    /// Forward speed, m/s.
    pub speed: f64,
    /// Ground friction.
    pub friction: f64,
    /// IMU orientation noise (standard deviation), rad.
    pub imu_noise: f64,
    /// IMU mounting bias, roll and pitch, rad.
    pub imu_bias: [f64; 2],
}

impl Variation {
    /// The variation of `seed`.
    pub fn of_seed(seed: u64) -> Self {
        let mut rng = SplitMix(seed ^ 0x005E_ED0F_5EE9);
        let imu = (-IMU_MAX_DEG.to_radians(), IMU_MAX_DEG.to_radians());
        Self {
            height: rng.uniform(HEIGHT_M),
            speed: rng.uniform(SPEED_M_S),
            friction: rng.uniform(FRICTION),
            imu_noise: rng.uniform((0.0, IMU_MAX_DEG.to_radians())),
            imu_bias: [rng.uniform(imu), rng.uniform(imu)],
        }
    }

    /// The variation of `seed` for runs of `base`: the parameters `base` fixes (height, speed,
    /// friction, IMU noise: the command line's `--height`, `--speed`, `--friction`) are kept,
    /// the others drawn.
    pub fn for_run(seed: u64, base: &RunConfig) -> Self {
        let drawn = Self::of_seed(seed);
        Self {
            height: base.height.unwrap_or(drawn.height),
            speed: base.speed.unwrap_or(drawn.speed),
            friction: base.friction.unwrap_or(drawn.friction),
            imu_noise: base.imu_noise.unwrap_or(drawn.imu_noise),
            ..drawn
        }
    }

    /// `base` with this variation (and `base.seed`).
    pub fn apply(&self, base: &RunConfig) -> RunConfig {
        RunConfig {
            height: Some(self.height),
            speed: Some(self.speed),
            friction: Some(self.friction),
            imu_noise: Some(self.imu_noise),
            imu_bias: self.imu_bias,
            ..base.clone()
        }
    }
}

/// The run of case `seed` of a sweep of `base` (and of `sim --seed S --vary`): `base` with the
/// noise seed `seed` and the variation of `seed` ([`Variation::for_run`]).
pub fn case(base: &RunConfig, seed: u64) -> RunConfig {
    RunConfig {
        seed,
        ..Variation::for_run(seed, base).apply(base)
    }
}

/// A worst case of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// The seed that re-runs it (`--seed S --vary`).
    pub seed: u64,
    /// Whether it succeeded.
    pub success: bool,
    /// Time to clear, s.
    pub time_to_clear_s: Option<f64>,
    /// Why it failed.
    pub failures: Vec<String>,
    /// Its parameters.
    pub variation: Variation,
}

/// A case of a sweep that stopped on a bus stall ([`RunError::is_bus_stall`]) and was run
/// again; the sweep's figures are the second run's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rerun {
    /// The case's seed.
    pub seed: u64,
    /// What stopped the first run.
    pub error: String,
}

/// The statistics of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepReport {
    /// Cases run.
    pub runs: usize,
    /// Successful cases.
    pub successes: usize,
    /// `successes / runs`.
    pub success_rate: f64,
    /// Median time to clear over the successful cases, s.
    pub median_time_to_clear_s: Option<f64>,
    /// 90th percentile of the time to clear over the successful cases, s.
    pub p90_time_to_clear_s: Option<f64>,
    /// The least chassis-obstacle clearance of a successful case, m: how near the chassis came
    /// to touching where it did not.
    pub min_clearance_m: Option<f64>,
    /// 10th percentile of the successful cases' least clearances, m.
    pub p10_clearance_m: Option<f64>,
    /// The failed cases, then the slowest, at most five.
    pub worst: Vec<Case>,
    /// The table choices (`--preset auto`, `[choice]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub choices: Option<ChoiceTally>,
    /// The cases run a second time after a bus stall.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub rerun: Vec<Rerun>,
}

/// The first table change of each run of a sweep that chooses its table from the laser.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ChoiceTally {
    /// Runs whose first change put the step table in force.
    pub step: usize,
    /// ... the high-step table.
    pub high_step: usize,
    /// ... the rail table.
    pub rail: usize,
    /// ... the drop table.
    pub drop: usize,
    /// ... refused the obstacle.
    pub refused: usize,
    /// Runs without any change (the default table throughout).
    pub none: usize,
    /// Largest error of the sighted height (the mean of the agreeing scans) against the
    /// obstacle's, m.
    pub worst_height_error_m: Option<f64>,
}

impl ChoiceTally {
    /// The tally of `reports`.
    fn of<'a>(reports: impl Iterator<Item = &'a Report>) -> Self {
        let mut tally = Self::default();
        for report in reports {
            let Some(first) = report.tables.first() else {
                tally.none += 1;
                continue;
            };
            match first.table {
                TableName::Chosen(ObstacleClass::Step) => tally.step += 1,
                TableName::Chosen(ObstacleClass::HighStep) => tally.high_step += 1,
                TableName::Chosen(ObstacleClass::Rail) => tally.rail += 1,
                TableName::Chosen(ObstacleClass::Drop) => tally.drop += 1,
                TableName::Refused => tally.refused += 1,
                // A release follows a choice: never a run's first change.
                TableName::Default => {}
            }
            if let Some(o) = &first.obstacle {
                let error = (o.height_m - report.setup.obstacle_height_m).abs();
                tally.worst_height_error_m =
                    Some(tally.worst_height_error_m.map_or(error, |w| w.max(error)));
            }
        }
        tally
    }
}

impl SweepReport {
    /// The report for a person.
    pub fn summary(&self) -> String {
        let t = |v: Option<f64>| v.map_or("-".to_owned(), |s| format!("{s:.2} s"));
        let mut out = format!(
            "sweep of {} runs: {} succeeded ({:.1} %), median time to clear {}, p90 {}\n",
            self.runs,
            self.successes,
            100.0 * self.success_rate,
            t(self.median_time_to_clear_s),
            t(self.p90_time_to_clear_s)
        );
        if let (Some(least), Some(p10)) = (self.min_clearance_m, self.p10_clearance_m) {
            out += &format!(
                "  least chassis-obstacle clearance of a success {:.2} cm, 10th percentile {:.2} cm\n",
                100.0 * least,
                100.0 * p10
            );
        }
        if let Some(c) = &self.choices {
            out += &format!(
                "  first table of each run: step {}, high step {}, rail {}, drop {}, refused {}, none {}; worst error of the sighted height {}\n",
                c.step,
                c.high_step,
                c.rail,
                c.drop,
                c.refused,
                c.none,
                c.worst_height_error_m
                    .map_or("-".to_owned(), |e| format!("{:.2} cm", 100.0 * e))
            );
        }
        for r in &self.rerun {
            out += &format!(
                "  seed {} run again after a bus stall: {}\n",
                r.seed, r.error
            );
        }
        for c in &self.worst {
            let v = &c.variation;
            out += &format!(
                "  seed {} ({}): height {:.3} m, speed {:.3} m/s, friction {:.2}, IMU noise {:.2} deg, bias {:.2}/{:.2} deg; {}\n",
                c.seed,
                if c.success { "ok" } else { "FAILED" },
                v.height,
                v.speed,
                v.friction,
                v.imu_noise.to_degrees(),
                v.imu_bias[0].to_degrees(),
                v.imu_bias[1].to_degrees(),
                if c.failures.is_empty() {
                    format!("cleared in {}", t(c.time_to_clear_s))
                } else {
                    c.failures.join("; ")
                }
            );
        }
        out
    }
}

/// The `q` quantile (nearest rank) of sorted `values`.
fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    Some(sorted[rank - 1])
}

/// The values `field` gives for the successful runs of `results`, sorted.
fn of_successes(
    results: &[(u64, Variation, Report)],
    field: impl Fn(&Report) -> Option<f64>,
) -> Vec<f64> {
    let mut values: Vec<f64> = results
        .iter()
        .filter(|r| r.2.success)
        .filter_map(|r| field(&r.2))
        .collect();
    values.sort_by(f64::total_cmp);
    values
}

/// `attempt` (the run of case `seed`), and once more if it stopped on a bus stall, which is
/// then listed in `reruns`.
fn once_more_after_a_stall<T>(
    seed: u64,
    reruns: &Mutex<Vec<Rerun>>,
    mut attempt: impl FnMut() -> Result<T, RunError>,
) -> Result<T, RunError> {
    match attempt() {
        Err(e) if e.is_bus_stall() => {
            if let Ok(mut r) = reruns.lock() {
                r.push(Rerun {
                    seed,
                    error: e.to_string(),
                });
            }
            attempt()
        }
        outcome => outcome,
    }
}

/// Runs `n` variations of `base` (seeds `base.seed ..`) on `threads` threads; `progress` gets
/// the number of finished runs. Seeds that would run past `u64::MAX` are refused before any
/// run ([`RunError::SweepSeeds`]), not wrapped around to 0.
pub fn sweep(
    base: &RunConfig,
    n: usize,
    threads: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<SweepReport, RunError> {
    let last = u64::try_from(n.saturating_sub(1))
        .ok()
        .and_then(|k| base.seed.checked_add(k));
    if last.is_none() {
        return Err(RunError::SweepSeeds {
            seed: base.seed,
            runs: n,
        });
    }
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    // Not reserved for `n`: `--sweep` takes any count, and the results grow as runs end.
    let results: Mutex<Vec<(u64, Variation, Report)>> = Mutex::new(Vec::new());
    let first_error: Mutex<Option<RunError>> = Mutex::new(None);
    let rerun: Mutex<Vec<Rerun>> = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, n.max(1)) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= n {
                        return;
                    }
                    let seed = base.seed + i as u64;
                    let config = case(base, seed);
                    match once_more_after_a_stall(seed, &rerun, || run(&config, &mut |_| {})) {
                        Ok(outcome) => {
                            if let Ok(mut r) = results.lock() {
                                let variation = Variation::for_run(seed, base);
                                r.push((seed, variation, outcome.report));
                            }
                        }
                        Err(e) => {
                            if let Ok(mut slot) = first_error.lock() {
                                slot.get_or_insert(e);
                            }
                            next.store(n, Ordering::Relaxed);
                            return;
                        }
                    }
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().ok().flatten() {
        return Err(e);
    }
    let mut rerun = rerun.into_inner().unwrap_or_default();
    rerun.sort_by_key(|r| r.seed);
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|r| r.0);
    let times = of_successes(&results, |r| r.time_to_clear_s);
    let clearances = of_successes(&results, |r| r.min_clearance_m);
    let successes = results.iter().filter(|r| r.2.success).count();
    // Failures first, then the slowest successes.
    let mut worst: Vec<&(u64, Variation, Report)> = results.iter().collect();
    worst.sort_by(|a, b| {
        a.2.success.cmp(&b.2.success).then(
            b.2.time_to_clear_s
                .unwrap_or(f64::INFINITY)
                .total_cmp(&a.2.time_to_clear_s.unwrap_or(f64::INFINITY)),
        )
    });
    Ok(SweepReport {
        runs: results.len(),
        successes,
        success_rate: successes as f64 / results.len().max(1) as f64,
        median_time_to_clear_s: quantile(&times, 0.5),
        p90_time_to_clear_s: quantile(&times, 0.9),
        min_clearance_m: clearances.first().copied(),
        p10_clearance_m: quantile(&clearances, 0.1),
        worst: worst
            .into_iter()
            .take(WORST_CASES)
            .map(|(seed, variation, report)| Case {
                seed: *seed,
                success: report.success,
                time_to_clear_s: report.time_to_clear_s,
                failures: report.failures.clone(),
                variation: *variation,
            })
            .collect(),
        choices: base
            .controller_config()
            .choice
            .is_some()
            .then(|| ChoiceTally::of(results.iter().map(|r| &r.2))),
        rerun,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::controller::ControllerKind;
    use rosi_sim::ScenarioKind;

    #[test]
    fn variations_are_a_function_of_the_seed_and_stay_in_their_ranges() {
        assert_eq!(Variation::of_seed(42), Variation::of_seed(42));
        assert_ne!(Variation::of_seed(42), Variation::of_seed(43));
        for seed in 0..200 {
            let v = Variation::of_seed(seed);
            assert!((0.10..0.20).contains(&v.height), "{v:?}");
            assert!((0.08..0.15).contains(&v.speed), "{v:?}");
            assert!((0.6..1.0).contains(&v.friction), "{v:?}");
            assert!(
                v.imu_noise >= 0.0 && v.imu_noise < 1f64.to_radians(),
                "{v:?}"
            );
            assert!(
                v.imu_bias.iter().all(|b| b.abs() < 1f64.to_radians()),
                "{v:?}"
            );
        }
    }

    /// What a run fixes is kept (a friction or a height given with --sweep or --vary used to
    /// be drawn over), the rest drawn as for that seed.
    #[test]
    fn a_variation_keeps_what_the_run_fixes() {
        let base = RunConfig {
            friction: Some(0.4),
            height: Some(0.18),
            ..RunConfig::new(ScenarioKind::Rail, ControllerKind::Pfc)
        };
        let drawn = Variation::of_seed(7);
        let v = Variation::for_run(7, &base);
        assert_eq!((v.friction, v.height), (0.4, 0.18));
        assert_eq!(
            (v.speed, v.imu_noise, v.imu_bias),
            (drawn.speed, drawn.imu_noise, drawn.imu_bias)
        );
        let free = RunConfig::new(ScenarioKind::Rail, ControllerKind::Pfc);
        assert_eq!(Variation::for_run(7, &free), drawn);
    }

    #[test]
    fn seeds_past_the_largest_are_refused_before_any_run() {
        let base = RunConfig {
            seed: u64::MAX - 1,
            ..RunConfig::new(ScenarioKind::Rail, ControllerKind::Pfc)
        };
        let ran = AtomicUsize::new(0);
        let count = |_| {
            ran.fetch_add(1, Ordering::Relaxed);
        };
        match sweep(&base, 3, 1, &count) {
            Err(RunError::SweepSeeds { seed, runs }) => assert_eq!((seed, runs), (base.seed, 3)),
            other => panic!("expected the seeds refused, got {other:?}"),
        }
        assert_eq!(ran.load(Ordering::Relaxed), 0);
        let message = RunError::SweepSeeds { seed: 5, runs: 2 }.to_string();
        assert!(message.contains("seed 5"), "{message}");
    }

    #[test]
    fn a_case_stopped_by_a_bus_stall_is_run_once_more_and_listed() {
        let stall = || {
            RunError::SimNode(crate::sim::nodes::NodeError::Bus(
                rosi_bus::BusError::Gone {
                    what: "clock owner".to_owned(),
                },
            ))
        };
        let reruns = Mutex::new(Vec::new());
        // A stall, then the run.
        let mut calls = 0;
        let outcome = once_more_after_a_stall(7, &reruns, || {
            calls += 1;
            if calls == 1 { Err(stall()) } else { Ok(calls) }
        });
        assert_eq!(outcome.ok(), Some(2));
        let listed = reruns.lock().unwrap().clone();
        assert_eq!(listed.len(), 1);
        assert_eq!(listed[0].seed, 7);
        assert!(
            listed[0].error.contains("clock owner went away"),
            "{listed:?}"
        );
        // Two stalls end it with the second; any other error is not retried.
        let mut calls = 0;
        let outcome: Result<u32, RunError> = once_more_after_a_stall(8, &reruns, || {
            calls += 1;
            Err(stall())
        });
        assert!(outcome.is_err_and(|e| e.is_bus_stall()) && calls == 2);
        let mut calls = 0;
        let outcome: Result<u32, RunError> = once_more_after_a_stall(9, &reruns, || {
            calls += 1;
            Err(RunError::ControllerPanic)
        });
        assert!(outcome.is_err() && calls == 1);
        assert_eq!(reruns.lock().unwrap().len(), 2);
    }

    #[test]
    fn quantiles_use_the_nearest_rank() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(quantile(&v, 0.5), Some(5.0));
        assert_eq!(quantile(&v, 0.9), Some(9.0));
        assert_eq!(quantile(&[], 0.5), None);
    }
}
