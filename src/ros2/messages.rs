//! The ROS 2 messages a run is exported as, with the definitions rosbag2
//! stores beside them (`ros2msg`, each dependency after a separator line),
//! and their CDR encoding ([`super::cdr`]).

use super::cdr::Cdr;

const SEPARATOR: &str =
    "================================================================================\n";

const TIME: &str = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
const HEADER: &str = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
const VECTOR3: &str = "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";
const POINT: &str = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n";
const QUATERNION: &str =
    "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";

fn definition(top: &str, deps: &[&str]) -> String {
    let mut s = top.to_string();
    for d in deps {
        s.push_str(SEPARATOR);
        s.push_str(d);
    }
    s
}

/// A ROS 2 message type: its name and its full definition.
pub struct MessageType {
    /// e.g. `geometry_msgs/msg/WrenchStamped`.
    pub name: &'static str,
    /// The `ros2msg` text rosbag2 stores as the schema.
    pub definition: String,
}

/// `geometry_msgs/msg/WrenchStamped`.
pub fn wrench_stamped() -> MessageType {
    MessageType {
        name: "geometry_msgs/msg/WrenchStamped",
        definition: definition(
            "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
            &[
                HEADER,
                TIME,
                "MSG: geometry_msgs/Wrench\ngeometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n",
                VECTOR3,
            ],
        ),
    }
}

/// `geometry_msgs/msg/PoseStamped`.
pub fn pose_stamped() -> MessageType {
    MessageType {
        name: "geometry_msgs/msg/PoseStamped",
        definition: definition(
            "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
            &[
                HEADER,
                TIME,
                "MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
                POINT,
                QUATERNION,
            ],
        ),
    }
}

/// `geometry_msgs/msg/TwistStamped`.
pub fn twist_stamped() -> MessageType {
    MessageType {
        name: "geometry_msgs/msg/TwistStamped",
        definition: definition(
            "std_msgs/Header header\ngeometry_msgs/Twist twist\n",
            &[
                HEADER,
                TIME,
                "MSG: geometry_msgs/Twist\ngeometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
                VECTOR3,
            ],
        ),
    }
}

/// `tf2_msgs/msg/TFMessage`.
pub fn tf_message() -> MessageType {
    MessageType {
        name: "tf2_msgs/msg/TFMessage",
        definition: definition(
            "geometry_msgs/TransformStamped[] transforms\n",
            &[
                "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
                HEADER,
                TIME,
                "MSG: geometry_msgs/Transform\ngeometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
                VECTOR3,
                QUATERNION,
            ],
        ),
    }
}

/// `std_msgs/msg/String`.
pub fn string() -> MessageType {
    MessageType {
        name: "std_msgs/msg/String",
        definition: "string data\n".to_string(),
    }
}

/// A stamp, ns since the epoch of the log.
fn header(c: &mut Cdr, stamp_ns: u64, frame: &str) {
    c.i32((stamp_ns / 1_000_000_000) as i32)
        .u32((stamp_ns % 1_000_000_000) as u32)
        .string(frame);
}

fn vector3(c: &mut Cdr, v: [f64; 3]) {
    c.f64(v[0]).f64(v[1]).f64(v[2]);
}

/// A `WrenchStamped`: force (N) and torque (N·m) in `frame`.
pub fn encode_wrench(stamp_ns: u64, frame: &str, force: [f64; 3], torque: [f64; 3]) -> Vec<u8> {
    let mut c = Cdr::new();
    header(&mut c, stamp_ns, frame);
    vector3(&mut c, force);
    vector3(&mut c, torque);
    c.finish()
}

/// A `PoseStamped` at `position` (m), not rotated (the thesis holds the
/// orientation fixed, §6.1).
pub fn encode_pose(stamp_ns: u64, frame: &str, position: [f64; 3]) -> Vec<u8> {
    let mut c = Cdr::new();
    header(&mut c, stamp_ns, frame);
    vector3(&mut c, position);
    c.f64(0.0).f64(0.0).f64(0.0).f64(1.0);
    c.finish()
}

/// A `TwistStamped` of linear `velocity` (m/s), no rotation.
pub fn encode_twist(stamp_ns: u64, frame: &str, velocity: [f64; 3]) -> Vec<u8> {
    let mut c = Cdr::new();
    header(&mut c, stamp_ns, frame);
    vector3(&mut c, velocity);
    vector3(&mut c, [0.0; 3]);
    c.finish()
}

/// A `TFMessage` of translations from `parent` to each `(child, position)`.
pub fn encode_tf(stamp_ns: u64, parent: &str, children: &[(&str, [f64; 3])]) -> Vec<u8> {
    let mut c = Cdr::new();
    c.u32(children.len() as u32);
    for (child, p) in children {
        header(&mut c, stamp_ns, parent);
        c.string(child);
        vector3(&mut c, *p);
        c.f64(0.0).f64(0.0).f64(0.0).f64(1.0);
    }
    c.finish()
}

/// A `String`.
pub fn encode_string(text: &str) -> Vec<u8> {
    Cdr::new().string(text).finish()
}
