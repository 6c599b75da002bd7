//! Tracking a whole path with look-ahead: where the tick-by-tick tracker
//! ([`ArmSolver::solve_near`]) runs its elbow into a part of the feasible
//! swivels that closes ahead of it, the swivels of the whole path are
//! planned backward from its end (the swivels from which the rest of the
//! path stays feasible, turning at most [`FUNNEL_STEP_DEG`] a step), and
//! the elbow kept within them, nearest the tracker's own choice.

use super::*;

/// The most the planned swivel turns from one step to the next in the
/// backward pass, degrees: below [`MAX_TRACKING_SWING_DEG`], the margin
/// covering the drift of the swivel's reference between steps.
const FUNNEL_STEP_DEG: f64 = 4.0;

/// The arm tracked through a path of wrist targets.
#[derive(Clone, Debug, PartialEq)]
pub struct Tracked {
    /// One posture per target.
    pub postures: Vec<ArmPosture>,
    /// Whether the look-ahead steered the elbow (the tracker alone would
    /// have missed): then each tick must take its planned swivel
    /// ([`ArmSolver::solve_at_swivel`]).
    pub planned: bool,
}

/// Swivel arcs on the circle, each within [-pi, pi], ascending.
type Circle = Vec<(f64, f64)>;

/// `arcs` turned by `by` and widened by `widen` either side, folded back
/// into [-pi, pi] and merged.
fn shifted(arcs: &[(f64, f64)], by: f64, widen: f64) -> Circle {
    let mut out: Circle = Vec::with_capacity(arcs.len() + 2);
    for &(lo, hi) in arcs {
        let (lo, hi) = (lo + by - widen, hi + by + widen);
        if hi - lo >= TAU {
            return vec![(-PI, PI)];
        }
        let start = wrap(lo);
        let end = start + (hi - lo);
        if end > PI {
            out.push((start, PI));
            out.push((-PI, end - TAU));
        } else {
            out.push((start, end));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut merged: Circle = Vec::with_capacity(out.len());
    for (lo, hi) in out {
        match merged.last_mut() {
            Some(last) if last.1 >= lo => last.1 = last.1.max(hi),
            _ => merged.push((lo, hi)),
        }
    }
    merged
}

/// The arcs in both `a` and `b` (each ascending within [-pi, pi]).
fn both(a: &[(f64, f64)], b: &[(f64, f64)]) -> Circle {
    let mut out = Vec::new();
    for &(p, q) in a {
        for &(r, t) in b {
            let (lo, hi) = (p.max(r), q.min(t));
            if lo <= hi {
                out.push((lo, hi));
            }
        }
    }
    out
}

/// The swivel of `arcs` nearest `x` on the circle, and how far it is.
fn nearest(arcs: &[(f64, f64)], x: f64) -> Option<(f64, f64)> {
    arcs.iter()
        .flat_map(|&(lo, hi)| [x, x - TAU, x + TAU].map(|y| (y.clamp(lo, hi), (y.clamp(lo, hi) - y).abs())))
        .min_by(|p, q| p.1.total_cmp(&q.1))
}

impl ArmSolver {
    /// The posture meeting `target` (shoulder frame) at `swivel` on
    /// `branch`, or the DOF its limits refuse.
    pub fn solve_at_swivel(&self, target: &Pose, swivel: f32, branch: usize) -> Result<ArmPosture, ArmMiss> {
        let setup = self.setup(target)?;
        let angles = self
            .angles_at(&setup, f64::from(swivel), branch)
            .map_err(|k| ArmMiss::Limits {
                joint: ARM_DOF_NAMES[k],
            })?;
        Ok(ArmPosture {
            angles: angles.map(|v| v as f32),
            swivel,
            branch,
        })
    }

    /// The arm tracked from `start` through the wrist `targets` (shoulder
    /// frame): each step [`ArmSolver::solve_near`] from the last, as a
    /// tick of SolveIk takes it; where that misses, the same path with
    /// look-ahead (the module's funnel) on the start's branch, each swivel
    /// rounded as a plan stores it. A miss names the first step the
    /// tracker alone missed, and why, when the look-ahead finds no way
    /// either.
    pub fn track_path(&self, targets: &[Pose], start: &[f32; 7]) -> Result<Tracked, (usize, ArmMiss)> {
        let mut postures = Vec::with_capacity(targets.len());
        let mut last = *start;
        for (k, target) in targets.iter().enumerate() {
            match self.solve_near(target, &last) {
                Ok(p) => {
                    last = p.angles;
                    postures.push(p);
                }
                Err(miss) => {
                    return self
                        .funnel(targets, start)
                        .map(|postures| Tracked {
                            postures,
                            planned: true,
                        })
                        .ok_or((k, miss));
                }
            }
        }
        Ok(Tracked {
            postures,
            planned: false,
        })
    }

    /// The look-ahead: each step's feasible swivels on the start's branch,
    /// backward from the end the ones from which the rest stays feasible
    /// turning at most [`FUNNEL_STEP_DEG`] a step, then forward the
    /// tracker's posture where it lies among them, else their swivel
    /// nearest the last posture's. None when there is no such way.
    fn funnel(&self, targets: &[Pose], start: &[f32; 7]) -> Option<Vec<ArmPosture>> {
        let from = start.map(f64::from);
        let branch = self.branch_of(&from);
        let setups: Vec<Setup> = targets.iter().map(|t| self.setup(t)).collect::<Result<_, _>>().ok()?;
        let mut safe: Vec<Circle> = vec![Vec::new(); setups.len()];
        let step = FUNNEL_STEP_DEG.to_radians();
        for k in (0..setups.len()).rev() {
            let feasible = self.feasible(&setups[k], 1 << branch).ok()?;
            let here = feasible[branch].items();
            safe[k] = match safe.get(k + 1) {
                None => here.to_vec(),
                Some(ahead) => {
                    // A swivel about step k+1's axis lies this much further
                    // round than the same elbow about step k's.
                    let (_, u, _) = setups[k].frame;
                    let (n1, u1, v1) = setups[k + 1].frame;
                    let u = u - n1 * n1.dot(u);
                    let drift = u.dot(v1).atan2(u.dot(u1));
                    both(here, &shifted(ahead, -drift, step))
                }
            };
            if safe[k].is_empty() {
                return None;
            }
        }
        let most = f64::from(MAX_TRACKING_SWING_DEG).to_radians();
        let mut last = *start;
        let mut out = Vec::with_capacity(setups.len());
        for (k, setup) in setups.iter().enumerate() {
            let near = self.solve_near(&targets[k], &last).ok().map(|p| p.swivel);
            let phi = match near.filter(|&phi| nearest(&safe[k], f64::from(phi)).is_some_and(|n| n.1 == 0.0)) {
                Some(phi) => phi,
                None => {
                    let x = self.swivel_about(setup, &last.map(f64::from));
                    let (phi, off) = nearest(&safe[k], x)?;
                    if off > most {
                        return None;
                    }
                    wrap(phi) as f32
                }
            };
            // At the swivel as a plan keeps it, so SolveIk meets the same posture.
            let angles = self.angles_at(setup, f64::from(phi), branch).ok()?;
            let posture = ArmPosture {
                angles: angles.map(|v| v as f32),
                swivel: phi,
                branch,
            };
            last = posture.angles;
            out.push(posture);
        }
        Some(out)
    }
}
