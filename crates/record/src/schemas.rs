//! The JSON schemas of the recorded channels: the parts of Foxglove's `SceneUpdate` and
//! `PoseInFrame` that groupnav writes (Foxglove picks its panels by the schema's name), and
//! groupnav's own per-step record.

use serde_json::{Value, json};

fn number() -> Value {
    json!({"type": "number"})
}

fn object(props: &[(&str, Value)]) -> Value {
    let properties: serde_json::Map<String, Value> = props
        .iter()
        .map(|(k, v)| ((*k).to_owned(), v.clone()))
        .collect();
    json!({"type": "object", "properties": properties})
}

fn time() -> Value {
    object(&[
        ("sec", json!({"type": "integer"})),
        ("nsec", json!({"type": "integer"})),
    ])
}

fn vector3() -> Value {
    object(&[("x", number()), ("y", number()), ("z", number())])
}

fn pose() -> Value {
    object(&[
        ("position", vector3()),
        (
            "orientation",
            object(&[
                ("x", number()),
                ("y", number()),
                ("z", number()),
                ("w", number()),
            ]),
        ),
    ])
}

fn color() -> Value {
    object(&[
        ("r", number()),
        ("g", number()),
        ("b", number()),
        ("a", number()),
    ])
}

fn array(items: Value) -> Value {
    json!({"type": "array", "items": items})
}

/// `foxglove.SceneUpdate`: cylinders (people, robot), spheres (goal), lines (walls, hulls),
/// texts (attention).
pub(crate) fn scene_update() -> Value {
    let primitive = |extra: &[(&str, Value)]| {
        let mut props = vec![("pose", pose()), ("color", color())];
        props.extend(extra.iter().cloned());
        object(&props)
    };
    let entity = object(&[
        ("timestamp", time()),
        ("frame_id", json!({"type": "string"})),
        ("id", json!({"type": "string"})),
        ("lifetime", time()),
        ("frame_locked", json!({"type": "boolean"})),
        (
            "cylinders",
            array(primitive(&[
                ("size", vector3()),
                ("bottom_scale", number()),
                ("top_scale", number()),
            ])),
        ),
        ("spheres", array(primitive(&[("size", vector3())]))),
        (
            "lines",
            array(primitive(&[
                ("type", json!({"type": "integer"})),
                ("thickness", number()),
                ("scale_invariant", json!({"type": "boolean"})),
                ("points", array(vector3())),
            ])),
        ),
        (
            "texts",
            array(primitive(&[
                ("billboard", json!({"type": "boolean"})),
                ("font_size", number()),
                ("scale_invariant", json!({"type": "boolean"})),
                ("text", json!({"type": "string"})),
            ])),
        ),
    ]);
    let mut s = object(&[
        ("deletions", array(json!({"type": "object"}))),
        ("entities", array(entity)),
    ]);
    s["title"] = json!("foxglove.SceneUpdate");
    s
}

/// `foxglove.PoseInFrame`.
pub(crate) fn pose_in_frame() -> Value {
    let mut s = object(&[
        ("timestamp", time()),
        ("frame_id", json!({"type": "string"})),
        ("pose", pose()),
    ]);
    s["title"] = json!("foxglove.PoseInFrame");
    s
}

/// `groupnav.Step`: one step's numbers.
pub(crate) fn step() -> Value {
    let mut s = object(&[
        ("time", number()),
        ("robot_speed", number()),
        ("nearest_pedestrian", number()),
        ("nearest_group", number()),
        ("reward", number()),
        ("discomfort_events", json!({"type": "integer"})),
        ("in_group_space", json!({"type": "integer"})),
        ("outcome", json!({"type": ["string", "null"]})),
    ]);
    s["title"] = json!("groupnav.Step");
    s
}
