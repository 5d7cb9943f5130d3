//! The constrained predictive controller: the PFC's model and horizon as a sparse QP solved by
//! clarabel's interior-point method.
//!
//! Decision variables, interleaved per sample so every matrix is banded:
//! `x = [u(0), theta(1), u(1), theta(2), ..., u(N-1), theta(N)]`, with `u` the input of each
//! layout input (rad/s) and `theta` the model angle of each input (rad). With the nominal
//! trajectory `theta_nom` (the previous solution shifted, or the PFC plan) the outputs are
//! re-linearised along it at every step:
//! `y^(i) = c(i) + J(i) theta(i)`, `c(i) = f(theta_nom(i)) - J(i) theta_nom(i) + e^(i)`.
//!
//! minimise `sum_i q_o (y^_o(i) - w_o(i))^2 + r (u(i) - u(i-1))^2 + rho u(i)^2` subject to
//! - `theta(i+1) = theta(i) + dt u(i)`, `theta(0) = theta_m(k)` (zero cone);
//! - `|u(i)| <= u_max`, `|u(i) - u(i-1)| <= dt * rate_limit` (if set; `u(-1)` the last move);
//! - the joint workspace on `theta(i)`, shifted by the measured-minus-model angle offset;
//! - paired layout: `pitch_min <= y^_pitch(i) <= pitch_max`.
//!
//! The solver is built once with presolve off; each step overwrites the values of `P`, `q`,
//! `A` and `b` in place (same sparsity) and solves. Any status but `Solved` (and any rejected
//! update or non-finite solution) falls back to the PFC move, reported in [`QpOutcome`].

use crate::config::{PfcConfig, QpConfig};
use crate::error::{ConfigError, StepError};
use crate::model::{Joints, Measurement, ProcessModel};
use crate::pfc::{Command, Pfc, Setpoint};
use crate::reference::reference_trajectory;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};

/// clarabel's termination status, as reported in [`QpOutcome::SolverFallback`].
pub use clarabel::solver::SolverStatus;

/// How the move of a QP step was obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum QpOutcome {
    /// The QP was solved; its first move was applied.
    Solved {
        /// Interior-point iterations.
        iterations: u32,
    },
    /// The solver ended with this status; the PFC move was applied.
    SolverFallback(SolverStatus),
    /// The solver rejected the data update; the PFC move was applied.
    UpdateFallback,
    /// The solution was not finite; the PFC move was applied.
    NonFiniteFallback,
}

impl QpOutcome {
    /// Whether the QP move was applied.
    pub fn solved(&self) -> bool {
        matches!(self, QpOutcome::Solved { .. })
    }
}

/// The result of one QP step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpCommand {
    /// The applied command (its `requested` is the QP move, or the PFC move on fallback).
    pub command: Command,
    /// How the move was obtained.
    pub outcome: QpOutcome,
    /// The PFC's unconstrained first move at this step, rad/s (the fallback).
    pub pfc_move: Joints,
}

/// Row offsets of the constraint blocks (`None`: block absent).
#[derive(Debug, Clone, Copy)]
struct Rows {
    dynamics: usize,
    u_upper: usize,
    u_lower: usize,
    du: Option<(usize, usize)>,
    theta_upper: usize,
    theta_lower: usize,
    pitch: Option<(usize, usize)>,
    total: usize,
    equalities: usize,
}

/// Sorted CSC assembly from `(row, col, value)` triplets (no duplicates).
fn csc(rows: usize, cols: usize, mut entries: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    entries.sort_by_key(|&(r, c, _)| (c, r));
    let mut colptr = vec![0; cols + 1];
    for &(_, c, _) in &entries {
        colptr[c + 1] += 1;
    }
    for c in 0..cols {
        colptr[c + 1] += colptr[c];
    }
    let rowval = entries.iter().map(|e| e.0).collect();
    let nzval = entries.iter().map(|e| e.2).collect();
    CscMatrix::new(rows, cols, colptr, rowval, nzval)
}

/// Index of entry (row, col) in the values of `m`.
fn slot(m: &CscMatrix<f64>, row: usize, col: usize) -> Option<usize> {
    let (start, end) = (m.colptr[col], m.colptr[col + 1]);
    m.rowval[start..end]
        .binary_search(&row)
        .ok()
        .map(|k| start + k)
}

/// The constrained predictive controller. It owns a [`Pfc`] that keeps the independent model,
/// the auto-compensation and the limits, and supplies the fallback move.
pub struct QpController {
    pfc: Pfc,
    config: QpConfig,
    horizon: usize,
    inputs: usize,
    rows: Rows,
    solver: DefaultSolver<f64>,
    p_values: Vec<f64>,
    q: Vec<f64>,
    a_values: Vec<f64>,
    b: Vec<f64>,
    /// Slots of the upper triangle of each sample's theta block in `p_values`:
    /// `[(0,0), (0,1), (1,1)]` (only the first in the single layout).
    p_slots: Vec<[usize; 3]>,
    /// Slots of the pitch rows in `a_values`: `[upper, lower][input]`.
    a_slots: Vec<[[usize; 2]; 2]>,
    /// Nominal angles theta_nom(i+1), rad.
    nominal: Vec<Joints>,
    /// The last solution, for the warm start of the nominal trajectory.
    previous: Vec<f64>,
    warm: bool,
}

impl std::fmt::Debug for QpController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpController")
            .field("pfc", &self.pfc)
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

impl QpController {
    /// A controller on `model` with the PFC parameters `pfc` (sample time, reference, model
    /// compensation, limits, fallback) and the QP parameters `qp`.
    pub fn new(pfc: PfcConfig, qp: QpConfig, model: ProcessModel) -> Result<Self, ConfigError> {
        qp.validate("qp")?;
        let pfc = Pfc::new(pfc, model)?;
        let n = qp.horizon_steps;
        let nu = pfc.model().layout().inputs();
        let paired = nu == 2;
        let dt = pfc.config().sample_time;
        let has_rate = pfc.limiter().max_step.is_finite();
        let block = nu * n;
        let mut next = block;
        let mut take = |size: usize| {
            let start = next;
            next += size;
            start
        };
        let u_upper = take(block);
        let u_lower = take(block);
        let du = has_rate.then(|| (take(block), take(block)));
        let theta_upper = take(block);
        let theta_lower = take(block);
        let pitch = paired.then(|| (take(n), take(n)));
        let rows = Rows {
            dynamics: 0,
            u_upper,
            u_lower,
            du,
            theta_upper,
            theta_lower,
            pitch,
            total: next,
            equalities: block,
        };
        let cols = 2 * nu * n;
        let cu = |i: usize, j: usize| i * 2 * nu + j;
        let ct = |i: usize, j: usize| i * 2 * nu + nu + j;
        let ri = |start: usize, i: usize, j: usize| start + i * nu + j;
        // A representative linearisation for the initial values (and equilibration).
        let lin = pfc.model().evaluate(&Joints::zeros());
        let r = qp.move_weight;
        let mut p = Vec::new();
        let mut a = Vec::new();
        for i in 0..n {
            for j in 0..nu {
                let diag = 2.0 * r * if i + 1 < n { 2.0 } else { 1.0 } + 2.0 * qp.speed_weight;
                p.push((cu(i, j), cu(i, j), diag));
                if i > 0 {
                    p.push((cu(i - 1, j), cu(i, j), -2.0 * r));
                }
                for k in 0..=j {
                    p.push((ct(i, k), ct(i, j), 1.0));
                }
                a.push((ri(rows.dynamics, i, j), cu(i, j), -dt));
                a.push((ri(rows.dynamics, i, j), ct(i, j), 1.0));
                if i + 1 < n {
                    a.push((ri(rows.dynamics, i + 1, j), ct(i, j), -1.0));
                }
                a.push((ri(u_upper, i, j), cu(i, j), 1.0));
                a.push((ri(u_lower, i, j), cu(i, j), -1.0));
                if let Some((up, lo)) = du {
                    a.push((ri(up, i, j), cu(i, j), 1.0));
                    a.push((ri(lo, i, j), cu(i, j), -1.0));
                    if i + 1 < n {
                        a.push((ri(up, i + 1, j), cu(i, j), -1.0));
                        a.push((ri(lo, i + 1, j), cu(i, j), 1.0));
                    }
                }
                a.push((ri(theta_upper, i, j), ct(i, j), 1.0));
                a.push((ri(theta_lower, i, j), ct(i, j), -1.0));
                if let Some((up, lo)) = pitch {
                    a.push((up + i, ct(i, j), lin.jacobian[(1, j)]));
                    a.push((lo + i, ct(i, j), -lin.jacobian[(1, j)]));
                }
            }
        }
        let p = csc(cols, cols, p);
        let a = csc(rows.total, cols, a);
        let missing = || ConfigError::invalid("qp", "internal: QP sparsity slot missing");
        let mut p_slots = Vec::with_capacity(n);
        let mut a_slots = Vec::with_capacity(n);
        for i in 0..n {
            let mut ps = [0; 3];
            ps[0] = slot(&p, ct(i, 0), ct(i, 0)).ok_or_else(missing)?;
            if paired {
                ps[1] = slot(&p, ct(i, 0), ct(i, 1)).ok_or_else(missing)?;
                ps[2] = slot(&p, ct(i, 1), ct(i, 1)).ok_or_else(missing)?;
            }
            p_slots.push(ps);
            let mut s = [[0; 2]; 2];
            if let Some(rows) = pitch {
                for (side, row) in [rows.0, rows.1].into_iter().enumerate() {
                    for (j, entry) in s[side].iter_mut().enumerate().take(nu) {
                        *entry = slot(&a, row + i, ct(i, j)).ok_or_else(missing)?;
                    }
                }
            }
            a_slots.push(s);
        }
        let q = vec![0.0; cols];
        let b = vec![0.0; rows.total];
        let cones = [
            SupportedConeT::ZeroConeT(rows.equalities),
            SupportedConeT::NonnegativeConeT(rows.total - rows.equalities),
        ];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(qp.max_iterations)
            // Iterative refinement roughly doubled the solve time here; the interior-point
            // termination still checks the residuals against the default tolerances.
            .iterative_refinement_enable(false)
            .build()
            .map_err(|e| ConfigError::invalid("qp", format!("solver settings: {e}")))?;
        let (p_values, a_values) = (p.nzval.clone(), a.nzval.clone());
        let solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
            .map_err(|e| ConfigError::invalid("qp", format!("solver setup: {e}")))?;
        Ok(Self {
            pfc,
            config: qp,
            horizon: n,
            inputs: nu,
            rows,
            solver,
            p_values,
            q,
            a_values,
            b,
            p_slots,
            a_slots,
            nominal: vec![Joints::zeros(); n],
            previous: vec![0.0; cols],
            warm: false,
        })
    }

    /// The PFC inside (model, limits, fallback).
    pub fn pfc(&self) -> &Pfc {
        &self.pfc
    }

    /// The QP parameters.
    pub fn config(&self) -> &QpConfig {
        &self.config
    }

    /// Forgets the model state, the error history and the warm start.
    pub fn reset(&mut self) {
        self.pfc.reset();
        self.warm = false;
    }

    /// One control step with the inputs of [`Pfc::step`]. On error nothing changes.
    pub fn step(&mut self, m: &Measurement, sp: &Setpoint) -> Result<QpCommand, StepError> {
        self.pfc.observe(m, sp)?;
        let pfc_move = self.pfc.plan(m, sp);
        let outcome = self.solve(m, sp);
        let requested = if outcome.solved() {
            let mut u = Joints::zeros();
            u.as_mut_slice()[..self.inputs].copy_from_slice(&self.previous[..self.inputs]);
            u
        } else {
            pfc_move
        };
        let command = self.pfc.apply(requested, m);
        Ok(QpCommand {
            command,
            outcome,
            pfc_move,
        })
    }

    /// Updates the QP data along the nominal trajectory and solves it.
    fn solve(&mut self, m: &Measurement, sp: &Setpoint) -> QpOutcome {
        let (n, nu) = (self.horizon, self.inputs);
        let cfg = self.pfc.config();
        let (dt, u_max) = (cfg.sample_time, cfg.max_speed);
        let max_step = self.pfc.limiter().max_step;
        let Some(theta0) = self.pfc.model_angles() else {
            return QpOutcome::UpdateFallback;
        };
        let previous_move = self.pfc.previous_input();
        // Nominal inputs: the last solution shifted by one sample, else the PFC plan.
        let mut theta = theta0;
        for i in 0..n {
            let mut u = Joints::zeros();
            for j in 0..nu {
                u[j] = if self.warm {
                    self.previous[(i + 1).min(n - 1) * 2 * nu + j]
                } else {
                    self.pfc.planned_input(i)[j]
                }
                .clamp(-u_max, u_max);
            }
            theta += dt * u;
            self.nominal[i] = theta;
        }
        let model = self.pfc.model();
        let (lower, upper) = self.pfc.workspace();
        let lowest = model.joint_extremes(&m.angles, false);
        let highest = model.joint_extremes(&m.angles, true);
        let weights = [self.config.lift_weight, self.config.pitch_weight];
        let target = [sp.lift, sp.pitch];
        let measured = [m.lift, m.pitch];
        let ny = model.layout().outputs();
        let (pitch_min, pitch_max) = (
            self.config.pitch_min_deg.to_radians(),
            self.config.pitch_max_deg.to_radians(),
        );
        let r = self.config.move_weight;
        let rows = self.rows;
        for i in 0..n {
            let nominal = self.nominal[i];
            let lin = model.evaluate(&nominal);
            let error = self.pfc.predicted_error(i + 1);
            let mut offset = [0.0; 2];
            for o in 0..ny {
                let j_row = lin.jacobian.row(o);
                offset[o] = lin.outputs[o] - (j_row * nominal)[0] + error[o]
                    - reference_trajectory(target[o], measured[o], sp.alpha, i + 1);
            }
            let jac = &lin.jacobian;
            let block = |a: usize, b: usize| {
                (0..ny)
                    .map(|o| 2.0 * weights[o] * jac[(o, a)] * jac[(o, b)])
                    .sum::<f64>()
            };
            let ps = self.p_slots[i];
            self.p_values[ps[0]] = block(0, 0);
            if nu == 2 {
                self.p_values[ps[1]] = block(0, 1);
                self.p_values[ps[2]] = block(1, 1);
            }
            for j in 0..nu {
                let cu = i * 2 * nu + j;
                let ct = cu + nu;
                self.q[cu] = if i == 0 {
                    -2.0 * r * previous_move[j]
                } else {
                    0.0
                };
                self.q[ct] = (0..ny)
                    .map(|o| 2.0 * weights[o] * jac[(o, j)] * offset[o])
                    .sum();
                let ri = |start: usize| start + i * nu + j;
                self.b[ri(rows.dynamics)] = if i == 0 { theta0[j] } else { 0.0 };
                self.b[ri(rows.u_upper)] = u_max;
                self.b[ri(rows.u_lower)] = u_max;
                if let Some((up, lo)) = rows.du {
                    let carry = if i == 0 { previous_move[j] } else { 0.0 };
                    self.b[ri(up)] = max_step + carry;
                    self.b[ri(lo)] = max_step - carry;
                }
                self.b[ri(rows.theta_upper)] = upper[j] - (highest[j] - theta0[j]);
                self.b[ri(rows.theta_lower)] = -(lower[j] - (lowest[j] - theta0[j]));
            }
            if let Some((up, lo)) = rows.pitch {
                let s = self.a_slots[i];
                for j in 0..nu {
                    self.a_values[s[0][j]] = jac[(1, j)];
                    self.a_values[s[1][j]] = -jac[(1, j)];
                }
                // The pitch offset without the reference: c_pitch(i).
                let c = offset[1] + reference_trajectory(target[1], measured[1], sp.alpha, i + 1);
                self.b[up + i] = pitch_max - c;
                self.b[lo + i] = c - pitch_min;
            }
        }
        let updated = self
            .solver
            .update_P(&self.p_values)
            .and_then(|_| self.solver.update_q(&self.q))
            .and_then(|_| self.solver.update_A(&self.a_values))
            .and_then(|_| self.solver.update_b(&self.b));
        if updated.is_err() {
            self.warm = false;
            return QpOutcome::UpdateFallback;
        }
        self.solver.solve();
        let solution = &self.solver.solution;
        if solution.status != SolverStatus::Solved {
            self.warm = false;
            return QpOutcome::SolverFallback(solution.status);
        }
        if solution.x.iter().any(|v| !v.is_finite()) {
            self.warm = false;
            return QpOutcome::NonFiniteFallback;
        }
        self.previous.copy_from_slice(&solution.x);
        self.warm = true;
        QpOutcome::Solved {
            iterations: solution.iterations,
        }
    }
}
