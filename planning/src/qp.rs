//! One convex QP subproblem, solved by Clarabel:
//! minimise `0.5 z' P z + q' z` subject to `A z <= b`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use nalgebra::DMatrix;

/// Why a QP gave no usable solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QpError {
    /// Clarabel rejected the data (dimensions or settings).
    #[error("QP set-up rejected: {0}")]
    Setup(String),
    /// Clarabel ran but ended without a solution.
    #[error("QP ended with status {0:?}")]
    Status(SolverStatus),
    /// Clarabel reported success with a non-finite point.
    #[error("QP solution is not finite")]
    NonFinite,
}

/// Inequalities `a' z <= b`, one sparse row each.
#[derive(Default)]
pub struct Rows {
    pub idx: Vec<usize>,
    pub col: Vec<usize>,
    pub val: Vec<f64>,
    pub b: Vec<f64>,
}

impl Rows {
    /// Appends a row from (column, value) pairs.
    pub fn push(&mut self, entries: &[(usize, f64)], b: f64) {
        let r = self.b.len();
        for &(c, v) in entries {
            self.idx.push(r);
            self.col.push(c);
            self.val.push(v);
        }
        self.b.push(b);
    }
}

/// The rows as a CSC matrix by a counting sort on the column (rows were
/// pushed in order, so each column comes out sorted by row). Entries in
/// columns beyond `n` are dropped.
fn csc(m: usize, n: usize, rows: &Rows) -> CscMatrix<f64> {
    let mut colptr = vec![0usize; n + 1];
    for &c in rows.col.iter().filter(|&&c| c < n) {
        colptr[c + 1] += 1;
    }
    for j in 0..n {
        colptr[j + 1] += colptr[j];
    }
    let nnz = colptr[n];
    let (mut rowval, mut nzval) = (vec![0usize; nnz], vec![0.0; nnz]);
    let mut next = colptr.clone();
    for ((&r, &c), &v) in rows.idx.iter().zip(&rows.col).zip(&rows.val) {
        if c < n {
            rowval[next[c]] = r;
            nzval[next[c]] = v;
            next[c] += 1;
        }
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// Primal point and the multipliers of the rows (`>= 0`).
pub struct QpSolution {
    pub z: Vec<f64>,
    pub duals: Vec<f64>,
}

/// Solves the QP; `p` is dense and symmetric, only its leading
/// `p.nrows()` variables carry curvature (the rest are linear slacks).
pub fn solve(
    p: &DMatrix<f64>,
    q: &[f64],
    rows: Rows,
    max_iter: u32,
    time_limit: f64,
) -> Result<QpSolution, QpError> {
    let n = q.len();
    // Clarabel reads only the upper triangle of P in CSC; walking columns
    // then rows gives that order directly, with no triplet sort.
    let (mut pcol, mut prow, mut pval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..n {
        if j < p.ncols() {
            for i in 0..=j {
                let v = p[(i, j)];
                if v != 0.0 {
                    prow.push(i);
                    pval.push(v);
                }
            }
        }
        pcol.push(prow.len());
    }
    let pm = CscMatrix::new(n, n, pcol, prow, pval);
    let m = rows.b.len();
    let am = csc(m, n, &rows);
    let settings = DefaultSettings::<f64> {
        verbose: false,
        max_iter,
        time_limit: time_limit.max(0.0),
        // The SQP re-linearises after every step: a subproblem solved to
        // 1e-7 gives the same iterates as one solved to the default 1e-8,
        // with fewer interior-point iterations.
        tol_gap_abs: 1e-7,
        tol_gap_rel: 1e-7,
        tol_feas: 1e-7,
        iterative_refinement_enable: false,
        ..DefaultSettings::default()
    };
    let cones = [NonnegativeConeT(m)];
    let mut solver = DefaultSolver::new(&pm, q, &am, &rows.b, &cones, settings)
        .map_err(|e| QpError::Setup(format!("{e:?}")))?;
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            if sol.x.iter().chain(&sol.z).all(|v| v.is_finite()) {
                Ok(QpSolution { z: sol.x.clone(), duals: sol.z.clone() })
            } else {
                Err(QpError::NonFinite)
            }
        }
        s @ (SolverStatus::Unsolved
        | SolverStatus::PrimalInfeasible
        | SolverStatus::DualInfeasible
        | SolverStatus::AlmostPrimalInfeasible
        | SolverStatus::AlmostDualInfeasible
        | SolverStatus::MaxIterations
        | SolverStatus::MaxTime
        | SolverStatus::NumericalError
        | SolverStatus::InsufficientProgress
        | SolverStatus::CallbackTerminated) => Err(QpError::Status(s)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Clarabel's own QP example: min 3x^2 + 2y^2 - x - 4y with x = 2y
    /// (two inequalities here) and |x|, |y| <= 1. On x = 2y the objective
    /// is 14y^2 - 6y, minimised at y = 3/14 (inside the box).
    #[test]
    fn solves_a_small_qp_exactly() {
        let p = DMatrix::from_row_slice(2, 2, &[6.0, 0.0, 0.0, 4.0]);
        let mut rows = Rows::default();
        rows.push(&[(0, 1.0), (1, -2.0)], 0.0);
        rows.push(&[(0, -1.0), (1, 2.0)], 0.0);
        for c in 0..2 {
            rows.push(&[(c, 1.0)], 1.0);
            rows.push(&[(c, -1.0)], 1.0);
        }
        let z = solve(&p, &[-1.0, -4.0], rows, 100, f64::INFINITY).unwrap().z;
        assert!((z[1] - 3.0 / 14.0).abs() < 1e-6 && (z[0] - 6.0 / 14.0).abs() < 1e-6, "{z:?}");
    }

    #[test]
    fn infeasible_qp_is_an_error() {
        let p = DMatrix::identity(1, 1);
        let mut rows = Rows::default();
        rows.push(&[(0, 1.0)], -1.0);
        rows.push(&[(0, -1.0)], -1.0);
        let r = solve(&p, &[0.0], rows, 100, f64::INFINITY);
        assert!(matches!(r, Err(QpError::Status(_))), "{:?}", r.err());
    }
}
