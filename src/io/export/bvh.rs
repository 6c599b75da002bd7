//! BVH (`.bvh`), the motion-capture text format: one sequence, a joint per
//! skeleton joint, a frame per keyframe interval.

use crate::io::sequence::Sequence;
use glam::{Quat, Vec3};

/// Frames per second of a BVH file when a sequence has a single keyframe.
pub const BVH_DEFAULT_FPS: f32 = 30.0;

/// The sequence as BVH: a ROOT at the shoulder frame (position and rotation
/// channels) and a JOINT per skeleton joint with its offset and Z, X, Y
/// rotation channels (degrees; the joint's whole local rotation, rest and
/// DOFs), an End Site at each fingertip; evenly spaced frames about the
/// sequence's keyframe interval, the first and last at its ends. Metres.
pub fn to_bvh(seq: &Sequence) -> String {
    use std::fmt::Write;
    let m = &seq.skeleton;
    let (children, roots) = m.joint_tree();
    let tip_of = |j: usize| m.digits.iter().find(|c| c.joints[2] == j).map(|c| c.tip);
    let mut out = String::from("HIERARCHY\n");
    let v = |p: Vec3| format!("{:.6} {:.6} {:.6}", p.x, p.y, p.z);
    let first = &seq.keyframes[0];
    let _ = writeln!(out, "ROOT {}\n{{", seq.hand);
    // The root's position is all in its channels.
    let _ = writeln!(out, "\tOFFSET 0.000000 0.000000 0.000000");
    let _ = writeln!(
        out,
        "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
    );
    // Depth-first, children in skeleton order; the frame values follow the
    // same order. An explicit stack: (joint, depth, whether it is being closed).
    let mut order = Vec::with_capacity(m.joints.len());
    let mut stack: Vec<(usize, usize, bool)> = roots.iter().rev().map(|&r| (r, 1, false)).collect();
    while let Some((j, depth, closing)) = stack.pop() {
        let pad = "\t".repeat(depth);
        if closing {
            if children[j].is_empty() {
                let tip = tip_of(j).unwrap_or(Vec3::ZERO);
                let _ = writeln!(out, "{pad}\tEnd Site\n{pad}\t{{\n{pad}\t\tOFFSET {}\n{pad}\t}}", v(tip));
            }
            let _ = writeln!(out, "{pad}}}");
            continue;
        }
        order.push(j);
        let _ = writeln!(out, "{pad}JOINT {}\n{pad}{{", m.joints[j].name);
        let _ = writeln!(out, "{pad}\tOFFSET {}", v(m.joints[j].offset));
        let _ = writeln!(out, "{pad}\tCHANNELS 3 Zrotation Xrotation Yrotation");
        stack.push((j, depth, true));
        stack.extend(children[j].iter().rev().map(|&c| (c, depth + 1, false)));
    }
    out.push_str("}\n");

    // BVH frames are evenly spaced: about the first keyframe interval, set
    // so the last frame falls exactly on the sequence's end.
    let step = match seq.keyframes.get(1) {
        Some(k) if k.time > first.time => k.time - first.time,
        _ => 1.0 / BVH_DEFAULT_FPS,
    };
    let span = seq.duration() - first.time;
    let frames = (span / step).round().max(1.0) as usize + 1;
    let frame_time = if span > 0.0 { span / (frames - 1) as f32 } else { step };
    let _ = writeln!(out, "MOTION\nFrames: {frames}\nFrame Time: {frame_time:.6}");
    let zxy = |q: Quat| {
        let (z, x, y) = q.to_euler(glam::EulerRot::ZXY);
        format!("{:.6} {:.6} {:.6}", z.to_degrees(), x.to_degrees(), y.to_degrees())
    };
    for k in 0..frames {
        let t = (first.time + k as f32 * frame_time).min(seq.duration());
        let s = seq.sample(if k + 1 == frames { seq.duration() } else { t });
        let mut line = format!("{} {}", v(s.root_translation), zxy(seq.base.rotation));
        for &j in &order {
            line.push(' ');
            line.push_str(&zxy(s.rotations[j]));
        }
        out.push_str(&line);
        out.push('\n');
    }
    out
}
