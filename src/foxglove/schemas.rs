//! Foxglove's well-known message types for its 3D panel, JSON-encoded: the
//! subset mmt writes (`foxglove.FrameTransforms`, `foxglove.SceneUpdate`).
//! Foxglove recognises a channel by its schema name, so the field names and
//! nesting follow its published schemas exactly; the JSON Schemas stored
//! with them are generated from these types like those of mmt's own topics.

use schemars::JsonSchema;
use serde::Serialize;

/// A point in time: whole seconds and nanoseconds (Foxglove's `time`).
#[derive(Clone, Copy, Serialize, JsonSchema)]
pub struct Time {
    /// Seconds, since the UNIX epoch on the wall clock or since the run's start in virtual time.
    pub sec: u32,
    /// Nanoseconds within the second.
    pub nsec: u32,
}

impl Time {
    /// The time `ns` nanoseconds after the origin.
    pub fn from_ns(ns: u64) -> Self {
        Time {
            sec: (ns / 1_000_000_000) as u32,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// A span of time (Foxglove's `duration`); zero means forever.
#[derive(Clone, Copy, Serialize, JsonSchema)]
pub struct Duration {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nsec: u32,
}

/// A 3-vector.
#[derive(Clone, Copy, Serialize, JsonSchema)]
pub struct Vector3 {
    /// x, m (a position or size) or its component.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// A rotation as a unit quaternion.
#[derive(Clone, Copy, Serialize, JsonSchema)]
pub struct Quaternion {
    /// x (vector part).
    pub x: f64,
    /// y (vector part).
    pub y: f64,
    /// z (vector part).
    pub z: f64,
    /// w (scalar part).
    pub w: f64,
}

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Quaternion = Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };
}

/// A position and orientation in a frame.
#[derive(Clone, Copy, Serialize, JsonSchema)]
pub struct Pose {
    /// Position, m.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

/// A colour, each channel in [0, 1].
#[derive(Clone, Copy, Serialize, JsonSchema)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Opacity.
    pub a: f64,
}

/// `foxglove.FrameTransform`: where a child frame is in its parent.
#[derive(Serialize, JsonSchema)]
pub struct FrameTransform {
    /// When the transform holds.
    pub timestamp: Time,
    /// The parent frame (`world`).
    pub parent_frame_id: &'static str,
    /// The child frame (`object`: the grasped object's centre; `proxy`: the local model's virtual position).
    pub child_frame_id: &'static str,
    /// The child's origin in the parent, m.
    pub translation: Vector3,
    /// The child's orientation in the parent.
    pub rotation: Quaternion,
}

/// `foxglove.FrameTransforms`: several transforms at once.
#[derive(Serialize, JsonSchema)]
pub struct FrameTransforms {
    /// The transforms.
    pub transforms: Vec<FrameTransform>,
}

/// `foxglove.ArrowPrimitive`: an arrow along its pose's +x axis.
#[derive(Serialize, JsonSchema)]
pub struct ArrowPrimitive {
    /// Where the arrow starts, and its direction (+x).
    pub pose: Pose,
    /// Shaft length, m.
    pub shaft_length: f64,
    /// Shaft diameter, m.
    pub shaft_diameter: f64,
    /// Head length, m.
    pub head_length: f64,
    /// Head diameter, m.
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.CubePrimitive`: a box.
#[derive(Serialize, JsonSchema)]
pub struct CubePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Full size along its axes, m.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// `foxglove.SpherePrimitive`: an ellipsoid.
#[derive(Serialize, JsonSchema)]
pub struct SpherePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Diameters along its axes, m.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// `foxglove.TextPrimitive`: a label.
#[derive(Serialize, JsonSchema)]
pub struct TextPrimitive {
    /// Where the label is.
    pub pose: Pose,
    /// Whether it always faces the camera.
    pub billboard: bool,
    /// Font size, px when scale invariant.
    pub font_size: f64,
    /// Whether its size is in screen pixels.
    pub scale_invariant: bool,
    /// Colour.
    pub color: Color,
    /// The text.
    pub text: String,
}

/// `foxglove.KeyValuePair`: one item of an entity's metadata.
#[derive(Serialize, JsonSchema)]
pub struct KeyValuePair {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// `foxglove.SceneEntity`: one thing drawn, made of primitives, replaced
/// by the next entity with the same id.
#[derive(Serialize, JsonSchema)]
pub struct SceneEntity {
    /// When it was drawn.
    pub timestamp: Time,
    /// The frame its primitives are in.
    pub frame_id: &'static str,
    /// Its id (`world/<object>`, `grasped`, `proxy`, `forces`).
    pub id: String,
    /// How long it stays; zero: until replaced.
    pub lifetime: Duration,
    /// Whether it moves with its frame after it was drawn.
    pub frame_locked: bool,
    /// What it is: the object's submodel, its kind.
    pub metadata: Vec<KeyValuePair>,
    /// Arrows (the forces).
    pub arrows: Vec<ArrowPrimitive>,
    /// Boxes (the world's objects, the grasped object).
    pub cubes: Vec<CubePrimitive>,
    /// Spheres (the virtual position).
    pub spheres: Vec<SpherePrimitive>,
    /// Cylinders: none drawn.
    pub cylinders: Vec<serde_json::Value>,
    /// Line strips: none drawn.
    pub lines: Vec<serde_json::Value>,
    /// Triangle meshes: none drawn.
    pub triangles: Vec<serde_json::Value>,
    /// Labels (object ids).
    pub texts: Vec<TextPrimitive>,
    /// Meshes from files: none drawn.
    pub models: Vec<serde_json::Value>,
}

/// `foxglove.SceneEntityDeletion`: entities to remove (none: entities are
/// replaced by id).
#[derive(Serialize, JsonSchema)]
pub struct SceneEntityDeletion {
    /// When.
    pub timestamp: Time,
    /// 0: the entity `id`; 1: all.
    #[serde(rename = "type")]
    pub kind: u8,
    /// The entity's id.
    pub id: String,
}

/// `foxglove.SceneUpdate`: entities added or replaced.
#[derive(Serialize, JsonSchema)]
pub struct SceneUpdate {
    /// Entities removed first.
    pub deletions: Vec<SceneEntityDeletion>,
    /// Entities added or replaced.
    pub entities: Vec<SceneEntity>,
}
