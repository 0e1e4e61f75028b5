//! The samples a PX4 flight log gives the rotor model: on the motor topic's clock, each
//! rotor's command, the body-frame specific force averaged over the interval, the body
//! velocity, and whether the vehicle is airborne.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use twinlab_lab::identify::formats::topics::{interpolate, mean_over, Topics};
use twinlab_lab::identify::log::LogError;

/// How far above the ground (m) a sample must be to count as airborne: clear of the
/// ground reaction a take-off and a landing add to the specific force.
pub const AIRBORNE_HEIGHT: f64 = 0.3;

/// The samples the fit uses, on the motor topic's clock.
pub struct Samples {
    /// Each sample's time (s): the middle of two motor messages.
    pub t: Vec<f64>,
    /// The motor messages' times (s).
    pub u_t: Vec<f64>,
    /// Commands per rotor, per motor message.
    pub u: Vec<Vec<f64>>,
    /// Specific force, body frame (FRD), m/s², averaged over each sample's interval.
    pub f: Vec<Vector3<f64>>,
    /// Velocity in the body frame (FRD), m/s.
    pub v: Vec<Vector3<f64>>,
    /// Whether the vehicle is airborne: not landed, every motor above idle, clear of the
    /// ground by [`AIRBORNE_HEIGHT`].
    pub airborne: Vec<bool>,
}

/// The samples of `log` on its motor topic's clock, and its rotor count.
pub fn samples(log: &Topics) -> Result<(Samples, usize), LogError> {
    let why_u = "the motor commands, 0…1";
    let mt = log.times("actuator_motors", why_u)?;
    let mut rotors = Vec::new();
    for i in 0..16 {
        match log.field("actuator_motors", &format!("control[{i}]"), why_u) {
            Ok(c) if c.iter().any(|v| v.is_finite()) => rotors.push(c.to_vec()),
            _ => break,
        }
    }
    if rotors.is_empty() {
        return Err(LogError::MissingTopic {
            path: log.source.clone(),
            topic: "actuator_motors".into(),
            field: " field `control[0]` with values".into(),
            why: "the motor commands: a log without actuator outputs cannot be fitted".into(),
        });
    }
    let why_a = "the specific force the thrust makes";
    let at = log.times("sensor_combined", why_a)?;
    let acc: Vec<&[f64]> = (0..3)
        .map(|i| {
            log.field(
                "sensor_combined",
                &format!("accelerometer_m_s2[{i}]"),
                why_a,
            )
        })
        .collect::<Result<_, _>>()?;
    let why_q = "the attitude, to turn velocities into the body frame";
    let qt = log.times("vehicle_attitude", why_q)?;
    let q: Vec<&[f64]> = (0..4)
        .map(|i| log.field("vehicle_attitude", &format!("q[{i}]"), why_q))
        .collect::<Result<_, _>>()?;
    let why_v = "the velocity the drag acts on";
    let vt = log.times("vehicle_local_position", why_v)?;
    let vel: Vec<&[f64]> = ["vx", "vy", "vz"]
        .iter()
        .map(|k| log.field("vehicle_local_position", k, why_v))
        .collect::<Result<_, _>>()?;
    let why_l = "which samples are airborne";
    let lt = log.times("vehicle_land_detected", why_l)?;
    let landed = log.field("vehicle_land_detected", "landed", why_l)?;
    let z = log.field("vehicle_local_position", "z", "the height above the ground")?;
    // The ground: the median height while the land detector says landed (NED: z down).
    let mut ground: Vec<f64> = vt
        .iter()
        .zip(z)
        .filter(|(t, _)| match lt.partition_point(|x| *x <= **t) {
            0 => landed[0] > 0.5,
            j => landed[j - 1] > 0.5,
        })
        .map(|(_, z)| *z)
        .collect();
    ground.sort_by(f64::total_cmp);
    let ground = ground.get(ground.len() / 2).copied().unwrap_or(f64::NAN);
    let mut s = Samples {
        t: Vec::new(),
        u_t: mt.clone(),
        u: rotors.clone(),
        f: Vec::new(),
        v: Vec::new(),
        airborne: Vec::new(),
    };
    for k in 1..mt.len() {
        let (a, b) = (mt[k - 1], mt[k]);
        let f = Vector3::new(
            mean_over(&at, acc[0], a, b),
            mean_over(&at, acc[1], a, b),
            mean_over(&at, acc[2], a, b),
        );
        let tm = 0.5 * (a + b);
        let quat = UnitQuaternion::from_quaternion(Quaternion::new(
            interpolate(&qt, q[0], tm),
            interpolate(&qt, q[1], tm),
            interpolate(&qt, q[2], tm),
            interpolate(&qt, q[3], tm),
        ));
        let v_ned = Vector3::new(
            interpolate(&vt, vel[0], tm),
            interpolate(&vt, vel[1], tm),
            interpolate(&vt, vel[2], tm),
        );
        // PX4's attitude turns the body (FRD) frame into NED.
        let v = quat.inverse() * v_ned;
        let last_landed = match lt.partition_point(|x| *x <= tm) {
            0 => landed[0],
            j => landed[j - 1],
        };
        let idle = rotors.iter().any(|c| c[k - 1].is_nan() || c[k - 1] <= 0.05);
        // Clear of the ground: 0.3 m above where it stood (no ground reaction in the
        // specific force).
        let height = interpolate(&vt, z, tm);
        let clear = height.is_nan() || ground.is_nan() || height <= ground - AIRBORNE_HEIGHT;
        s.t.push(tm);
        s.f.push(f);
        s.v.push(v);
        s.airborne.push(last_landed < 0.5 && !idle && clear);
    }
    Ok((s, rotors.len()))
}

/// Σu² and Σu of the commands at time `t − tau`.
pub fn command_sums(s: &Samples, t: f64, tau: f64) -> (f64, f64) {
    let mut s2 = 0.0;
    let mut s1 = 0.0;
    for c in &s.u {
        let u = interpolate(&s.u_t, c, t - tau);
        s2 += u * u;
        s1 += u;
    }
    (s2, s1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;
    use twinlab_lab::identify::formats::topics::Topic;

    /// A take-off as a PX4 log's topics at 100 Hz: on the ground (landed, 0 m) until 1 s,
    /// motors idle until 0.5 s then at 0.5, the land detector clearing at 1 s, and the body
    /// climbing at 0.5 m/s from 1 s (NED: `z` falls), hovering level.
    fn take_off() -> Topics {
        let t: Vec<f64> = (0..300).map(|k| k as f64 * 0.01).collect();
        let us: Vec<f64> = t.iter().map(|t| t * 1e6).collect();
        let series = |f: &dyn Fn(f64) -> f64| t.iter().map(|t| f(*t)).collect::<Vec<_>>();
        let topic = |fields: Vec<(&str, Vec<f64>)>| {
            let mut map: HashMap<String, Vec<f64>> = fields
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect();
            map.insert("timestamp".into(), us.clone());
            Topic { fields: map }
        };
        let motor = |t: f64| if t < 0.5 { 0.0 } else { 0.5 };
        let climb = |t: f64| -0.5 * (t - 1.0).max(0.0);
        let motors = (0..4).map(|i| (format!("control[{i}]"), series(&motor)));
        let motors: Vec<(String, Vec<f64>)> = motors.collect();
        let topics = HashMap::from([
            (
                "actuator_motors".to_string(),
                topic(
                    motors
                        .iter()
                        .map(|(k, v)| (k.as_str(), v.clone()))
                        .collect(),
                ),
            ),
            (
                "sensor_combined".to_string(),
                topic(vec![
                    ("accelerometer_m_s2[0]", series(&|_| 0.0)),
                    ("accelerometer_m_s2[1]", series(&|_| 0.0)),
                    ("accelerometer_m_s2[2]", series(&|_| -9.81)),
                ]),
            ),
            (
                "vehicle_attitude".to_string(),
                topic(vec![
                    ("q[0]", series(&|_| 1.0)),
                    ("q[1]", series(&|_| 0.0)),
                    ("q[2]", series(&|_| 0.0)),
                    ("q[3]", series(&|_| 0.0)),
                ]),
            ),
            (
                "vehicle_local_position".to_string(),
                topic(vec![
                    ("vx", series(&|_| 0.0)),
                    ("vy", series(&|_| 0.0)),
                    ("vz", series(&|t| if t < 1.0 { 0.0 } else { -0.5 })),
                    ("z", series(&climb)),
                ]),
            ),
            (
                "vehicle_land_detected".to_string(),
                topic(vec![("landed", series(&|t| f64::from(t < 1.0)))]),
            ),
        ]);
        Topics {
            source: "take_off.ulg".into(),
            format: "ULog",
            clock: ("timestamp", 1e-6),
            topics,
        }
    }

    /// Airborne starts where the body is 0.3 m clear of the ground, 0.6 s into the climb
    /// (1.6 s), not where the land detector clears (1 s) nor where the motors spin up
    /// (0.5 s): the samples in between carry the ground's reaction. The body frame turns
    /// the climb into −0.5 m/s along body z (FRD, level).
    #[test]
    fn a_take_off_is_airborne_from_where_the_body_clears_the_ground() {
        let (s, rotors) = samples(&take_off()).unwrap();
        assert_eq!(rotors, 4);
        assert_eq!(s.t.len(), 299, "one sample between two motor messages");
        let first = s.airborne.iter().position(|a| *a).unwrap();
        // 0.3 m at 0.5 m/s from 1 s; the samples sit mid-way between motor messages.
        assert!(
            (s.t[first] - 1.6).abs() <= 0.01,
            "first airborne at {}",
            s.t[first]
        );
        assert!(s.airborne[first..].iter().all(|a| *a));
        assert_eq!(s.airborne.iter().filter(|a| **a).count(), 299 - first);
        assert!((s.v[first].z + 0.5).abs() < 1e-12, "{:?}", s.v[first]);
        assert!((s.f[first].z + 9.81).abs() < 1e-12, "{:?}", s.f[first]);
    }
}
