//! Arm inverse kinematics: damped least squares over the 7 arm DOFs (shoulder 3,
//! elbow 1, wrist 3) so the wrist frame meets a target position AND orientation
//! (thesis section 5.3.2). A plain solver struct; it never sees the World.

use crate::geometry::pose::{Pose, rotation_angle_between};
use crate::model::skeleton::{ArmDof, SkeletonModel};
use glam::{Quat, Vec3};
use thiserror::Error;

/// Why the arm could not meet its target.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IkError {
    #[error("target {distance_m:.3} m from the shoulder is beyond the arm's reach {reach_m:.3} m")]
    OutOfReach { distance_m: f32, reach_m: f32 },
    #[error(
        "no arm posture within joint limits meets the target: residual {position_error_m:.4} m, {angle_error_deg:.2} deg"
    )]
    NotConverged {
        position_error_m: f32,
        angle_error_deg: f32,
    },
}

/// Result of a successful solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkResidual {
    /// Distance between the achieved and target wrist positions, metres.
    pub position_error_m: f32,
    /// Angle between the achieved and target wrist orientations, radians.
    pub angle_error_rad: f32,
    pub iterations: u32,
}

/// Damped-least-squares solver with joint limits (clamped, with limit-bound
/// DOFs removed from the step until the error pulls them back).
#[derive(Debug, Clone, Copy)]
pub struct ArmIk {
    /// Converged when the position error is below this, metres.
    pub position_tolerance: f32,
    /// ... and the orientation error is below this, radians.
    pub angle_tolerance: f32,
    pub max_iterations: u32,
    /// Gives up early when the weighted error has not fallen below
    /// [`STALL_RATIO`] of its best for this many iterations (a target the arm
    /// cannot meet: the solve has settled in its nearest posture). 0 turns
    /// stall detection off.
    pub stall_iterations: u32,
    /// The same for the warm start of [`ArmIk::solve_with_restarts`]: a
    /// restart far from the target stalls for good where a warm start may
    /// only pause (its pinned DOFs are re-admitted every 10 iterations), so
    /// the warm start gets a longer window.
    pub warm_stall_iterations: u32,
    /// Damping lambda of the DLS step, metres.
    pub damping: f32,
    /// Metres per radian when mixing orientation error with position error.
    pub orientation_weight: f32,
    /// Largest joint change per iteration, radians.
    pub max_step: f32,
    /// Each step also moves the arm within its redundancy (the task's null
    /// space: chiefly the elbow's swing about the shoulder-wrist line),
    /// pushing every DOF inside the outer [`LIMIT_MARGIN`] of its range back
    /// by this fraction of its depth there, at most [`AVOID_STEP_RAD`],
    /// until the error is within [`POLISH`] times the tolerances (the last
    /// steps meet the target on the task alone). 0 (the default) turns it
    /// off; SolveIk's tracking turns it on, so an arm keeps clear of its
    /// limits as it reaches, where a DOF pinned at a limit would later force
    /// a sudden swing of the others.
    pub limit_avoidance: f32,
}

/// The outer part of a DOF's range, each side, where limit avoidance pushes
/// back (a fraction of the range).
pub const LIMIT_MARGIN: f32 = 0.15;

/// Largest limit-avoidance move of a DOF per step, radians.
pub const AVOID_STEP_RAD: f32 = 0.05;

/// Limit avoidance stops once the error is within this many times the
/// tolerances.
pub const POLISH: f32 = 10.0;

impl Default for ArmIk {
    fn default() -> Self {
        Self {
            position_tolerance: 2e-5,
            angle_tolerance: 2e-4,
            max_iterations: 200,
            stall_iterations: 8,
            warm_stall_iterations: 32,
            damping: 0.01,
            orientation_weight: 0.1,
            max_step: 0.2,
            limit_avoidance: 0.0,
        }
    }
}

/// An arm posture as a few DOF angles, degrees; the other arm DOFs 0.
pub type ArmPostureDeg = [(ArmDof, f32)];

/// Arm postures the IK restarts from when the warm start does not converge:
/// other branches of the arm's solutions.
pub const RESTARTS_DEG: [&ArmPostureDeg; 4] = [
    &[
        (ArmDof::ShoulderPitch, -35.0),
        (ArmDof::ElbowFlex, 70.0),
        (ArmDof::ShoulderYaw, 10.0),
    ],
    &[
        (ArmDof::ShoulderPitch, -35.0),
        (ArmDof::ElbowFlex, 70.0),
        (ArmDof::ForearmSupination, 90.0),
    ],
    &[
        (ArmDof::ShoulderPitch, -20.0),
        (ArmDof::ElbowFlex, 100.0),
        (ArmDof::ShoulderRoll, 40.0),
    ],
    &[
        (ArmDof::ShoulderPitch, -50.0),
        (ArmDof::ElbowFlex, 45.0),
        (ArmDof::ForearmSupination, 45.0),
        (ArmDof::ShoulderYaw, 30.0),
    ],
];

/// Wrist pose from the arm angles in `q` (the other entries are ignored).
pub fn wrist_pose(model: &SkeletonModel, base: &Pose, q: &[f32]) -> Pose {
    let mut pose = *base;
    for &j in &model.arm_joints {
        pose = pose.mul(&model.local_pose(j, q));
    }
    pose
}

/// Rotation vector (axis * angle, world frame) taking `from` to `to`, shortest way.
pub(crate) fn rotation_error(from: Quat, to: Quat) -> Vec3 {
    let mut d = to * from.conjugate();
    if d.w < 0.0 {
        d = -d;
    }
    let (axis, angle) = d.to_axis_angle();
    if angle.is_finite() { axis * angle } else { Vec3::ZERO }
}

/// A solve progresses while its weighted error falls below this fraction of
/// the best so far at least once in [`ArmIk::stall_iterations`] iterations.
pub const STALL_RATIO: f32 = 0.99;

/// Upper bound on the arm's DOFs (shoulder 3 + elbow 1 + wrist 3 = 7).
pub(crate) const MAX_ARM_DOFS: usize = 8;

impl ArmIk {
    /// Like [`ArmIk::solve`], warm-started from `q`; when that does not
    /// converge, restarts from each of `restarts` (normally [`RESTARTS_DEG`];
    /// none makes it a plain warm-started solve) and keeps the converged
    /// solution nearest the warm start (in joint space), so the arm changes
    /// branch only when it must. The hand DOFs of `q` are kept. Runs every
    /// tick per hand, so the copies live on the stack.
    pub fn solve_with_restarts(
        &self,
        model: &SkeletonModel,
        base: &Pose,
        q: &mut [f32],
        target: &Pose,
        restarts: &[&ArmPostureDeg],
    ) -> Result<IkResidual, IkError> {
        let n = model.arm_dofs().end;
        let mut warm = [0f32; MAX_ARM_DOFS];
        warm[..n].copy_from_slice(&q[..n]);
        let patient = ArmIk {
            stall_iterations: self.warm_stall_iterations,
            ..*self
        };
        let first = patient.solve(model, base, q, target);
        if first.is_ok() || matches!(first, Err(IkError::OutOfReach { .. })) {
            return first;
        }
        let mut failed = [0f32; MAX_ARM_DOFS];
        failed[..n].copy_from_slice(&q[..n]);
        let mut best: Option<(f32, [f32; MAX_ARM_DOFS], IkResidual)> = None;
        for restart in restarts {
            q[..n].fill(0.0);
            for &(dof, deg) in restart.iter() {
                q[model.arm_dof(dof)] = deg.to_radians();
            }
            for (i, a) in q[..n].iter_mut().enumerate() {
                *a = model.dof(i).clamp(*a);
            }
            if let Ok(r) = self.solve(model, base, q, target) {
                let d: f32 = q[..n].iter().zip(&warm).map(|(a, b)| (a - b).powi(2)).sum();
                if best.as_ref().is_none_or(|b| d < b.0) {
                    let mut arm = [0f32; MAX_ARM_DOFS];
                    arm[..n].copy_from_slice(&q[..n]);
                    best = Some((d, arm, r));
                }
            }
        }
        match best {
            Some((_, arm, r)) => {
                q[..n].copy_from_slice(&arm[..n]);
                Ok(r)
            }
            None => {
                q[..n].copy_from_slice(&failed[..n]);
                first
            }
        }
    }

    /// Moves the arm DOFs of `q` so the wrist meets `target`; `q` is the warm start.
    pub fn solve(
        &self,
        model: &SkeletonModel,
        base: &Pose,
        q: &mut [f32],
        target: &Pose,
    ) -> Result<IkResidual, IkError> {
        let [sh, el, wr] = model.arm_joints;
        let reach = model.joints[el].offset.length() + model.joints[wr].offset.length();
        let distance = (target.translation - base.transform_point(model.joints[sh].offset)).length();
        if distance > reach + self.position_tolerance {
            return Err(IkError::OutOfReach {
                distance_m: distance,
                reach_m: reach,
            });
        }
        let (dofs, n) = arm_state_indices(model);
        let mut jac = [[0f32; 6]; MAX_ARM_DOFS];
        let mut free = [true; MAX_ARM_DOFS];
        let mut iterations = 0;
        // Best weighted error that counted as progress, and when it was reached.
        let (mut progress_err, mut progress_at) = (f32::INFINITY, 0);
        loop {
            let (pose, axes) = arm_frames(model, base, q);
            let e_pos = target.translation - pose.translation;
            let e_rot = rotation_error(pose.rotation, target.rotation);
            let pos_err = e_pos.length();
            let ang_err = rotation_angle_between(pose.rotation, target.rotation);
            if pos_err < self.position_tolerance && ang_err < self.angle_tolerance {
                return Ok(IkResidual {
                    position_error_m: pos_err,
                    angle_error_rad: ang_err,
                    iterations,
                });
            }
            let err = pos_err + self.orientation_weight * ang_err;
            if err < STALL_RATIO * progress_err {
                (progress_err, progress_at) = (err, iterations);
            }
            let stalled = self.stall_iterations > 0 && iterations - progress_at >= self.stall_iterations;
            if iterations >= self.max_iterations || stalled {
                return Err(IkError::NotConverged {
                    position_error_m: pos_err,
                    angle_error_deg: ang_err.to_degrees(),
                });
            }
            iterations += 1;
            let w = self.orientation_weight;
            let e = [e_pos.x, e_pos.y, e_pos.z, w * e_rot.x, w * e_rot.y, w * e_rot.z];
            for (c, (axis, pivot)) in axes.iter().take(n).enumerate() {
                let v = axis.cross(pose.translation - *pivot);
                jac[c] = if free[c] {
                    [v.x, v.y, v.z, w * axis.x, w * axis.y, w * axis.z]
                } else {
                    [0.0; 6]
                };
            }
            // (J J^T + lambda^2 I) y = e ; step = J^T y
            let a = normal_matrix(&jac[..n], self.damping);
            let y = solve_spd6(a, e.map(f64::from));
            let mut step = [0f32; MAX_ARM_DOFS];
            for (s, j) in step.iter_mut().zip(&jac[..n]) {
                *s = j.iter().zip(&y).map(|(a, b)| *a as f64 * b).sum::<f64>() as f32;
            }
            if self.limit_avoidance > 0.0
                && (pos_err > POLISH * self.position_tolerance || ang_err > POLISH * self.angle_tolerance)
            {
                // Not while polishing (the last steps meet the target exactly).
                self.avoid_limits(model, &dofs[..n], q, &free, &jac[..n], a, &mut step);
            }
            self.take_step(model, &dofs[..n], q, &step, &mut free);
            // Re-admit pinned DOFs when none is left, and periodically, so the active set can change.
            if free[..n].iter().all(|f| !*f) || iterations % READMIT_EVERY == 0 {
                free = [true; MAX_ARM_DOFS];
            }
        }
    }

    /// Adds to `step` the limit-avoidance move in the task's null space:
    /// `z - J^T (J J^T + lambda^2 I)^-1 J z`, no task motion to first order,
    /// where `z` pushes each free DOF inside the outer [`LIMIT_MARGIN`] of its
    /// range back, at most [`AVOID_STEP_RAD`]; `a` is the damped `J J^T`.
    #[allow(clippy::too_many_arguments)]
    fn avoid_limits(
        &self,
        model: &SkeletonModel,
        dofs: &[usize],
        q: &[f32],
        free: &[bool; MAX_ARM_DOFS],
        jac: &[[f32; 6]],
        a: [[f64; 6]; 6],
        step: &mut [f32; MAX_ARM_DOFS],
    ) {
        let mut z = [0f64; MAX_ARM_DOFS];
        for (c, zc) in z.iter_mut().enumerate().take(dofs.len()) {
            let inside = model.dof(dofs[c]).into_margin(q[dofs[c]], LIMIT_MARGIN);
            if free[c] {
                *zc = f64::from((self.limit_avoidance * inside).clamp(-AVOID_STEP_RAD, AVOID_STEP_RAD));
            }
        }
        if z.iter().all(|v| *v == 0.0) {
            return;
        }
        let mut jz = [0f64; 6];
        for (j, zc) in jac.iter().zip(&z) {
            for r in 0..6 {
                jz[r] += f64::from(j[r]) * zc;
            }
        }
        let y = solve_spd6(a, jz);
        for c in 0..dofs.len() {
            let back = jac[c].iter().zip(&y).map(|(a, b)| f64::from(*a) * b).sum::<f64>();
            step[c] += (z[c] - back) as f32;
        }
    }

    /// Moves the arm DOFs by `step`, scaled to at most `max_step` on any,
    /// clamped to their limits; a DOF the step pushes past a limit leaves
    /// the next steps (`free`).
    fn take_step(
        &self,
        model: &SkeletonModel,
        dofs: &[usize],
        q: &mut [f32],
        step: &[f32; MAX_ARM_DOFS],
        free: &mut [bool; MAX_ARM_DOFS],
    ) {
        let largest = step.iter().fold(0f32, |m, s| m.max(s.abs()));
        let scale = if largest > self.max_step {
            self.max_step / largest
        } else {
            1.0
        };
        for (c, &i) in dofs.iter().enumerate() {
            let dof = model.dof(i);
            let want = q[i] + step[c] * scale;
            q[i] = dof.clamp(want);
            free[c] = (dof.min..=dof.max).contains(&want);
        }
    }
}

/// Pinned DOFs rejoin the solve every this many iterations.
const READMIT_EVERY: u32 = 10;

/// State indices of the arm DOFs, in chain order, and their number
/// (fixed-size: the solve runs every tick per hand).
fn arm_state_indices(model: &SkeletonModel) -> ([usize; MAX_ARM_DOFS], usize) {
    let mut dofs = [0usize; MAX_ARM_DOFS];
    let mut n = 0;
    for &j in &model.arm_joints {
        let d = &model.joints[j];
        for i in d.first_dof..d.first_dof + d.dofs.len() {
            dofs[n] = i;
            n += 1;
        }
    }
    (dofs, n)
}

/// Forward kinematics of the arm: the wrist pose, and each arm DOF's world
/// axis and pivot, in chain order.
fn arm_frames(model: &SkeletonModel, base: &Pose, q: &[f32]) -> (Pose, [(Vec3, Vec3); MAX_ARM_DOFS]) {
    let mut pose = *base;
    let mut col = 0;
    let mut axes = [(Vec3::ZERO, Vec3::ZERO); MAX_ARM_DOFS];
    for &j in &model.arm_joints {
        let p = model.packed_joint(j);
        let pivot = pose.transform_point(p.offset.into());
        let mut rot = pose.rotation * p.rest;
        let first = usize::from(p.first_dof);
        for (k, axis) in p.axes[..usize::from(p.dof_count)].iter().enumerate() {
            axes[col] = (Vec3::from(rot * *axis), pivot);
            rot *= Quat::from_axis_angle(Vec3::from(*axis), q[first + k]);
            col += 1;
        }
        pose = Pose::new(pivot, rot.normalize());
    }
    (pose, axes)
}

/// `J J^T + damping^2 I` of the rows `jac` (one per DOF), lower triangle
/// only: the Cholesky factorisation reads no more.
fn normal_matrix(jac: &[[f32; 6]], damping: f32) -> [[f64; 6]; 6] {
    let mut a = [[0f64; 6]; 6];
    for j in jac {
        let j = j.map(f64::from);
        for r in 0..6 {
            for c in 0..=r {
                a[r][c] += j[r] * j[c];
            }
        }
    }
    for (r, row) in a.iter_mut().enumerate() {
        row[r] += (damping as f64).powi(2);
    }
    a
}

/// Solves a 6x6 symmetric positive-definite system by Cholesky factorisation,
/// reading only the lower triangle of `a`.
#[allow(clippy::needless_range_loop)]
fn solve_spd6(a: [[f64; 6]; 6], mut b: [f64; 6]) -> [f64; 6] {
    // Lower factor L with A = L L^T.
    let mut l = [[0f64; 6]; 6];
    for i in 0..6 {
        for j in 0..=i {
            let s: f64 = a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            l[i][j] = if i == j { s.max(1e-18).sqrt() } else { s / l[j][j] };
        }
    }
    for i in 0..6 {
        b[i] = (b[i] - (0..i).map(|k| l[i][k] * b[k]).sum::<f64>()) / l[i][i];
    }
    for i in (0..6).rev() {
        b[i] = (b[i] - (i + 1..6).map(|k| l[k][i] * b[k]).sum::<f64>()) / l[i][i];
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hand::typical_adult;
    use crate::model::skeleton::Side;

    #[test]
    fn cholesky_solves_spd_system() {
        let mut a = [[0f64; 6]; 6];
        for (i, row) in a.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = if i == j { 4.0 } else { 1.0 / (1 + i + j) as f64 };
            }
        }
        let x = [1.0, -2.0, 0.5, 3.0, 0.0, -1.0];
        let b: [f64; 6] = std::array::from_fn(|i| (0..6).map(|j| a[i][j] * x[j]).sum());
        let y = solve_spd6(a, b);
        for i in 0..6 {
            assert!((y[i] - x[i]).abs() < 1e-9);
        }
    }

    #[test]
    fn reaches_poses_generated_by_forward_kinematics() {
        for side in [Side::Right, Side::Left] {
            let m = typical_adult(side);
            let base = Pose::from_translation(Vec3::new(0.0, 0.4, 0.18));
            let solver = ArmIk::default();
            let ik_dofs = [
                "shoulder_yaw",
                "shoulder_pitch",
                "shoulder_roll",
                "elbow_flex",
                "forearm_supination",
                "wrist_flex",
                "wrist_deviation",
            ];
            let poses: [[f32; 7]; 4] = [
                [10.0, -30.0, 0.0, 60.0, 0.0, 10.0, 0.0],
                [30.0, -20.0, 20.0, 80.0, 90.0, -10.0, 5.0],
                [-20.0, -45.0, -10.0, 40.0, 45.0, 20.0, -10.0],
                [50.0, -10.0, 30.0, 100.0, 120.0, 0.0, 10.0],
            ];
            for (k, p) in poses.into_iter().enumerate() {
                let mut q_goal = m.neutral_state();
                for (name, deg) in ik_dofs.iter().zip(p) {
                    q_goal[m.dof_index(name).unwrap()] = deg.to_radians();
                }
                let target = wrist_pose(&m, &base, &q_goal);
                let mut q = m.neutral_state();
                q[m.dof_index("elbow_flex").unwrap()] = 1.0;
                q[m.dof_index("shoulder_pitch").unwrap()] = -0.5;
                // The first three from the one start posture; the last, far
                // round (yaw 50, supination 120), needs the restart branches.
                let restarts: &[&ArmPostureDeg] = if k < 3 { &[] } else { &RESTARTS_DEG };
                let res = solver
                    .solve_with_restarts(&m, &base, &mut q, &target, restarts)
                    .unwrap_or_else(|e| panic!("{side:?} {p:?}: {e:?}"));
                let got = wrist_pose(&m, &base, &q);
                let dp = (got.translation - target.translation).length();
                let da = rotation_angle_between(got.rotation, target.rotation).to_degrees();
                assert!(dp < 1e-3 && da < 1.0, "{side:?} {p:?}: {dp} m, {da} deg");
                assert!(res.position_error_m < 1e-3);
                assert_eq!(m.limit_violations(&q, 1e-6), 0);
            }
        }
    }

    /// Tracking a target that drives the wrist's flexion to its limit (the
    /// path is forward kinematics of a joint path, so each target is
    /// reachable): with limit avoidance every tick still meets the target to
    /// the tolerances, and the arm's mean depth in the outer margins of its
    /// ranges is at least 10% less than without it (measured: 18%; the
    /// arm's one redundant direction can do only so much).
    #[test]
    fn limit_avoidance_keeps_the_arm_off_its_limits_at_no_cost_in_accuracy() {
        let m = typical_adult(Side::Right);
        let base = Pose::from_translation(Vec3::new(0.0, 0.4, 0.18));
        let arm = m.arm_dofs();
        let depth = |q: &[f32]| -> f32 {
            arm.clone()
                .map(|i| m.dof(i).into_margin(q[i], LIMIT_MARGIN).abs())
                .sum()
        };
        let mut deepest = [0f32; 2]; // mean depth, without and with
        for (k, gain) in [0.0, 0.5].into_iter().enumerate() {
            let solver = ArmIk {
                limit_avoidance: gain,
                ..ArmIk::default()
            };
            let mut q = m.neutral_state();
            let set = |q: &mut [f32], name: &str, deg: f32| q[m.dof_index(name).unwrap()] = deg.to_radians();
            set(&mut q, "shoulder_pitch", -40.0);
            set(&mut q, "elbow_flex", 70.0);
            set(&mut q, "wrist_flex", 30.0);
            for step in 0..=60 {
                let f = step as f32 / 60.0;
                let mut goal = m.neutral_state();
                set(&mut goal, "shoulder_pitch", -40.0 + 20.0 * f);
                set(&mut goal, "shoulder_yaw", 10.0 * f);
                set(&mut goal, "elbow_flex", 70.0 + 20.0 * f);
                set(&mut goal, "forearm_supination", 40.0 * f);
                set(&mut goal, "wrist_flex", 30.0 + 44.5 * f);
                let target = wrist_pose(&m, &base, &goal);
                let r = solver.solve(&m, &base, &mut q, &target).expect("tracked");
                assert!(r.position_error_m < solver.position_tolerance && r.angle_error_rad < solver.angle_tolerance);
                deepest[k] += depth(&q) / 61.0;
            }
        }
        assert!(
            deepest[1] < 0.9 * deepest[0],
            "mean depth in the margins: {} rad with avoidance, {} without",
            deepest[1],
            deepest[0]
        );
    }

    #[test]
    fn unreachable_target_is_an_error_not_a_panic() {
        let m = typical_adult(Side::Right);
        let base = Pose::IDENTITY;
        let mut q = m.neutral_state();
        let far = Pose::from_translation(Vec3::new(1.5, 0.0, 0.0));
        let err = ArmIk::default().solve(&m, &base, &mut q, &far).unwrap_err();
        assert!(matches!(err, IkError::OutOfReach { reach_m, .. } if (reach_m - 0.55).abs() < 1e-5));
        // Within reach but with an orientation the wrist limits forbid.
        let twisted = Pose::new(Vec3::new(0.4, 0.0, 0.0), Quat::from_rotation_z(3.0));
        let err = ArmIk::default().solve(&m, &base, &mut q, &twisted).unwrap_err();
        assert!(matches!(err, IkError::NotConverged { .. }), "{err:?}");
        assert_eq!(m.limit_violations(&q, 1e-6), 0);
    }
}
