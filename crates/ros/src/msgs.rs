//! The ROS 2 messages the node reads and writes, as serde structs whose field order is the
//! `.msg` definitions' (CDR serialises fields in declaration order; `ros2-client` adds the
//! encapsulation header). Definitions: `../shared/reference/ros2-wire.md`, i.e. the
//! standard `builtin_interfaces`, `std_msgs`, `geometry_msgs`, `nav_msgs`, `people_msgs`.

use serde::de::{Deserializer, Error as _, SeqAccess, Visitor};
use serde::ser::{SerializeTuple, Serializer};
use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, in [0, 10⁹).
    pub nanosec: u32,
}

impl Time {
    /// Seconds as one number.
    pub fn seconds(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }

    /// The time `t` seconds (rounded down to the nanosecond; 0 for a negative or
    /// non-finite `t`).
    pub fn from_seconds(t: f64) -> Self {
        if !(t.is_finite() && t >= 0.0) {
            return Self::default();
        }
        let sec = t.floor().min(f64::from(i32::MAX));
        let nanosec = (((t - sec) * 1e9) as u32).min(999_999_999);
        Self {
            sec: sec as i32,
            nanosec,
        }
    }

    /// Whether the stamp is unset (zero), as some publishers leave it.
    pub fn is_zero(&self) -> bool {
        self.sec == 0 && self.nanosec == 0
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// When.
    pub stamp: Time,
    /// In which frame.
    pub frame_id: String,
}

/// `geometry_msgs/msg/Point` (also `Vector3`'s layout).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    #[allow(missing_docs)]
    pub x: f64,
    #[allow(missing_docs)]
    pub y: f64,
    #[allow(missing_docs)]
    pub z: f64,
}

/// `geometry_msgs/msg/Vector3`.
pub type Vector3 = Point;

/// `geometry_msgs/msg/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    #[allow(missing_docs)]
    pub x: f64,
    #[allow(missing_docs)]
    pub y: f64,
    #[allow(missing_docs)]
    pub z: f64,
    #[allow(missing_docs)]
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::from_yaw(0.0)
    }
}

impl Quaternion {
    /// The rotation by `yaw` (rad) about z.
    pub fn from_yaw(yaw: f64) -> Self {
        let (s, c) = (yaw / 2.0).sin_cos();
        Self {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }

    /// The rotation's yaw (rad, about z; REP 103), whatever its length.
    pub fn yaw(&self) -> f64 {
        let (x, y, z, w) = (self.x, self.y, self.z, self.w);
        (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
    }
}

/// `geometry_msgs/msg/Pose`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    #[allow(missing_docs)]
    pub position: Point,
    #[allow(missing_docs)]
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseStamped` (the robot's pose; the goal on `goal_pose`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    #[allow(missing_docs)]
    pub header: Header,
    #[allow(missing_docs)]
    pub pose: Pose,
}

/// `geometry_msgs/msg/PoseArray` (tracked people, no velocities).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseArray {
    #[allow(missing_docs)]
    pub header: Header,
    #[allow(missing_docs)]
    pub poses: Vec<Pose>,
}

/// `geometry_msgs/msg/Twist` (the command on `cmd_vel`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    #[allow(missing_docs)]
    pub linear: Vector3,
    #[allow(missing_docs)]
    pub angular: Vector3,
}

/// A `float64[36]` covariance (a fixed array: no length on the wire).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Self([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(36)?;
        for x in &self.0 {
            t.serialize_element(x)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Thirty6;
        impl<'de> Visitor<'de> for Thirty6 {
            type Value = Covariance;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("36 float64")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Covariance, A::Error> {
                let mut out = [0.0; 36];
                for (k, x) in out.iter_mut().enumerate() {
                    *x = seq
                        .next_element()?
                        .ok_or_else(|| A::Error::invalid_length(k, &self))?;
                }
                Ok(Covariance(out))
            }
        }
        d.deserialize_tuple(36, Thirty6)
    }
}

/// `geometry_msgs/msg/PoseWithCovariance`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    #[allow(missing_docs)]
    pub pose: Pose,
    #[allow(missing_docs)]
    pub covariance: Covariance,
}

/// `geometry_msgs/msg/TwistWithCovariance`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    #[allow(missing_docs)]
    pub twist: Twist,
    #[allow(missing_docs)]
    pub covariance: Covariance,
}

/// `nav_msgs/msg/Odometry` (the robot's pose, as odometry publishes it).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    #[allow(missing_docs)]
    pub header: Header,
    #[allow(missing_docs)]
    pub child_frame_id: String,
    #[allow(missing_docs)]
    pub pose: PoseWithCovariance,
    #[allow(missing_docs)]
    pub twist: TwistWithCovariance,
}

/// `people_msgs/msg/Person`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Person {
    /// The track's name (its id).
    pub name: String,
    #[allow(missing_docs)]
    pub position: Point,
    #[allow(missing_docs)]
    pub velocity: Point,
    #[allow(missing_docs)]
    pub reliability: f64,
    #[allow(missing_docs)]
    pub tagnames: Vec<String>,
    #[allow(missing_docs)]
    pub tags: Vec<String>,
}

/// `people_msgs/msg/People` (tracked people with velocities).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct People {
    #[allow(missing_docs)]
    pub header: Header,
    #[allow(missing_docs)]
    pub people: Vec<Person>,
}

/// The ROS 2 type name (`package`, `name`) of each message, for `ros2-client`'s topics
/// (DDS type `package::msg::dds_::Name_`), and its definition as rosbag2 writes it into an
/// MCAP schema (`ros2msg`: the `.msg` text, then each type it uses after a line of `=` and
/// `MSG: package/Name`).
pub trait RosType {
    /// `(package, name)`.
    const TYPE: (&'static str, &'static str);
    /// The full definition.
    fn definition() -> String;
}

const TIME: &str = "builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
const HEADER: &str = "std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
const POINT: &str = "geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n";
const QUATERNION: &str = "geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n";
const POSE: &str = "geometry_msgs/Pose\nPoint position\nQuaternion orientation\n";
const VECTOR3: &str = "geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";
const TWIST: &str = "geometry_msgs/Twist\nVector3 linear\nVector3 angular\n";

/// `main` followed by each dependency (`"pkg/Name\n<fields>"`) in rosbag2's layout.
fn with_dependencies(main: &str, deps: &[&str]) -> String {
    let mut out = main.to_owned();
    for d in deps {
        out.push_str(&"=".repeat(80));
        out.push_str("\nMSG: ");
        out.push_str(d);
    }
    out
}

impl RosType for PoseStamped {
    const TYPE: (&'static str, &'static str) = ("geometry_msgs", "PoseStamped");
    fn definition() -> String {
        with_dependencies(
            "std_msgs/Header header\nPose pose\n",
            &[HEADER, TIME, POSE, POINT, QUATERNION],
        )
    }
}

impl RosType for PoseArray {
    const TYPE: (&'static str, &'static str) = ("geometry_msgs", "PoseArray");
    fn definition() -> String {
        with_dependencies(
            "std_msgs/Header header\nPose[] poses\n",
            &[HEADER, TIME, POSE, POINT, QUATERNION],
        )
    }
}

impl RosType for Twist {
    const TYPE: (&'static str, &'static str) = ("geometry_msgs", "Twist");
    fn definition() -> String {
        with_dependencies("Vector3 linear\nVector3 angular\n", &[VECTOR3])
    }
}

impl RosType for Odometry {
    const TYPE: (&'static str, &'static str) = ("nav_msgs", "Odometry");
    fn definition() -> String {
        with_dependencies(
            "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
            &[
                HEADER,
                TIME,
                "geometry_msgs/PoseWithCovariance\nPose pose\nfloat64[36] covariance\n",
                POSE,
                POINT,
                QUATERNION,
                "geometry_msgs/TwistWithCovariance\nTwist twist\nfloat64[36] covariance\n",
                TWIST,
                VECTOR3,
            ],
        )
    }
}

impl RosType for People {
    const TYPE: (&'static str, &'static str) = ("people_msgs", "People");
    fn definition() -> String {
        with_dependencies(
            "std_msgs/Header header\nPerson[] people\n",
            &[
                HEADER,
                TIME,
                "people_msgs/Person\nstring name\ngeometry_msgs/Point position\ngeometry_msgs/Point velocity\nfloat64 reliability\nstring[] tagnames\nstring[] tags\n",
                POINT,
            ],
        )
    }
}

/// A message as it goes on the wire: the CDR encapsulation header (little endian, `00 01 00
/// 00`) and the CDR body.
pub fn to_cdr<M: Serialize>(msg: &M) -> Vec<u8> {
    let mut out = vec![0u8, 1, 0, 0];
    // A `Vec` writer cannot fail, and every message here is a plain struct.
    if let Ok(body) = cdr_encoding::to_vec::<M, byteorder::LittleEndian>(msg) {
        out.extend(body);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use byteorder::LittleEndian;

    fn cdr<T: Serialize>(v: &T) -> Vec<u8> {
        cdr_encoding::to_vec::<T, LittleEndian>(v).unwrap()
    }

    fn f64s(xs: &[f64]) -> Vec<u8> {
        xs.iter().flat_map(|x| x.to_le_bytes()).collect()
    }

    #[test]
    fn twist_is_six_doubles() {
        let t = Twist {
            linear: Point {
                x: 0.5,
                y: -0.25,
                z: 0.0,
            },
            angular: Point {
                x: 0.0,
                y: 0.0,
                z: 1.0,
            },
        };
        assert_eq!(cdr(&t), f64s(&[0.5, -0.25, 0.0, 0.0, 0.0, 1.0]));
    }

    #[test]
    fn pose_stamped_aligns_the_doubles_after_the_frame_id() {
        // Time (8 bytes), frame_id "map": length 4 (with its NUL), "map\0", then padding
        // to the next multiple of 8 (the body starts aligned), then 7 doubles.
        let p = PoseStamped {
            header: Header {
                stamp: Time {
                    sec: 3,
                    nanosec: 250_000_000,
                },
                frame_id: "map".to_owned(),
            },
            pose: Pose {
                position: Point {
                    x: 1.0,
                    y: 2.0,
                    z: 0.0,
                },
                orientation: Quaternion::from_yaw(0.0),
            },
        };
        let mut want = Vec::new();
        want.extend(3i32.to_le_bytes());
        want.extend(250_000_000u32.to_le_bytes());
        want.extend(4u32.to_le_bytes());
        want.extend(b"map\0");
        want.extend([0u8; 0]); // 16 bytes so far: already aligned to 8
        want.extend(f64s(&[1.0, 2.0, 0.0, 0.0, 0.0, 0.0, 1.0]));
        assert_eq!(cdr(&p), want);
        let (back, _) = cdr_encoding::from_bytes::<PoseStamped, LittleEndian>(&want).unwrap();
        assert_eq!(back, p);
    }

    #[test]
    fn people_and_odometry_round_trip() {
        let people = People {
            header: Header {
                stamp: Time::from_seconds(12.5),
                frame_id: "map".to_owned(),
            },
            people: vec![Person {
                name: "7".to_owned(),
                position: Point {
                    x: 1.0,
                    y: 2.0,
                    z: 0.0,
                },
                velocity: Point {
                    x: 0.1,
                    y: 0.0,
                    z: 0.0,
                },
                reliability: 1.0,
                tagnames: vec!["group".to_owned()],
                tags: vec!["a".to_owned()],
            }],
        };
        let bytes = cdr(&people);
        let (back, _) = cdr_encoding::from_bytes::<People, LittleEndian>(&bytes).unwrap();
        assert_eq!(back, people);
        let mut odom = Odometry::default();
        odom.pose.covariance.0[35] = 0.5;
        odom.child_frame_id = "base_link".to_owned();
        let bytes = cdr(&odom);
        // Header 8 + "\0" string (4 + 1, padded) ... the two covariances are 2 · 288 bytes.
        assert!(bytes.len() > 2 * 288 + 13 * 8);
        let (back, _) = cdr_encoding::from_bytes::<Odometry, LittleEndian>(&bytes).unwrap();
        assert_eq!(back, odom);
    }

    #[test]
    fn yaw_and_time() {
        for yaw in [0.0, 0.3, -2.0, 3.0] {
            assert!((Quaternion::from_yaw(yaw).yaw() - yaw).abs() < 1e-12);
        }
        assert_eq!(Time::from_seconds(2.75).seconds(), 2.75);
        assert!(Time::from_seconds(f64::NAN).is_zero());
        assert!(Time::from_seconds(-1.0).is_zero());
    }
}
