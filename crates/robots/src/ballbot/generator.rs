//! Writes `assets/ballbot.urdf` from the parameter file: the body, three omniwheels at
//! 120° tilted to touch the ball at the chosen contact zenith angle, each wheel's rollers on
//! their own continuous joints, and the ball as a free body (a `floating` joint, which the
//! world leaves unconstrained: only contacts connect it).
//!
//! Frames: the body frame's origin is the ball centre when upright, z up. Wheel `i`
//! touches the ball at the unit normal `n_i = (sin ζ cos ψ_i, sin ζ sin ψ_i, cos ζ)`, its
//! axle `a_i = (cos ζ cos ψ_i, cos ζ sin ψ_i, −sin ζ)` (the thesis's eq. 3.29 rows), centre
//! `(r_b + r_w) n_i`; the wheel frame has x = a_i and z = −n_i (towards the ball).
//!
//! Rollers: `rows` staggered rows of `rollers_per_row`, each a sphere of radius ρ centred
//! `r_w − ρ` from the axle, turning about the rim tangent at its angle. A sphere's contact
//! normal passes through its centre, so the ball's normal force puts no torque on the
//! roller's axis and the roller is free along the axle exactly like a barrel roller; the
//! spheres of one wheel overlap (self-contacts within a robot are off) so that the rim
//! stays within a fraction of a millimetre of a circle. They are drawn as barrels.

use super::params::BallbotParams;
use nalgebra::{Matrix3, Rotation3, Vector3};
use std::fmt::Write;
use twinlab_sim::RollerSurface;

/// Names used in the URDF.
pub const BODY: &str = "body";
/// The ball link.
pub const BALL: &str = "ball";

/// The wheel link of wheel `i` (0-based).
pub fn wheel_link(i: usize) -> String {
    format!("wheel_{}", i + 1)
}

/// The link (and joint) of roller `k` of row `r` on wheel `i` (all 0-based).
pub fn roller_link(i: usize, r: usize, k: usize) -> String {
    format!("roller_{}_{}_{}", i + 1, r + 1, k + 1)
}

/// The wheel joint (the motor axle) of wheel `i` (0-based).
pub fn wheel_joint(i: usize) -> String {
    format!("wheel_{}_axle", i + 1)
}

/// Prefix shared by the wheel joints (simulated as impulse joints).
pub const WHEEL_JOINT_PREFIX: &str = "wheel_";

/// The contact normal `n_i` and axle `a_i` of wheel `i` (body frame, upright).
pub fn wheel_geometry(p: &BallbotParams, i: usize) -> (Vector3<f64>, Vector3<f64>) {
    let zeta = p.wheel.contact_zenith_deg.to_radians();
    let psi = (p.wheel.first_azimuth_deg + 120.0 * i as f64).to_radians();
    (
        Vector3::new(zeta.sin() * psi.cos(), zeta.sin() * psi.sin(), zeta.cos()),
        Vector3::new(zeta.cos() * psi.cos(), zeta.cos() * psi.sin(), -zeta.sin()),
    )
}

fn num(v: f64) -> String {
    let s = format!("{:.7}", if v.abs() < 5e-8 { 0.0 } else { v });
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

fn v3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

fn rpy(r: &Rotation3<f64>) -> String {
    let (a, b, c) = r.euler_angles();
    format!("{} {} {}", num(a), num(b), num(c))
}

/// The rotation taking z onto `v` (for cylinders, whose URDF axis is z).
fn z_onto(v: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::rotation_between(&Vector3::z(), v)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

fn inertial(out: &mut String, com: &Vector3<f64>, mass: f64, i: &Matrix3<f64>) {
    let _ = writeln!(
        out,
        "    <inertial>\n      <origin xyz=\"{}\" rpy=\"0 0 0\"/>\n      <mass value=\"{}\"/>\n      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n    </inertial>",
        v3(com),
        num(mass),
        num(i[(0, 0)]),
        num(i[(0, 1)]),
        num(i[(0, 2)]),
        num(i[(1, 1)]),
        num(i[(1, 2)]),
        num(i[(2, 2)])
    );
}

fn cylinder_visual(
    out: &mut String,
    at: &Vector3<f64>,
    axis: &Vector3<f64>,
    radius: f64,
    length: f64,
    material: &str,
) {
    let _ = writeln!(
        out,
        "    <visual>\n      <origin xyz=\"{}\" rpy=\"{}\"/>\n      <geometry><cylinder radius=\"{}\" length=\"{}\"/></geometry>\n      <material name=\"{material}\"/>\n    </visual>",
        v3(at),
        rpy(&z_onto(axis)),
        num(radius),
        num(length)
    );
}

/// One rigid piece of the body: mass, centre and inertia about its own centre (body frame).
struct Piece {
    mass: f64,
    at: Vector3<f64>,
    inertia: Matrix3<f64>,
}

fn composite(pieces: &[Piece]) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let mass: f64 = pieces.iter().map(|p| p.mass).sum();
    let com = pieces.iter().map(|p| p.at * p.mass).sum::<Vector3<f64>>() / mass;
    let inertia = pieces
        .iter()
        .map(|p| {
            let d = p.at - com;
            p.inertia + p.mass * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
        })
        .sum();
    (mass, com, inertia)
}

/// The body's composite rigid body: plates, rod, motors, electronics (body frame).
pub fn body_composite(p: &BallbotParams) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let b = &p.body;
    let plate_mass = b.plate_density
        * std::f64::consts::PI
        * b.plate_radius
        * b.plate_radius
        * b.plate_thickness;
    let plate_inertia = Matrix3::from_diagonal(&Vector3::new(
        plate_mass * (3.0 * b.plate_radius.powi(2) + b.plate_thickness.powi(2)) / 12.0,
        plate_mass * (3.0 * b.plate_radius.powi(2) + b.plate_thickness.powi(2)) / 12.0,
        plate_mass * b.plate_radius.powi(2) / 2.0,
    ));
    let [z0, z1] = b.plate_heights;
    let rod_len = z1 - z0;
    let rod_r = b.rod_diameter / 2.0;
    let rod_mass = b.rod_density * std::f64::consts::PI * rod_r * rod_r * rod_len;
    let rod_inertia = Matrix3::from_diagonal(&Vector3::new(
        rod_mass * (3.0 * rod_r * rod_r + rod_len * rod_len) / 12.0,
        rod_mass * (3.0 * rod_r * rod_r + rod_len * rod_len) / 12.0,
        rod_mass * rod_r * rod_r / 2.0,
    ));
    let mut pieces = vec![
        Piece {
            mass: plate_mass,
            at: Vector3::new(0.0, 0.0, z0),
            inertia: plate_inertia,
        },
        Piece {
            mass: plate_mass,
            at: Vector3::new(0.0, 0.0, z1),
            inertia: plate_inertia,
        },
        Piece {
            mass: rod_mass,
            at: Vector3::new(0.0, 0.0, 0.5 * (z0 + z1)),
            inertia: rod_inertia,
        },
        Piece {
            mass: b.electronics_mass,
            at: Vector3::new(0.0, 0.0, z0 + 0.03),
            inertia: Matrix3::zeros(),
        },
    ];
    for i in 0..3 {
        pieces.push(Piece {
            mass: b.motor_mass,
            at: motor_position(p, i),
            inertia: Matrix3::zeros(),
        });
    }
    composite(&pieces)
}

/// Where gearmotor `i` sits (body frame): on the axle, behind its wheel.
fn motor_position(p: &BallbotParams, i: usize) -> Vector3<f64> {
    let (n, a) = wheel_geometry(p, i);
    n * (p.ball.radius + p.wheel.radius) - a * 0.05
}

/// Roller `k` of row `r`: centre in the wheel frame, rim angle φ and collision radius.
pub fn roller_geometry(p: &BallbotParams, r: usize, k: usize) -> (Vector3<f64>, f64, f64) {
    let w = &p.wheel;
    let pitch = std::f64::consts::TAU / w.rollers_per_row as f64;
    let phi = (k as f64 + r as f64 / w.rows as f64) * pitch;
    let offset = (r as f64 - (w.rows as f64 - 1.0) / 2.0) * w.row_spacing;
    let rc = w.radius - w.roller_sphere_radius;
    let centre = Vector3::new(offset, rc * phi.sin(), rc * phi.cos());
    // The sphere reaches the ball at its own axial offset: centre at r_b + ρ from the
    // ball's centre when it faces the ball.
    let rb = p.ball.radius;
    let rho = ((rb + w.roller_sphere_radius).powi(2) + offset * offset).sqrt() - rb;
    (centre, phi, rho)
}

/// How far (degrees of wheel turn) each roller's barrel reaches past the half-pitch at
/// which the next roller, in the other row, takes over: the two overlap by twice this, so
/// the ball is always touched and the hand-over is shared rather than abrupt.
pub const ROLLER_OVERLAP_DEG: f64 = 2.0;

/// The contact surface of the rollers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RollerShape {
    /// A barrel: the rim's arc revolved about the roller's axis, so that every roller's
    /// surface lies on the wheel's rim and the ball is touched at one radius throughout
    /// (solved by [`twinlab_sim::RollerSurface`]'s contact hook; URDF cannot describe it).
    #[default]
    Barrel,
    /// A sphere about the roller's centre, the URDF's collision (`roller_sphere_radius`):
    /// on the rim only at the roller's middle, a scalloped envelope in between.
    Sphere,
}

/// The contact surface of roller `k` of row `r` in its link's frame (see
/// [`twinlab_sim::RollerSurface`]): a barrel whose profile circle is centred on the far
/// side of the axle, so that it touches the ball (centred `r_b + r_w` from the axle in
/// the wheel's mid-plane) at every wheel angle within its span, or the sphere.
pub fn roller_surface(p: &BallbotParams, r: usize, k: usize, shape: RollerShape) -> RollerSurface {
    let w = &p.wheel;
    let (c, phi, rho) = roller_geometry(p, r, k);
    let radial = Vector3::new(0.0, phi.sin(), phi.cos());
    let axis = Vector3::x().cross(&radial);
    match shape {
        RollerShape::Sphere => RollerSurface {
            axis,
            profile_offset: 0.0,
            profile_radius: rho,
            half_length: 1.0,
        },
        RollerShape::Barrel => {
            let offset = (c.y * c.y + c.z * c.z).sqrt();
            let reach = p.ball.radius + w.radius - offset;
            let radius = (reach * reach + c.x * c.x).sqrt() + offset - p.ball.radius;
            let half_turn = std::f64::consts::PI / (w.rows * w.rollers_per_row) as f64
                + ROLLER_OVERLAP_DEG.to_radians();
            RollerSurface {
                axis,
                profile_offset: offset,
                profile_radius: radius,
                half_length: radius * half_turn.sin(),
            }
        }
    }
}

/// Radius of a sphere about each roller's centre that contains its barrel (and the URDF's
/// sphere): the collider that stands in for the barrel in the engine's collision search.
pub fn roller_bound_radius(p: &BallbotParams) -> f64 {
    let mut bound: f64 = 0.0;
    for r in 0..p.wheel.rows {
        let (_, _, rho) = roller_geometry(p, r, 0);
        let s = roller_surface(p, r, 0, RollerShape::Barrel);
        let (a, big) = (s.profile_offset, s.profile_radius);
        let cos_end = (1.0 - (s.half_length / big).powi(2)).sqrt();
        let barrel = (a * a + big * big - 2.0 * a * big * cos_end).sqrt();
        bound = bound.max(barrel).max(rho);
    }
    // Half a millimetre of margin: the bound may touch first, never the surface.
    bound + 5e-4
}

/// How the generated wheels touch the ball.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WheelKind {
    /// Jointed rollers with spherical contact surfaces (the reference).
    Rollers,
    /// No rollers and no collider: the wheel's rim is held on the ball by the engine-side
    /// ideal-omniwheel constraint (`MultibodyWorld::add_omniwheel`); the rollers' mass
    /// and axial inertia are added to the hub so that the wheel turns with the same
    /// inertia.
    Ideal,
}

/// The URDF text for `p` (deterministic: the committed file must equal it).
pub fn urdf(p: &BallbotParams) -> String {
    write_urdf(p, WheelKind::Rollers)
}

/// The URDF text of the ideal-omniwheel variant (`assets/ballbot_ideal.urdf`).
pub fn ideal_urdf(p: &BallbotParams) -> String {
    write_urdf(p, WheelKind::Ideal)
}

/// The rollers' mass and inertia about the axle, per wheel.
fn rollers_on_axle(p: &BallbotParams) -> (f64, f64) {
    let w = &p.wheel;
    let mut inertia = 0.0;
    for r in 0..w.rows {
        for k in 0..w.rollers_per_row {
            let (c, _, _) = roller_geometry(p, r, k);
            inertia += w.roller_inertia + w.roller_mass * (c.y * c.y + c.z * c.z);
        }
    }
    (w.roller_mass * (w.rows * w.rollers_per_row) as f64, inertia)
}

fn write_urdf(p: &BallbotParams, kind: WheelKind) -> String {
    let mut out = String::new();
    let w = &p.wheel;
    let (mb, com, ib) = body_composite(p);
    let _ = writeln!(
        out,
        include_str!("templates/generator_write_urdf.xml"),
        num(mb),
        num(com.z),
        num(w.radius),
        num(w.contact_zenith_deg),
        w.rows,
        w.rollers_per_row,
        match kind {
            WheelKind::Rollers => "",
            WheelKind::Ideal => " - IDEAL variant: no rollers, their mass in the hubs, the rims held on\n  the ball by the engine-side ideal-omniwheel constraint",
        },
        num(p.ball.radius),
        num(p.ball.mass)
    );
    // Body.
    let _ = writeln!(out, "  <link name=\"{BODY}\">");
    inertial(&mut out, &com, mb, &ib);
    let b = &p.body;
    for z in b.plate_heights {
        cylinder_visual(
            &mut out,
            &Vector3::new(0.0, 0.0, z),
            &Vector3::z(),
            b.plate_radius,
            b.plate_thickness,
            "acrylic",
        );
    }
    let [z0, z1] = b.plate_heights;
    cylinder_visual(
        &mut out,
        &Vector3::new(0.0, 0.0, 0.5 * (z0 + z1)),
        &Vector3::z(),
        b.rod_diameter / 2.0,
        z1 - z0,
        "steel",
    );
    for i in 0..3 {
        let (_, a) = wheel_geometry(p, i);
        cylinder_visual(&mut out, &motor_position(p, i), &a, 0.0125, 0.06, "motor");
    }
    let _ = writeln!(out, "  </link>\n");
    // Wheels and rollers.
    let reflected = p.motor.rotor_inertia * p.motor.gear_ratio.powi(2);
    for i in 0..3 {
        let (n, a) = wheel_geometry(p, i);
        let z = -n;
        let y = z.cross(&a);
        let frame = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[a, y, z]));
        let centre = n * (p.ball.radius + w.radius);
        let _ = writeln!(
            out,
            include_str!("templates/generator_write_urdf_2.xml"),
            wheel_joint(i),
            wheel_link(i),
            v3(&centre),
            rpy(&frame),
            BODY = BODY,
        );
        let _ = writeln!(out, "  <link name=\"{}\">", wheel_link(i));
        // The gearmotor's rotor turns N times faster: about the axle the wheel carries
        // J_rotor N² more inertia (an approximation: exact for a body that does not rotate).
        // A rigid body needs I_yy + I_zz ≥ I_xx: the transverse moments are raised to about
        // half the axial one (adds ~1e-3 kg·m² in all to a body of ~0.3 kg·m²). They are kept
        // 2% apart: with two equal principal moments the engine's eigen-decomposition
        // (parry3d 0.31) can pair the axes wrongly and put the axial moment on a
        // transverse axis (measured: the wheel then turned with half its inertia).
        let (extra_mass, extra_axial) = match kind {
            WheelKind::Rollers => (0.0, 0.0),
            WheelKind::Ideal => rollers_on_axle(p),
        };
        let axial = w.hub_inertia + reflected + extra_axial;
        inertial(
            &mut out,
            &Vector3::zeros(),
            w.hub_mass + extra_mass,
            &Matrix3::from_diagonal(&Vector3::new(axial, 0.5 * axial, 0.51 * axial)),
        );
        let hub_radius = match kind {
            WheelKind::Rollers => 0.6 * w.radius,
            WheelKind::Ideal => w.radius,
        };
        cylinder_visual(
            &mut out,
            &Vector3::zeros(),
            &Vector3::x(),
            hub_radius,
            w.row_spacing + 0.01,
            "hub",
        );
        let _ = writeln!(out, "  </link>\n");
        if kind == WheelKind::Ideal {
            continue;
        }
        for r in 0..w.rows {
            for k in 0..w.rollers_per_row {
                let (c, phi, rho) = roller_geometry(p, r, k);
                let radial = Vector3::new(0.0, phi.sin(), phi.cos());
                let tangent = Vector3::x().cross(&radial);
                let name = roller_link(i, r, k);
                let _ = writeln!(
                    out,
                    include_str!("templates/generator_write_urdf_3.xml"),
                    wheel_link(i),
                    v3(&c),
                    v3(&tangent),
                    name = name,
                );
                let _ = writeln!(out, "  <link name=\"{name}\">");
                inertial(
                    &mut out,
                    &Vector3::zeros(),
                    w.roller_mass,
                    &(Matrix3::identity() * w.roller_inertia),
                );
                let [vr, vl] = w.roller_visual;
                let rc = w.radius - w.roller_sphere_radius;
                cylinder_visual(
                    &mut out,
                    &(radial * (w.radius - vr - rc)),
                    &tangent,
                    vr,
                    vl,
                    "roller",
                );
                let _ = writeln!(
                    out,
                    "    <collision>\n      <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n      <geometry><sphere radius=\"{}\"/></geometry>\n    </collision>\n  </link>\n",
                    num(rho)
                );
            }
        }
    }
    // The ball.
    let ball = &p.ball;
    let ib = ball.inertia_factor * ball.mass * ball.radius * ball.radius;
    let _ = writeln!(
        out,
        "  <joint name=\"ball_free\" type=\"floating\">\n    <parent link=\"{BODY}\"/>\n    <child link=\"{BALL}\"/>\n    <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n  </joint>\n  <link name=\"{BALL}\">"
    );
    inertial(
        &mut out,
        &Vector3::zeros(),
        ball.mass,
        &(Matrix3::identity() * ib),
    );
    let _ = writeln!(
        out,
        "    <visual>\n      <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n      <geometry><sphere radius=\"{}\"/></geometry>\n      <material name=\"ball\"/>\n    </visual>",
        num(ball.radius)
    );
    // Markers on the surface make the ball's rotation visible.
    for m in [
        Vector3::x(),
        -Vector3::x(),
        Vector3::y(),
        -Vector3::y(),
        Vector3::z(),
        -Vector3::z(),
    ] {
        let _ = writeln!(
            out,
            "    <visual>\n      <origin xyz=\"{}\" rpy=\"0 0 0\"/>\n      <geometry><sphere radius=\"{}\"/></geometry>\n      <material name=\"marker\"/>\n    </visual>",
            v3(&(m * ball.radius * 0.97)),
            num(0.15 * ball.radius)
        );
    }
    let _ = writeln!(
        out,
        "    <collision>\n      <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n      <geometry><sphere radius=\"{}\"/></geometry>\n    </collision>\n  </link>\n</robot>",
        num(ball.radius)
    );
    out
}
