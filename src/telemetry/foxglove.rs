//! Foxglove's well-known message schemas (<https://docs.foxglove.dev/docs/sdk/schemas>) as JSON
//! Schema documents, and builders for their JSON-encoded messages.
//!
//! Only the fields this crate writes are described in detail; the other primitive arrays of
//! `foxglove.SceneEntity` (arrows, spheres, …) are written empty, so a viewer that reads them
//! without defaults still finds them. Viewers recognise a schema by its name (`foxglove.…`).

use serde_json::{json, Value};

/// A quaternion `[x, y, z, w]`.
pub type Quat = [f64; 4];

/// Seconds to `{sec, nsec}` (negative times are clamped to 0).
pub fn time(t_s: f64) -> Value {
    let ns = nanos(t_s);
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// Seconds to nanoseconds (negative and non-finite times are 0).
pub fn nanos(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).round() as u64
    } else {
        0
    }
}

/// The rotation `R_z(yaw) R_y(pitch)` (no roll) as a quaternion `[x, y, z, w]`.
pub fn yaw_pitch_quat(yaw_rad: f64, pitch_rad: f64) -> Quat {
    let (sy, cy) = (0.5 * yaw_rad).sin_cos();
    let (sp, cp) = (0.5 * pitch_rad).sin_cos();
    [-sy * sp, cy * sp, sy * cp, cy * cp]
}

/// `v` rounded to a multiple of `step` (shorter JSON; 1 µm for positions).
fn round_to(v: f64, step: f64) -> f64 {
    let r = (v / step).round() * step;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

/// A position or size, rounded to 1 µm.
pub fn vec3(v: [f64; 3]) -> Value {
    let r = |x: f64| round_to(x, 1e-6);
    json!({"x": r(v[0]), "y": r(v[1]), "z": r(v[2])})
}

/// A quaternion, rounded to 1e-7.
pub fn quat(q: Quat) -> Value {
    let r = |x: f64| round_to(x, 1e-7);
    json!({"x": r(q[0]), "y": r(q[1]), "z": r(q[2]), "w": r(q[3])})
}

pub fn pose(position: [f64; 3], orientation: Quat) -> Value {
    json!({"position": vec3(position), "orientation": quat(orientation)})
}

/// A color from a `#rrggbb` hex string and an alpha.
pub fn color(hex: &str, a: f64) -> Value {
    let c = |i: usize| {
        hex.get(i..i + 2)
            .and_then(|h| u8::from_str_radix(h, 16).ok())
            .map_or(0.0, |v| f64::from(v) / 255.0)
    };
    json!({"r": c(1), "g": c(3), "b": c(5), "a": a})
}

/// One `foxglove.FrameTransform`.
pub fn frame_transform(t_s: f64, parent: &str, child: &str, p: [f64; 3], q: Quat) -> Value {
    json!({
        "timestamp": time(t_s),
        "parent_frame_id": parent,
        "child_frame_id": child,
        "translation": vec3(p),
        "rotation": quat(q),
    })
}

/// A `foxglove.LinePrimitive` line strip through `points`.
pub fn line_strip(points: &[[f64; 3]], thickness_m: f64, rgba: Value) -> Value {
    json!({
        "type": 0,
        "pose": pose([0.0; 3], [0.0, 0.0, 0.0, 1.0]),
        "thickness": thickness_m,
        "scale_invariant": false,
        "points": points.iter().map(|p| vec3(*p)).collect::<Vec<_>>(),
        "color": rgba,
        "colors": [],
        "indices": [],
    })
}

/// A `foxglove.CubePrimitive` centred at `center` with the given size and yaw.
pub fn cube(center: [f64; 3], size: [f64; 3], yaw_rad: f64, rgba: Value) -> Value {
    json!({
        "pose": pose(center, yaw_pitch_quat(yaw_rad, 0.0)),
        "size": vec3(size),
        "color": rgba,
    })
}

/// A `foxglove.SceneEntity` in frame `frame_id` with the given lines and cubes.
pub fn entity(t_s: f64, frame_id: &str, id: &str, lines: Vec<Value>, cubes: Vec<Value>) -> Value {
    json!({
        "timestamp": time(t_s),
        "frame_id": frame_id,
        "id": id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": false,
        "metadata": [],
        "arrows": [], "cubes": cubes, "spheres": [], "cylinders": [], "lines": lines,
        "triangles": [], "texts": [], "models": [],
    })
}

/// A `foxglove.SceneUpdate` that adds or replaces `entities`.
pub fn scene_update(entities: Vec<Value>) -> Value {
    json!({"deletions": [], "entities": entities})
}

/// A `foxglove.Log` line at level INFO (2).
pub fn log(t_s: f64, message: &str) -> Value {
    json!({"timestamp": time(t_s), "level": 2, "message": message, "name": "serpens", "file": "", "line": 0})
}

// ---- JSON Schema documents ----

fn number() -> Value {
    json!({"type": "number"})
}

fn object(title: Option<&str>, properties: Value) -> Value {
    let required: Vec<String> = properties
        .as_object()
        .map(|m| m.keys().cloned().collect())
        .unwrap_or_default();
    let mut o = json!({"type": "object", "properties": properties, "required": required});
    if let (Some(t), Some(m)) = (title, o.as_object_mut()) {
        m.insert("title".into(), json!(t));
    }
    o
}

fn time_schema() -> Value {
    object(
        Some("time"),
        json!({"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}),
    )
}

fn vec3_schema() -> Value {
    object(
        Some("foxglove.Vector3"),
        json!({"x": number(), "y": number(), "z": number()}),
    )
}

fn quat_schema() -> Value {
    object(
        Some("foxglove.Quaternion"),
        json!({"x": number(), "y": number(), "z": number(), "w": number()}),
    )
}

fn pose_schema() -> Value {
    object(
        Some("foxglove.Pose"),
        json!({"position": vec3_schema(), "orientation": quat_schema()}),
    )
}

fn color_schema() -> Value {
    object(
        Some("foxglove.Color"),
        json!({"r": number(), "g": number(), "b": number(), "a": number()}),
    )
}

fn array(items: Value) -> Value {
    json!({"type": "array", "items": items})
}

fn frame_transform_schema() -> Value {
    object(
        Some("foxglove.FrameTransform"),
        json!({
            "timestamp": time_schema(),
            "parent_frame_id": {"type": "string"},
            "child_frame_id": {"type": "string"},
            "translation": vec3_schema(),
            "rotation": quat_schema(),
        }),
    )
}

/// `foxglove.FrameTransforms`.
pub fn frame_transforms_schema() -> Value {
    object(
        Some("foxglove.FrameTransforms"),
        json!({"transforms": array(frame_transform_schema())}),
    )
}

fn line_schema() -> Value {
    object(
        Some("foxglove.LinePrimitive"),
        json!({
            "type": {"title": "foxglove.LineType", "oneOf": [
                {"title": "LINE_STRIP", "const": 0},
                {"title": "LINE_LOOP", "const": 1},
                {"title": "LINE_LIST", "const": 2}]},
            "pose": pose_schema(),
            "thickness": number(),
            "scale_invariant": {"type": "boolean"},
            "points": array(object(Some("foxglove.Point3"), json!({"x": number(), "y": number(), "z": number()}))),
            "color": color_schema(),
            "colors": array(color_schema()),
            "indices": array(json!({"type": "integer", "minimum": 0})),
        }),
    )
}

fn cube_schema() -> Value {
    object(
        Some("foxglove.CubePrimitive"),
        json!({"pose": pose_schema(), "size": vec3_schema(), "color": color_schema()}),
    )
}

/// `foxglove.SceneUpdate` (entities with lines and cubes).
pub fn scene_update_schema() -> Value {
    let other = || array(json!({"type": "object"}));
    let entity = object(
        Some("foxglove.SceneEntity"),
        json!({
            "timestamp": time_schema(),
            "frame_id": {"type": "string"},
            "id": {"type": "string"},
            "lifetime": object(Some("duration"), json!({"sec": {"type": "integer"}, "nsec": {"type": "integer"}})),
            "frame_locked": {"type": "boolean"},
            "metadata": array(object(Some("foxglove.KeyValuePair"), json!({"key": {"type": "string"}, "value": {"type": "string"}}))),
            "arrows": other(), "cubes": array(cube_schema()), "spheres": other(),
            "cylinders": other(), "lines": array(line_schema()), "triangles": other(),
            "texts": other(), "models": other(),
        }),
    );
    let deletion = object(
        Some("foxglove.SceneEntityDeletion"),
        json!({"timestamp": time_schema(), "type": {"type": "integer"}, "id": {"type": "string"}}),
    );
    object(
        Some("foxglove.SceneUpdate"),
        json!({"deletions": array(deletion), "entities": array(entity)}),
    )
}

/// `foxglove.Log`.
pub fn log_schema() -> Value {
    object(
        Some("foxglove.Log"),
        json!({
            "timestamp": time_schema(),
            "level": {"type": "integer"},
            "message": {"type": "string"},
            "name": {"type": "string"},
            "file": {"type": "string"},
            "line": {"type": "integer", "minimum": 0},
        }),
    )
}

/// A plain object schema for a time series channel: `fields` are `(name, JSON Schema)`.
pub fn series_schema(title: &str, fields: &[(&str, Value)]) -> Value {
    let props: serde_json::Map<String, Value> = fields
        .iter()
        .map(|(k, v)| ((*k).to_string(), v.clone()))
        .collect();
    object(Some(title), Value::Object(props))
}

pub fn number_schema() -> Value {
    number()
}

pub fn numbers_schema() -> Value {
    array(number())
}

/// An array of numbers, or null (a value the tick did not have).
pub fn optional_numbers_schema() -> Value {
    json!({"type": ["array", "null"], "items": number()})
}

pub fn string_schema() -> Value {
    json!({"type": "string"})
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotate_x(q: Quat) -> [f64; 3] {
        // First column of the rotation matrix of q.
        let [x, y, z, w] = q;
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + z * w),
            2.0 * (x * z - y * w),
        ]
    }

    #[test]
    fn yaw_pitch_quat_points_x_along_the_direction() {
        let (yaw, pitch) = (0.7_f64, -0.3_f64);
        let d = rotate_x(yaw_pitch_quat(yaw, pitch));
        let expect = [
            pitch.cos() * yaw.cos(),
            pitch.cos() * yaw.sin(),
            -pitch.sin(),
        ];
        for i in 0..3 {
            approx::assert_relative_eq!(d[i], expect[i], epsilon = 1e-12);
        }
    }

    #[test]
    fn time_splits_seconds_and_nanoseconds() {
        assert_eq!(time(1.25), json!({"sec": 1, "nsec": 250_000_000}));
        assert_eq!(nanos(-1.0), 0);
        assert_eq!(nanos(f64::NAN), 0);
    }

    #[test]
    fn color_parses_hex() {
        assert_eq!(
            color("#ff0000", 1.0),
            json!({"r": 1.0, "g": 0.0, "b": 0.0, "a": 1.0})
        );
    }
}
