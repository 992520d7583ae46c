//! `groupnav-ros`: a groupnav model driving a robot over ROS 2 with no ROS installation
//! (pure-Rust DDS by `ros2-client` over `rustdds`; ROS 2's topic and type names, CDR).
//!
//! The robot's pose (`geometry_msgs/PoseStamped` or `nav_msgs/Odometry`), the goal
//! (`geometry_msgs/PoseStamped` on `goal_pose`) and the tracked people
//! (`geometry_msgs/PoseArray`, velocities by finite differences as in the paper, or
//! `people_msgs/People` with velocities) come in; a `geometry_msgs/Twist` goes out on
//! `cmd_vel` at the policy's rate, in the robot's body frame, times the speed scale.
//! The rules between them are `groupnav_deploy`'s, which the Python controller shares;
//! the safety rules are in [`core`]. `docs/deploy.md` is the user's page.

pub mod core;
pub mod dds;
pub mod msgs;
pub mod record;
pub mod sim;
