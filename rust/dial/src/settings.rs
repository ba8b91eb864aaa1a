//! The render settings a user sets, by name: each one's kind, its default (read from the
//! structs' `Default`/`RenderSettings::new`, the only place a default is written) and its
//! limits (the constants beside the structs), and applying a value given by name within them.
//! The binding reports this table to Python (`dial_core.settings()`) and applies a session's
//! keyword arguments through it, so the add-on and the CLI can take defaults and limits from here.
use crate::error::{DialError, Result};
use crate::integrator::ppgi::settings as ppgi;
use crate::session::{self, RenderSettings};
use crate::IntegratorKind;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Bool(bool),
    Int(u64),
    Float(f64),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    Bool,
    Int,
    Float,
}

/// One setting: its name, kind, default and inclusive limits (as f64; an integer's are exact
/// up to 2^53), and whether the upper limit is excluded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettingInfo {
    pub name: &'static str,
    pub kind: Kind,
    pub default: Value,
    pub min: f64,
    pub max: f64,
    pub max_exclusive: bool,
}

/// Every setting `RenderSettings::set` takes, with the defaults of a render with `integrator`.
pub fn table() -> Vec<SettingInfo> {
    let d = RenderSettings::new(1, 1, IntegratorKind::Dial);
    let p = d.dial;
    let int = |name, v: u64, (min, max): (u64, u64)| SettingInfo {
        name,
        kind: Kind::Int,
        default: Value::Int(v),
        min: min as f64,
        max: max as f64,
        max_exclusive: false,
    };
    let float = |name, v: f64, (min, max): (f64, f64), max_exclusive| SettingInfo {
        name,
        kind: Kind::Float,
        default: Value::Float(v),
        min,
        max,
        max_exclusive,
    };
    let flag = |name, v: bool| SettingInfo { name, kind: Kind::Bool, default: Value::Bool(v), min: 0.0, max: 1.0, max_exclusive: false };
    vec![
        int("seed", d.seed, (0, u64::MAX)),
        int("max_passes", d.max_passes as u64, (0, u32::MAX as u64)),
        float("time_limit", d.time_limit, (0.0, f64::MAX), false),
        int("threads", d.threads as u64, (0, session::MAX_THREADS as u64)),
        int("max_bounces", d.max_bounces as u64, (0, session::MAX_BOUNCES as u64)),
        float("noise_target", d.noise_target, (0.0, f64::MAX), false),
        flag("technique_passes", d.technique_passes),
        flag("stratified", d.stratified),
        int("vpl_paths", p.vpl_paths as u64, (0, ppgi::MAX_VPL_PATHS as u64)),
        int("vpl_sets", p.vpl_sets as u64, (1, ppgi::MAX_VPL_SETS as u64)),
        float("photons_per_pixel", p.photons_per_pixel as f64, (0.0, ppgi::MAX_PHOTONS_PER_PIXEL as f64), false),
        float("caustic_radius_alpha", p.caustic_radius_alpha as f64, (f32::MIN_POSITIVE as f64, 1.0), false),
        float("clamp_distance", p.clamp_distance as f64, (0.0, f32::MAX as f64), false),
        flag("bias_compensation", p.bias_compensation),
        flag("culling", p.culling),
        flag("projection_maps", p.projection_maps),
        int("indirect_caustic_depth", p.indirect_caustic_depth as u64, (0, u32::MAX as u64)),
        float("shadow_roulette", p.shadow_roulette as f64, (0.0, 1.0), true),
        flag("next_event_direct", p.next_event_direct),
    ]
}

/// A limit as a person reads it: plain for everyday magnitudes, in exponent form for the
/// extremes (f32::MIN_POSITIVE, f32::MAX), which plain notation writes out in 40 digits.
fn readable(limit: f64) -> String {
    if limit == 0.0 || (1e-4..1e16).contains(&limit.abs()) {
        limit.to_string()
    } else {
        format!("{limit:e}")
    }
}

impl RenderSettings {
    /// Sets the setting `name` (one of `table()`'s) to `value`, refusing a wrong kind, a value
    /// outside its limits and an unknown name. `validate` still checks the whole.
    pub fn set(&mut self, name: &str, value: Value) -> Result<()> {
        let info = table().into_iter().find(|s| s.name == name).ok_or_else(|| {
            let known: Vec<_> = table().iter().map(|s| s.name).collect();
            DialError::InvalidSettings(format!("unknown setting '{name}' (known: {})", known.join(", ")))
        })?;
        let number = match (info.kind, value) {
            (Kind::Bool, Value::Bool(b)) => b as u64 as f64,
            (Kind::Int, Value::Int(i)) => i as f64,
            (Kind::Float, Value::Float(f)) => f,
            (Kind::Float, Value::Int(i)) => i as f64,
            _ => return Err(DialError::InvalidSettings(format!("setting '{name}' takes a {:?} value, not {value:?}", info.kind))),
        };
        let above = if info.max_exclusive { number >= info.max } else { number > info.max };
        if !number.is_finite() || number < info.min || above {
            let close = if info.max_exclusive { ")" } else { "]" };
            let label = name.replace('_', " ");
            return Err(DialError::InvalidSettings(format!(
                "{label} {number} is outside its limits [{}, {}{close}",
                readable(info.min),
                readable(info.max)
            )));
        }
        let int = || match value {
            Value::Int(i) => i,
            _ => 0,
        };
        let flag = matches!(value, Value::Bool(true));
        let p = &mut self.dial;
        match name {
            "seed" => self.seed = int(),
            "max_passes" => self.max_passes = int() as u32,
            "time_limit" => self.time_limit = number,
            "threads" => self.threads = int() as usize,
            "max_bounces" => self.max_bounces = int() as u32,
            "noise_target" => self.noise_target = number,
            "technique_passes" => self.technique_passes = flag,
            "stratified" => self.stratified = flag,
            "vpl_paths" => p.vpl_paths = int() as u32,
            "vpl_sets" => p.vpl_sets = int() as u32,
            "photons_per_pixel" => p.photons_per_pixel = number as f32,
            "caustic_radius_alpha" => p.caustic_radius_alpha = number as f32,
            "clamp_distance" => p.clamp_distance = number as f32,
            "bias_compensation" => p.bias_compensation = flag,
            "culling" => p.culling = flag,
            "projection_maps" => p.projection_maps = flag,
            "indirect_caustic_depth" => p.indirect_caustic_depth = int() as u32,
            "shadow_roulette" => p.shadow_roulette = number as f32,
            "next_event_direct" => p.next_event_direct = flag,
            _ => unreachable!("every name in table() is applied above"),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_setting_in_the_table_is_applied_and_its_default_is_the_structs() {
        let defaults = RenderSettings::new(8, 8, IntegratorKind::Dial);
        for info in table() {
            let mut s = defaults.clone();
            s.set(info.name, info.default).unwrap();
            assert_eq!(format!("{s:?}"), format!("{defaults:?}"), "{} default", info.name);
            let other = match info.default {
                Value::Bool(b) => Value::Bool(!b),
                Value::Int(i) => Value::Int(if i as f64 >= info.max { i - 1 } else { i + 1 }),
                Value::Float(f) => Value::Float(if f + 0.25 >= info.max { f / 2.0 } else { f + 0.25 }),
            };
            s.set(info.name, other).unwrap();
            assert_ne!(format!("{s:?}"), format!("{defaults:?}"), "{} was not applied", info.name);
        }
    }

    #[test]
    fn values_outside_the_limits_and_unknown_names_are_refused() {
        let mut s = RenderSettings::new(8, 8, IntegratorKind::Dial);
        assert!(s.set("shadow_roulette", Value::Float(1.0)).is_err(), "the upper limit is excluded");
        assert!(s.set("vpl_paths", Value::Int(ppgi::MAX_VPL_PATHS as u64 + 1)).is_err());
        assert!(s.set("clamp_distance", Value::Float(f64::NAN)).is_err());
        assert!(s.set("time_limit", Value::Float(-1.0)).is_err());
        assert!(s.set("culling", Value::Int(1)).is_err(), "a flag takes a bool");
        assert!(s.set("vpl_path", Value::Int(3)).unwrap_err().to_string().contains("unknown setting 'vpl_path'"));
        assert_eq!(s, RenderSettings::new(8, 8, IntegratorKind::Dial), "a refused value changes nothing");
    }
}
