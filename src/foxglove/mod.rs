//! Foxglove: the 3D view the log carries ([`scene`], in Foxglove's
//! well-known schemas, [`schemas`]) and the live view over the Foxglove
//! WebSocket protocol ([`live`]). The layout shipped for both is
//! `docs/foxglove-layout.json`.

pub mod live;
pub mod scene;
pub mod schemas;

/// The 3D view's topics, their schema names and JSON Schemas.
pub fn topics() -> [(&'static str, &'static str, String); 2] {
    use crate::log_messages::schema;
    [
        (
            scene::TRANSFORMS,
            "foxglove.FrameTransforms",
            schema::<schemas::FrameTransforms>(),
        ),
        (
            scene::SCENE,
            "foxglove.SceneUpdate",
            schema::<schemas::SceneUpdate>(),
        ),
    ]
}
