//! `--record FILE.mcap`: every message the node takes in and every command it sends, as
//! ROS 2 messages in CDR with their `ros2msg` schemas (rosbag2's MCAP layout), so
//! `ros2 bag`, Foxglove and the `mcap` tools read it. Messages are written as they come
//! (no chunks) and flushed each tick, so a node that is killed leaves every message up to
//! its last tick in the file; a clean shutdown adds the summary.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use anyhow::{Context as _, Result};
use mcap::records::MessageHeader;
use serde::Serialize;

use crate::msgs::{RosType, to_cdr};

/// An open recording.
pub struct Recorder {
    writer: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<String, u16>,
    sequence: u32,
}

impl Recorder {
    /// Creates (or replaces) `path`.
    pub fn create(path: &Path) -> Result<Self> {
        let file = File::create(path)
            .with_context(|| format!("creating the recording {}", path.display()))?;
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("groupnav-ros ", env!("CARGO_PKG_VERSION")))
            .use_chunks(false)
            .compression(None)
            .create(BufWriter::new(file))
            .with_context(|| format!("starting the recording {}", path.display()))?;
        Ok(Self {
            writer,
            channels: BTreeMap::new(),
            sequence: 0,
        })
    }

    /// Records `msg` on ROS topic `topic` at `time_ns` (nanoseconds since the Unix epoch).
    pub fn record<M: RosType + Serialize>(
        &mut self,
        topic: &str,
        time_ns: u64,
        msg: &M,
    ) -> Result<()> {
        let channel = match self.channels.get(topic) {
            Some(&c) => c,
            None => {
                let name = format!("{}/msg/{}", M::TYPE.0, M::TYPE.1);
                let schema =
                    self.writer
                        .add_schema(&name, "ros2msg", M::definition().as_bytes())?;
                let c = self
                    .writer
                    .add_channel(schema, topic, "cdr", &BTreeMap::new())?;
                self.channels.insert(topic.to_owned(), c);
                c
            }
        };
        self.sequence += 1;
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.writer.write_to_known_channel(&header, &to_cdr(msg))?;
        Ok(())
    }

    /// Pushes what was recorded to the file.
    pub fn flush(&mut self) -> Result<()> {
        self.writer.flush()?;
        Ok(())
    }

    /// Writes the summary and closes the file.
    pub fn finish(mut self) -> Result<()> {
        self.writer.finish()?;
        Ok(())
    }
}

/// The wall clock in nanoseconds since the Unix epoch (0 before it): a recording's log
/// time, as rosbag2 stamps it (no result depends on it; the node's rules run on its own
/// monotonic clock and the messages' stamps).
#[allow(clippy::disallowed_methods)]
pub fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::{PoseStamped, Twist};

    #[test]
    fn a_recording_reads_back_in_order_with_its_schemas() {
        let dir = std::env::temp_dir().join(format!("groupnav-ros-rec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("run.mcap");
        let mut rec = Recorder::create(&path).unwrap();
        let mut twist = Twist::default();
        for k in 0..3 {
            twist.linear.x = k as f64;
            rec.record("/cmd_vel", 1_000 + k, &twist).unwrap();
            rec.record("/robot_pose", 1_000 + k, &PoseStamped::default())
                .unwrap();
        }
        rec.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let messages: Vec<_> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| m.unwrap())
            .collect();
        assert_eq!(messages.len(), 6);
        let first = &messages[0];
        assert_eq!(first.channel.topic, "/cmd_vel");
        assert_eq!(first.channel.message_encoding, "cdr");
        let schema = first.channel.schema.as_ref().unwrap();
        assert_eq!(schema.name, "geometry_msgs/msg/Twist");
        assert_eq!(schema.encoding, "ros2msg");
        assert!(String::from_utf8_lossy(&schema.data).contains("MSG: geometry_msgs/Vector3"));
        assert_eq!(&first.data[..4], &[0, 1, 0, 0]);
        assert_eq!(messages[4].data[4..12], 2f64.to_le_bytes());
        std::fs::remove_dir_all(&dir).ok();
    }
}
