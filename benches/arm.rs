//! One arm solve (`cargo bench --bench arm`): the closed-form solver
//! (tracking a target a tick from the last posture, and the natural posture
//! planning asks for) beside the iterative damped-least-squares solver it
//! replaced, on the same targets: the forward kinematics of random postures
//! within the limits of a median adult's right arm. Divan gives the median;
//! the 99th percentiles, timed one solve at a time over the same targets,
//! are printed after.

use grasp::geometry::Pose;
use grasp::model::{ArmIk, ArmSolver, RESTARTS_DEG, Side, SkeletonModel, typical_adult};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    divan::main();
    percentiles();
}

/// Targets per run.
const TARGETS: usize = 1_000;

/// SplitMix64 in [0, 1).
fn next(s: &mut u64) -> f32 {
    *s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *s;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
}

/// For each target: the posture a tick before (each DOF 0.5 degree off,
/// within its limits) and the target, in the shoulder frame.
struct Case {
    last: [f32; 7],
    target: Pose,
}

fn cases(solver: &ArmSolver) -> Vec<Case> {
    let mut seed = 2026u64;
    let limits = solver.limits();
    (0..TARGETS)
        .map(|_| {
            let q: [f32; 7] = std::array::from_fn(|k| limits[k].0 + (limits[k].1 - limits[k].0) * next(&mut seed));
            let last = std::array::from_fn(|k| (q[k] + 0.5f32.to_radians()).clamp(limits[k].0, limits[k].1));
            Case {
                last,
                target: solver.forward(&q),
            }
        })
        .collect()
}

fn setting() -> (SkeletonModel, ArmSolver, Vec<Case>) {
    let model = typical_adult(Side::Right);
    let solver = model.arm_solver().unwrap().clone();
    let cases = cases(&solver);
    (model, solver, cases)
}

/// The closed form, tracking (counter: solves).
#[divan::bench(sample_count = 30)]
fn closed_form_tracking(bencher: divan::Bencher) {
    let (_, solver, cases) = setting();
    bencher
        .counter(divan::counter::ItemsCount::new(TARGETS))
        .bench_local(|| {
            for c in &cases {
                let _ = black_box(solver.solve_near(black_box(&c.target), &c.last));
            }
        });
}

/// The closed form, the natural posture (counter: solves).
#[divan::bench(sample_count = 30)]
fn closed_form_natural(bencher: divan::Bencher) {
    let (_, solver, cases) = setting();
    bencher
        .counter(divan::counter::ItemsCount::new(TARGETS))
        .bench_local(|| {
            for c in &cases {
                let _ = black_box(solver.solve_natural(black_box(&c.target)));
            }
        });
}

/// Damped least squares warm-started from the last posture, with the
/// restart postures when it misses, as SolveIk used it (counter: solves).
#[divan::bench(sample_count = 5)]
fn iterative_tracking(bencher: divan::Bencher) {
    let (model, solver, cases) = setting();
    let ik = ArmIk::default();
    let mut q = model.neutral_state();
    bencher
        .counter(divan::counter::ItemsCount::new(TARGETS))
        .bench_local(|| {
            for c in &cases {
                solver.write(&mut q, &c.last);
                let _ = black_box(ik.solve_with_restarts(
                    &model,
                    &Pose::IDENTITY,
                    &mut q,
                    &world(&solver, c),
                    &RESTARTS_DEG,
                ));
            }
        });
}

/// A case's target in the world of a skeleton based at the origin.
fn world(solver: &ArmSolver, c: &Case) -> Pose {
    solver.shoulder_frame(&Pose::IDENTITY).mul(&c.target)
}

/// The 50th and 99th percentiles of one solve of each kind, microseconds.
fn percentiles() {
    let (model, solver, cases) = setting();
    let ik = ArmIk::default();
    let mut q = model.neutral_state();
    let time = |f: &mut dyn FnMut(&Case)| {
        let mut t: Vec<f64> = cases
            .iter()
            .map(|c| {
                let start = Instant::now();
                f(c);
                start.elapsed().as_secs_f64() * 1e6
            })
            .collect();
        t.sort_by(f64::total_cmp);
        (t[t.len() / 2], t[t.len() * 99 / 100])
    };
    let tracking = time(&mut |c| {
        let _ = black_box(solver.solve_near(&c.target, &c.last));
    });
    let natural = time(&mut |c| {
        let _ = black_box(solver.solve_natural(&c.target));
    });
    let iterative = time(&mut |c| {
        solver.write(&mut q, &c.last);
        let _ = black_box(ik.solve_with_restarts(&model, &Pose::IDENTITY, &mut q, &world(&solver, c), &RESTARTS_DEG));
    });
    println!("one solve, microseconds (median, 99th percentile) over {TARGETS} targets:");
    for (name, (m, p)) in [
        ("closed form, tracking", tracking),
        ("closed form, natural", natural),
        ("iterative, tracking", iterative),
    ] {
        println!("  {name:<24} {m:8.2} {p:8.2}");
    }
}
