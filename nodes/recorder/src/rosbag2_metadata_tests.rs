use super::*;

fn topic(name: &str, count: u64) -> TopicInformation {
    let topic_metadata = TopicMetadata {
        name: name.into(),
        type_name: "fracsim_msgs/msg/MsdState".into(),
        serialization_format: "cdr".into(),
        offered_qos_profiles: vec![QosProfile::offered(TopicQos { delivery: Delivery::Reliable, depth: 64 })],
        type_description_hash: "RIHS01_00".into(),
    };
    TopicInformation { topic_metadata, message_count: count }
}

fn file(name: &str, start_ns: u64, duration_ns: u64, counts: [u64; 2]) -> BagMetadata {
    BagMetadata {
        relative_file_path: name.into(),
        starting_time_ns: start_ns,
        duration_ns,
        topics: vec![topic("/a", counts[0]), topic("/b", counts[1])],
    }
}

#[test]
fn the_record_is_rosbag2_v9_with_qos_as_a_sequence_of_mappings() {
    let m = file("run.mcap", 1_700_000_000_123_456_789, 2_500_000_000, [3, 4]);
    let y = m.to_yaml();
    assert!(
        y.starts_with("version: 9\nstorage_identifier: mcap\nduration:\n  nanoseconds: 2500000000\n"),
        "{y}"
    );
    // rosbag2 ≥ 9 reads this node as std::vector<rclcpp::QoS>: a sequence, not a string.
    assert!(y.contains("  offered_qos_profiles:\n    - history: keep_last\n      depth: 64\n      reliability: reliable\n"), "{y}");
    assert!(y.contains("deadline:\n        sec: 9223372036\n        nsec: 854775807\n"), "{y}");
    assert!(y.ends_with("ros_distro: jazzy\n"), "{y}");
    let back: BagInformation = yaml_serde::from_str(&y).unwrap();
    assert_eq!(back, m.information(), "what we write reads back as the same typed document");
    assert_eq!((back.message_count, back.files[0].message_count), (7, 7));
    assert_eq!(back.relative_file_paths, ["run.mcap"]);
}

#[test]
fn a_bag_of_rotated_files_sums_per_topic_and_spans_them_all() {
    let files = [file("r_0.mcap", 1_000, 500, [3, 4]), file("r_1.mcap", 1_600, 400, [5, 0])];
    let bag = bag_of(&files);
    assert_eq!(bag.message_count, 12);
    let counts: Vec<u64> = bag.topics_with_message_count.iter().map(|t| t.message_count).collect();
    assert_eq!(counts, [8, 4]);
    assert_eq!((bag.starting_time.nanoseconds_since_epoch, bag.duration.nanoseconds), (1_000, 1_000));
    assert_eq!(bag.relative_file_paths, ["r_0.mcap", "r_1.mcap"]);
    assert_eq!(bag.files[1].message_count, 5);
    let text = metadata_file_yaml(&files);
    assert!(text.starts_with("rosbag2_bagfile_information:\n  version: 9\n"), "{text}");
    let back: MetadataFile = yaml_serde::from_str(&text).unwrap();
    assert_eq!(back.rosbag2_bagfile_information, bag);
}

#[test]
fn channel_qos_text_round_trips_and_an_empty_bag_is_valid() {
    let profiles = [QosProfile::offered(TopicQos { delivery: Delivery::BestEffort, depth: 0 })];
    let text = qos_profiles_yaml(&profiles);
    assert!(text.starts_with("- history: keep_last\n  depth: 1\n  reliability: best_effort\n"), "{text}");
    assert_eq!(parse_qos_profiles(&text).unwrap(), profiles);
    assert!(
        parse_qos_profiles("- history: 1\n  depth: 5\n").is_err(),
        "the version 8 integer form is not ours"
    );
    let empty =
        BagMetadata { relative_file_path: "x".into(), starting_time_ns: 0, duration_ns: 0, topics: vec![] };
    let back: BagInformation = yaml_serde::from_str(&empty.to_yaml()).unwrap();
    assert_eq!((back.message_count, back.topics_with_message_count.len()), (0, 0));
}
