//! Foxglove's well-known message types, JSON-encoded: their JSON schemas
//! (written out here, with the fields this export fills) and the messages.
//! The schema names (`foxglove.Grid`, ...) are what Foxglove keys its
//! panels on; the field names and layouts are those of Foxglove's schema
//! reference (<https://docs.foxglove.dev/docs/visualization/message-schemas>).

use serde_json::{json, Value};

/// `{sec, nsec}` of a step: the step is the time, one step one second.
pub fn time(step: u32) -> Value {
    json!({ "sec": step, "nsec": 0 })
}

/// Nanoseconds of a step, for the MCAP log and publish times.
pub fn nanos(step: u32) -> u64 {
    u64::from(step) * 1_000_000_000
}

fn num() -> Value {
    json!({ "type": "number" })
}

fn int() -> Value {
    json!({ "type": "integer", "minimum": 0 })
}

fn string() -> Value {
    json!({ "type": "string" })
}

fn object(title: &str, props: Value) -> Value {
    json!({ "title": title, "type": "object", "properties": props })
}

fn array(items: Value) -> Value {
    json!({ "type": "array", "items": items })
}

fn time_schema() -> Value {
    json!({ "type": "object", "title": "time", "properties": { "sec": int(), "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 } } })
}

fn vector3() -> Value {
    object("foxglove.Vector3", json!({ "x": num(), "y": num(), "z": num() }))
}

fn quaternion() -> Value {
    object("foxglove.Quaternion", json!({ "x": num(), "y": num(), "z": num(), "w": num() }))
}

fn pose_schema() -> Value {
    object("foxglove.Pose", json!({ "position": vector3(), "orientation": quaternion() }))
}

fn color() -> Value {
    object("foxglove.Color", json!({ "r": num(), "g": num(), "b": num(), "a": num() }))
}

fn point3() -> Value {
    object("foxglove.Point3", json!({ "x": num(), "y": num(), "z": num() }))
}

/// The schemas this export uses: (name, JSON schema).
pub fn schemas() -> Vec<(&'static str, Value)> {
    let grid = object(
        "foxglove.Grid",
        json!({
            "timestamp": time_schema(),
            "frame_id": string(),
            "pose": pose_schema(),
            "column_count": int(),
            "cell_size": object("foxglove.Vector2", json!({ "x": num(), "y": num() })),
            "row_stride": int(),
            "cell_stride": int(),
            "fields": array(object("foxglove.PackedElementField", json!({ "name": string(), "offset": int(), "type": int() }))),
            "data": { "type": "string", "contentEncoding": "base64" },
        }),
    );
    let pose_in_frame = object("foxglove.PoseInFrame", json!({ "timestamp": time_schema(), "frame_id": string(), "pose": pose_schema() }));
    let frame_transform = object(
        "foxglove.FrameTransform",
        json!({ "timestamp": time_schema(), "parent_frame_id": string(), "child_frame_id": string(), "translation": vector3(), "rotation": quaternion() }),
    );
    let line = object(
        "foxglove.LinePrimitive",
        json!({
            "type": int(), "pose": pose_schema(), "thickness": num(), "scale_invariant": { "type": "boolean" },
            "points": array(point3()), "color": color(), "colors": array(color()), "indices": array(int()),
        }),
    );
    let shape = |title: &str| object(title, json!({ "pose": pose_schema(), "size": vector3(), "color": color() }));
    let text = object(
        "foxglove.TextPrimitive",
        json!({ "pose": pose_schema(), "billboard": { "type": "boolean" }, "font_size": num(), "scale_invariant": { "type": "boolean" }, "color": color(), "text": string() }),
    );
    let entity = object(
        "foxglove.SceneEntity",
        json!({
            "timestamp": time_schema(), "frame_id": string(), "id": string(), "lifetime": time_schema(), "frame_locked": { "type": "boolean" },
            "lines": array(line), "cubes": array(shape("foxglove.CubePrimitive")), "cylinders": array(shape("foxglove.CylinderPrimitive")),
            "spheres": array(shape("foxglove.SpherePrimitive")), "texts": array(text),
        }),
    );
    let deletion = object("foxglove.SceneEntityDeletion", json!({ "timestamp": time_schema(), "type": int(), "id": string() }));
    let scene = object("foxglove.SceneUpdate", json!({ "deletions": array(deletion), "entities": array(entity) }));
    let log = object(
        "foxglove.Log",
        json!({ "timestamp": time_schema(), "level": int(), "message": string(), "name": string(), "file": string(), "line": int() }),
    );
    let per_estimator = object(
        "swarm.EstimatorEstimate",
        json!({
            "estimator": string(), "target": int(), "map": array(num()), "mean": array(num()),
            "error": { "type": "number", "description": "m" }, "entropy": { "type": "number", "description": "nats" },
        }),
    );
    let estimate = json!({
        "title": "swarm.Estimates",
        "description": "one agent's estimates at one step (estimates.csv rows)",
        "type": "object",
        "properties": { "timestamp": time_schema(), "step": int(), "agent": { "type": "integer" }, "estimates": array(per_estimator) },
    });
    vec![
        ("foxglove.Grid", grid),
        ("foxglove.PoseInFrame", pose_in_frame),
        ("foxglove.FrameTransform", frame_transform),
        ("foxglove.SceneUpdate", scene),
        ("foxglove.Log", log),
        ("swarm.Estimates", estimate),
    ]
}

/// A rotation of `theta` about +z.
pub fn yaw(theta: f64) -> Value {
    json!({ "x": 0.0, "y": 0.0, "z": (theta / 2.0).sin(), "w": (theta / 2.0).cos() })
}

pub fn pose(x: f64, y: f64, theta: f64) -> Value {
    json!({ "position": { "x": x, "y": y, "z": 0.0 }, "orientation": yaw(theta) })
}

pub fn rgba(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({ "r": r, "g": g, "b": b, "a": a })
}

pub fn pose_in_frame(step: u32, x: f64, y: f64, theta: f64) -> Value {
    json!({ "timestamp": time(step), "frame_id": "world", "pose": pose(x, y, theta) })
}

pub fn frame_transform(step: u32, child: &str, x: f64, y: f64, theta: f64) -> Value {
    json!({
        "timestamp": time(step), "parent_frame_id": "world", "child_frame_id": child,
        "translation": { "x": x, "y": y, "z": 0.0 }, "rotation": yaw(theta),
    })
}

/// A `foxglove.Grid` of one PDF: `mass[iy * nx + ix]` as FLOAT64 cells,
/// the grid's corner at `(x_min, y_min)` of frame `world`.
pub fn grid(step: u32, origin: (f64, f64), cell: (f64, f64), nx: usize, mass: &[f64]) -> Value {
    let bytes: Vec<u8> = mass.iter().flat_map(|v| v.to_le_bytes()).collect();
    json!({
        "timestamp": time(step),
        "frame_id": "world",
        "pose": pose(origin.0, origin.1, 0.0),
        "column_count": nx,
        "cell_size": { "x": cell.0, "y": cell.1 },
        "row_stride": nx * 8,
        "cell_stride": 8,
        "fields": [{ "name": "probability", "offset": 0, "type": 8 }],
        "data": base64(&bytes),
    })
}

/// A line primitive: `kind` 0 strip, 1 loop, 2 list.
pub fn line(kind: u8, points: &[(f64, f64)], thickness: f64, color: Value) -> Value {
    let points: Vec<Value> = points.iter().map(|(x, y)| json!({ "x": x, "y": y, "z": 0.0 })).collect();
    json!({
        "type": kind, "pose": pose(0.0, 0.0, 0.0), "thickness": thickness, "scale_invariant": false,
        "points": points, "color": color, "colors": [], "indices": [],
    })
}

/// A scene entity in `world`, replaced by the next of its id.
pub fn entity(step: u32, id: &str, parts: Value) -> Value {
    let mut e = json!({
        "timestamp": time(step), "frame_id": "world", "id": id,
        "lifetime": { "sec": 0, "nsec": 0 }, "frame_locked": false,
        "lines": [], "cubes": [], "cylinders": [], "spheres": [], "texts": [],
    });
    if let (Some(e), Some(parts)) = (e.as_object_mut(), parts.as_object()) {
        for (k, v) in parts {
            e.insert(k.clone(), v.clone());
        }
    }
    e
}

pub fn scene(entities: Vec<Value>) -> Value {
    json!({ "deletions": [], "entities": entities })
}

/// `foxglove.Log` of an event (level 2 info, 3 warning).
pub fn log(step: u32, warning: bool, message: String) -> Value {
    json!({ "timestamp": time(step), "level": if warning { 3 } else { 2 }, "message": message, "name": "swarm", "file": "events.jsonl", "line": 0 })
}

/// Standard base64 with padding (RFC 4648), as JSON carries bytes.
pub fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(ABC[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The inverse of [`base64`] (for tests and readers); None on bad input.
pub fn unbase64(text: &str) -> Option<Vec<u8>> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    };
    let text = text.as_bytes();
    if text.len() % 4 != 0 {
        return None;
    }
    let mut out = Vec::with_capacity(text.len() / 4 * 3);
    for chunk in text.chunks(4) {
        let pad = chunk.iter().rev().take_while(|c| **c == b'=').count();
        let mut n = 0u32;
        for &c in &chunk[..4 - pad] {
            n = (n << 6) | u32::from(value(c)?);
        }
        n <<= 6 * pad as u32;
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips_and_matches_rfc4648() {
        for (plain, coded) in [("", ""), ("f", "Zg=="), ("fo", "Zm8="), ("foo", "Zm9v"), ("foobar", "Zm9vYmFy")] {
            assert_eq!(base64(plain.as_bytes()), coded);
            assert_eq!(unbase64(coded).unwrap(), plain.as_bytes());
        }
        let bytes: Vec<u8> = (0..=255).collect();
        assert_eq!(unbase64(&base64(&bytes)).unwrap(), bytes);
    }

    #[test]
    fn schemas_are_titled_by_their_names() {
        for (name, s) in schemas() {
            assert_eq!(s["title"], name);
        }
        let q = yaw(std::f64::consts::PI);
        assert!((q["z"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    }
}
