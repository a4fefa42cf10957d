//! The minimum-curvature quadratic programme over the sections' offsets (Heilmeier et al.
//! 2019, "Minimum curvature trajectory planning and control for an autonomous race car"),
//! blended with the shortest path, solved by Clarabel.
//!
//! With the line's points `p_i = inner_i + t_i·across_i` and the tangent `c_i = (p̄_{i+1} −
//! p̄_{i−1})/2` of the current line p̄ held fixed, the curvature
//! `κ_i = c_i × (p_{i+1} − 2p_i + p_{i−1}) / |c_i|³` is linear in t, so
//! `J_κ = Σ κ_i²·ds` is a quadratic in t; the path length's stand-in
//! `J_L = Σ |p_{i+1} − p_i|² / ds` is one exactly. The programme is
//!
//! `minimise (1 − λ)·J_κ/J_κ⁰ + λ·J_L/J_L⁰  subject to  lo_i ≤ t_i ≤ hi_i`
//!
//! (⁰: the values on the starting line, so that λ ∈ [0, 1] trades comparable numbers), solved
//! again around each new line until it settles ([`Settling`]).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use glam::DVec2;

use super::RacelineError;
use super::corridor::Corridor;

/// The symmetric matrix of a quadratic form, its upper triangle accumulated entry by entry.
#[derive(Clone, Default)]
struct UpperTriangle {
    /// (column, row, value) with row ≤ column, repeats summed when the matrix is built.
    entries: Vec<(usize, usize, f64)>,
}

impl UpperTriangle {
    /// Adds `value` at (i, j) and (j, i) of the full matrix.
    fn add(&mut self, i: usize, j: usize, value: f64) {
        match i.cmp(&j) {
            std::cmp::Ordering::Equal => self.entries.push((i, i, value)),
            // The full matrix gets value at both places; the triangle holds each pair once.
            std::cmp::Ordering::Less => self.entries.push((j, i, 0.5 * value)),
            std::cmp::Ordering::Greater => self.entries.push((i, j, 0.5 * value)),
        }
    }

    /// Adds `weight·r rᵀ` for the sparse row `r` (index, coefficient).
    fn add_outer(&mut self, row: &[(usize, f64)], weight: f64) {
        for &(i, a) in row {
            for &(j, b) in row {
                self.add(i, j, weight * a * b);
            }
        }
    }

    /// In compressed columns, rows ascending within a column: the form Clarabel takes.
    fn into_csc(mut self, n: usize) -> CscMatrix<f64> {
        self.entries
            .sort_unstable_by_key(|&(col, row, _)| (col, row));
        let mut colptr = vec![0; n + 1];
        let mut rowval: Vec<usize> = Vec::with_capacity(self.entries.len());
        let mut nzval: Vec<f64> = Vec::with_capacity(self.entries.len());
        let mut last = None;
        for (col, row, value) in self.entries {
            if last == Some((col, row)) {
                *nzval.last_mut().expect("a previous entry") += value;
                continue;
            }
            last = Some((col, row));
            colptr[col + 1] += 1;
            rowval.push(row);
            nzval.push(value);
        }
        for j in 0..n {
            colptr[j + 1] += colptr[j];
        }
        CscMatrix::new(n, n, colptr, rowval, nzval)
    }
}

/// The quadratic objective `½ tᵀ P t + qᵀ t` being built (its constant, which the solver
/// does not need, is left out).
#[derive(Clone)]
struct Quadratic {
    p: UpperTriangle,
    q: Vec<f64>,
}

impl Quadratic {
    fn new(n: usize) -> Self {
        Self {
            p: UpperTriangle::default(),
            q: vec![0.0; n],
        }
    }

    /// Adds `weight·(b + Σ a_j t_j)²`.
    fn add_square(&mut self, row: &[(usize, f64)], b: f64, weight: f64) {
        self.p.add_outer(row, 2.0 * weight);
        for &(j, a) in row {
            self.q[j] += 2.0 * weight * a * b;
        }
    }
}

/// The discrete curvature of the closed line `p` at each point,
/// `κ_i = c_i × s_i / |c_i|³` with `c_i = (p_{i+1} − p_{i−1})/2` and
/// `s_i = p_{i+1} − 2p_i + p_{i−1}`, and its gradients with respect to `c_i` and `s_i`.
fn curvature_parts(p: &[DVec2]) -> Vec<(f64, DVec2, DVec2)> {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (prev, next) = ((i + n - 1) % n, (i + 1) % n);
            let c = 0.5 * (p[next] - p[prev]);
            let s = p[next] - 2.0 * p[i] + p[prev];
            let length2 = c.length_squared().max(1e-18);
            let inv3 = 1.0 / (length2 * length2.sqrt());
            let cross = c.perp_dot(s);
            let kappa = cross * inv3;
            // ∂(c × s)/∂c = (s.y, −s.x); ∂|c|⁻³/∂c = −3c/|c|⁵; ∂(c × s)/∂s = c⊥.
            let by_c = DVec2::new(s.y, -s.x) * inv3 - c * (3.0 * kappa / length2);
            let by_s = c.perp() * inv3;
            (kappa, by_c, by_s)
        })
        .collect()
}

/// Σ κ_i² of the closed line `p`.
fn curvature_sum(p: &[DVec2]) -> f64 {
    curvature_parts(p).iter().map(|(k, _, _)| k * k).sum()
}

/// The curvature of the line at offsets `t`, linearised (Gauss–Newton): one row per point,
/// `κ_i(t) ≈ b_i + Σ_j a_ij t_j`, exact at `t`.
fn curvature_rows(corridor: &Corridor, t: &[f64]) -> Vec<(Vec<(usize, f64)>, f64)> {
    let n = corridor.len();
    let d = &corridor.across_m;
    let parts = curvature_parts(&corridor.points(t));
    (0..n)
        .map(|i| {
            let (prev, next) = ((i + n - 1) % n, (i + 1) % n);
            let (kappa, by_c, by_s) = parts[i];
            let g_next = 0.5 * by_c + by_s;
            let g_prev = -0.5 * by_c + by_s;
            let g_here = -2.0 * by_s;
            let row = vec![
                (prev, g_prev.dot(d[prev])),
                (i, g_here.dot(d[i])),
                (next, g_next.dot(d[next])),
            ];
            let b = kappa - row.iter().map(|(j, a)| a * t[*j]).sum::<f64>();
            (row, b)
        })
        .collect()
}

/// Value of `Σ weight·(b + a·t)²` for rows as built above.
fn value_of(rows: &[(Vec<(usize, f64)>, f64)], t: &[f64], weight: f64) -> f64 {
    rows.iter()
        .map(|(row, b)| {
            let v = b + row.iter().map(|(j, a)| a * t[*j]).sum::<f64>();
            weight * v * v
        })
        .sum()
}

/// The length rows: for each segment and axis, `e + t_{i+1} d_{i+1} − t_i d_i`.
fn length_rows(corridor: &Corridor) -> Vec<(Vec<(usize, f64)>, f64)> {
    let n = corridor.len();
    let a = &corridor.inner_m;
    let d = &corridor.across_m;
    let mut rows = Vec::with_capacity(2 * n);
    for i in 0..n {
        let j = (i + 1) % n;
        let e = a[j] - a[i];
        rows.push((vec![(j, d[j].x), (i, -d[i].x)], e.x));
        rows.push((vec![(j, d[j].y), (i, -d[i].y)], e.y));
    }
    rows
}

/// The line of the programme above with length share `lambda`, from offsets `start_t`, within
/// `lo`/`hi`, its curvature held to `max_curvature_per_m` where the road allows.
///
/// Each round solves the programme with the curvature linearised at the current line
/// (Gauss–Newton) and a Levenberg–Marquardt term `ρ·Σ|Δp_j|²` that keeps the step where the
/// linearisation holds: a round that does not lower the true objective is undone and ρ
/// raised, one that does is kept and ρ lowered.
pub fn solve(
    corridor: &Corridor,
    start: &Start,
    lambda: f64,
    lo: &[f64],
    hi: &[f64],
    max_curvature_per_m: f64,
) -> Result<Vec<f64>, RacelineError> {
    let n = corridor.len();
    let lengths = length_rows(corridor);
    let mut t: Vec<f64> = (0..n).map(|i| start.t[i].clamp(lo[i], hi[i])).collect();
    let kappa_scale = (1.0 - lambda) / start.curvature_sum;
    let length_scale = lambda / start.length_sum;
    let objective = |t: &[f64]| {
        kappa_scale * curvature_sum(&corridor.points(t)) + length_scale * value_of(&lengths, t, 1.0)
    };
    let mut value = objective(&t);
    let mut rho = start.damping;
    let settling = start.settling;
    for _ in 0..settling.max_rounds {
        let curvature = curvature_rows(corridor, &t);
        let kappas: Vec<f64> = curvature_parts(&corridor.points(&t))
            .iter()
            .map(|p| p.0)
            .collect();
        let mut form = Quadratic::new(n);
        for (row, b) in &curvature {
            form.add_square(row, *b, kappa_scale);
        }
        if lambda > 0.0 {
            for (row, b) in &lengths {
                form.add_square(row, *b, length_scale);
            }
        }
        for (j, tj) in t.iter().enumerate() {
            let width = corridor.across_m[j].length();
            form.add_square(&[(j, width)], -width * tj, rho);
        }
        // Only the rows near the cap can reach it in one round.
        let capped: Vec<_> = curvature
            .iter()
            .zip(&kappas)
            .filter(|(_, k)| k.abs() > NEAR_CAP * max_curvature_per_m)
            .map(|(row, _)| row)
            .collect();
        let next = match solve_qp(
            form.clone(),
            lo,
            hi,
            &capped,
            max_curvature_per_m,
            &settling,
        ) {
            Ok(next) => next,
            // Too tight for the car somewhere: the least curvature the road allows.
            Err(_) => solve_qp(form, lo, hi, &[], f64::INFINITY, &settling)?,
        };
        let next_value = objective(&next);
        let moved_m = (0..n)
            .map(|i| (next[i] - t[i]).abs() * corridor.across_m[i].length())
            .fold(0.0, f64::max);
        if next_value < value {
            let gain = (value - next_value) / value.max(1e-300);
            t = next;
            value = next_value;
            rho = (rho / 3.0).max(MIN_DAMPING);
            if moved_m < settling.moved_m || gain < settling.gain {
                break;
            }
        } else {
            rho *= 4.0;
            if moved_m < settling.moved_m {
                break;
            }
        }
    }
    Ok(t)
}

/// When a solve has settled: after a round that moves no point more than `moved_m`, or
/// lowers the objective by less than `gain` of it, or after `max_rounds`; each round's
/// programme solved to `solver_tolerance` (Clarabel's gap and feasibility), with Clarabel's
/// iterative refinement of each linear solve when `refine`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settling {
    pub moved_m: f64,
    pub gain: f64,
    pub max_rounds: usize,
    pub solver_tolerance: f64,
    pub refine: bool,
}

impl Settling {
    /// For the line kept: to a millimetre.
    pub const KEPT: Self = Self {
        moved_m: 1e-3,
        gain: 1e-4,
        max_rounds: 20,
        solver_tolerance: 1e-8,
        refine: true,
    };
    /// For a search that compares lap times, which a few millimetres do not change: over
    /// the 91 built-in tracks the kept line's lap is within 1.2 % of searching to the
    /// millimetre (median 0.0 %) in half the time (docs/measurements.md).
    pub const SEARCH: Self = Self {
        moved_m: 5e-3,
        gain: 1e-3,
        max_rounds: 6,
        solver_tolerance: 1e-6,
        refine: false,
    };
}

/// Where a solve starts, and the two sums its objective is normalised by (taken on the centre
/// line, so that λ means the same from any start).
#[derive(Clone, Debug)]
pub struct Start {
    pub t: Vec<f64>,
    curvature_sum: f64,
    length_sum: f64,
    /// ρ of the first round, per m² of movement (the objective is about 1 on the centre
    /// line): large from far away, small from a nearby solution.
    pub damping: f64,
    pub settling: Settling,
}

impl Start {
    /// From the centre line.
    pub fn centre(corridor: &Corridor) -> Self {
        let t = corridor.centre_t.clone();
        let p = corridor.points(&t);
        Self {
            curvature_sum: curvature_sum(&p).max(1e-12),
            length_sum: value_of(&length_rows(corridor), &t, 1.0).max(1e-12),
            t,
            damping: FAR_DAMPING,
            settling: Settling::KEPT,
        }
    }

    /// The same start, settling as `settling` says.
    pub fn settling(mut self, settling: Settling) -> Self {
        self.settling = settling;
        self
    }

    /// From the solution `t` of another λ, normalised as `self` is.
    pub fn near(&self, t: Vec<f64>) -> Self {
        Self {
            t,
            damping: NEAR_DAMPING,
            ..self.clone()
        }
    }
}

const FAR_DAMPING: f64 = 0.1;
const NEAR_DAMPING: f64 = 1e-3;
const MIN_DAMPING: f64 = 1e-6;
/// A point's curvature cap joins the programme when the point is within this share of it.
const NEAR_CAP: f64 = 0.5;

/// `minimise ½ tᵀPt + qᵀt subject to lo ≤ t ≤ hi and |b_k + a_k·t| ≤ cap` for the
/// `capped` rows, by Clarabel.
fn solve_qp(
    form: Quadratic,
    lo: &[f64],
    hi: &[f64],
    capped: &[&(Vec<(usize, f64)>, f64)],
    cap: f64,
    settling: &Settling,
) -> Result<Vec<f64>, RacelineError> {
    let tolerance = settling.solver_tolerance;
    let n = lo.len();
    let p = form.p.into_csc(n);
    // Rows of A·t ≤ b: t ≤ hi, −t ≤ −lo, a·t ≤ cap − b, −a·t ≤ cap + b.
    let mut columns: Vec<Vec<(usize, f64)>> =
        (0..n).map(|j| vec![(j, 1.0), (n + j, -1.0)]).collect();
    let mut b: Vec<f64> = hi.iter().copied().chain(lo.iter().map(|x| -x)).collect();
    for (row, offset) in capped {
        for sign in [1.0, -1.0] {
            let r = b.len();
            for &(j, a) in row {
                columns[j].push((r, sign * a));
            }
            b.push(cap - sign * offset);
        }
    }
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for column in &mut columns {
        column.sort_by_key(|(r, _)| *r);
        for &(r, v) in column.iter() {
            rowval.push(r);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(b.len(), n, colptr, rowval, nzval);
    let cones = [NonnegativeConeT(b.len())];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .tol_gap_abs(tolerance)
        .tol_gap_rel(tolerance)
        .tol_feas(tolerance)
        .iterative_refinement_enable(settling.refine)
        .build()
        .map_err(|e| RacelineError::Solver(e.to_string()))?;
    let mut solver = DefaultSolver::new(&p, &form.q, &a, &b, &cones, settings)
        .map_err(|e| RacelineError::Solver(e.to_string()))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(solver
            .solution
            .x
            .iter()
            .zip(lo.iter().zip(hi))
            .map(|(x, (l, h))| x.clamp(*l, *h))
            .collect()),
        status => Err(RacelineError::Solver(format!("{status:?}"))),
    }
}
