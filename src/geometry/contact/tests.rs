//! Accuracy tests of the contact module against analytic and f64 reference distances.

use super::*;
use glam::{DQuat, DVec3, EulerRot, Quat};

/// Distance tolerance used by every accuracy test: 1e-5 m = 0.01 mm.
const TOL: f32 = 1e-5;

/// A world pose ~1 m from the origin with a non-trivial rotation, so that any computation
/// done in world coordinates (instead of A's frame) would show up as error.
fn world_pose() -> Pose {
    Pose::new(
        Vec3::new(0.62, 0.41, -0.87),
        Quat::from_euler(EulerRot::YXZ, 0.7, -0.4, 1.1),
    )
}

/// Places a configuration given in a local "scene" frame into the world by `base`.
fn place(base: &Pose, local: Pose) -> Pose {
    base.mul(&local)
}

/// Exact signed distance from a point to an axis-aligned box centred at the origin.
fn point_box_distance(p: Vec3, h: Vec3) -> f32 {
    let q = p.abs() - h;
    q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
}

fn assert_close(got: f32, want: f32, tol: f32, what: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got:e}, want {want:e}, err {:e} > {tol:e}",
        (got - want).abs()
    );
}

/// Deterministic pseudo-random numbers in [0, 1) (xorshift), no external crate.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            if (0.01..=1.0).contains(&v.length_squared()) {
                return v.normalize();
            }
        }
    }
    fn rotation(&mut self) -> Quat {
        Quat::from_axis_angle(self.unit(), self.range(0.0, std::f32::consts::TAU))
    }
}

// ----- f64 reference: signed distance = max over unit axes u of the separation along u ----

fn support64(shape: &ContactShape, d: DVec3) -> DVec3 {
    let d = d.normalize();
    match *shape {
        ContactShape::Ellipsoid { semi_axes } => {
            let a = semi_axes.as_dvec3();
            a * (a * d) / (a * d).length()
        }
        ContactShape::RoundBox { half_extents, radius } => half_extents.as_dvec3().copysign(d) + d * radius as f64,
        ContactShape::Cylinder { radius, half_height } => {
            let xz = DVec3::new(d.x, 0.0, d.z);
            let rim = if xz.length() > 0.0 {
                xz / xz.length() * radius as f64
            } else {
                DVec3::ZERO
            };
            DVec3::new(rim.x, (half_height as f64).copysign(d.y), rim.z)
        }
        ContactShape::Cuboid { half_extents } => half_extents.as_dvec3().copysign(d),
        ContactShape::Sphere { radius } => d * radius as f64,
    }
}

fn world_support64(shape: &ContactShape, pose: &Pose, d: DVec3) -> DVec3 {
    let r = DQuat::from_xyzw(
        pose.rotation.x as f64,
        pose.rotation.y as f64,
        pose.rotation.z as f64,
        pose.rotation.w as f64,
    )
    .normalize();
    pose.translation.as_dvec3() + r * support64(shape, r.conjugate() * d)
}

fn separation64(a: &ContactShape, pa: &Pose, b: &ContactShape, pb: &Pose, u: DVec3) -> f64 {
    (world_support64(b, pb, -u) - world_support64(a, pa, u)).dot(u)
}

/// Point of minimum norm of the convex hull of `pts` (at most 5 points), by enumerating the
/// affine hulls of all subsets; returns it with the subset (bit mask) that supports it.
fn min_norm_hull(pts: &[DVec3]) -> (DVec3, u32) {
    let mut best = (pts[0], 1u32);
    for mask in 1u32..(1 << pts.len()) {
        let idx: Vec<usize> = (0..pts.len()).filter(|i| mask & (1 << i) != 0).collect();
        let p0 = pts[idx[0]];
        let e: Vec<DVec3> = idx[1..].iter().map(|&i| pts[i] - p0).collect();
        let k = e.len();
        if k > 3 {
            continue;
        }
        // Solve G lambda = -E^T p0 (Gram system), k <= 3.
        let mut g = [[0.0f64; 3]; 3];
        let mut rhs = [0.0f64; 3];
        for i in 0..k {
            for j in 0..k {
                g[i][j] = e[i].dot(e[j]);
            }
            rhs[i] = -e[i].dot(p0);
        }
        let lambda = match k {
            0 => [0.0; 3],
            _ => {
                let m = glam::DMat3::from_cols_array_2d(&[
                    [g[0][0], g[1][0], g[2][0]],
                    [g[0][1], g[1][1], g[2][1]],
                    [g[0][2], g[1][2], g[2][2]],
                ]);
                let m = match k {
                    1 => glam::DMat3::from_diagonal(DVec3::new(g[0][0], 1.0, 1.0)),
                    2 => glam::DMat3::from_cols(
                        DVec3::new(g[0][0], g[1][0], 0.0),
                        DVec3::new(g[0][1], g[1][1], 0.0),
                        DVec3::Z,
                    ),
                    _ => m,
                };
                // Degenerate (affinely dependent) subset: relative Gram determinant.
                let diag: f64 = (0..k).map(|i| g[i][i]).product();
                if m.determinant().abs() <= 1e-14 * diag {
                    continue;
                }
                let l = m.inverse() * DVec3::from_array(rhs);
                [l.x, l.y, l.z]
            }
        };
        let l0 = 1.0 - lambda[..k].iter().sum::<f64>();
        if l0 < -1e-12 || lambda[..k].iter().any(|&l| l < -1e-12) {
            continue;
        }
        let mut p = p0;
        for i in 0..k {
            p += e[i] * lambda[i];
        }
        if p.length_squared() < best.0.length_squared() || mask == 1 {
            best = (p, mask);
        }
    }
    best
}

/// Reference gap in f64 for separated shapes: a plain GJK on the Minkowski difference with
/// brute-force sub-simplex projection, certified by upper and lower bounds 1e-9 m apart. None
/// when the shapes overlap or GJK does not converge (nearly touching).
fn reference_gap(a: &ContactShape, pa: &Pose, b: &ContactShape, pb: &Pose) -> Option<f64> {
    let cso = |u: DVec3| world_support64(a, pa, u) - world_support64(b, pb, -u);
    let mut w = vec![cso(DVec3::X)];
    let mut v = w[0];
    // Upper bound: the norm of a point of the CSO; lower bound: the CSO's extent along -v.
    let (mut upper, mut lower) = (f64::INFINITY, f64::NEG_INFINITY);
    for _ in 0..2000 {
        if v.length() < 1e-12 {
            return None;
        }
        let s = cso(-v);
        upper = upper.min(v.length());
        lower = lower.max(v.dot(s) / v.length());
        if upper - lower <= 1e-9 {
            return (lower > 0.0).then_some(upper);
        }
        w.push(s);
        let (p, mask) = min_norm_hull(&w);
        w = (0..w.len()).filter(|i| mask & (1 << i) != 0).map(|i| w[i]).collect();
        v = p;
    }
    None // not converged (origin within rounding of the boundary): no certified answer
}

/// Reference signed distance in f64: the exact GJK gap when apart; when overlapping, the
/// maximum over axes of the separation (minus the minimum overlap), found by global sampling
/// then multi-start pattern search on the sphere (reliable for shallow overlaps).
fn reference_distance(a: &ContactShape, pa: &Pose, b: &ContactShape, pb: &Pose) -> f64 {
    if let Some(d) = reference_gap(a, pa, b, pb) {
        return d;
    }
    let f = |u: DVec3| separation64(a, pa, b, pb, u.normalize());
    let n = 4000;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let mut samples: Vec<(f64, DVec3)> = (0..n)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - y * y).sqrt();
            let u = DVec3::new(r * (golden * i as f64).cos(), y, r * (golden * i as f64).sin());
            (f(u), u)
        })
        .collect();
    samples.sort_by(|x, y| y.0.total_cmp(&x.0));
    let mut overall = f64::NEG_INFINITY;
    for &(v0, u0) in samples.iter().take(4) {
        let (mut best, mut best_u) = (v0, u0);
        let mut step = 0.05;
        while step > 1e-11 {
            let (t1, t2) = best_u.any_orthonormal_pair();
            let mut moved = false;
            for k in 0..32 {
                let ang = k as f64 * std::f64::consts::TAU / 32.0;
                let u = (best_u + (t1 * ang.cos() + t2 * ang.sin()) * step).normalize();
                let v = f(u);
                if v > best {
                    (best, best_u, moved) = (v, u, true);
                }
            }
            if !moved {
                step *= 0.5;
            }
        }
        overall = overall.max(best);
    }
    overall
}

// ----- accuracy tests --------------------------------------------------------------------

/// Sphere (r = 8 mm) vs cuboid (40 x 30 x 60 mm), apart, in face, edge and corner regions,
/// with the box at a rotated world pose ~1 m away and once more rotated in the scene.
/// Analytic: point-to-box distance minus radius. Tolerance 1e-5 m.
#[test]
fn sphere_cuboid_apart_matches_analytic() {
    let r = 0.008;
    let h = Vec3::new(0.02, 0.015, 0.03);
    let sphere = ContactShape::Sphere { radius: r };
    let cuboid = ContactShape::Cuboid { half_extents: h };
    let centres = [
        Vec3::new(0.02 + r + 0.0001, 0.003, -0.01),  // face +x, 0.1 mm gap
        Vec3::new(0.0, -(0.015 + r + 0.0007), 0.02), // face -y, 0.7 mm
        Vec3::new(0.004, 0.002, 0.03 + r + 0.012),   // face +z, 12 mm
        Vec3::new(0.0262, 0.0212, 0.0),              // edge x/y, ~0.8 mm
        Vec3::new(-0.034, 0.0, -0.046),              // edge x/z, ~12 mm
        Vec3::new(0.0255, 0.0205, 0.0355),           // corner, ~1.5 mm
        Vec3::new(-0.035, -0.03, 0.048),             // corner, ~30 mm
        Vec3::new(0.02 + r + 0.03, 0.01, 0.025),     // face +x, 30 mm
    ];
    let box_rotations = [Quat::IDENTITY, Quat::from_euler(EulerRot::XYZ, 0.3, -1.2, 0.5)];
    let base = world_pose();
    let mut worst: f32 = 0.0;
    for rot in box_rotations {
        let box_pose = place(&base, Pose::from_rotation(rot));
        for c in centres {
            let want = point_box_distance(c, h) - r;
            assert!(want > 0.0);
            let sphere_pose = Pose::new(box_pose.transform_point(c), Quat::from_rotation_z(0.9));
            let got = signed_distance(&sphere, &sphere_pose, &cuboid, &box_pose);
            assert_close(got, want, TOL, &format!("sphere at {c} vs box"));
            let back = signed_distance(&cuboid, &box_pose, &sphere, &sphere_pose);
            assert_close(back, want, TOL, &format!("box vs sphere at {c}"));
            worst = worst.max((got - want).abs()).max((back - want).abs());
        }
    }
    println!("sphere-cuboid apart: worst error {worst:e} m");
}

/// Sphere overlapping a cuboid face by 0.3 mm: -0.0003 m within 1e-5 m.
#[test]
fn sphere_cuboid_face_overlap() {
    let r = 0.01;
    let h = Vec3::new(0.03, 0.02, 0.025);
    let base = world_pose();
    let box_pose = place(&base, Pose::from_rotation(Quat::from_rotation_y(0.4)));
    let c = Vec3::new(0.005, 0.02 + r - 0.0003, -0.004);
    let sphere_pose = Pose::from_translation(box_pose.transform_point(c));
    let p = proximity(
        &ContactShape::Sphere { radius: r },
        &sphere_pose,
        &ContactShape::Cuboid { half_extents: h },
        &box_pose,
    );
    assert_close(p.distance, -0.0003, TOL, "0.3 mm face overlap");
    // Witnesses: the sphere's lowest point and the face point below the centre.
    let wa = box_pose.inverse_transform_point(p.point_a);
    let wb = box_pose.inverse_transform_point(p.point_b);
    assert!((wa - (c - Vec3::Y * r)).length() < 1e-4, "point_a {wa}");
    assert!((wb - Vec3::new(c.x, h.y, c.z)).length() < 1e-4, "point_b {wb}");
    println!(
        "sphere-cuboid 0.3 mm overlap: error {:e} m",
        (p.distance + 0.0003).abs()
    );
}

/// Sphere vs cuboid across contact and far: 0.01..30 mm apart and 0..0.5 mm overlapping,
/// 4000 directions around a rotated box at a world pose. Tolerance 1e-5 m.
#[test]
fn sphere_cuboid_sweep_across_contact() {
    let r = 0.008;
    let h = Vec3::new(0.02, 0.015, 0.03);
    let sphere = ContactShape::Sphere { radius: r };
    let cuboid = ContactShape::Cuboid { half_extents: h };
    let base = world_pose();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut worst_far, mut worst_near): (f32, f32) = (0.0, 0.0);
    for i in 0..4000 {
        let dir = rng.unit();
        let target = if i % 2 == 0 {
            rng.range(0.00001, 0.03)
        } else {
            rng.range(-0.0005, 0.0005)
        };
        // Put the sphere centre along `dir` at the radius giving signed distance `target`.
        let (mut lo, mut hi) = (0.0f32, 0.2f32);
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            if point_box_distance(dir * m, h) - r < target {
                lo = m;
            } else {
                hi = m;
            }
        }
        let c = dir * (0.5 * (lo + hi));
        let want = point_box_distance(c, h) - r;
        let got = signed_distance(
            &sphere,
            &Pose::from_translation(base.transform_point(c)),
            &cuboid,
            &base,
        );
        assert_close(got, want, TOL, &format!("sphere at {c}"));
        let e = (got - want).abs();
        if want.abs() < 0.001 {
            worst_near = worst_near.max(e);
        } else {
            worst_far = worst_far.max(e);
        }
    }
    println!("sphere-cuboid sweep: worst error {worst_far:e} m (1-30 mm), {worst_near:e} m (|d| < 1 mm)");
}

/// Rotated ellipsoid above the table: analytic lowest point
/// centre.y - sqrt(sum_i (R^T e_y)_i^2 a_i^2). Tolerance 1e-5 m (error is ~1e-7).
#[test]
fn ellipsoid_height_above_table() {
    let a = Vec3::new(0.021, 0.008, 0.012);
    let shape = ContactShape::Ellipsoid { semi_axes: a };
    let mut worst: f32 = 0.0;
    for (i, rot) in [
        Quat::IDENTITY,
        Quat::from_euler(EulerRot::XYZ, 0.4, 1.1, -0.3),
        Quat::from_euler(EulerRot::ZXY, 2.0, -0.7, 0.9),
    ]
    .into_iter()
    .enumerate()
    {
        let pose = Pose::new(Vec3::new(0.45, 0.03 + 0.01 * i as f32, -0.62), rot);
        let ly = rot.conjugate() * Vec3::Y;
        let want = pose.translation.y - (ly * a).length();
        let got = height_above_table(&shape, &pose);
        assert_close(got, want, TOL, "ellipsoid height");
        worst = worst.max((got - want).abs());
        // Below the table: negative.
        let sunk = Pose::new(Vec3::new(0.45, 0.001, -0.62), rot);
        assert!(height_above_table(&shape, &sunk) < 0.0);
    }
    println!("ellipsoid height above table: worst error {worst:e} m");
}

/// Rotated ellipsoid over a big thin cuboid standing in for a plane (top face y = 0.01 in
/// world), via signed_distance: the analytic height of the lowest point above the top face,
/// from 0.2 mm to 25 mm and 0.4 mm overlapping. Tolerance 1e-5 m.
#[test]
fn ellipsoid_vs_thin_cuboid_plane() {
    let a = Vec3::new(0.02, 0.009, 0.013);
    let ell = ContactShape::Ellipsoid { semi_axes: a };
    let slab_h = Vec3::new(0.25, 0.002, 0.25);
    let slab = ContactShape::Cuboid { half_extents: slab_h };
    let slab_pose = Pose::from_translation(Vec3::new(0.5, 0.008, -0.4));
    let top = slab_pose.translation.y + slab_h.y;
    let rot = Quat::from_euler(EulerRot::YXZ, 0.8, 0.5, -1.3);
    let reach = (rot.conjugate() * Vec3::Y * a).length();
    let mut worst: f32 = 0.0;
    for gap in [0.0002, 0.001, 0.005, 0.025, -0.0004] {
        let pose = Pose::new(Vec3::new(0.53, top + reach + gap, -0.37), rot);
        let got = signed_distance(&ell, &pose, &slab, &slab_pose);
        assert_close(got, gap, TOL, &format!("ellipsoid over slab, gap {gap}"));
        let back = signed_distance(&slab, &slab_pose, &ell, &pose);
        assert_close(back, gap, TOL, &format!("slab under ellipsoid, gap {gap}"));
        worst = worst.max((got - gap).abs()).max((back - gap).abs());
    }
    println!("ellipsoid vs thin cuboid: worst error {worst:e} m");
}

/// Axis-aligned ellipsoid beside a vertical cylinder (r = 30 mm): the ellipsoid's +x tip and
/// the cylinder side have antiparallel normals, so the gap is -R - (cx + a) exactly. Whole
/// scene placed at a rotated world pose. Tolerance 1e-5 m.
#[test]
fn ellipsoid_vs_cylinder_side_on() {
    let semi = Vec3::new(0.018, 0.008, 0.01);
    let ell = ContactShape::Ellipsoid { semi_axes: semi };
    let (cr, hh) = (0.03, 0.06);
    let cyl = ContactShape::Cylinder {
        radius: cr,
        half_height: hh,
    };
    let base = world_pose();
    let cyl_pose = place(&base, Pose::IDENTITY);
    let mut worst: f32 = 0.0;
    for gap in [0.0001, 0.0008, 0.003, 0.012, 0.03] {
        let local = Pose::from_translation(Vec3::new(-(cr + gap + semi.x), 0.015, 0.0));
        let ell_pose = place(&base, local);
        let got = signed_distance(&ell, &ell_pose, &cyl, &cyl_pose);
        assert_close(got, gap, TOL, &format!("ellipsoid beside cylinder, gap {gap}"));
        let p = proximity(&cyl, &cyl_pose, &ell, &ell_pose);
        assert_close(p.distance, gap, TOL, "cylinder vs ellipsoid");
        assert!((p.point_b - p.point_a).length() - gap < TOL);
        let tip = base.transform_point(Vec3::new(-cr - gap, 0.015, 0.0));
        assert!(
            (p.point_b - tip).length() < 1e-3,
            "witness on ellipsoid {} vs tip {tip}",
            p.point_b
        );
        worst = worst.max((got - gap).abs()).max((p.distance - gap).abs());
    }
    println!("ellipsoid vs cylinder side-on: worst error {worst:e} m");
}

/// Spheres, and ellipsoids whose semi-axes are all equal (spheres in disguise):
/// |c1 - c2| - r1 - r2 apart and overlapping. Tolerance 1e-5 m.
#[test]
fn sphere_sphere_and_round_ellipsoids() {
    let base = world_pose();
    let mut worst: f32 = 0.0;
    for (r1, r2, d) in [
        (0.01, 0.006, 0.0003),
        (0.005, 0.02, 0.02),
        (0.012, 0.012, -0.0015),
        (0.008, 0.009, 0.0),
    ] {
        let offset = Vec3::new(0.3, -0.5, 0.81).normalize() * (r1 + r2 + d);
        let p1 = place(&base, Pose::from_rotation(Quat::from_rotation_x(0.3)));
        let p2 = place(&base, Pose::new(offset, Quat::from_rotation_z(1.7)));
        let spheres = signed_distance(
            &ContactShape::Sphere { radius: r1 },
            &p1,
            &ContactShape::Sphere { radius: r2 },
            &p2,
        );
        let e1 = ContactShape::Ellipsoid {
            semi_axes: Vec3::splat(r1),
        };
        let e2 = ContactShape::Ellipsoid {
            semi_axes: Vec3::splat(r2),
        };
        let ellipsoids = proximity(&e1, &p1, &e2, &p2);
        assert_close(spheres, d, TOL, "spheres");
        assert_close(ellipsoids.distance, d, TOL, "round ellipsoids");
        // Witnesses lie on the segment between the centres.
        let dir = (p2.translation - p1.translation).normalize();
        assert!((ellipsoids.point_a - (p1.translation + dir * r1)).length() < 1e-4);
        assert!((ellipsoids.point_b - (p2.translation - dir * r2)).length() < 1e-4);
        worst = worst.max((spheres - d).abs()).max((ellipsoids.distance - d).abs());
    }
    println!("sphere-sphere / round ellipsoids: worst error {worst:e} m");
}

/// Round box (the palm: 40 x 8 x 45 mm core + 5 mm rounding) face to face with a cuboid,
/// rotated together at a world pose: gap = offset - total half extents. Tolerance 1e-5 m.
#[test]
fn round_box_vs_cuboid_face_to_face() {
    let (h, rr) = (Vec3::new(0.02, 0.004, 0.0225), 0.005);
    let palm = ContactShape::RoundBox {
        half_extents: h,
        radius: rr,
    };
    let hc = Vec3::new(0.03, 0.05, 0.03);
    let cuboid = ContactShape::Cuboid { half_extents: hc };
    let base = world_pose();
    let mut worst: f32 = 0.0;
    for gap in [0.0001, 0.0005, 0.002, 0.01, 0.028, -0.0006] {
        let palm_pose = place(&base, Pose::new(Vec3::new(0.003, 0.0, -0.002), Quat::IDENTITY));
        let box_pose = place(
            &base,
            Pose::from_translation(Vec3::new(0.0, h.y + rr + gap + hc.y, 0.0)),
        );
        let got = signed_distance(&palm, &palm_pose, &cuboid, &box_pose);
        assert_close(got, gap, TOL, &format!("palm vs box, gap {gap}"));
        let back = signed_distance(&cuboid, &box_pose, &palm, &palm_pose);
        assert_close(back, gap, TOL, &format!("box vs palm, gap {gap}"));
        worst = worst.max((got - gap).abs()).max((back - gap).abs());
    }
    println!("round box vs cuboid face to face: worst error {worst:e} m");
}

/// Random hand-scale shape (5-50 mm) of kind `k % 5`.
fn random_shape(rng: &mut Rng, k: usize) -> ContactShape {
    match k % 5 {
        0 => ContactShape::Ellipsoid {
            semi_axes: Vec3::new(
                rng.range(0.005, 0.025),
                rng.range(0.004, 0.012),
                rng.range(0.004, 0.015),
            ),
        },
        1 => ContactShape::RoundBox {
            half_extents: Vec3::new(rng.range(0.01, 0.025), rng.range(0.002, 0.006), rng.range(0.01, 0.025)),
            radius: rng.range(0.002, 0.006),
        },
        2 => ContactShape::Cylinder {
            radius: rng.range(0.01, 0.04),
            half_height: rng.range(0.02, 0.06),
        },
        3 => ContactShape::Cuboid {
            half_extents: Vec3::new(rng.range(0.01, 0.05), rng.range(0.005, 0.05), rng.range(0.01, 0.05)),
        },
        _ => ContactShape::Sphere {
            radius: rng.range(0.005, 0.02),
        },
    }
}

/// Exact signed distance (f64) from a local point to a shape other than an ellipsoid.
fn point_sdf64(shape: &ContactShape, p: DVec3) -> Option<f64> {
    let box_sdf = |p: DVec3, h: DVec3| {
        let q = p.abs() - h;
        q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
    };
    match *shape {
        ContactShape::Ellipsoid { .. } => None,
        ContactShape::RoundBox { half_extents, radius } => Some(box_sdf(p, half_extents.as_dvec3()) - radius as f64),
        ContactShape::Cylinder { radius, half_height } => {
            let q = glam::DVec2::new(
                DVec3::new(p.x, 0.0, p.z).length() - radius as f64,
                p.y.abs() - half_height as f64,
            );
            Some(q.max(glam::DVec2::ZERO).length() + q.max_element().min(0.0))
        }
        ContactShape::Cuboid { half_extents } => Some(box_sdf(p, half_extents.as_dvec3())),
        ContactShape::Sphere { radius } => Some(p.length() - radius as f64),
    }
}

/// Random pose about 0.1-1 m from the world origin.
fn random_world_pose(rng: &mut Rng) -> Pose {
    Pose::new(
        Vec3::new(rng.range(0.1, 1.0), rng.range(0.1, 1.0), rng.range(-1.0, -0.1)),
        rng.rotation(),
    )
}

/// Slides `b` from `a`'s centre along a random direction until our signed distance is about
/// `target`; returns b's pose (the accuracy check is then against an f64 reference).
fn pose_at_distance(rng: &mut Rng, a: &ContactShape, pa: &Pose, b: &ContactShape, target: f32) -> Pose {
    let rb = rng.rotation();
    let dir = rng.unit();
    let at = |t: f32| Pose::new(pa.translation + dir * t, rb);
    let (mut lo, mut hi) = (0.0f32, 0.3f32);
    for _ in 0..30 {
        let m = 0.5 * (lo + hi);
        if signed_distance(a, pa, b, &at(m)) < target {
            lo = m;
        } else {
            hi = m;
        }
    }
    at(0.5 * (lo + hi))
}

/// Random hand-scale pairs of every kind (ellipsoid, round box, cylinder, cuboid, sphere;
/// 5-50 mm) at rotated world poses 0.1-1 m out, 0.1-30 mm apart, against an independent
/// f64 GJK (brute-force simplex projection, certified to 1e-9 m), both argument
/// orders. Tolerance 1e-5 m.
#[test]
fn random_pairs_apart_match_f64_gjk() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let mut worst: f32 = 0.0;
    for i in 0..250 {
        let a = random_shape(&mut rng, i / 5);
        let b = random_shape(&mut rng, i);
        let pa = random_world_pose(&mut rng);
        let target = rng.range(0.0001, 0.03);
        let pb = pose_at_distance(&mut rng, &a, &pa, &b, target);
        let Some(want) = reference_gap(&a, &pa, &b, &pb) else {
            panic!("no ref {i} {a:?} {b:?} ours {}", signed_distance(&a, &pa, &b, &pb))
        };
        let want = want as f32;
        let got = signed_distance(&a, &pa, &b, &pb);
        assert_close(got, want, TOL, &format!("pair {i}: {a:?} vs {b:?}"));
        let back = proximity(&b, &pb, &a, &pa);
        assert_close(back.distance, want, TOL, &format!("pair {i} reversed"));
        assert_close((back.point_b - back.point_a).length(), want, TOL, "witness distance");
        worst = worst.max((got - want).abs()).max((back.distance - want).abs());
    }
    println!("random pairs apart vs f64 GJK: worst error {worst:e} m");
}

/// Centres 5 cm to 2 m apart (beyond hand scale): against the f64 GJK within 1e-5 of the
/// distance (at least 1e-6 m).
#[test]
fn far_pairs_relative_accuracy() {
    let mut rng = Rng(0x005e_ed0f_fa12);
    let mut worst: f32 = 0.0;
    for i in 0..100 {
        let a = random_shape(&mut rng, i / 5);
        let b = random_shape(&mut rng, i);
        let pa = random_world_pose(&mut rng);
        let pb = Pose::new(pa.translation + rng.unit() * rng.range(0.05, 2.0), rng.rotation());
        let want = reference_gap(&a, &pa, &b, &pb).expect("apart") as f32;
        let got = signed_distance(&a, &pa, &b, &pb);
        assert_close(got, want, (1e-5 * want).max(1e-6), &format!("far pair {i}"));
        worst = worst.max((got - want).abs() / want);
    }
    println!("far pairs: worst relative error {worst:e}");
}

/// Random overlapping pairs (up to 1 mm deep, and touching), both argument orders:
/// a sphere against every kind, with the exact answer sdf(centre) - r, and ellipsoid against
/// ellipsoid, with an f64 maximisation of the separation over axes (smooth for ellipsoids).
/// Tolerance 1e-5 m.
#[test]
fn random_overlaps_match_reference() {
    let mut rng = Rng(0x0bad_cafe_1234_5678);
    let (mut worst_sphere, mut worst_ell): (f32, f32) = (0.0, 0.0);
    for i in 0..200 {
        let sphere_case = i % 2 == 0;
        let a = if sphere_case {
            random_shape(&mut rng, i / 2)
        } else {
            random_shape(&mut rng, 0)
        };
        let b = if sphere_case {
            random_shape(&mut rng, 4)
        } else {
            random_shape(&mut rng, 0)
        };
        let a = if sphere_case && matches!(a, ContactShape::Ellipsoid { .. }) {
            random_shape(&mut rng, 2)
        } else {
            a
        };
        let pa = random_world_pose(&mut rng);
        let target = if i % 10 == 1 { 0.0 } else { rng.range(-0.001, 0.0) };
        let pb = pose_at_distance(&mut rng, &a, &pa, &b, target);
        let want = if sphere_case {
            let ContactShape::Sphere { radius } = b else {
                unreachable!()
            };
            let local = pa.inverse_transform_point(pb.translation).as_dvec3();
            (point_sdf64(&a, local).unwrap() - radius as f64) as f32
        } else {
            reference_distance(&a, &pa, &b, &pb) as f32
        };
        let got = signed_distance(&a, &pa, &b, &pb);
        assert_close(got, want, TOL, &format!("overlap {i}: {a:?} vs {b:?}"));
        let back = signed_distance(&b, &pb, &a, &pa);
        assert_close(back, want, TOL, &format!("overlap {i} reversed"));
        let e = (got - want).abs().max((back - want).abs());
        if sphere_case {
            worst_sphere = worst_sphere.max(e);
        } else {
            worst_ell = worst_ell.max(e);
        }
    }
    println!("random overlaps: worst error {worst_sphere:e} m (sphere vs any), {worst_ell:e} m (ellipsoid pairs)");
}

/// Why the module scales to millimetres (documentation test). The same cylinder-vs-ellipsoid
/// and cylinder-vs-cuboid queries (GJK pairs in parry) are run three ways against the f64
/// reference: parry's own `query::distance` in metres at the world poses, parry's GJK in
/// millimetres in A's frame without polishing, and `signed_distance`. Prints the three worst
/// errors; checks ours meets 1e-5 m and is the most accurate.
#[test]
fn millimetre_scaling_beats_naive_metres() {
    use parry3d::shape::{Cuboid, Cylinder};
    let to_parry = |p: &Pose| ParryPose::from_parts(p.translation, p.rotation);
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let (mut naive_worst, mut mm_worst, mut ours_worst): (f32, f32, f32) = (0.0, 0.0, 0.0);
    for i in 0..200 {
        let (cr, hh) = (rng.range(0.01, 0.04), rng.range(0.02, 0.06));
        let cyl = ContactShape::Cylinder {
            radius: cr,
            half_height: hh,
        };
        let h = Vec3::new(rng.range(0.005, 0.03), rng.range(0.005, 0.03), rng.range(0.005, 0.03));
        let other = if i % 2 == 0 {
            ContactShape::Ellipsoid { semi_axes: h }
        } else {
            ContactShape::Cuboid { half_extents: h }
        };
        let pa = random_world_pose(&mut rng);
        let target = rng.range(0.0001, 0.01);
        let pb = pose_at_distance(&mut rng, &cyl, &pa, &other, target);
        let Some(want) = reference_gap(&cyl, &pa, &other, &pb) else {
            continue;
        };
        let want = want as f32;
        let naive = if i % 2 == 0 {
            // Parry has no ellipsoid; run its GJK on our support map, in metres, world poses.
            let pos12 = to_parry(&pa).inv_mul(&to_parry(&pb));
            parry3d::query::details::distance_support_map_support_map(
                &pos12,
                &Cylinder::new(hh, cr),
                &ScaledShape::new(&ContactShape::Ellipsoid { semi_axes: h }, 1.0),
            )
        } else {
            parry3d::query::distance(&to_parry(&pa), &Cylinder::new(hh, cr), &to_parry(&pb), &Cuboid::new(h))
                .map_or(f32::NAN, |d| d.distance)
        };
        let rel = pa.inverse().mul(&pb);
        let pos12_mm = ParryPose::from_parts(rel.translation * MM_PER_M, rel.rotation);
        let mm = parry3d::query::details::distance_support_map_support_map(
            &pos12_mm,
            &ScaledShape::new(&cyl, MM_PER_M),
            &ScaledShape::new(&other, MM_PER_M),
        ) / MM_PER_M;
        let ours = signed_distance(&cyl, &pa, &other, &pb);
        naive_worst = naive_worst.max((naive - want).abs());
        mm_worst = mm_worst.max((mm - want).abs());
        ours_worst = ours_worst.max((ours - want).abs());
    }
    println!(
        "0.1-10 mm gaps, worst error: parry in metres {naive_worst:e} m, parry GJK in mm {mm_worst:e} m, ours {ours_worst:e} m"
    );
    assert!(ours_worst <= TOL);
    assert!(ours_worst < naive_worst && ours_worst < mm_worst);
}

// ----- robustness and API ----------------------------------------------------------------

#[test]
fn support_point_is_world_frame_and_total() {
    let pose = world_pose();
    let cyl = ContactShape::Cylinder {
        radius: 0.02,
        half_height: 0.05,
    };
    let up = pose.rotation * Vec3::Y;
    let p = cyl.support_point(&pose, up * 3.0);
    assert!((pose.inverse_transform_point(p).y - 0.05).abs() < 1e-6);
    let ell = ContactShape::Ellipsoid {
        semi_axes: Vec3::new(0.01, 0.02, 0.03),
    };
    for shape in [
        ell,
        cyl,
        ContactShape::Sphere { radius: 0.01 },
        ContactShape::RoundBox {
            half_extents: Vec3::splat(0.01),
            radius: 0.002,
        },
    ] {
        for dir in [Vec3::ZERO, Vec3::NAN, Vec3::splat(1e-30), Vec3::splat(1e30)] {
            assert!(shape.support_point(&pose, dir).is_finite(), "{shape:?} {dir}");
        }
    }
    // Ellipsoid support formula against a direct evaluation.
    let d = Vec3::new(0.3, -0.5, 0.8);
    let a = Vec3::new(0.01, 0.02, 0.03);
    let want = a * a * d / (a * d).length();
    let got = ell.support_point(&Pose::IDENTITY, d);
    assert!((got - want).length() < 1e-7);
}

#[test]
fn degenerate_and_extreme_inputs_never_panic() {
    let shapes = [
        ContactShape::Ellipsoid { semi_axes: Vec3::ZERO },
        ContactShape::Ellipsoid {
            semi_axes: Vec3::new(0.01, 0.0, 0.02),
        },
        ContactShape::RoundBox {
            half_extents: Vec3::ZERO,
            radius: 0.0,
        },
        ContactShape::Cylinder {
            radius: 0.0,
            half_height: 0.01,
        },
        ContactShape::Cuboid {
            half_extents: Vec3::new(0.01, 0.0, 0.0),
        },
        ContactShape::Sphere { radius: 0.0 },
        ContactShape::Sphere { radius: -0.01 },
        ContactShape::Cuboid {
            half_extents: Vec3::splat(1e30),
        },
        ContactShape::Ellipsoid {
            semi_axes: Vec3::splat(1e-30),
        },
    ];
    let poses = [
        Pose::IDENTITY,
        world_pose(),
        Pose::from_translation(Vec3::new(0.0, 0.005, 0.0)),
        Pose::from_translation(Vec3::splat(1e30)),
        Pose::new(Vec3::ZERO, Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)),
        Pose::new(Vec3::ZERO, Quat::from_xyzw(3.0, 0.0, 0.0, 1.0)),
    ];
    for a in &shapes {
        for b in &shapes {
            for pa in &poses {
                for pb in &poses {
                    let p = proximity(a, pa, b, pb);
                    let _ = height_above_table(a, pa);
                    if p.distance.is_finite() {
                        assert!(p.point_a.is_finite() && p.point_b.is_finite());
                    }
                }
            }
        }
    }
    // Identical shapes at the same pose: deep overlap, finite.
    let s = ContactShape::Ellipsoid {
        semi_axes: Vec3::new(0.02, 0.01, 0.015),
    };
    let d = signed_distance(&s, &world_pose(), &s, &world_pose());
    assert!(d < -0.015 && d > -0.045, "{d}");
    // Non-finite input gives NaN rather than a panic.
    assert!(
        signed_distance(
            &ContactShape::Sphere { radius: f32::NAN },
            &Pose::IDENTITY,
            &s,
            &Pose::IDENTITY
        )
        .is_nan()
    );
    let bad = Pose::from_translation(Vec3::new(f32::INFINITY, 0.0, 0.0));
    assert!(signed_distance(&s, &bad, &s, &Pose::IDENTITY).is_nan());
}

#[test]
fn contact_shape_serde_round_trip() {
    let s = ContactShape::RoundBox {
        half_extents: Vec3::new(0.02, 0.004, 0.0225),
        radius: 0.005,
    };
    let json = serde_json::to_string(&s).unwrap();
    assert_eq!(serde_json::from_str::<ContactShape>(&json).unwrap(), s);
}

/// Pair `i` of a random set of every kind, from 1 mm deep to 30 mm apart:
/// (a, pose of a, b, pose of b, their signed distance).
fn random_pair_near_contact(rng: &mut Rng, i: usize) -> (ContactShape, Pose, ContactShape, Pose, f32) {
    let a = random_shape(rng, i / 5);
    let b = random_shape(rng, i);
    let pa = random_world_pose(rng);
    let target = rng.range(-0.001, 0.03);
    let pb = pose_at_distance(rng, &a, &pa, &b, target);
    let d = signed_distance(&a, &pa, &b, &pb);
    (a, pa, b, pb, d)
}

/// `farther_than` is `signed_distance > gap` wherever the distance is more than
/// 2.2e-6 m from `gap`, and `penetration_depth` is minus the signed distance (or
/// 0) within 1e-5 m: random pairs of every kind from 1 mm deep to 30 mm apart,
/// against the thresholds the engine uses (0, 0.25 mm, 0.5 mm) and random ones.
#[test]
fn threshold_queries_agree_with_the_signed_distance() {
    let mut rng = Rng(0x007e_570f_9a95);
    let mut decided = 0;
    for i in 0..300 {
        let (a, pa, b, pb, d) = random_pair_near_contact(&mut rng, i);
        // One remembered axis carried through the queries on the pair, as the
        // engine does, and a fresh one each time the other way round.
        let mut axis = SeparatingAxis::default();
        for gap in [0.0, 0.00025, 0.0005, rng.range(0.0, 0.03), d + 5e-6, d - 5e-6] {
            if (d - gap).abs() > 2.0 * APPROXIMATE_TOL_M + 2e-7 {
                decided += 1;
                assert_eq!(
                    farther_than(&a, &pa, &b, &pb, gap, &mut axis),
                    d > gap,
                    "pair {i} ({a:?} vs {b:?}) at {d} m against gap {gap}"
                );
                let fresh = &mut SeparatingAxis::default();
                assert_eq!(farther_than(&b, &pb, &a, &pa, gap, fresh), d > gap, "pair {i} reversed");
            }
        }
        // A remembered axis that no longer separates (the pair moved) is only a first guess.
        let mut stale = SeparatingAxis(-axis.0);
        assert_close(
            penetration_depth(&a, &pa, &b, &pb, &mut stale),
            (-d).max(0.0),
            TOL,
            &format!("depth {i}"),
        );
    }
    assert!(decided > 1500, "{decided} decisions checked");
    let nan = Pose::from_translation(Vec3::NAN);
    let s = ContactShape::Sphere { radius: 0.01 };
    assert!(!farther_than(
        &s,
        &nan,
        &s,
        &Pose::IDENTITY,
        0.0,
        &mut SeparatingAxis::default()
    ));
}

/// `approximate_distance` is the signed distance to within 2e-6 m on pairs
/// apart (and equal to it in overlap, to 1e-5 m): random pairs of every kind
/// from 1 mm deep to 30 mm apart, both argument orders.
#[test]
fn approximate_distance_is_within_its_stated_tolerance() {
    let mut rng = Rng(0x00a9_9a0c_1d57);
    let mut worst = 0f32;
    for i in 0..600 {
        let (a, pa, b, pb, d) = random_pair_near_contact(&mut rng, i);
        let tol = if d > 0.0 { 2.0 * APPROXIMATE_TOL_M + 2e-7 } else { TOL };
        for (got, what) in [
            (approximate_distance(&a, &pa, &b, &pb), "pair"),
            (approximate_distance(&b, &pb, &a, &pa), "reversed pair"),
        ] {
            assert_close(got, d, tol, &format!("{what} {i} {a:?} vs {b:?}"));
            if d > 0.0 {
                worst = worst.max((got - d).abs());
            }
        }
    }
    println!("approximate distance: worst error {worst:e} m on pairs apart");
}
