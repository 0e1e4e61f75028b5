//! The joint-space mass matrix Rapier factors for each multibody equals the one rebuilt
//! densely from its public API: `M = Σ_links Jᵀ diag(m, I_world) J + diag(armature)`.
//!
//! The project keeps a change to `Multibody::update_mass_matrix` that assembles each link's
//! `Jᵀ M J` on its ancestors' degrees of freedom only (bench/rapier-patch, built on demand);
//! the default build uses the published crate. This test, run against either, rebuilds the whole matrix with dense products over every degree of freedom, an
//! independent computation, on the two robots whose multibodies are trees of several links:
//! the ballbot (three wheels, each a free hub with six rollers) and the vehicle (a chassis
//! with steered and driven wheels).

use nalgebra::{DMatrix, Matrix6};
use rapier3d::dynamics::RigidBodySet;
use rapier3d::utils::AngularInertiaOps;
use std::sync::Arc;
use twinlab_sim::{Assembly, MultibodyWorld, UrdfModel, WorldOptions};

/// `Σ Jᵀ diag(m, I) J + diag(armature)` over the links of `multibody`, at its current
/// configuration (the body Jacobians of its last forward kinematics).
fn dense_mass_matrix(
    multibody: &rapier3d::dynamics::Multibody,
    bodies: &RigidBodySet,
) -> DMatrix<f32> {
    let n = multibody.ndofs();
    let mut m = DMatrix::<f32>::zeros(n, n);
    for (i, link) in multibody.links().enumerate() {
        let props = bodies[link.rigid_body_handle()].mass_properties();
        let mass = props.effective_mass();
        let inertia = props.effective_angular_inertia().into_matrix();
        let mut spatial = Matrix6::<f32>::zeros();
        for k in 0..3 {
            spatial[(k, k)] = mass[k];
            for l in 0..3 {
                spatial[(3 + k, 3 + l)] = inertia.col(l)[k];
            }
        }
        let j = multibody.body_jacobian(i);
        m += j.transpose() * spatial * j;
    }
    for k in 0..n {
        m[(k, k)] += multibody.armature()[k];
    }
    m
}

/// Steps `world` a little, then compares every multibody's factored mass matrix with the
/// dense rebuild, entry by entry; returns how many multibodies and links it compared.
fn compare(mut world: MultibodyWorld, steps: usize) -> (usize, usize) {
    for _ in 0..steps {
        world.step();
    }
    let physics = &mut world.physics;
    let indices: Vec<_> = physics
        .multibody_joints
        .multibodies()
        .map(|mb| {
            physics
                .multibody_joints
                .rigid_body_link(mb.root().rigid_body_handle())
        })
        .map(|link| link.expect("a multibody's root is a link").multibody)
        .collect();
    let (mut multibodies, mut links) = (0, 0);
    for index in indices {
        let mb = physics
            .multibody_joints
            .get_multibody_mut(index)
            .expect("listed multibody");
        if mb.num_links() < 2 {
            continue;
        }
        // Forward kinematics and the mass matrix at the current state, with dt = 0 (no
        // damping or spring terms on the diagonal): Rapier's own public entry point.
        mb.dof_inverse_inertia(&physics.bodies);
        let dense = dense_mass_matrix(mb, &physics.bodies);
        let (p, l, u) = mb.inv_augmented_mass().clone().unpack();
        let mut factored = l * u;
        p.inv_permute_rows(&mut factored);
        assert_eq!(factored.shape(), dense.shape());
        // f32 throughout: both sides sum a few dozen products of O(1) factors, and the
        // LU's reconstruction adds n·ε·‖L‖‖U‖. Relative to the diagonal's scale, 1e-4
        // leaves two orders of magnitude above that and is far below what a missing
        // block (an entry of its own size) would leave.
        for r in 0..dense.nrows() {
            for c in 0..dense.ncols() {
                let scale = (dense[(r, r)] * dense[(c, c)]).sqrt();
                let gap = (factored[(r, c)] - dense[(r, c)]).abs();
                assert!(
                    gap <= 1e-4 * scale,
                    "entry ({r}, {c}) of a {}-DOF multibody: factored {} vs dense {} (scale {scale})",
                    dense.nrows(),
                    factored[(r, c)],
                    dense[(r, c)]
                );
            }
        }
        multibodies += 1;
        links += mb.num_links();
    }
    (multibodies, links)
}

fn urdf(name: &str) -> Arc<UrdfModel> {
    Arc::new(UrdfModel::load(format!("builtin:{name}")).expect("built-in URDF"))
}

#[test]
fn ballbot_wheels_mass_matrices_match_the_dense_sum() {
    let options = WorldOptions {
        dt: 1.25e-3,
        substeps: 1,
        fixed_root: false,
        ground: true,
        ..Default::default()
    };
    let assembly = Assembly {
        joint_armature: 1e-5,
        impulse_joint_prefix: Some("wheel_"),
        exclusive_contacts: Some(("roller_", "ball")),
    };
    let world = MultibodyWorld::assembled(urdf("ballbot.urdf"), options, assembly).unwrap();
    let (multibodies, links) = compare(world, 40);
    assert!(
        multibodies >= 3 && links >= 21,
        "the three wheels (hub + six rollers) were compared: {multibodies} multibodies, {links} links"
    );
}

#[test]
fn vehicle_mass_matrix_matches_the_dense_sum() {
    let options = WorldOptions {
        dt: 1e-3,
        substeps: 4,
        fixed_root: false,
        ground: true,
        root_position: [0.0, 0.0, 0.2],
        ..Default::default()
    };
    let world = MultibodyWorld::new(urdf("vehicle.urdf"), options).unwrap();
    let (multibodies, links) = compare(world, 40);
    assert!(
        multibodies >= 1 && links >= 5,
        "{multibodies} multibodies, {links} links"
    );
}
