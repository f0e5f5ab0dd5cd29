//! `serde` for [`Settings`] (feature `serde`): one table of optional keys over a named preset,
//! so that a configuration file states only what it changes.
//!
//! ```toml
//! stop = "paper"            # preset: "tight" (Settings::default) or "paper" (Settings::paper)
//! max_iterations = 200
//! time_limit = 2.5          # seconds
//! find_stabilizing_start = true
//! ```
//!
//! Keys: `stop`, `gradient_tolerance`, `paper_gradient_tolerance`,
//! `relative_decrease_tolerance`, `step_tolerance`, `max_iterations`, `max_evaluations`,
//! `max_line_search_evaluations`, `time_limit` (seconds, finite and > 0), `initial_step`,
//! `wolfe_c1`, `wolfe_c2`, `record_history`, `find_stabilizing_start`, `max_restarts`.
//! Unknown keys are errors; the result is validated ([`Settings::validate`]). The scaling and
//! the warm-start inverse Hessian depend on the problem and are not serialized
//! ([`Scaling::Start`](crate::Scaling::Start) and `None` after deserialization).

use crate::optimizer::Settings;
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// The named presets of the `stop` key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
enum Stop {
    /// [`Settings::default`]: the scale-aware gradient rule.
    Tight,
    /// [`Settings::paper`]: also the paper's absolute rule `|∂J/∂θ_i| < 1e-4`.
    Paper,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SettingsRepr {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    stop: Option<Stop>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    gradient_tolerance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    paper_gradient_tolerance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    relative_decrease_tolerance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    step_tolerance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_iterations: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_evaluations: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_line_search_evaluations: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    time_limit: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    initial_step: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    wolfe_c1: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    wolfe_c2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    record_history: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    find_stabilizing_start: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_restarts: Option<usize>,
}

impl TryFrom<SettingsRepr> for Settings {
    type Error = String;
    fn try_from(r: SettingsRepr) -> Result<Self, String> {
        let mut s = match r.stop.unwrap_or(Stop::Tight) {
            Stop::Tight => Settings::default(),
            Stop::Paper => Settings::paper(),
        };
        macro_rules! set {
            ($($field:ident),*) => {$(
                if let Some(v) = r.$field {
                    s.$field = v;
                }
            )*};
        }
        set!(
            gradient_tolerance,
            relative_decrease_tolerance,
            step_tolerance,
            max_iterations,
            max_evaluations,
            max_line_search_evaluations,
            initial_step,
            wolfe_c1,
            wolfe_c2,
            record_history,
            find_stabilizing_start,
            max_restarts
        );
        if let Some(t) = r.paper_gradient_tolerance {
            s.paper_gradient_tolerance = Some(t);
        }
        if let Some(t) = r.time_limit {
            let d = Duration::try_from_secs_f64(t)
                .ok()
                .filter(|_| t > 0.0)
                .ok_or_else(|| {
                    format!(
                        "invalid setting `time_limit`: must be finite and > 0 seconds (at most \
                         ~5.8e11 years), got {t}"
                    )
                })?;
            s.time_limit = Some(d);
        }
        // The scaling is `Start` and there is no warm start: the parameter count is irrelevant.
        s.validate(0).map_err(|e| e.to_string())?;
        Ok(s)
    }
}

impl From<&Settings> for SettingsRepr {
    fn from(s: &Settings) -> Self {
        SettingsRepr {
            stop: None,
            gradient_tolerance: Some(s.gradient_tolerance),
            paper_gradient_tolerance: s.paper_gradient_tolerance,
            relative_decrease_tolerance: Some(s.relative_decrease_tolerance),
            step_tolerance: Some(s.step_tolerance),
            max_iterations: Some(s.max_iterations),
            max_evaluations: Some(s.max_evaluations),
            max_line_search_evaluations: Some(s.max_line_search_evaluations),
            time_limit: s.time_limit.map(|d| d.as_secs_f64()),
            initial_step: Some(s.initial_step),
            wolfe_c1: Some(s.wolfe_c1),
            wolfe_c2: Some(s.wolfe_c2),
            record_history: Some(s.record_history),
            find_stabilizing_start: Some(s.find_stabilizing_start),
            max_restarts: Some(s.max_restarts),
        }
    }
}

impl Serialize for Settings {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        SettingsRepr::from(self).serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for Settings {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let r = SettingsRepr::deserialize(deserializer)?;
        Settings::try_from(r).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_presets() {
        let mut s = Settings::paper();
        s.max_iterations = 77;
        s.time_limit = Some(Duration::from_millis(2500));
        s.find_stabilizing_start = true;
        let text = serde_json::to_string(&s).unwrap();
        let back: Settings = serde_json::from_str(&text).unwrap();
        assert_eq!(back, s);
        let p: Settings = serde_json::from_str(r#"{"stop": "paper"}"#).unwrap();
        assert_eq!(p, Settings::paper());
        let d: Settings = serde_json::from_str("{}").unwrap();
        assert_eq!(d, Settings::default());
    }

    #[test]
    fn bad_values_and_keys_are_named() {
        for (text, want) in [
            (r#"{"time_limit": -1.0}"#, "time_limit"),
            (r#"{"time_limit": 1e300}"#, "time_limit"),
            (r#"{"gradient_tolerance": -1.0}"#, "gradient_tolerance"),
            (r#"{"max_iterations": 0}"#, "max_iterations"),
            (r#"{"stop": "loose"}"#, "loose"),
            (r#"{"max_iteration": 3}"#, "max_iteration"),
        ] {
            let e = serde_json::from_str::<Settings>(text)
                .unwrap_err()
                .to_string();
            assert!(e.contains(want), "{text}: {e}");
        }
    }
}
