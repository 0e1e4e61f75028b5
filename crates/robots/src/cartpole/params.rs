//! Reading the analytic model's parameters from the URDF the physics loads.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use twinlab_models::cartpole::CartPoleParams;
use twinlab_sim::urdf_rs::JointType;
use twinlab_sim::{InvalidValue, SimError, UrdfModel};

/// The prismatic joint of the cart.
pub const CART_JOINT: &str = "cart_slider";
/// The pole's hinge.
pub const POLE_JOINT: &str = "pole_hinge";
/// The cart link.
pub const CART_LINK: &str = "cart";
/// The pole link.
pub const POLE_LINK: &str = "pole";

fn invalid(
    urdf: &UrdfModel,
    element: &'static str,
    name: &str,
    field: &'static str,
    value: String,
    expected: &str,
) -> SimError {
    SimError::Invalid(Box::new(InvalidValue {
        path: urdf.path.clone(),
        line: if element == "link" {
            urdf.link_line(name)
        } else {
            urdf.joint_line(name)
        },
        element,
        name: name.to_string(),
        field,
        value,
        expected: expected.to_string(),
    }))
}

/// `joint`'s axis is `axis` (after normalising) and its origin has no rotation.
fn check_axis(
    urdf: &UrdfModel,
    name: &str,
    joint: &twinlab_sim::urdf_rs::Joint,
    axis: Vector3<f64>,
    expected: &str,
) -> Result<(), SimError> {
    let ax = Vector3::from(joint.axis.xyz.0).normalize();
    if (ax - axis).norm() > 1e-9 || joint.origin.rpy.0 != [0.0; 3] {
        return Err(invalid(
            urdf,
            "joint",
            name,
            "axis/xyz",
            format!("{:?}", joint.axis.xyz.0),
            expected,
        ));
    }
    Ok(())
}

/// Cart mass, pole mass, hinge-to-COM distance and the pole's inertia about its COM
/// around the hinge axis, from the URDF; checks that the file has the cart-pole's
/// structure (prismatic cart along x, hinge about y, pole COM above the hinge).
pub fn params_from_urdf(urdf: &UrdfModel, gravity: f64) -> Result<CartPoleParams, SimError> {
    let why = "the cart-pole needs it";
    let slider = urdf.joint_of_type(CART_JOINT, &[JointType::Prismatic], why)?;
    let hinge = urdf.joint_of_type(
        POLE_JOINT,
        &[JointType::Continuous, JointType::Revolute],
        why,
    )?;
    let cart = urdf.link(CART_LINK, why)?;
    let pole = urdf.link(POLE_LINK, why)?;
    if slider.child.link != CART_LINK
        || hinge.parent.link != CART_LINK
        || hinge.child.link != POLE_LINK
    {
        return Err(invalid(
            urdf,
            "joint",
            POLE_JOINT,
            "parent/child",
            format!("{} -> {}", hinge.parent.link, hinge.child.link),
            "cart_slider: rail -> cart, pole_hinge: cart -> pole",
        ));
    }
    check_axis(
        urdf,
        CART_JOINT,
        slider,
        Vector3::x(),
        "1 0 0 with zero origin rpy (the model's cart moves along +x)",
    )?;
    check_axis(
        urdf,
        POLE_JOINT,
        hinge,
        Vector3::y(),
        "0 1 0 with zero origin rpy (the model's pole tilts about +y)",
    )?;
    let com = Vector3::from(pole.inertial.origin.xyz.0);
    if com.x.abs() > 1e-9 || com.y.abs() > 1e-9 || com.z <= 0.0 {
        return Err(invalid(
            urdf,
            "link",
            POLE_LINK,
            "inertial/origin/xyz",
            format!("{:?}", com.as_slice()),
            "0 0 l with l > 0 (COM straight above the hinge when upright)",
        ));
    }
    let [r, p, y] = pole.inertial.origin.rpy.0;
    let rot = UnitQuaternion::from_euler_angles(r, p, y).to_rotation_matrix();
    let t = &pole.inertial.inertia;
    let i_local = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    let i_link = rot.matrix() * i_local * rot.matrix().transpose();
    Ok(CartPoleParams {
        cart_mass: cart.inertial.mass.value,
        pole_mass: pole.inertial.mass.value,
        pivot_to_com: com.z,
        pole_inertia: i_link[(1, 1)],
        gravity,
    })
}
