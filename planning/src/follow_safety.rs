//! The follower's safety layer. The NMPC keeps the safe distance from
//! the person's *predicted* path; a person who turns back at a
//! destination walks at the robot for a second or more before the
//! filters' velocity turns (at 1.5 m^2 of reading noise), and under
//! Eq. 2.12 the robot's next position is already fixed. So the layer does
//! not trust the prediction: the person may be anywhere within `speed * t`
//! of where the estimate puts them now (their reachable set, grown by the
//! safe distance and a margin for the estimate's error). A plan's first
//! input is applied only if, after it, one of the evasive manoeuvres of
//! `safety` (turning, braking, backing off) keeps the robot outside that
//! set and outside every obstacle over the layer's horizon. Otherwise the
//! layer brakes the plan's input in steps, then tries the manoeuvres'
//! own first inputs, and applies the first that passes.
//!
//! Why this holds step after step: a manoeuvre is a feedback law, so the
//! escape found at step `k` continues from `k + 1`; and the reachable set
//! seen at `k + 1` lies inside the one of step `k` grown by one step (as
//! long as the estimate's error stays within the margin and the person
//! within `speed`). The escape found at `k` therefore still passes at
//! `k + 1`, except at its last step, which the horizon adds.

use nalgebra::Vector2;

use super::barrier::{margin, Obstacle};
use super::kinematics::{Robot, RobotState};
use super::safety::manoeuvres;

/// Where the person can be: within `radius + speed * t` of one of the
/// `centres` (estimates of the person's position now, from filters that
/// err in different ways: the person is taken to be near at least one).
#[derive(Clone, Debug, PartialEq)]
pub struct Reach {
    pub centres: Vec<Vector2<f64>>,
    /// Safe distance plus the margin for the estimate's error, m.
    pub radius: f64,
    /// The person's top speed, m/s.
    pub speed: f64,
}

impl Reach {
    /// Distance from `p` to the set `t` seconds ahead; negative inside.
    pub fn clearance(&self, p: &Vector2<f64>, t: f64) -> f64 {
        let d = self
            .centres
            .iter()
            .map(|c| (p - c).norm())
            .fold(f64::INFINITY, f64::min);
        d - self.radius - self.speed * t
    }
}

/// What the layer decided.
#[derive(Clone, Debug, PartialEq)]
pub enum Guard {
    /// The plan's first input leaves an escape.
    Safe,
    /// Apply `inputs` instead (its first input and then its escape); it
    /// keeps `clearance` (m, the smaller of the person's set and the
    /// obstacles).
    Replaced { inputs: Vec<f64>, clearance: f64 },
    /// Nothing passes; `inputs` keeps the most, `clearance` (< 0).
    Unavoidable { inputs: Vec<f64>, clearance: f64 },
}

/// Steps of braking tried between the plan's acceleration and the
/// hardest braking.
const BRAKE_STEPS: usize = 4;

/// The obstacles as the layer sees them: kept `clearance` away through
/// the inflated ellipses the NMPC plans with (`barrier::margin`), so an
/// escape never leaves the robot where the NMPC's start is infeasible.
#[derive(Clone, Copy, Debug)]
pub struct Walls<'a> {
    pub obstacles: &'a [Obstacle],
    pub clearance: f64,
}

/// The layer: `horizon` steps looked ahead (as `Safety::for_robot`).
pub fn guard(
    robot: &Robot,
    state: &RobotState,
    plan: &[f64],
    reach: &Reach,
    obstacles: Walls<'_>,
    horizon: usize,
) -> Guard {
    let first = [
        plan.first().copied().unwrap_or(0.0),
        plan.get(1).copied().unwrap_or(0.0),
    ];
    if value(robot, state, first, reach, obstacles, horizon, true).0 >= 0.0 {
        return Guard::Safe;
    }
    let a_min = robot.limits.a_min;
    let braked = (1..=BRAKE_STEPS).map(|j| {
        let f = j as f64 / BRAKE_STEPS as f64;
        [first[0], first[1] + (a_min - first[1]) * f]
    });
    let own = manoeuvres(robot, state, 1)
        .into_iter()
        .map(|m| [m[0], m[1]]);
    let mut best: Option<(f64, Vec<f64>)> = None;
    for u in braked.chain([[0.0, a_min]]).chain(own) {
        let u = robot.clamp_input(state, u);
        let (c, escape) = value(robot, state, u, reach, obstacles, horizon, false);
        let mut inputs = u.to_vec();
        inputs.extend_from_slice(&escape);
        if c >= 0.0 {
            return Guard::Replaced {
                inputs,
                clearance: c,
            };
        }
        // Ties keep the first: the candidates come in a fixed order.
        if best.as_ref().is_none_or(|b| c > b.0) {
            best = Some((c, inputs));
        }
    }
    match best {
        Some((clearance, inputs)) => Guard::Unavoidable { inputs, clearance },
        None => Guard::Safe,
    }
}

/// The clearance at `state`'s position `step` steps from now.
fn at(robot: &Robot, s: &RobotState, step: usize, reach: &Reach, walls: Walls<'_>) -> f64 {
    let p = Vector2::new(s.x, s.y);
    let person = reach.clearance(&p, step as f64 * robot.dt);
    walls
        .obstacles
        .iter()
        .map(|o| margin(&o.shape, &o.position, &p, walls.clearance))
        .fold(person, f64::min)
}

/// The clearance kept by applying `first` now and then the best escape,
/// with that escape. `any`: stop at the first escape that passes.
fn value(
    robot: &Robot,
    state: &RobotState,
    first: [f64; 2],
    reach: &Reach,
    obstacles: Walls<'_>,
    horizon: usize,
    any: bool,
) -> (f64, Vec<f64>) {
    let next = robot.step(state, first);
    let now = at(robot, &next, 1, reach, obstacles);
    let rest = horizon.saturating_sub(1);
    let mut best: Option<(f64, Vec<f64>)> = None;
    for m in manoeuvres(robot, &next, rest) {
        let mut s = next;
        let mut worst = now;
        for (k, u) in m.chunks_exact(2).enumerate() {
            s = robot.step(&s, [u[0], u[1]]);
            worst = worst.min(at(robot, &s, k + 2, reach, obstacles));
        }
        if best.as_ref().is_none_or(|b| worst > b.0) {
            best = Some((worst, m));
        }
        if any && worst >= 0.0 {
            break;
        }
    }
    best.unwrap_or((now, Vec::new()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Field, Limits, Model};

    fn robot(v_min: f64) -> Robot {
        Robot {
            model: Model::Unicycle,
            limits: Limits {
                v_min,
                v_max: 3.0,
                a_min: -3.0,
                a_max: 1.0,
                omega_max: std::f64::consts::FRAC_PI_2,
            },
            dt: 0.5,
            field: Field {
                x_min: 0.0,
                x_max: 100.0,
                y_min: 0.0,
                y_max: 100.0,
            },
        }
    }

    /// A person `d` m ahead coming back at 1.5 m/s, the robot driving at
    /// them at 1.25 m/s: the guarded loop, with the person walking straight
    /// at the robot (the reachable set's worst case), never lets the true
    /// distance fall below the safe distance when reversing is allowed,
    /// from every start distance at which a first escape exists.
    #[test]
    fn guarded_robot_keeps_the_safe_distance_from_a_person_walking_at_it() {
        let r = robot(-1.5);
        let mut kept = 0;
        for d0 in [3.6, 4.0, 5.0, 6.0] {
            let mut s = RobotState {
                x: 50.0,
                y: 50.0,
                theta: 0.0,
                v: 1.25,
            };
            let mut p = Vector2::new(50.0 + d0, 50.0);
            let reach = |p: Vector2<f64>| Reach {
                centres: vec![p],
                radius: 1.5,
                speed: 1.5,
            };
            if !matches!(
                guard(
                    &r,
                    &s,
                    &[0.0, 0.0],
                    &reach(p),
                    Walls {
                        obstacles: &[],
                        clearance: 0.0
                    },
                    6
                ),
                Guard::Safe | Guard::Replaced { .. }
            ) {
                continue;
            }
            kept += 1;
            let mut min = f64::INFINITY;
            for _ in 0..30 {
                // The plan would keep closing in: full throttle at the person.
                let plan = [0.0, 1.0];
                let u = match guard(
                    &r,
                    &s,
                    &plan,
                    &reach(p),
                    Walls {
                        obstacles: &[],
                        clearance: 0.0,
                    },
                    6,
                ) {
                    Guard::Safe => [plan[0], plan[1]],
                    Guard::Replaced { inputs, .. } | Guard::Unavoidable { inputs, .. } => {
                        [inputs[0], inputs[1]]
                    }
                };
                s = r.step(&s, u);
                let towards = Vector2::new(s.x, s.y) - p;
                p += towards.normalize() * (1.5 * r.dt).min(towards.norm());
                min = min.min((Vector2::new(s.x, s.y) - p).norm());
            }
            assert!(min >= 1.0, "start {d0} m: closest {min} m");
        }
        assert_eq!(kept, 4, "every start had an escape");
    }

    #[test]
    fn a_plan_that_keeps_away_is_left_alone() {
        let r = robot(-1.5);
        let s = RobotState {
            x: 50.0,
            y: 50.0,
            theta: 0.0,
            v: 1.0,
        };
        let reach = Reach {
            centres: vec![Vector2::new(40.0, 50.0)],
            radius: 1.5,
            speed: 1.5,
        };
        assert_eq!(
            guard(
                &r,
                &s,
                &[0.0, 1.0],
                &reach,
                Walls {
                    obstacles: &[],
                    clearance: 0.0
                },
                6
            ),
            Guard::Safe
        );
    }

    #[test]
    fn an_escape_never_enters_an_obstacle() {
        let r = robot(-1.5);
        // A wall 1.5 m behind the robot, the person ahead and closing: from
        // every distance at which the layer replaces the plan, what it
        // applies keeps 0.3 m off the wall.
        let s = RobotState {
            x: 50.0,
            y: 50.0,
            theta: 0.0,
            v: 1.25,
        };
        let wall = Obstacle {
            shape: crate::barrier::Shape::Rectangle {
                width: 1.0,
                height: 20.0,
            },
            position: Vector2::new(48.0, 50.0),
            velocity: Vector2::zeros(),
        };
        let mut replaced = 0;
        for i in 0..40 {
            let reach = Reach {
                centres: vec![Vector2::new(53.0 + 0.1 * f64::from(i), 50.0)],
                radius: 1.5,
                speed: 1.5,
            };
            if let Guard::Replaced {
                inputs,
                clearance: kept,
            } = guard(
                &r,
                &s,
                &[0.0, 1.0],
                &reach,
                Walls {
                    obstacles: &[wall],
                    clearance: 0.3,
                },
                6,
            ) {
                replaced += 1;
                assert!(kept >= 0.0);
                let mut st = s;
                for u in inputs.chunks_exact(2) {
                    st = r.step(&st, [u[0], u[1]]);
                    let c = crate::barrier::clearance(
                        &wall.shape,
                        &wall.position,
                        &Vector2::new(st.x, st.y),
                    );
                    assert!(c >= 0.3, "{c} m from the wall");
                }
            }
        }
        assert!(replaced > 0, "some distance needed an escape");
    }
}
