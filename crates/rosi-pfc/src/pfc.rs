//! Predictive Functional Control (thesis 4.5) of the lift (and, in the paired layout, the pitch).
//!
//! Each step:
//! 1. the independent model `theta_m(k+1) = theta_m(k) + dt u(k)` (fed by the limited move, so
//!    no windup) gives `y_m(k)`; the model error `e(k) = y_p(k) - y_m(k)` is extrapolated to
//!    `e^(k+n)` (eq. 4.11-4.13);
//! 2. the reference trajectory `w(k+n) = r - alpha^n (r - y_p(k))` (eq. 4.6) is set at every
//!    coincidence point n;
//! 3. the future input is `u(k+i) = sum_j mu_j U_j(i)` (eq. 4.9); the angle it produces is
//!    integrated exactly (eq. 4.10 corrected), `theta(k+n) = theta_m(k) + dt sum_j mu_j
//!    sum_{i<n} U_j(i)`, and mapped through the nonlinear kinematics. The prediction is
//!    linearised in `mu` about the current angle, then re-linearised along the trajectory the
//!    previous pass predicts (Gauss-Newton passes, `iterations`), so it follows the nonlinear
//!    model rather than a fixed linearisation:
//!    `y^(k+n) = f(nom(n)) + J(nom(n)) (theta_m + dt G(n) mu - nom(n)) + e^(k+n)`, where the
//!    nominal angle `nom(n)` is the predicted one kept within what the saturated flippers can
//!    reach in n samples and within the workspace;
//! 4. the gains solve the least-squares normal equations of eq. 4.17 with the lambda term of
//!    eq. 4.7 (DESIGN.md correction 7):
//!    `(Y_B^T Y_B + lambda e_1 e_1^T) mu = Y_B^T d + lambda e_1 u(k-1)`;
//! 5. the first move `u(k) = sum_j mu_j U_j(0) = mu_1` (eq. 4.20) passes the rate limit, the
//!    saturator and the workspace guard ([`crate::limits`]).

use crate::basis::{Basis, MAX_BASIS};
use crate::compensation::ErrorPredictor;
use crate::config::PfcConfig;
use crate::error::{ConfigError, StepError};
use crate::limits::{LimitFlags, Limiter};
use crate::model::{Joints, Layout, Measurement, ProcessModel};
use crate::reference::reference_trajectory;
use nalgebra::{SMatrix, SVector, Vector2};
use rosi_kinematics::FlipperAngles;

/// Number of gains: up to 3 basis functions for each of up to 2 inputs.
const GAINS: usize = 2 * MAX_BASIS;

/// What the controller should achieve now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// Lift reference r_h, m (crate docs, "The controlled output").
    pub lift: f64,
    /// Body pitch reference relative to the contact plane, rad, REP 103 (positive nose down);
    /// used by [`Layout::Paired`] only.
    pub pitch: f64,
    /// Decay factor of the reference trajectory (eq. 4.6), in (0, 1).
    pub alpha: f64,
}

impl Setpoint {
    /// A lift reference (m) with a level body and the given alpha.
    pub fn lift(lift: f64, alpha: f64) -> Self {
        Self {
            lift,
            pitch: 0.0,
            alpha,
        }
    }

    fn validate(&self) -> Result<(), StepError> {
        if !self.lift.is_finite() {
            return Err(StepError::InvalidSetpoint {
                field: "lift",
                reason: "not finite",
            });
        }
        if !self.pitch.is_finite() {
            return Err(StepError::InvalidSetpoint {
                field: "pitch",
                reason: "not finite",
            });
        }
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return Err(StepError::InvalidSetpoint {
                field: "alpha",
                reason: "must lie in (0, 1)",
            });
        }
        Ok(())
    }

    fn target(&self) -> Vector2<f64> {
        Vector2::new(self.lift, self.pitch)
    }
}

/// The result of one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Flipper speed commands, rad/s, module order (1 FR, 2 RR, 3 FL, 4 RL); positive pushes the
    /// tip toward the ground.
    pub speeds: FlipperAngles,
    /// The applied move of each input of the layout, rad/s (what the model was fed).
    pub input: Joints,
    /// The move before any limit (the first move of eq. 4.20, or the QP's), rad/s.
    pub requested: Joints,
    /// Which limits bound each input (entry 1 unused in the single layout).
    pub limits: [LimitFlags; 2],
    /// Current model error `e(k) = y_p(k) - y_m(k)`: `[lift (m), pitch (rad)]`.
    pub model_error: Vector2<f64>,
}

/// A coincidence point with its integrated basis responses.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Point {
    /// Samples ahead.
    n: usize,
    /// `dt sum_{i<n} U_j(i)`, rad per rad/s, for each basis function.
    response: [f64; MAX_BASIS],
}

/// The state carried between steps.
#[derive(Debug, Clone, PartialEq)]
struct State {
    /// Angle of the independent model, rad.
    theta: Joints,
    /// The move applied last step, rad/s.
    previous: Joints,
    /// Gains of the plan of the last step, `[input][basis]`.
    gains: [[f64; MAX_BASIS]; 2],
}

/// The PFC controller. Build it once; call [`Pfc::step`] every sample time.
#[derive(Debug, Clone)]
pub struct Pfc {
    config: PfcConfig,
    model: ProcessModel,
    basis: Basis,
    points: Vec<Point>,
    limiter: Limiter,
    workspace: (Joints, Joints),
    errors: ErrorPredictor,
    state: Option<State>,
}

impl Pfc {
    /// A controller with `config` on the process model `model` (its kinematics and layout are
    /// the controller's internal model; `config.layout` must match `model.layout()`).
    pub fn new(config: PfcConfig, model: ProcessModel) -> Result<Self, ConfigError> {
        config.validate("pfc")?;
        if config.layout != model.layout() {
            return Err(ConfigError::invalid(
                "pfc.layout",
                format!(
                    "is {:?} but the process model is {:?}",
                    config.layout,
                    model.layout()
                ),
            ));
        }
        let joint_speed = model
            .kinematics()
            .limits()
            .iter()
            .map(|l| l.velocity)
            .fold(f64::INFINITY, f64::min);
        if config.max_speed > joint_speed {
            return Err(ConfigError::invalid(
                "pfc.max_speed",
                format!("exceeds the joint velocity limit {joint_speed} rad/s"),
            ));
        }
        let basis = Basis::new(config.basis_functions, config.horizon_steps());
        let dt = config.sample_time;
        let points = config
            .coincidence_points
            .iter()
            .map(|&n| {
                let mut response = [0.0; MAX_BASIS];
                for (j, r) in response.iter_mut().enumerate().take(basis.count()) {
                    *r = dt * basis.accumulated(j, n);
                }
                Point { n, response }
            })
            .collect();
        let limiter = Limiter {
            max_speed: config.max_speed,
            max_step: config.rate_limit.map_or(f64::INFINITY, |r| r * dt),
            sample_time: dt,
            guard: config.workspace_guard,
        };
        Ok(Self {
            errors: ErrorPredictor::new(config.error_degree, config.auto_compensation),
            workspace: model.joint_bounds(),
            config,
            model,
            basis,
            points,
            limiter,
            state: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PfcConfig {
        &self.config
    }

    /// The internal process model.
    pub fn model(&self) -> &ProcessModel {
        &self.model
    }

    /// The limits applied to every move.
    pub fn limiter(&self) -> &Limiter {
        &self.limiter
    }

    /// The independent model's joint angles, rad (`None` before the first step).
    pub fn model_angles(&self) -> Option<Joints> {
        self.state.as_ref().map(|s| s.theta)
    }

    /// Forgets the model state and the error history; the next step re-initialises the
    /// independent model at the measured angles with zero previous move.
    pub fn reset(&mut self) {
        self.state = None;
        self.errors.reset();
    }

    /// One control step: the measurement of this sample and the set-point in, the flipper
    /// speeds for this sample out. On error nothing changes (hold the flippers).
    pub fn step(
        &mut self,
        measurement: &Measurement,
        setpoint: &Setpoint,
    ) -> Result<Command, StepError> {
        self.observe(measurement, setpoint)?;
        let requested = self.plan(measurement, setpoint);
        Ok(self.apply(requested, measurement))
    }

    /// Validates the inputs, initialises the model on the first call and records e(k).
    pub(crate) fn observe(&mut self, m: &Measurement, sp: &Setpoint) -> Result<(), StepError> {
        sp.validate()?;
        m.check_finite()?;
        let state = self.state.get_or_insert_with(|| State {
            theta: self.model.joints(&m.angles),
            previous: Joints::zeros(),
            gains: [[0.0; MAX_BASIS]; 2],
        });
        let y_m = self.model.evaluate(&state.theta).outputs;
        let mut error = Vector2::new(m.lift - y_m[0], m.pitch - y_m[1]);
        if self.model.layout() == Layout::Single {
            error[1] = 0.0;
        }
        self.errors.push(error);
        Ok(())
    }

    /// Solves for the gains (updating the plan) and returns the unconstrained first move.
    pub(crate) fn plan(&mut self, m: &Measurement, sp: &Setpoint) -> Joints {
        let Some(state) = self.state.as_mut() else {
            return Joints::zeros();
        };
        let nb = self.basis.count();
        let nu = self.model.layout().inputs();
        let ny = self.model.layout().outputs();
        let active = |k: usize| k % MAX_BASIS < nb && k / MAX_BASIS < nu;
        let measured = Vector2::new(m.lift, m.pitch);
        let target = sp.target();
        let weights = [1.0, self.config.pitch_weight * self.config.pitch_weight];
        let lambda = self.config.lambda;
        let (lower, upper) = self.workspace;
        let reach = self.config.max_speed * self.config.sample_time;
        // Pass 1 linearises at the current angle (mu = 0); later passes along the trajectory
        // the previous pass predicts.
        let mut gains = [[0.0; MAX_BASIS]; 2];
        for _ in 0..self.config.iterations {
            let mut normal = SMatrix::<f64, GAINS, GAINS>::zeros();
            let mut rhs = SVector::<f64, GAINS>::zeros();
            let mut at_start = None;
            for p in &self.points {
                // The nominal angle: the planned one, kept where the flippers can physically be
                // (saturated speed, workspace) so a large plan does not leave the model's domain.
                let mut nominal = state.theta;
                for j in 0..nu {
                    let planned: f64 = (0..nb).map(|b| gains[j][b] * p.response[b]).sum();
                    let r = reach * p.n as f64;
                    nominal[j] = (state.theta[j] + planned.clamp(-r, r)).clamp(lower[j], upper[j]);
                }
                let lin = if nominal == state.theta {
                    *at_start.get_or_insert_with(|| self.model.evaluate(&nominal))
                } else {
                    self.model.evaluate(&nominal)
                };
                let error = self.errors.predict(p.n);
                for o in 0..ny {
                    let w = reference_trajectory(target[o], measured[o], sp.alpha, p.n);
                    let mut row = [0.0; GAINS];
                    let mut free = lin.outputs[o];
                    for j in 0..nu {
                        let jac = lin.jacobian[(o, j)];
                        free += jac * (state.theta[j] - nominal[j]);
                        for b in 0..nb {
                            row[j * MAX_BASIS + b] = jac * p.response[b];
                        }
                    }
                    // y^(n) = f(nom) + J (theta_m + G mu - nom) + e^(n); d = w - e^ - free
                    // response (eq. 4.15).
                    let d = w - error[o] - free;
                    for r in (0..GAINS).filter(|&r| active(r)) {
                        rhs[r] += weights[o] * row[r] * d;
                        for c in (r..GAINS).filter(|&c| active(c)) {
                            normal[(r, c)] += weights[o] * row[r] * row[c];
                        }
                    }
                }
            }
            for j in 0..nu {
                let k = j * MAX_BASIS;
                normal[(k, k)] += lambda;
                rhs[k] += lambda * state.previous[j];
            }
            let scale = 1e-12 * (1.0 + normal.trace());
            for r in 0..GAINS {
                if active(r) {
                    normal[(r, r)] += scale;
                    for c in 0..r {
                        normal[(r, c)] = normal[(c, r)];
                    }
                } else {
                    normal[(r, r)] = 1.0;
                }
            }
            let Some(solution) = normal.cholesky().map(|ch| ch.solve(&rhs)) else {
                break;
            };
            if solution.iter().any(|v| !v.is_finite()) {
                break;
            }
            for j in 0..nu {
                for b in 0..nb {
                    gains[j][b] = solution[j * MAX_BASIS + b];
                }
            }
        }
        state.gains = gains;
        let mut first = Joints::zeros();
        for j in 0..nu {
            first[j] = gains[j][0];
        }
        first
    }

    /// The planned input `i` samples ahead of the current step, rad/s (`[input]`).
    pub(crate) fn planned_input(&self, i: usize) -> Joints {
        let mut u = Joints::zeros();
        if let Some(state) = &self.state {
            for j in 0..self.model.layout().inputs() {
                for b in 0..self.basis.count() {
                    u[j] += state.gains[j][b] * self.basis.value(b, i);
                }
            }
        }
        u
    }

    /// The predicted model error `i` samples ahead.
    pub(crate) fn predicted_error(&self, i: usize) -> Vector2<f64> {
        self.errors.predict(i)
    }

    /// The previously applied move, rad/s.
    pub(crate) fn previous_input(&self) -> Joints {
        self.state.as_ref().map_or(Joints::zeros(), |s| s.previous)
    }

    /// The workspace of each input, `(lower, upper)`, rad.
    pub(crate) fn workspace(&self) -> (Joints, Joints) {
        self.workspace
    }

    /// Limits `requested` and feeds the result to the model.
    pub(crate) fn apply(&mut self, requested: Joints, m: &Measurement) -> Command {
        let nu = self.model.layout().inputs();
        let previous = self.previous_input();
        let lowest = self.model.joint_extremes(&m.angles, false);
        let highest = self.model.joint_extremes(&m.angles, true);
        let (input, limits) = self.limiter.apply_all(
            nu,
            &requested,
            &previous,
            (&lowest, &highest),
            (&self.workspace.0, &self.workspace.1),
        );
        let model_error = self.errors.current();
        if let Some(state) = self.state.as_mut() {
            state.theta += self.config.sample_time * input;
            state.previous = input;
        }
        Command {
            speeds: self.model.expand(&input),
            input,
            requested,
            limits,
            model_error,
        }
    }
}
