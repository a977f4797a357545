//! The min-makespan allocation of Eq. 6.2 as the MILP of appendix A.4,
//! solved through `good_lp`: microlp (pure Rust) by default, HiGHS with the
//! `highs` feature.
//!
//! The formulation keeps appendix A.4's arcs `y^v_{ij}` (agent `v` goes
//! from its start or task `i` straight to task `j` or to its sink) and
//! constraints 1-4, 6 and 7, and tightens its timing:
//!
//! * one time `c_j` per task (when it is done) instead of an arrival and a
//!   departure per agent and position: a one-agent task's arrival is its
//!   departure (timing constraint 2), a joint task's departure is the
//!   later arrival (3, 4), so `c_j >= c_i + t_ij` along every arc used
//!   covers constraint 5's `>=` half. The `<=` half is dropped: arriving
//!   later than needed never lowers the makespan, so the optimum is the
//!   same. This also breaks the formulation's symmetry: the times an agent
//!   would have at tasks it does not visit are free in A.4 (any value is
//!   as good), here they do not exist.
//! * a small big-M per arc, `M_ij = UB + t_ij - lb_j`, where `UB` is the
//!   makespan of a feasible plan found first (list scheduling, or the
//!   caller's incumbent) and `lb_j` the earliest `j` can be done; every
//!   time is bounded by `[lb_j, UB]`, and an arc that cannot be on a plan
//!   better than `UB` (`lb_i + t_ij > UB`) is not a variable at all.
//! * valid inequalities: the makespan is at least each agent's travel time
//!   (`z >= sum t_ij y^v_ij`), and no two-task cycles (`y_ij + y_ji <= 1`).
//! * the incumbent is handed to the solver as its warm start.
//!
//! Subtours (constraint 5) are impossible: on a cycle of arcs used, the
//! times would have to grow all the way round. Every two tasks of a layout
//! are apart ([`crate::layout::LayoutGen::min_gap`]); coincident tasks are
//! separated by a micrometre of travel so that this stays true.

#![allow(clippy::needless_range_loop)]

use good_lp::{
    constraint, variable, Expression, ProblemVariables, Solution, SolverModel, Variable,
    WithInitialSolution,
};

use crate::heuristic::greedy;
use crate::layout::TaskKind;
use crate::plan::{completion_times, AllocError, Allocation, JointPlan, Problem};

const PERSON: usize = 0;
const ROBOT: usize = 1;
/// Up to this many tasks the LP gets every subtour cut (2^n per agent).
const SUBTOUR_CUTS_UP_TO: usize = 9;

/// Solves `p`, with the list-scheduling plan as the incumbent.
pub fn solve(p: &Problem) -> Result<Allocation, AllocError> {
    solve_from(p, None)
}

/// Solves `p` with `incumbent` (if it is a feasible plan of `p` and better
/// than list scheduling's) as the upper bound and warm start.
pub fn solve_from(p: &Problem, incumbent: Option<&JointPlan>) -> Result<Allocation, AllocError> {
    solve_with(p, incumbent, &Options::default()).map(|(a, _)| a)
}

/// The formulation's switches, for measuring what each is worth. The
/// subtour cuts (generalised, for the tasks an agent may skip) and the arc
/// bounds tighten the root LP (6 tasks: gap 25.6% -> 17.3%) and halve the
/// nodes, but microlp's nodes cost more with them and the solve takes
/// longer (examples/alloc_bench.rs), so both are off by default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    pub subtour_cuts: bool,
    pub arc_bounds: bool,
    pub warm_start: bool,
    /// A binary per one-agent task: done by the person.
    pub assignment_vars: bool,
    /// Solve the LP relaxation only (the plan is then meaningless).
    pub relax: bool,
    /// Times carried along the arcs (a departure time per arc used)
    /// instead of one big-M constraint per arc.
    pub time_flow: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            subtour_cuts: false,
            arc_bounds: false,
            warm_start: true,
            assignment_vars: true,
            relax: false,
            time_flow: false,
        }
    }
}

/// What the solve cost.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    pub binaries: usize,
    pub nodes: u64,
    pub objective: f64,
}

pub fn solve_with(
    p: &Problem,
    incumbent: Option<&JointPlan>,
    opt: &Options,
) -> Result<(Allocation, Stats), AllocError> {
    let n = p.n();
    if n == 0 {
        return Ok((
            Allocation {
                plan: JointPlan::default(),
                makespan: 0.0,
            },
            Stats::default(),
        ));
    }
    let mut inc = greedy(p);
    let mut ub = p.makespan(&inc).ok_or(AllocError::Infeasible)?;
    if let Some(other) = incumbent {
        if let Some(m) = p.makespan(other) {
            if m < ub {
                ub = m;
                inc = other.clone();
            }
        }
    }
    let ub = ub + 1e-6;
    let t = |a, b| p.time(a, b).max(1e-6);
    let starts = [p.person, p.robot];
    let at: Vec<_> = p.tasks.iter().map(|t| t.at).collect();
    let joint: Vec<bool> = p.tasks.iter().map(|t| t.kind == TaskKind::Joint).collect();
    let lb: Vec<f64> = (0..n)
        .map(|j| {
            let (h, r) = (t(starts[PERSON], at[j]), t(starts[ROBOT], at[j]));
            if joint[j] || p.person_first.is_some_and(|f| f != j) {
                // A joint task waits for both; after the person's first task
                // the person gets anywhere later than straight from the start.
                if joint[j] {
                    h.max(r)
                } else {
                    h.min(r)
                }
            } else if p.person_first == Some(j) {
                h
            } else {
                h.min(r)
            }
        })
        .collect();

    let mut vars = ProblemVariables::new();
    let z = vars.add(
        variable()
            .min(lb.iter().copied().fold(0.0, f64::max))
            .max(ub),
    );
    let c: Vec<Variable> = (0..n)
        .map(|j| vars.add(variable().min(lb[j]).max(ub.max(lb[j]))))
        .collect();
    // arcs[v]: (from, to, var); from n = start, to n = sink.
    let mut arcs: [Vec<(usize, usize, Variable)>; 2] = [Vec::new(), Vec::new()];
    for v in [PERSON, ROBOT] {
        for j in 0..n {
            if v == PERSON && p.person_first.is_some_and(|f| f != j) {
                continue;
            }
            if v == ROBOT && p.person_first == Some(j) && !joint[j] {
                continue;
            }
            if t(starts[v], at[j]) <= ub {
                arcs[v].push((n, j, vars.add(bin(opt))));
            }
        }
        let person_idle_allowed =
            v == ROBOT || (p.person_first.is_none() && !joint.iter().any(|&x| x));
        let robot_idle_allowed = !joint.iter().any(|&x| x);
        if (v == PERSON && person_idle_allowed) || (v == ROBOT && robot_idle_allowed) {
            arcs[v].push((n, n, vars.add(bin(opt))));
        }
        for i in 0..n {
            for j in 0..n {
                if i == j || (v == PERSON && p.person_first == Some(j)) {
                    continue;
                }
                if lb[i] + t(at[i], at[j]) <= ub {
                    arcs[v].push((i, j, vars.add(bin(opt))));
                }
            }
            arcs[v].push((i, n, vars.add(bin(opt))));
        }
    }

    let x: Vec<Option<Variable>> = (0..n)
        .map(|j| (!joint[j] && opt.assignment_vars).then(|| vars.add(bin(opt))))
        .collect();
    // time_flow: f[v][a] is when agent v leaves the tail of arc a if it
    // takes it, else 0 (arcs from the start leave at 0 and have none).
    let flow: [Vec<Option<Variable>>; 2] = [PERSON, ROBOT].map(|v| {
        arcs[v]
            .iter()
            .map(|&(i, _, _)| {
                (opt.time_flow && i < n).then(|| vars.add(variable().min(0.0).max(ub)))
            })
            .collect()
    });
    let mut initial: Vec<(Variable, f64)> = Vec::new();
    if let Some(times) = completion_times(p, &inc) {
        initial.push((z, p.makespan(&inc).unwrap_or(ub)));
        for j in 0..n {
            initial.push((c[j], times[j].clamp(lb[j], ub)));
        }
        for j in 0..n {
            if let Some(xj) = x[j] {
                initial.push((xj, if inc.person.contains(&j) { 1.0 } else { 0.0 }));
            }
        }
        for (v, seq) in [(PERSON, &inc.person), (ROBOT, &inc.robot)] {
            let mut used = std::collections::HashSet::new();
            let mut prev = n;
            for &j in seq.iter() {
                used.insert((prev, j));
                prev = j;
            }
            used.insert((prev, n));
            for (a, &(i, j, y)) in arcs[v].iter().enumerate() {
                let on = used.contains(&(i, j));
                initial.push((y, if on { 1.0 } else { 0.0 }));
                if let Some(f) = flow[v][a] {
                    let leave = if on { times[i].clamp(lb[i], ub) } else { 0.0 };
                    initial.push((f, leave));
                }
            }
        }
    }

    let mut travel: [Expression; 2] = [Expression::from(0.0), Expression::from(0.0)];
    for v in [PERSON, ROBOT] {
        for &(i, j, y) in &arcs[v] {
            if j < n {
                let from = if i == n { starts[v] } else { at[i] };
                travel[v] += t(from, at[j]) * y;
            }
        }
    }
    let mut model = vars.minimise(z).using(solver());
    if !initial.is_empty() && opt.warm_start {
        model = model.with_initial_solution(initial);
    }
    for v in [PERSON, ROBOT] {
        let into = |j: usize| {
            arcs[v]
                .iter()
                .filter(move |a| a.1 == j)
                .map(|a| a.2)
                .sum::<Expression>()
        };
        let out = |i: usize| {
            arcs[v]
                .iter()
                .filter(move |a| a.0 == i)
                .map(|a| a.2)
                .sum::<Expression>()
        };
        // 6: every agent leaves its start (to a task or straight to its sink).
        model = model.with(constraint!(out(n) == 1));
        for j in 0..n {
            // 3, 4: leaves a task once, exactly when it came.
            model = model.with(constraint!(out(j) == into(j)));
            // Joint tasks, constraint 2: both agents come.
            if joint[j] {
                model = model.with(constraint!(into(j) == 1));
            }
        }
        for &(i, j, y) in arcs[v].iter().filter(|_| !opt.time_flow) {
            if j == n {
                continue;
            }
            if i == n {
                let tj = t(starts[v], at[j]);
                if tj > lb[j] {
                    model = model.with(constraint!(c[j] >= tj * y));
                }
            } else {
                let tij = t(at[i], at[j]);
                let m = ub + tij - lb[j];
                model = model.with(constraint!(c[j] - c[i] - m * y >= tij - m));
                if let Some(&(_, _, back)) = arcs[v].iter().find(|a| a.0 == j && a.1 == i) {
                    if i < j {
                        model = model.with(constraint!(y + back <= 1));
                    }
                }
            }
        }
        for (a, &(i, j, y)) in arcs[v].iter().enumerate() {
            if let Some(f) = flow[v][a] {
                model = model.with(constraint!(f <= ub * y));
                model = model.with(constraint!(f >= lb[i] * y));
                if let Some(&(_, _, back)) = arcs[v].iter().find(|b| b.0 == j && b.1 == i) {
                    if i < j {
                        model = model.with(constraint!(y + back <= 1));
                    }
                }
            }
        }
        model = model.with(constraint!(z >= travel[v].clone()));
        // Constraint 5 (no subtours) is implied by the times, but not in the
        // LP relaxation, whose bound it tightens: every subset of 2..n tasks.
        if opt.subtour_cuts && n <= SUBTOUR_CUTS_UP_TO {
            for set in 1u32..(1 << n) {
                if set.count_ones() < 2 {
                    continue;
                }
                let inside = || -> Expression {
                    arcs[v]
                        .iter()
                        .filter(|a| {
                            a.0 < n && a.1 < n && set & (1 << a.0) != 0 && set & (1 << a.1) != 0
                        })
                        .map(|a| a.2)
                        .sum()
                };
                let members: Vec<usize> = (0..n).filter(|&i| set & (1 << i) != 0).collect();
                if members.iter().all(|&i| joint[i]) {
                    model = model.with(constraint!(inside() <= set.count_ones() as f64 - 1.0));
                } else {
                    // Generalised (tasks the agent may not visit): the arcs
                    // inside are fewer than the visits to all but any one.
                    for &k in &members {
                        let visits: Expression =
                            members.iter().filter(|&&i| i != k).map(|&i| into(i)).sum();
                        model = model.with(constraint!(inside() <= visits));
                    }
                }
            }
        }
        for j in (0..n).filter(|_| opt.arc_bounds) {
            // Done no earlier than the earliest the agent can come from the
            // task it comes from; the makespan no earlier than the next task.
            let from: Expression = arcs[v]
                .iter()
                .filter(|a| a.1 == j && a.0 < n)
                .map(|a| (lb[a.0] + t(at[a.0], at[j])) * a.2)
                .sum();
            model = model.with(constraint!(c[j] >= from));
            let next: Expression = arcs[v]
                .iter()
                .filter(|a| a.0 == j && a.1 < n)
                .map(|a| t(at[j], at[a.1]) * a.2)
                .sum();
            model = model.with(constraint!(z >= c[j] + next));
        }
    }
    if opt.time_flow {
        // Along the arcs used, a task is done no earlier than its
        // predecessor plus the travel (arrival), and left when it is done
        // (departure): per agent for a joint task, over both for a
        // one-agent task (exactly one of them comes).
        let arrival = |v: usize, j: usize| -> Expression {
            arcs[v]
                .iter()
                .zip(&flow[v])
                .filter(|(a, _)| a.1 == j)
                .map(|(a, f)| {
                    let from = if a.0 == n { starts[v] } else { at[a.0] };
                    let mut e = t(from, at[j]) * a.2;
                    if let Some(f) = f {
                        e += *f;
                    }
                    e
                })
                .sum()
        };
        let departure = |v: usize, j: usize| -> Expression {
            arcs[v]
                .iter()
                .zip(&flow[v])
                .filter(|(a, _)| a.0 == j)
                .filter_map(|(_, f)| *f)
                .map(Expression::from)
                .sum()
        };
        for j in 0..n {
            if joint[j] {
                for v in [PERSON, ROBOT] {
                    model = model.with(constraint!(c[j] >= arrival(v, j)));
                    model = model.with(constraint!(departure(v, j) == c[j]));
                }
            } else {
                model = model.with(constraint!(c[j] >= arrival(PERSON, j) + arrival(ROBOT, j)));
                model = model.with(constraint!(
                    departure(PERSON, j) + departure(ROBOT, j) == c[j]
                ));
            }
        }
    }
    for j in 0..n {
        if !joint[j] {
            // Constraint 1: a one-agent task is visited once, by either:
            // by the person iff x_j. x_j is implied integral by the arcs,
            // but as a variable of its own it is what branch and bound
            // splits on first (its pseudocost is the largest): each side is
            // a problem without the fractional split of work that makes
            // the LP weak (root gap 25% with one-agent tasks, 4% without).
            // (microlp's branching makes little of it: 6 tasks, 907 -> 852
            // nodes; solving one MILP per assignment with the best plan so
            // far as the bound took 287 nodes but no less time.)
            let into = |v: usize| {
                arcs[v]
                    .iter()
                    .filter(|a| a.1 == j)
                    .map(|a| a.2)
                    .sum::<Expression>()
            };
            match x[j] {
                Some(xj) => {
                    model = model.with(constraint!(into(PERSON) == xj));
                    model = model.with(constraint!(into(ROBOT) == 1 - xj));
                }
                None => model = model.with(constraint!(into(PERSON) + into(ROBOT) == 1)),
            }
        }
        model = model.with(constraint!(z >= c[j]));
    }
    let binaries = arcs[0].len() + arcs[1].len();
    let sol = model.solve().map_err(|e| match e {
        good_lp::ResolutionError::Infeasible => AllocError::Infeasible,
        other => AllocError::Solver(other.to_string()),
    })?;

    let mut plan = JointPlan::default();
    for (v, seq) in [(PERSON, &mut plan.person), (ROBOT, &mut plan.robot)] {
        let mut here = n;
        for _ in 0..=n {
            let next = arcs[v]
                .iter()
                .find(|a| a.0 == here && sol.value(a.2) > 0.5)
                .map(|a| a.1);
            match next {
                Some(j) if j < n => {
                    seq.push(j);
                    here = j;
                }
                _ => break,
            }
        }
    }
    let objective = sol.value(z);
    let stats = Stats {
        binaries,
        nodes: nodes(sol),
        objective,
    };
    if opt.relax {
        return Ok((
            Allocation {
                plan,
                makespan: objective,
            },
            stats,
        ));
    }
    let makespan = p
        .makespan(&plan)
        .ok_or_else(|| AllocError::Solver("the solution is no feasible plan".into()))?;
    Ok((Allocation { plan, makespan }, stats))
}

fn bin(opt: &Options) -> good_lp::VariableDefinition {
    if opt.relax {
        variable().min(0.0).max(1.0)
    } else {
        variable().binary()
    }
}

#[cfg(not(feature = "highs"))]
fn nodes(sol: good_lp::solvers::microlp::MicroLpSolution) -> u64 {
    sol.into_inner().stats().nodes_solved
}

#[cfg(feature = "highs")]
fn nodes<S>(_: S) -> u64 {
    0
}

#[cfg(not(feature = "highs"))]
fn solver() -> impl good_lp::Solver<Model = good_lp::solvers::microlp::MicroLpProblem> {
    good_lp::microlp
}

#[cfg(feature = "highs")]
fn solver() -> impl good_lp::Solver<Model = good_lp::solvers::highs::HighsProblem> {
    good_lp::highs
}
