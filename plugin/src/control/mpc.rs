//! `mpc`: receding-horizon control of the wheel loads.
//!
//! Every step, over a horizon of `horizon` blocks of `block_steps` physics steps each, it minimises
//! the predicted
//!
//! ```text
//! sum_b ( W_b² + r sum_i (u_i,b / Q_st)² )  +  s_N' P_f s_N
//! ```
//!
//! on the same design model as [`super::ClippedLq`] (the linear 7-DOF vehicle, the road as a
//! state, the coil's lag as four more states; `P_f` the infinite-horizon LQ cost at the block
//! step, so that with no constraint active the plan is the LQ law's), with the commanded forces
//! held over each block and kept inside each damper's allowed set Omega(v) linearised at the
//! damper velocities now (a box per corner). The quadratic programme (`4 horizon` variables,
//! their boxes) is condensed once; a step forms its linear term and its boxes and solves it
//! exactly (`BoxQp`: the last step's active set checked against the KKT conditions and mended
//! by active-set updates, the Clarabel interior-point solver where none passes). The first
//! block's forces are the demand. With rear preview (roads), the front road estimate a wheelbase
//! ago gives the rear wheels' road over the horizon. If the solver does not converge, the
//! unconstrained plan's first move stands in (projected onto Omega, as always).
//!
//! The forces of the blocks after the first `constrained_blocks` are free (the velocities, and so
//! the allowed sets, change over the horizon): they are eliminated exactly when the problem is
//! condensed, leaving a QP in the boxed blocks' forces alone (4 variables by default). Plans
//! move little from one step to the next, so the last plan's active set mostly holds: a step
//! takes about 0.35 us, against some 18 us with the interior-point solver at every step (see the
//! benchmarks' README).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use nalgebra::DMatrix;

use super::lq::design::ZETA;
use super::lq::{rear_delay_steps, riccati, FrontRoadLine, LqConfig, ModelFront, Regulator, NS};
use super::{Command, Controller, Dampers, Demand, Demands, Sensors, CORNERS};
use crate::damper::DamperLaw;

/// Most boxed blocks a plan may have: each plan solves a QP of four variables a boxed block, and
/// its cost grows with about the cube of their number (on the project's machine a plan with 1
/// boxed block takes some 20 us, with 8 about 2 ms, with 20 about 10 ms, with 100 over a
/// second: a 4 s run did not end in five minutes).
pub const MAX_CONSTRAINED_BLOCKS: usize = 20;

/// Options of `mpc`. Units in each field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcConfig {
    /// The design model, weights, lag, speed and estimator (as `clipped-lq`'s).
    pub lq: LqConfig,
    /// Physics steps per prediction block.
    pub block_steps: usize,
    /// Blocks in the horizon.
    pub horizon: usize,
    /// Leading blocks whose forces are boxed by Omega at today's velocities (the rest are free:
    /// the velocities, and so the allowed sets, change over the horizon).
    pub constrained_blocks: usize,
}

impl Default for MpcConfig {
    fn default() -> Self {
        Self {
            lq: LqConfig::default(),
            // 2.5 ms blocks over 25 ms; chosen on assets/tune/train-d-25kmh.toml (3x3x3 sweep of
            // 5/10/20 steps, 4/10/20 blocks, 1/2/4 boxed blocks: all within 2 % of each other).
            block_steps: 5,
            horizon: 10,
            constrained_blocks: 1,
        }
    }
}

/// The condensed problem over the constrained blocks' forces `U` (the free blocks eliminated):
/// predicted cost `U'HU + 2 (F_s s0 + F_w w)'U + const`.
#[derive(Clone, Debug)]
pub(crate) struct Condensed {
    /// Blocks.
    pub n: usize,
    /// Variables of the reduced problem (4 per constrained block).
    pub nu: usize,
    /// Road channels given over the horizon (2: the rear wheels; 4: all).
    pub wheels: usize,
    /// `F_s`, row-major (4n x NS).
    f_s: Vec<f64>,
    /// `F_w`, row-major (4n x wheels n): per block increments of the given wheels' roads.
    f_w: Vec<f64>,
    /// First move of the unconstrained plan, `-(H^-1)[0..4] f` as rows on `f` (4 x 4n).
    first_free: Vec<f64>,
    /// `H` (upper triangle, CSC) for the solver.
    pub h: CscMatrix<f64>,
    /// The road filter's factor over one block.
    pub a_road: f64,
}

/// `(m + m') / 2`: a matrix made symmetric against rounding.
fn symmetric(m: DMatrix<f64>) -> DMatrix<f64> {
    (&m + m.transpose()) * 0.5
}

/// The free blocks `b = n-1 .. c` eliminated by a backward Riccati recursion: the value of the
/// state at block `c`, `V(s) = s'P s + 2 s'p`, with `p_b = A'(M~ E w_b) + Phi_b p_{b+1}`,
/// `M = Q_{b+1} + P_{b+1}`, `M~ = M - M B S^-1 B'M`, `Phi_b = A'(I - M B S^-1 B')`,
/// `S = R + B'M B`. Returns `P` at block `c`, and each free block's `Phi_b` and `A' M~ E`.
#[allow(clippy::type_complexity)]
fn free_blocks(
    reg: &Regulator,
    p_f: &DMatrix<f64>,
    e: &DMatrix<f64>,
    n: usize,
    c: usize,
) -> Result<(DMatrix<f64>, Vec<DMatrix<f64>>, Vec<DMatrix<f64>>), String> {
    let (a, b, q, r) = (&reg.a, &reg.b, &reg.q, &reg.r);
    let mut p_b = DMatrix::<f64>::zeros(NS, NS);
    let mut phi = vec![DMatrix::<f64>::zeros(0, 0); n];
    let mut lw = vec![DMatrix::<f64>::zeros(0, 0); n];
    for bk in (c..n).rev() {
        let m = if bk + 1 == n { p_f } else { q } + &p_b;
        let mb = &m * b;
        let chol = (r + b.transpose() * &mb)
            .cholesky()
            .ok_or("mpc: the free blocks' stage Hessian is not positive definite")?;
        let m_tilde = symmetric(&m - &mb * chol.solve(&mb.transpose()));
        let pass = DMatrix::<f64>::identity(NS, NS) - &mb * chol.solve(&b.transpose());
        phi[bk] = a.transpose() * pass;
        lw[bk] = a.transpose() * &m_tilde * e;
        p_b = symmetric(a.transpose() * &m_tilde * a);
    }
    Ok((p_b, phi, lw))
}

impl Condensed {
    /// Condense the regulator's problem at block step `h` for `n` blocks, the road increments of
    /// `wheels` wheels (the last `wheels` of FL FR RL RR) known over the horizon.
    ///
    /// The free blocks are eliminated by a backward Riccati recursion from the horizon's end to
    /// the last boxed block (the value of the state there, `s'P s + 2 s'p(w)`, the exact minimum
    /// over the free forces), and only the boxed blocks are condensed densely against it: the
    /// set-up grows with the horizon, not with its cube (a horizon of 700 blocks took 46 s and
    /// 256 MB condensed whole and its free part inverted).
    pub fn new(
        cfg: &LqConfig,
        h: f64,
        n: usize,
        wheels: usize,
        constrained_blocks: usize,
    ) -> Result<Self, String> {
        let reg = Regulator::new(cfg, h);
        let (a, b, q, r) = (&reg.a, &reg.b, &reg.q, &reg.r);
        let p_f = riccati::dare(a, b, q, r).map_err(|e| format!("mpc: {e}"))?;
        let c = constrained_blocks.clamp(1, n);
        let nu = CORNERS * c;
        let nw = wheels * n;
        let mut e = DMatrix::zeros(NS, wheels);
        for w in 0..wheels {
            e[(ZETA + 4 - wheels + w, w)] = 1.0;
        }
        // The state's weight after block b - 1 (at s_b): P_f at the horizon's end.
        let q_at = |bk: usize| if bk == n { &p_f } else { q };
        let (p_b, phi, lw) = free_blocks(&reg, &p_f, &e, n, c)?;
        // The boxed blocks 0..c, the value of s_c as their terminal cost: s_c'(Q_c + P_c)s_c
        // plus 2 s_c' sum_k L_k w_k, L_k = Phi_c .. Phi_{k-1} (A' M~_k E).
        let terminal = q_at(c) + &p_b;
        let mut powers = vec![DMatrix::<f64>::identity(NS, NS)];
        for k in 1..=c {
            let next = a * &powers[k - 1];
            powers.push(next);
        }
        let mut hm = DMatrix::<f64>::zeros(nu, nu);
        let mut f_s = DMatrix::<f64>::zeros(nu, NS);
        let mut f_w = DMatrix::<f64>::zeros(nu, nw);
        let mut gu = DMatrix::<f64>::zeros(NS, nu);
        for bk in 1..=c {
            let qb = if bk == c { &terminal } else { q };
            // the block rows of s_b's input maps
            let mut gw = DMatrix::<f64>::zeros(NS, nw);
            for j in 0..bk {
                let m = &powers[bk - 1 - j];
                gu.view_mut((0, CORNERS * j), (NS, CORNERS)).copy_from(&(m * b));
                gw.view_mut((0, wheels * j), (NS, wheels)).copy_from(&(m * &e));
            }
            let guq = gu.transpose() * qb;
            hm += &guq * &gu;
            f_s += &guq * &powers[bk];
            f_w += &guq * &gw;
        }
        // (gu is now s_c's map of the boxed forces.)
        let gut = gu.transpose();
        let mut chain = DMatrix::<f64>::identity(NS, NS);
        for k in c..n {
            let mut block = f_w.view_mut((0, wheels * k), (nu, wheels));
            block += &gut * (&chain * &lw[k]);
            chain = &chain * &phi[k];
        }
        for j in 0..c {
            let mut blk = hm.view_mut((CORNERS * j, CORNERS * j), (CORNERS, CORNERS));
            blk += r;
        }
        let hm = symmetric(hm);
        let h_inv = hm.clone().try_inverse().ok_or("mpc: singular condensed Hessian")?;
        let flat = |m: &DMatrix<f64>| -> Vec<f64> {
            (0..m.nrows())
                .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
                .map(|(i, j)| m[(i, j)])
                .collect()
        };
        let first = -h_inv.rows(0, CORNERS).into_owned();
        let mut dense = vec![vec![0.0; nu]; nu];
        for (i, row) in dense.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                if j >= i {
                    *v = hm[(i, j)];
                }
            }
        }
        Ok(Self {
            n,
            nu,
            wheels,
            f_s: flat(&f_s),
            f_w: flat(&f_w),
            first_free: flat(&first),
            h: CscMatrix::from(&dense),
            a_road: (-reg.model.omega_c_rps * h).exp(),
        })
    }

    /// The linear term `F_s s0 + F_w w` into `f`; `w` the road increments, block-major.
    pub fn linear_term(&self, s0: &[f64; NS], w: &[f64], f: &mut [f64]) {
        let nw = self.wheels * self.n;
        for (i, fi) in f.iter_mut().enumerate() {
            let rs = &self.f_s[i * NS..(i + 1) * NS];
            let mut acc: f64 = rs.iter().zip(s0.iter()).map(|(a, b)| a * b).sum();
            if !w.is_empty() {
                let rw = &self.f_w[i * nw..(i + 1) * nw];
                acc += rw.iter().zip(w.iter()).map(|(a, b)| a * b).sum::<f64>();
            }
            *fi = acc;
        }
    }

    /// The unconstrained plan's first move for linear term `f`.
    pub fn first_free_move(&self, f: &[f64]) -> [f64; CORNERS] {
        let nu = self.nu;
        [0, 1, 2, 3].map(|o| {
            self.first_free[o * nu..(o + 1) * nu].iter().zip(f.iter()).map(|(a, b)| a * b).sum()
        })
    }
}

/// The box-constrained QP `min 1/2 U'HU + f'U, lo <= U <= hi` and its solvers, kept from step to
/// step.
///
/// A strictly convex QP has one minimum, and a point is it exactly when it meets the KKT
/// conditions: each variable between its bounds with no gradient, or at a bound with the descent
/// direction pointing out of its box. So a step first guesses which variables sit at which bound
/// (the last plan's, then the primal-dual active-set update of Hintermüller, Ito and Kunisch
/// (2002) on what the guess left wrong, a few times), solves the free variables' equations
/// exactly (Cholesky) and checks the conditions; only when no guess passes does the Clarabel
/// interior-point solver solve it, and its answer is then polished the same way (the bounds it
/// ends near taken as the guess, and updated as above). Plans move little from one step to the
/// next, so the guess of the last plan mostly holds: a plan then costs a few hundred
/// instructions instead of the interior-point method's iterations (about 20 us), and the plan
/// is the exact minimum (to rounding) rather than one to the solver's tolerance, whichever path
/// found it.
pub(crate) struct BoxQp {
    solver: DefaultSolver<f64>,
    /// `H`, whole and dense (nu x nu, row-major).
    h: Vec<f64>,
    f: Vec<f64>,
    /// `[hi; -lo]`, the solver's form of the boxes.
    bounds: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Each variable's place in the guess: -1 at its lower bound, 1 at its upper, 0 between.
    side: Vec<i8>,
    /// The guess's point, and scratch for its free variables' equations.
    x: Vec<f64>,
    free: Vec<usize>,
    m: Vec<f64>,
    rhs: Vec<f64>,
    /// Whether a plan starts from the last plan's guess (else straight from the interior-point
    /// solver's point: for tests of its polishing).
    guess: bool,
    /// Solves that did not converge (the unconstrained first move was used).
    pub failures: u64,
    /// Plans the interior-point solver was called for.
    pub interior_point_solves: u64,
}

/// Primal-dual active-set updates tried after the last plan's guess before the interior-point
/// solver is called.
const ACTIVE_SET_UPDATES: usize = 4;

/// How near a bound (a fraction of its box's width) a variable of the interior-point solution
/// is taken to sit on it, for the guess that polishes it (the active-set updates then mend a
/// wrong one): the solver stops at a duality gap of 1e-6 relative, its point inside the box by
/// about the square root of that.
const AT_BOUND: f64 = 1e-3;

/// The relative rounding allowed in a KKT check (of the gradient against the terms that make it,
/// of a free variable against its box's width): some 1e6 times the f64 epsilon, the Cholesky
/// solution of a system with a condition number up to about 1e6 rounded.
const KKT_ROUNDING: f64 = 1e-9;

impl BoxQp {
    pub fn new(c: &Condensed) -> Result<Self, crate::Error> {
        let nu = c.nu;
        let nc = nu;
        // constraints [I; -I] U[..nc] + s = [hi; -lo], s >= 0
        let mut rows = vec![vec![0.0; nu]; 2 * nc];
        for i in 0..nc {
            rows[i][i] = 1.0;
            rows[nc + i][i] = -1.0;
        }
        let a = CscMatrix::from(&rows);
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(40)
            .tol_gap_abs(1e-7)
            .tol_gap_rel(1e-6)
            .tol_feas(1e-7)
            .build()
            .map_err(|e| format!("mpc: solver settings: {e}"))?;
        let bounds = vec![1.0; 2 * nc];
        let f = vec![0.0; nu];
        let cones = [NonnegativeConeT(2 * nc)];
        let solver = DefaultSolver::new(&c.h, &f, &a, &bounds, &cones, settings)
            .map_err(|e| format!("mpc: solver: {e:?}"))?;
        let mut h = vec![0.0; nu * nu];
        for col in 0..nu {
            for k in c.h.colptr[col]..c.h.colptr[col + 1] {
                let row = c.h.rowval[k];
                h[row * nu + col] = c.h.nzval[k];
                h[col * nu + row] = c.h.nzval[k];
            }
        }
        Ok(Self {
            solver,
            h,
            f,
            bounds,
            lo: vec![0.0; nu],
            hi: vec![0.0; nu],
            side: vec![0; nu],
            x: vec![0.0; nu],
            free: Vec::with_capacity(nu),
            m: vec![0.0; nu * nu],
            rhs: vec![0.0; nu],
            guess: true,
            failures: 0,
            interior_point_solves: 0,
        })
    }

    /// Solve with linear term `self.f` (filled by the caller) and per-corner boxes `[lo, hi]`
    /// held over the horizon; the first block's forces, or `None` if it did not converge.
    pub fn solve(&mut self, boxes: &[[f64; 2]; CORNERS]) -> Option<[f64; CORNERS]> {
        let nc = self.lo.len();
        for k in 0..nc {
            let [lo, hi] = boxes[k % CORNERS];
            self.lo[k] = lo;
            self.hi[k] = hi;
        }
        if self.guess && self.settle() {
            return Some(self.first_block());
        }
        self.interior_point_solves += 1;
        // (the boxes in the solver's form only for the solver)
        for k in 0..nc {
            self.bounds[k] = self.hi[k];
            self.bounds[nc + k] = -self.lo[k];
        }
        self.solver.update_q(&self.f).ok()?;
        self.solver.update_b(&self.bounds).ok()?;
        self.solver.solve();
        match self.solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let x = &self.solver.solution.x;
                let found = [x[0], x[1], x[2], x[3]];
                for k in 0..nc {
                    let (lo, hi) = (self.lo[k], self.hi[k]);
                    let near = AT_BOUND * (hi - lo);
                    self.side[k] = if x[k] - lo <= near {
                        -1
                    } else if hi - x[k] <= near {
                        1
                    } else {
                        0
                    };
                }
                if self.settle() {
                    Some(self.first_block())
                } else {
                    // (polishing failed: the solver's point, to its tolerance, as it is)
                    self.side.fill(0);
                    Some(found)
                }
            }
            _ => {
                self.side.fill(0);
                None
            }
        }
    }

    fn first_block(&self) -> [f64; CORNERS] {
        [self.x[0], self.x[1], self.x[2], self.x[3]]
    }

    /// The exact minimum from the last plan's guess and a few active-set updates, if one of them
    /// meets the KKT conditions (then in `self.x`, the guess in `self.side`).
    fn settle(&mut self) -> bool {
        for _ in 0..=ACTIVE_SET_UPDATES {
            if self.kkt_point() {
                return true;
            }
            if !self.update_guess() {
                return false;
            }
        }
        false
    }

    /// The primal-dual active-set update of the guess from its point in `self.x` (a variable
    /// past a bound goes to it; one at a bound whose gradient pulls it inwards is freed);
    /// false when it changes nothing or the point could not be formed.
    fn update_guess(&mut self) -> bool {
        let nu = self.lo.len();
        if !self.x.iter().all(|x| x.is_finite()) {
            return false;
        }
        let mut changed = false;
        for i in 0..nu {
            let g = self.gradient(i);
            let side = match self.side[i] {
                0 if self.x[i] < self.lo[i] => -1,
                0 if self.x[i] > self.hi[i] => 1,
                -1 if g < 0.0 => 0,
                1 if g > 0.0 => 0,
                s => s,
            };
            changed |= side != self.side[i];
            self.side[i] = side;
        }
        changed
    }

    /// Component `i` of the gradient `H x + f` at `self.x`.
    fn gradient(&self, i: usize) -> f64 {
        self.gradient_and_size(i).0
    }

    /// [`Self::gradient`] and the size of the terms that make it, `sum_j |H_ij x_j| + |f_i|` (the
    /// scale its rounding is judged on), in one pass over the row.
    fn gradient_and_size(&self, i: usize) -> (f64, f64) {
        let nu = self.lo.len();
        let row = &self.h[i * nu..(i + 1) * nu];
        let (mut g, mut size) = (0.0, 0.0);
        for (h, x) in row.iter().zip(&self.x) {
            g += h * x;
            size += (h * x).abs();
        }
        (g + self.f[i], size + self.f[i].abs())
    }

    /// Form the guess's point in `self.x` (bound variables at their bounds, the free ones solving
    /// their equations `H_FF x_F = -(f_F + H_FB x_B)`) and say whether it meets the KKT
    /// conditions (to [`KKT_ROUNDING`]).
    fn kkt_point(&mut self) -> bool {
        let nu = self.lo.len();
        self.free.clear();
        for i in 0..nu {
            match self.side[i] {
                -1 => self.x[i] = self.lo[i],
                1 => self.x[i] = self.hi[i],
                _ => self.free.push(i),
            }
        }
        let nf = self.free.len();
        for (a, &i) in self.free.iter().enumerate() {
            let row = &self.h[i * nu..(i + 1) * nu];
            let mut r = -self.f[i];
            for j in 0..nu {
                if self.side[j] != 0 {
                    r -= row[j] * self.x[j];
                }
            }
            self.rhs[a] = r;
            for (b, &j) in self.free.iter().enumerate() {
                self.m[a * nf + b] = row[j];
            }
        }
        // Cholesky, L in the lower triangle of `m`.
        for a in 0..nf {
            for b in 0..=a {
                let mut s = self.m[a * nf + b];
                for k in 0..b {
                    s -= self.m[a * nf + k] * self.m[b * nf + k];
                }
                if a == b {
                    // (not positive, or NaN: no Cholesky factor)
                    if s.is_nan() || s <= 0.0 {
                        return false;
                    }
                    self.m[a * nf + a] = s.sqrt();
                } else {
                    self.m[a * nf + b] = s / self.m[b * nf + b];
                }
            }
        }
        for a in 0..nf {
            let mut s = self.rhs[a];
            for k in 0..a {
                s -= self.m[a * nf + k] * self.rhs[k];
            }
            self.rhs[a] = s / self.m[a * nf + a];
        }
        for a in (0..nf).rev() {
            let mut s = self.rhs[a];
            for k in a + 1..nf {
                s -= self.m[k * nf + a] * self.rhs[k];
            }
            self.rhs[a] = s / self.m[a * nf + a];
        }
        for (a, &i) in self.free.iter().enumerate() {
            self.x[i] = self.rhs[a];
        }
        let mut ok = true;
        for i in 0..nu {
            let (lo, hi) = (self.lo[i], self.hi[i]);
            match self.side[i] {
                0 => {
                    let slack = KKT_ROUNDING * (hi - lo);
                    if !(self.x[i] >= lo - slack && self.x[i] <= hi + slack) {
                        ok = false;
                    }
                }
                s => {
                    let (g, size) = self.gradient_and_size(i);
                    let slack = KKT_ROUNDING * size;
                    // at the lower bound the gradient may not be negative, at the upper positive
                    if f64::from(s) * g > slack {
                        ok = false;
                    }
                }
            }
        }
        if ok {
            for i in 0..nu {
                self.x[i] = self.x[i].clamp(self.lo[i], self.hi[i]);
            }
        }
        ok
    }

    pub fn f_mut(&mut self) -> &mut [f64] {
        &mut self.f
    }
}

/// The receding-horizon problem, condensed once and solved at each step: the planning part of
/// [`Mpc`], for any source of the state and of the road ahead (an estimator and the front road,
/// or, in `honker bound`, the true state and the whole road).
pub struct Planner {
    plan: Condensed,
    qp: BoxQp,
}

impl Planner {
    /// The problem of `cfg`'s design model at blocks of `block_steps` steps, `horizon` blocks, the
    /// first `constrained_blocks` boxed, the road increments of the last `wheels` wheels (of FL FR
    /// RL RR: 0, 2 for the rear, 4 for all) given over the horizon.
    pub fn new(
        cfg: &LqConfig,
        block_steps: usize,
        horizon: usize,
        wheels: usize,
        constrained_blocks: usize,
    ) -> Result<Self, crate::Error> {
        let h = cfg.dt_s * block_steps as f64;
        let plan = Condensed::new(cfg, h, horizon, wheels, constrained_blocks)?;
        let qp = BoxQp::new(&plan).map_err(|e| e.to_string())?;
        Ok(Self { plan, qp })
    }

    /// The road filter's factor over one block (the increment of a road over a block is
    /// `z_{b+1} - a z_b`).
    pub fn a_road(&self) -> f64 {
        self.plan.a_road
    }

    /// Solves that did not converge so far (the unconstrained plan's first move stood in).
    pub fn failures(&self) -> u64 {
        self.qp.failures
    }

    /// The first block's forces (per Q_st) for the regulator state `s0` (`[x, T_prev / Q_st]`),
    /// the given wheels' road increments `w` over the horizon (block-major; empty: none known)
    /// and the boxes `[lo, hi]` (per Q_st) of each corner.
    pub fn plan(
        &mut self,
        s0: &[f64; NS],
        w: &[f64],
        boxes: &[[f64; 2]; CORNERS],
    ) -> [f64; CORNERS] {
        self.plan.linear_term(s0, w, self.qp.f_mut());
        match self.qp.solve(boxes) {
            Some(u) => u,
            None => {
                self.qp.failures += 1;
                self.plan.first_free_move(&self.qp.f)
            }
        }
    }
}

/// A corner's box for the planner: Omega(v) per Q_st, widened to a width of at least 1e-6 (a box
/// of zero width, no velocity and no friction, has no interior for the solver).
pub fn omega_box(law: &dyn DamperLaw, v_mps: f64, q_st_n: f64) -> [f64; 2] {
    let o = law.allowed(if v_mps.is_finite() { v_mps } else { 0.0 });
    let lo = o.min_n / q_st_n;
    [lo, (o.max_n / q_st_n).max(lo + 1e-6)]
}

/// The receding-horizon controller (see the module).
pub struct Mpc {
    cfg: MpcConfig,
    front: ModelFront,
    planner: Planner,
    line: Option<FrontRoadLine>,
    w: Vec<f64>,
}

impl std::fmt::Debug for Mpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mpc").field("cfg", &self.cfg).finish()
    }
}

impl Mpc {
    /// Design: the estimator, the condensed problem, the solver.
    pub fn new(cfg: MpcConfig) -> Result<Self, crate::Error> {
        cfg.lq.check()?;
        if cfg.block_steps == 0 || cfg.horizon == 0 || cfg.block_steps * cfg.horizon > 10_000 {
            return Err(crate::Error::Invalid(format!(
                "mpc: `block_steps` and `horizon` must be at least 1 and their product at most \
                 10000, found {} and {}",
                cfg.block_steps, cfg.horizon
            )));
        }
        if !(1..=MAX_CONSTRAINED_BLOCKS).contains(&cfg.constrained_blocks) {
            return Err(crate::Error::Invalid(format!(
                "mpc: `constrained_blocks` must be from 1 to {MAX_CONSTRAINED_BLOCKS} (each \
                 plan's QP grows with the cube of its boxed blocks), found {}",
                cfg.constrained_blocks
            )));
        }
        let lq = &cfg.lq;
        let delay = rear_delay_steps(lq);
        let preview = lq.rear_preview && delay >= cfg.block_steps * cfg.horizon;
        let wheels = if preview { 2 } else { 0 };
        let planner =
            Planner::new(lq, cfg.block_steps, cfg.horizon, wheels, cfg.constrained_blocks)?;
        let front = ModelFront::new(lq, &Regulator::new(lq, lq.dt_s).model)?;
        Ok(Self {
            line: preview.then(|| FrontRoadLine::new(delay)),
            w: vec![0.0; wheels * cfg.horizon],
            cfg,
            front,
            planner,
        })
    }

    fn plan(&mut self, st: &[f64; NS], boxes: &[[f64; 2]; CORNERS]) -> [f64; CORNERS] {
        let m = self.cfg.block_steps;
        let mut have_w = false;
        if let Some(line) = self.line.as_ref() {
            if let Some(h) = line.rear_ahead(m * self.cfg.horizon) {
                let a = self.planner.a_road();
                for bk in 0..self.cfg.horizon {
                    let (z0, z1) = (h[bk * m], h[(bk + 1) * m]);
                    self.w[2 * bk] = z1[0] - a * z0[0];
                    self.w[2 * bk + 1] = z1[1] - a * z0[1];
                }
                have_w = true;
            }
        }
        let w: &[f64] = if have_w { &self.w } else { &[] };
        self.planner.plan(st, w, boxes)
    }
}

impl Controller for Mpc {
    fn name(&self) -> &str {
        "mpc"
    }

    fn demand(&mut self, s: &Sensors, dampers: &Dampers, _h: &[bool; CORNERS], out: &mut Demands) {
        let st = self.front.sense(s);
        if let Some(line) = self.line.as_mut() {
            line.push([st[ZETA], st[ZETA + 1]]);
        }
        let q_st = self.front.q_st_n;
        let boxes =
            [0, 1, 2, 3].map(|i| omega_box(&dampers[i], s.corners[i].damper_velocity_mps, q_st));
        let u = self.plan(&st, &boxes);
        *out = u.map(|f| Demand::Force(f * q_st));
    }

    fn applied(&mut self, s: &Sensors, dampers: &Dampers, out: &Command) {
        self.front.applied(s, dampers, out);
    }

    fn solver_failures(&self) -> u64 {
        self.planner.failures()
    }

    fn tyre_load_estimate_n(&self) -> Option<[f64; CORNERS]> {
        self.front.tyre_load_estimate_n()
    }

    fn reset(&mut self) {
        self.front.reset();
        if let Some(l) = self.line.as_mut() {
            l.reset();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The condensed problem from its definition: every block's state stacked,
    /// `S = Phi s0 + Gamma U + Psi w`, cost `S' Qbar S + U' Rbar U` over all `n` blocks' forces,
    /// then the free blocks minimised out by the Schur complement of their Hessian (dense, with
    /// an inverse: what the recursion replaces). Returns `(H, F_s, F_w)` of the boxed blocks.
    fn by_definition(
        cfg: &LqConfig,
        h: f64,
        n: usize,
        wheels: usize,
        c: usize,
    ) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let reg = Regulator::new(cfg, h);
        let (a, b, q, r) = (&reg.a, &reg.b, &reg.q, &reg.r);
        let p_f = riccati::dare(a, b, q, r).unwrap();
        let (nu, nw) = (CORNERS * n, wheels * n);
        let mut e = DMatrix::zeros(NS, wheels);
        for w in 0..wheels {
            e[(ZETA + 4 - wheels + w, w)] = 1.0;
        }
        let mut phi = DMatrix::zeros(NS * n, NS);
        let mut gamma = DMatrix::zeros(NS * n, nu);
        let mut psi = DMatrix::zeros(NS * n, nw);
        let mut qbar = DMatrix::zeros(NS * n, NS * n);
        let mut rbar = DMatrix::zeros(nu, nu);
        let mut ak = DMatrix::<f64>::identity(NS, NS);
        let mut powers = vec![ak.clone()];
        for bk in 1..=n {
            ak = a * &ak;
            powers.push(ak.clone());
            phi.view_mut((NS * (bk - 1), 0), (NS, NS)).copy_from(&ak);
            for j in 0..bk {
                let m = &powers[bk - 1 - j];
                gamma.view_mut((NS * (bk - 1), CORNERS * j), (NS, CORNERS)).copy_from(&(m * b));
                psi.view_mut((NS * (bk - 1), wheels * j), (NS, wheels)).copy_from(&(m * &e));
            }
            let qb = if bk == n { &p_f } else { q };
            qbar.view_mut((NS * (bk - 1), NS * (bk - 1)), (NS, NS)).copy_from(qb);
            rbar.view_mut((CORNERS * (bk - 1), CORNERS * (bk - 1)), (CORNERS, CORNERS))
                .copy_from(r);
        }
        let gq = gamma.transpose() * &qbar;
        let hm = &gq * &gamma + rbar;
        let (fs, fw) = (&gq * phi, &gq * psi);
        let nc = CORNERS * c;
        if nc == nu {
            return (hm, fs, fw);
        }
        let nf = nu - nc;
        let hff_inv = hm.view((nc, nc), (nf, nf)).into_owned().try_inverse().unwrap();
        let k = hm.view((0, nc), (nc, nf)) * hff_inv;
        (
            hm.view((0, 0), (nc, nc)) - &k * hm.view((nc, 0), (nf, nc)),
            fs.rows(0, nc) - &k * fs.rows(nc, nf),
            fw.rows(0, nc) - &k * fw.rows(nc, nf),
        )
    }

    fn worst(got: &[f64], want: &DMatrix<f64>) -> (f64, f64) {
        let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let want_rows: Vec<f64> =
            (0..want.nrows()).flat_map(|i| (0..want.ncols()).map(move |j| want[(i, j)])).collect();
        assert_eq!(got.len(), want_rows.len());
        let err = got.iter().zip(want_rows.iter()).fold(0.0f64, |m, (g, w)| m.max((g - w).abs()));
        (err, scale)
    }

    /// A box QP `min 1/2 x'Hx + f'x, lo <= x <= hi` by its definition: every way of holding
    /// some variables at a bound and solving the others' equations, the feasible point of least
    /// cost (the minimum's own active set is among them). Returns the point and its cost.
    fn by_enumeration(h: &DMatrix<f64>, f: &[f64], lo: &[f64], hi: &[f64]) -> (Vec<f64>, f64) {
        let n = f.len();
        let cost = |x: &[f64]| {
            let xv = nalgebra::DVector::from_column_slice(x);
            0.5 * (xv.transpose() * h * &xv)[0] + f.iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
        };
        let mut best: Option<(Vec<f64>, f64)> = None;
        for code in 0..3usize.pow(n as u32) {
            let side: Vec<usize> = (0..n).map(|i| code / 3usize.pow(i as u32) % 3).collect();
            let mut x = vec![0.0; n];
            let free: Vec<usize> = (0..n).filter(|&i| side[i] == 0).collect();
            for i in 0..n {
                x[i] = match side[i] {
                    1 => lo[i],
                    2 => hi[i],
                    _ => 0.0,
                };
            }
            if !free.is_empty() {
                let hff = DMatrix::from_fn(free.len(), free.len(), |a, b| h[(free[a], free[b])]);
                let r = nalgebra::DVector::from_fn(free.len(), |a, _| {
                    -f[free[a]]
                        - (0..n)
                            .filter(|&j| side[j] != 0)
                            .map(|j| h[(free[a], j)] * x[j])
                            .sum::<f64>()
                });
                let xf = hff.lu().solve(&r).unwrap();
                for (a, &i) in free.iter().enumerate() {
                    x[i] = xf[a];
                }
            }
            if (0..n).all(|i| x[i] >= lo[i] - 1e-12 && x[i] <= hi[i] + 1e-12) {
                let c = cost(&x);
                if best.as_ref().is_none_or(|(_, b)| c < *b) {
                    best = Some((x, c));
                }
            }
        }
        best.unwrap()
    }

    /// The QP's exact path (the last plan's guess, active-set updates, the interior-point
    /// solver's answer polished) against the definition's minimum, on the condensed problems of
    /// one and two boxed blocks (4 and 8 variables) with linear terms and boxes drawn at random
    /// from one plan to the next, some boxes cutting the unconstrained plan and some not. Every
    /// plan's first block within 1e-9 of the largest bound's size of the enumeration's (the
    /// Cholesky and LU solutions of systems conditioned up to about 1e4, rounded), and most
    /// plans settled without the interior-point solver (the boxes drift slowly, as a run's do).
    #[test]
    fn the_box_qp_finds_the_minimum_the_enumeration_finds() {
        use rand::{Rng, SeedableRng};
        let cfg = LqConfig::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for (c, polished) in [(1, false), (2, false), (1, true), (2, true)] {
            let plan = Condensed::new(&cfg, 5.0 * cfg.dt_s, 10, 0, c).unwrap();
            let mut qp = BoxQp::new(&plan).unwrap();
            if polished {
                // no guess but the interior-point solver's: every plan by the solver, polished
                qp.guess = false;
            }
            let nu = plan.nu;
            let mut at_bounds = 0u64;
            let h = DMatrix::from_fn(nu, nu, |i, j| qp.h[i * nu + j]);
            let mut centre = [0.0; CORNERS];
            // the unconstrained minimum, -H^-1 f
            let mut free_min = vec![0.0; nu];
            let plans = 400;
            let mut worst: f64 = 0.0;
            for k in 0..plans {
                // a random walk of the unconstrained minimum and of the boxes' centres
                for v in free_min.iter_mut() {
                    *v = 0.98 * *v + 0.05 * rng.random_range(-1.0..1.0);
                }
                let f = -(&h * nalgebra::DVector::from_column_slice(&free_min));
                qp.f.copy_from_slice(f.as_slice());
                for m in centre.iter_mut() {
                    *m = 0.95 * *m + 0.1 * rng.random_range(-1.0..1.0);
                }
                let boxes = centre.map(|m| [m - 0.2, m + 0.3]);
                let got = qp.solve(&boxes).expect("solved");
                let lo: Vec<f64> = (0..nu).map(|i| boxes[i % CORNERS][0]).collect();
                let hi: Vec<f64> = (0..nu).map(|i| boxes[i % CORNERS][1]).collect();
                let (want, _) = by_enumeration(&h, &qp.f, &lo, &hi);
                at_bounds += u64::from((0..nu).any(|i| want[i] == lo[i] || want[i] == hi[i]));
                let scale = lo.iter().chain(&hi).fold(0.0f64, |m, x| m.max(x.abs()));
                for i in 0..CORNERS {
                    let err = (got[i] - want[i]).abs();
                    worst = worst.max(err / scale);
                    assert!(
                        err <= 1e-9 * scale,
                        "{nu} variables, plan {k}, corner {i}: {} against the enumeration's {} \
                         (boxes {boxes:?})",
                        got[i],
                        want[i]
                    );
                }
            }
            assert!(
                polished || qp.interior_point_solves * 10 < plans,
                "{nu} variables: the interior-point solver was called for {} of {plans} plans",
                qp.interior_point_solves
            );
            assert!(
                at_bounds > plans / 4 && at_bounds < plans,
                "{nu} variables: {at_bounds} of {plans} minima at a bound: the boxes should cut \
                 some plans and not others"
            );
            eprintln!(
                "{nu} variables{}: worst {worst:.1e} of the bounds' size, {at_bounds} of {plans} \
                 minima at a bound, {} plans by the interior-point solver",
                if polished { ", polished" } else { "" },
                qp.interior_point_solves
            );
        }
    }

    /// The recursion's condensed problem equals the definition's, for a horizon wholly boxed,
    /// mostly free, and between, with no road, the rear roads and all four given. The two differ
    /// in rounding only: a relative 1e-9 of each matrix's largest entry (the free blocks' Hessian
    /// the definition inverts has a condition number of some 1e4 here).
    #[test]
    fn the_recursion_condenses_as_the_definition_does() {
        let cfg = LqConfig::default();
        let h = 5.0 * cfg.dt_s;
        let n = 8;
        for wheels in [0, 2, 4] {
            for c in [1, 3, n] {
                let plan = Condensed::new(&cfg, h, n, wheels, c).unwrap();
                let (hm, fs, fw) = by_definition(&cfg, h, n, wheels, c);
                let mut h_got = DMatrix::<f64>::zeros(plan.nu, plan.nu);
                for col in 0..plan.nu {
                    for k in plan.h.colptr[col]..plan.h.colptr[col + 1] {
                        let row = plan.h.rowval[k];
                        h_got[(row, col)] = plan.h.nzval[k];
                        h_got[(col, row)] = plan.h.nzval[k];
                    }
                }
                for (what, got, want) in [
                    ("H", h_got.transpose().as_slice().to_vec(), &hm),
                    ("F_s", plan.f_s.clone(), &fs),
                    ("F_w", plan.f_w.clone(), &fw),
                ] {
                    if want.is_empty() {
                        continue;
                    }
                    let (err, scale) = worst(&got, want);
                    assert!(
                        err <= 1e-9 * scale,
                        "{what}, {wheels} wheels, {c} of {n} blocks boxed: off by {err:e} \
                         against a largest entry of {scale:e}"
                    );
                }
            }
        }
    }
}
