//! A flight controller's log as topics of named fields, each topic on its own clock, and
//! the resampling an equation-error fit needs: [`interpolate`] and [`mean_over`].

use crate::identify::log::LogError;
use std::collections::HashMap;
use std::path::PathBuf;

/// One topic: its fields as `f64` series, by flattened name (`accelerometer_m_s2[2]`).
#[derive(Clone, Debug, Default)]
pub struct Topic {
    /// The fields, each one value per message.
    pub fields: HashMap<String, Vec<f64>>,
}

/// A log's topics, by name.
#[derive(Clone, Debug)]
pub struct Topics {
    /// Where it was read from.
    pub source: PathBuf,
    /// The format's name.
    pub format: &'static str,
    /// The field every topic's clock is (`timestamp`) and its unit in seconds (1e-6: µs).
    pub clock: (&'static str, f64),
    /// The topics.
    pub topics: HashMap<String, Topic>,
}

impl Topics {
    /// Field `field` of topic `topic`, or the error naming both and `why` it is needed.
    pub fn field(&self, topic: &str, field: &str, why: &str) -> Result<&[f64], LogError> {
        let missing = |f: &str| LogError::MissingTopic {
            path: self.source.clone(),
            topic: topic.into(),
            field: f.into(),
            why: why.into(),
        };
        let t = self.topics.get(topic).ok_or_else(|| missing(""))?;
        t.fields
            .get(field)
            .map(|v| v.as_slice())
            .ok_or_else(|| missing(&format!(" field `{field}`")))
    }

    /// A topic's clock (s).
    pub fn times(&self, topic: &str, why: &str) -> Result<Vec<f64>, LogError> {
        let (field, unit) = self.clock;
        Ok(self
            .field(topic, field, why)?
            .iter()
            .map(|t| t * unit)
            .collect())
    }

    /// The error of a log whose content does not allow the fit, naming the file.
    pub fn unusable(&self, message: String) -> LogError {
        LogError::Unusable {
            path: self.source.clone(),
            message,
        }
    }
}

/// Linear interpolation of `(t, v)` at `at` (held at the ends); `t` increasing.
pub fn interpolate(t: &[f64], v: &[f64], at: f64) -> f64 {
    match t.partition_point(|x| *x < at) {
        0 => v[0],
        k if k >= t.len() => v[t.len() - 1],
        k => {
            let w = (at - t[k - 1]) / (t[k] - t[k - 1]);
            v[k - 1] + w * (v[k] - v[k - 1])
        }
    }
}

/// The mean of `(t, v)` over `[a, b)` (the value interpolated at the midpoint when no
/// sample falls in).
pub fn mean_over(t: &[f64], v: &[f64], a: f64, b: f64) -> f64 {
    let (i, j) = (t.partition_point(|x| *x < a), t.partition_point(|x| *x < b));
    if j > i {
        v[i..j].iter().sum::<f64>() / (j - i) as f64
    } else {
        interpolate(t, v, 0.5 * (a + b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A line sampled at 0, 1, 3: interpolation is exact on it, held beyond the ends, and
    /// the mean over an interval is the samples' mean (or the midpoint's value without one).
    #[test]
    fn interpolation_and_means_of_a_sampled_line() {
        let (t, v) = ([0.0, 1.0, 3.0], [1.0, 3.0, 7.0]);
        assert_eq!(interpolate(&t, &v, 2.0), 5.0);
        assert_eq!(interpolate(&t, &v, -1.0), 1.0);
        assert_eq!(interpolate(&t, &v, 9.0), 7.0);
        assert_eq!(mean_over(&t, &v, 0.0, 1.5), 2.0);
        assert_eq!(mean_over(&t, &v, 1.5, 2.5), 5.0);
    }

    #[test]
    fn a_missing_topic_or_field_is_named_with_its_use() {
        let mut fields = HashMap::new();
        fields.insert("timestamp".to_string(), vec![1e6, 2e6]);
        let topics = Topics {
            source: "f.ulg".into(),
            format: "PX4 ULog",
            clock: ("timestamp", 1e-6),
            topics: [("gps".to_string(), Topic { fields })].into(),
        };
        assert_eq!(topics.times("gps", "why").unwrap(), vec![1.0, 2.0]);
        let e = topics.field("gps", "lat", "the position").unwrap_err();
        assert_eq!(
            e.to_string(),
            "f.ulg: no topic `gps` field `lat` (the position)"
        );
        let e = topics.field("imu", "x", "the rates").unwrap_err();
        assert_eq!(e.to_string(), "f.ulg: no topic `imu` (the rates)");
    }
}
