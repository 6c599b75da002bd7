//! No float maths of a simulation reads a denormal operand.
//!
//! A denormal input costs the x86 SSE unit a microcode assist of ~100 cycles.
//! The engine's data holds none, but glam's SSE2 code loads a `Vec3` as 16
//! bytes, so whatever sits in the 4 bytes after a `Vec3` field enters the
//! multiply: padding or a small integer reads as a denormal. That made the wrap
//! phase 40% slower until `Pose` and the packed joint table kept that lane a
//! normal float. The processor records any denormal operand in the sticky DE
//! flag of MXCSR (per thread), which this test clears before a run of many
//! hands through every phase and reads after it.
#![cfg(all(target_arch = "x86_64", not(feature = "bevy-multi-threaded")))]

use grasp::Simulation;
use grasp::batch::BatchSpec;
use grasp::io::Outcome;

/// MXCSR's denormal-operand flag.
const DENORMAL_FLAG: u32 = 1 << 1;

#[expect(unsafe_code, reason = "reading and writing MXCSR needs inline assembly")]
fn mxcsr() -> u32 {
    let mut value: u32 = 0;
    // SAFETY: stmxcsr stores the 32-bit control/status register into `value`,
    // a valid, writable u32; it has no other effect.
    unsafe { std::arch::asm!("stmxcsr [{}]", in(reg) &mut value, options(nostack)) };
    value
}

#[expect(unsafe_code, reason = "reading and writing MXCSR needs inline assembly")]
fn set_mxcsr(value: u32) {
    // SAFETY: ldmxcsr loads a valid control/status word read by `mxcsr` with only
    // status flags cleared: rounding, masks and flush modes are unchanged.
    unsafe { std::arch::asm!("ldmxcsr [{}]", in(reg) &value, options(nostack, readonly)) };
}

#[test]
fn a_study_batch_reads_no_denormal_operand() {
    let text = std::fs::read_to_string("scenes/grasp_study.batch.ron").unwrap();
    let spec = BatchSpec::from_ron(&text, "scenes/grasp_study.batch.ron").unwrap();
    let ids: Vec<u32> = (0..64).collect();
    let scene = spec.scene(&ids).unwrap();
    let mut sim = Simulation::new(&scene);
    // Rule inference and planning run on the first tick; scalar code there may
    // compare a `None`'s unset payload, which is harmless once per hand. The
    // per-tick stages (reach, IK, preshaping, closing with contact) follow.
    sim.step();
    // Status flags are the low six bits; clear them all, keep the controls.
    set_mxcsr(mxcsr() & !0x3f);
    sim.run();
    let flags = mxcsr();
    let report = sim.report();
    let grasped = report.hands.iter().filter(|h| h.outcome == Outcome::Grasped).count();
    assert!(
        grasped >= 32,
        "only {grasped} of 64 hands grasped: the run did not reach the wrap phase"
    );
    assert_eq!(
        flags & DENORMAL_FLAG,
        0,
        "a denormal float was an operand (MXCSR {flags:#06x})"
    );
}
