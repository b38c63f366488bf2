//! The state that conditions, hooks and target functions see, as the Rhai map `state`.

use rhai::{Array, Dynamic, Map};

use crate::backend::{HookState, SimTruth};
use crate::control::ControlParams;
use crate::mission::operator::OperatorInput;

/// What the runtime knows at one control cycle. Built by the runtime, turned into the Rhai
/// object map `state` by [`StateView::to_rhai`] (fields as below, numbers as floats).
#[derive(Debug, Clone, Default)]
pub struct StateView {
    /// `t`: mission time (s).
    pub t_s: f64,
    /// `phase_t`: time since the present phase was entered (s).
    pub phase_t_s: f64,
    /// `phase`: name of the present phase.
    pub phase: String,
    /// `head`: estimated head pose `[x, y, z, R, P, Y]` in the world (m, rad).
    pub head: [f64; 6],
    /// `tail`: estimated tail pose `[x, y, Y]` in the world (m, rad).
    pub tail: [f64; 3],
    /// `body`: the estimated body points `[x, y, z]` in the world (m): the head tip, joint 1
    /// to joint 2n−1, the tail tip (the telemetry's `estimate_body`).
    pub body: Vec<[f64; 3]>,
    /// `joints`: measured joint angles (rad), joint k at index k−1.
    pub joints_rad: Vec<f64>,
    /// `mode`: the present wheel mode, e.g. `"LLGGGLGGLLGGLLG"`.
    pub mode: String,
    /// `v1`, `v2`, `v3`: the evaluation functions of the selected mode (Eq. 23–30).
    pub v: [f64; 3],
    /// `limited`: the input limit (Eq. 22) tripped in the last cycle.
    pub limited: bool,
    /// `hook`: `"engaged"`, `"free"` or `"unknown"`.
    pub hook: HookState,
    /// `operator`: `#{ buttons: [..], axes: #{..} }`.
    pub operator: OperatorInput,
    /// `params`: the controller parameters in force.
    pub params: ControlParams,
    /// `sim_truth`: ground truth, in simulation only (`()` on hardware).
    pub sim_truth: Option<SimTruth>,
    /// `frames`: the world pose `[x, y, z, yaw]` of every named frame (m, rad), e.g.
    /// `state.frames.door`; with `in_frame` (stdlib `frames`) conditions can be written in a
    /// frame as targets are.
    pub frames: std::collections::BTreeMap<String, [f64; 4]>,
}

fn floats(v: &[f64]) -> Dynamic {
    Dynamic::from_array(v.iter().map(|x| Dynamic::from_float(*x)).collect())
}

/// JSON → Rhai value (numbers become floats unless they are integers).
pub(crate) fn json_to_dynamic(v: &serde_json::Value) -> Dynamic {
    match v {
        serde_json::Value::Null => Dynamic::UNIT,
        serde_json::Value::Bool(b) => Dynamic::from_bool(*b),
        serde_json::Value::Number(n) => match n.as_i64() {
            Some(i) => Dynamic::from_int(i),
            None => Dynamic::from_float(n.as_f64().unwrap_or(f64::NAN)),
        },
        serde_json::Value::String(s) => Dynamic::from(s.clone()),
        serde_json::Value::Array(a) => {
            Dynamic::from_array(a.iter().map(json_to_dynamic).collect::<Array>())
        }
        serde_json::Value::Object(o) => {
            let mut m = Map::new();
            for (k, v) in o {
                m.insert(k.as_str().into(), json_to_dynamic(v));
            }
            Dynamic::from_map(m)
        }
    }
}

/// Rhai value → JSON; `Err` names the type that has no JSON form (functions, custom types).
pub(crate) fn dynamic_to_json(v: &Dynamic) -> Result<serde_json::Value, String> {
    use serde_json::Value;
    if v.is_unit() {
        return Ok(Value::Null);
    }
    if let Ok(b) = v.as_bool() {
        return Ok(Value::Bool(b));
    }
    if let Ok(i) = v.as_int() {
        return Ok(Value::from(i));
    }
    if let Ok(f) = v.as_float() {
        return serde_json::Number::from_f64(f)
            .map(Value::Number)
            .ok_or_else(|| format!("number {f} is not finite"));
    }
    if v.is_string() {
        return Ok(Value::String(v.clone().into_string().unwrap_or_default()));
    }
    if v.is_array() {
        let a = v.clone().into_array().unwrap_or_default();
        return a
            .iter()
            .map(dynamic_to_json)
            .collect::<Result<_, _>>()
            .map(Value::Array);
    }
    if v.is_map() {
        let mut out = serde_json::Map::new();
        if let Some(m) = v.read_lock::<Map>() {
            for (k, x) in m.iter() {
                out.insert(k.to_string(), dynamic_to_json(x)?);
            }
        }
        return Ok(Value::Object(out));
    }
    Err(format!("a value of type `{}`", v.type_name()))
}

/// The parts of `state` that go through their JSON form (`params`, `sim_truth`), kept from one
/// conversion to the next while they are equal: a cycle runs several scripts on one state, and
/// the JSON round trip of the truth cost about as much as running the door mission's scripts.
#[derive(Debug, Clone, Default)]
pub struct RhaiCache {
    params: Option<(ControlParams, Dynamic)>,
    truth: Option<(Option<SimTruth>, Dynamic)>,
}

/// `value` as Rhai, from `cache` if it holds the same value, else converted and kept.
fn cached<T: PartialEq + Clone>(
    cache: &mut Option<(T, Dynamic)>,
    value: &T,
    convert: impl FnOnce(&T) -> Dynamic,
) -> Dynamic {
    match cache {
        Some((v, d)) if v == value => d.clone(),
        _ => {
            let d = convert(value);
            *cache = Some((value.clone(), d.clone()));
            d
        }
    }
}

fn params_to_rhai(params: &ControlParams) -> Dynamic {
    serde_json::to_value(params)
        .map(|v| json_to_dynamic(&v))
        .unwrap_or(Dynamic::UNIT)
}

fn truth_to_rhai(truth: &Option<SimTruth>) -> Dynamic {
    match truth {
        Some(s) => serde_json::to_value(s)
            .map(|v| json_to_dynamic(&v))
            .unwrap_or(Dynamic::UNIT),
        None => Dynamic::UNIT,
    }
}

/// The keys of the map `state`, in the order [`StateView::to_rhai`] builds them.
pub const STATE_KEYS: [&str; 17] = [
    "t",
    "phase_t",
    "phase",
    "head",
    "tail",
    "body",
    "joints",
    "mode",
    "v1",
    "v2",
    "v3",
    "limited",
    "hook",
    "operator",
    "params",
    "frames",
    "sim_truth",
];

impl StateView {
    /// The Rhai object map `state`.
    pub fn to_rhai(&self) -> Dynamic {
        self.to_rhai_with(&mut RhaiCache::default())
    }

    /// [`StateView::to_rhai`], with the JSON-converted parts taken from `cache` where they have
    /// not changed (the same map, converted less often).
    pub fn to_rhai_with(&self, cache: &mut RhaiCache) -> Dynamic {
        self.to_rhai_keys(cache, &STATE_KEYS)
    }

    /// The map `state` with only the entries `keys` (of [`STATE_KEYS`]; others are ignored).
    pub fn to_rhai_keys(&self, cache: &mut RhaiCache, keys: &[&str]) -> Dynamic {
        let mut m = Map::new();
        for key in keys {
            if let Some(v) = self.entry(key, cache) {
                m.insert((*key).into(), v);
            }
        }
        Dynamic::from_map(m)
    }

    /// The value of the entry `key` of the map `state`.
    fn entry(&self, key: &str, cache: &mut RhaiCache) -> Option<Dynamic> {
        Some(match key {
            "t" => Dynamic::from_float(self.t_s),
            "phase_t" => Dynamic::from_float(self.phase_t_s),
            "phase" => Dynamic::from(self.phase.clone()),
            "head" => floats(&self.head),
            "tail" => floats(&self.tail),
            "body" => Dynamic::from_array(self.body.iter().map(|p| floats(p.as_slice())).collect()),
            "joints" => floats(&self.joints_rad),
            "mode" => Dynamic::from(self.mode.clone()),
            "v1" => Dynamic::from_float(self.v[0]),
            "v2" => Dynamic::from_float(self.v[1]),
            "v3" => Dynamic::from_float(self.v[2]),
            "limited" => Dynamic::from_bool(self.limited),
            "hook" => Dynamic::from(
                match self.hook {
                    HookState::Engaged => "engaged",
                    HookState::Free => "free",
                    HookState::Unknown => "unknown",
                }
                .to_string(),
            ),
            "operator" => {
                let mut op = Map::new();
                let buttons = self.operator.buttons.iter();
                op.insert(
                    "buttons".into(),
                    Dynamic::from_array(buttons.map(|b| Dynamic::from(b.clone())).collect()),
                );
                let mut axes = Map::new();
                for (k, v) in &self.operator.axes {
                    axes.insert(k.as_str().into(), Dynamic::from_float(*v));
                }
                op.insert("axes".into(), Dynamic::from_map(axes));
                Dynamic::from_map(op)
            }
            "params" => cached(&mut cache.params, &self.params, params_to_rhai),
            "frames" => {
                let mut frames = Map::new();
                for (k, f) in &self.frames {
                    frames.insert(k.as_str().into(), floats(f));
                }
                Dynamic::from_map(frames)
            }
            "sim_truth" => cached(&mut cache.truth, &self.sim_truth, truth_to_rhai),
            _ => return None,
        })
    }
}
