//! The contact module against analytic distances at hand scale (shapes of
//! 5-50 mm, gaps of 0.1-30 mm, far from the world origin): within 0.01 mm.

use glam::{Quat, Vec3};
use grasp::contact::{ContactShape, height_above_table, signed_distance};
use grasp::pose::Pose;

const TOL_M: f32 = 1e-5;

/// Distance from a point to an axis-aligned box of half extents `h` (outside).
fn point_box(p: Vec3, h: Vec3) -> f32 {
    (p.abs() - h).max(Vec3::ZERO).length()
}

fn far_pose(rot: Quat) -> Pose {
    Pose::new(Vec3::new(0.61, 0.23, -0.47), rot)
}

#[test]
fn sphere_against_box_faces_edges_and_corners() {
    let h = Vec3::new(0.02, 0.015, 0.03);
    let r = 0.008;
    for rot in [Quat::IDENTITY, Quat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 0.2)] {
        let box_pose = far_pose(rot);
        for local in [
            Vec3::new(0.02 + r + 0.0001, 0.0, 0.0),
            Vec3::new(0.0, 0.015 + r + 0.003, 0.01),
            Vec3::new(0.025, 0.02, 0.0),
            Vec3::new(0.03, -0.025, 0.045),
            Vec3::new(-0.05, 0.01, -0.04),
        ] {
            let centre = box_pose.transform_point(local);
            let want = point_box(local, h) - r;
            let got = signed_distance(
                &ContactShape::Sphere { radius: r },
                &Pose::from_translation(centre),
                &ContactShape::Cuboid { half_extents: h },
                &box_pose,
            );
            assert!((got - want).abs() < TOL_M, "{local}: got {got}, want {want}");
        }
    }
}

#[test]
fn sphere_overlapping_a_face_gives_negative_depth() {
    let h = Vec3::new(0.02, 0.015, 0.03);
    let box_pose = far_pose(Quat::from_rotation_y(0.4));
    let centre = box_pose.transform_point(Vec3::new(0.02 + 0.008 - 0.0003, 0.0, 0.0));
    let got = signed_distance(
        &ContactShape::Sphere { radius: 0.008 },
        &Pose::from_translation(centre),
        &ContactShape::Cuboid { half_extents: h },
        &box_pose,
    );
    assert!((got + 0.0003).abs() < TOL_M, "got {got}");
}

#[test]
fn ellipsoid_above_the_table_matches_its_support_function() {
    let a = Vec3::new(0.025, 0.008, 0.011);
    for (i, rot) in [
        Quat::IDENTITY,
        Quat::from_rotation_z(0.8),
        Quat::from_euler(glam::EulerRot::XYZ, 0.5, 1.1, -0.3),
    ]
    .into_iter()
    .enumerate()
    {
        let pose = Pose::new(Vec3::new(0.4, 0.03 + 0.001 * i as f32, -0.2), rot);
        let e = rot.conjugate() * Vec3::Y;
        let want = pose.translation.y - ((e * a) * (e * a)).element_sum().sqrt();
        let shape = ContactShape::Ellipsoid { semi_axes: a };
        let got = height_above_table(&shape, &pose);
        assert!((got - want).abs() < TOL_M, "{rot}: {got} vs {want}");
        // The same through GJK against a thin slab standing in for the table.
        let slab = ContactShape::Cuboid {
            half_extents: Vec3::new(0.5, 0.005, 0.5),
        };
        let slab_pose = Pose::from_translation(Vec3::new(0.4, -0.005, -0.2));
        let gjk = signed_distance(&shape, &pose, &slab, &slab_pose);
        assert!((gjk - want).abs() < TOL_M, "gjk {gjk} vs {want}");
    }
}

#[test]
fn ellipsoid_beside_a_cylinder() {
    let cyl = ContactShape::Cylinder {
        radius: 0.02,
        half_height: 0.15,
    };
    let cyl_pose = Pose::from_translation(Vec3::new(0.42, 0.15, 0.02));
    let a = Vec3::new(0.012, 0.007, 0.009);
    for gap in [0.0001, 0.001, 0.01] {
        let pose = Pose::from_translation(cyl_pose.translation + Vec3::new(0.0, 0.05, 0.02 + a.z + gap));
        let got = signed_distance(&ContactShape::Ellipsoid { semi_axes: a }, &pose, &cyl, &cyl_pose);
        assert!((got - gap).abs() < TOL_M, "gap {gap}: got {got}");
    }
}

#[test]
fn round_box_face_to_face() {
    let rb = ContactShape::RoundBox {
        half_extents: Vec3::new(0.03, 0.006, 0.03),
        radius: 0.009,
    };
    let bx = ContactShape::Cuboid {
        half_extents: Vec3::splat(0.02),
    };
    let rot = Quat::from_rotation_x(1.2);
    let rb_pose = far_pose(rot);
    for gap in [0.0002, 0.002] {
        let p = rb_pose.transform_point(Vec3::new(0.0, -(0.015 + 0.02 + gap), 0.0));
        let got = signed_distance(&rb, &rb_pose, &bx, &Pose::new(p, rot));
        assert!((got - gap).abs() < TOL_M, "gap {gap}: got {got}");
    }
}
