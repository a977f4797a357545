//! The min-makespan allocation by trying every one: each subset of the
//! one-agent tasks for the person (the rest for the robot), every order of
//! the person's tasks, and every order of the robot's that does its joint
//! tasks in the person's order (any other deadlocks). Small problems only:
//! 6 tasks are at most 25,920 plans.

use crate::layout::TaskKind;
use crate::plan::{Allocation, JointPlan, Problem};

/// The best plan (ties: the first found), `None` if nothing is feasible.
pub fn solve(p: &Problem) -> Option<Allocation> {
    let n = p.n();
    let ones: Vec<usize> = (0..n)
        .filter(|&j| p.tasks[j].kind == TaskKind::One)
        .collect();
    let joints: Vec<usize> = (0..n)
        .filter(|&j| p.tasks[j].kind == TaskKind::Joint)
        .collect();
    let mut best: Option<Allocation> = None;
    for mask in 0u32..(1 << ones.len()) {
        let mut h: Vec<usize> = joints.clone();
        let mut r: Vec<usize> = joints.clone();
        for (b, &j) in ones.iter().enumerate() {
            if mask & (1 << b) != 0 {
                h.push(j);
            } else {
                r.push(j);
            }
        }
        if let Some(f) = p.person_first {
            if !h.contains(&f) {
                continue;
            }
        }
        permutations(&mut h, &mut |hs| {
            if p.person_first.is_some_and(|f| hs[0] != f) {
                return;
            }
            let order: Vec<usize> = hs
                .iter()
                .copied()
                .filter(|&j| p.tasks[j].kind == TaskKind::Joint)
                .collect();
            let mut rr = r.clone();
            permutations(&mut rr, &mut |rs| {
                let mut k = 0;
                for &j in rs.iter() {
                    if p.tasks[j].kind == TaskKind::Joint {
                        if order[k] != j {
                            return;
                        }
                        k += 1;
                    }
                }
                if let Some((th, tr)) = p.times_unchecked(hs, rs) {
                    let m = th.max(tr);
                    if best.as_ref().is_none_or(|b| m < b.makespan - 1e-9) {
                        best = Some(Allocation {
                            plan: JointPlan {
                                person: hs.to_vec(),
                                robot: rs.to_vec(),
                            },
                            makespan: m,
                        });
                    }
                }
            });
        });
    }
    best
}

/// Calls `f` with every permutation of `v` (Heap's algorithm; `f` sees the
/// empty slice once if `v` is empty).
pub fn permutations(v: &mut [usize], f: &mut impl FnMut(&[usize])) {
    fn heap(k: usize, v: &mut [usize], f: &mut impl FnMut(&[usize])) {
        if k <= 1 {
            f(v);
            return;
        }
        for i in 0..k - 1 {
            heap(k - 1, v, f);
            if k.is_multiple_of(2) {
                v.swap(i, k - 1);
            } else {
                v.swap(0, k - 1);
            }
        }
        heap(k - 1, v, f);
    }
    let n = v.len();
    heap(n, v, f);
}
