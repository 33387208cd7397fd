//! The Foxglove layouts of launch-scripts/foxglove/ (one per model) can only show what the graph
//! publishes: every plotted message path names a topic of the contract for that model and a
//! field of that topic's `.msg`, every panel is placed in the layout tree, and each layout plots
//! its model's state.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use fracsim_msgs::{Message, RosMessage, MEASURED_STATE_TOPICS};
use fracsim_scenario::graph::state_topic;
use fracsim_scenario::ModelKind;
use serde_json::Value;

const MODELS: &[ModelKind] = ModelKind::ALL;

fn layouts_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../launch-scripts/foxglove")
}

macro_rules! definitions {
    ($($t:ty),*) => {
        /// Topic → the field names of its message (`.msg` lines `type name`).
        fn fields_by_topic() -> BTreeMap<&'static str, BTreeSet<String>> {
            let mut map = BTreeMap::new();
            $(
                let fields: BTreeSet<String> = <$t as RosMessage>::MSG_DEFINITION
                    .lines()
                    .map(str::trim)
                    .filter(|l| !l.is_empty() && !l.starts_with('#') && !l.contains('='))
                    .filter_map(|l| l.split_whitespace().nth(1).map(str::to_string))
                    .collect();
                map.insert(<$t as Message>::TOPIC, fields);
            )*
            for (state, measured) in MEASURED_STATE_TOPICS {
                let same = map[state].clone();
                map.insert(measured, same);
            }
            map
        }
    };
}
fracsim_msgs::for_each_message_type!(definitions);

/// Panel ids placed in a mosaic tree (a panel id string, or a split with first/second).
fn placed(tree: &Value, into: &mut BTreeSet<String>) {
    match tree {
        Value::String(id) => {
            into.insert(id.clone());
        }
        Value::Object(split) => {
            placed(&split["first"], into);
            placed(&split["second"], into);
        }
        other => panic!("not a layout tree: {other}"),
    }
}

/// Whether `topic` can be in a graph of `model`: its own topics, or the shared ones.
fn of_model(topic: &str, model: ModelKind) -> bool {
    let own = format!("/fracsim/{}/", model.name());
    topic.starts_with(&own) || !topic.trim_start_matches("/fracsim/").contains('/')
}

#[test]
fn every_models_layout_plots_only_fields_its_graph_publishes() {
    let fields = fields_by_topic();
    for &model in MODELS {
        let path = layouts_dir().join(format!("{}.json", model.name()));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let layout: Value = serde_json::from_str(&text).unwrap();
        let panels = layout["configById"].as_object().unwrap();
        let mut tree = BTreeSet::new();
        placed(&layout["layout"], &mut tree);
        assert_eq!(
            tree,
            panels.keys().cloned().collect(),
            "{}: panels not placed or missing",
            path.display()
        );
        let mut plotted_topics = BTreeSet::new();
        for (id, config) in panels {
            let paths: Vec<&str> = if id.starts_with("Plot!") {
                config["paths"].as_array().unwrap().iter().map(|p| p["value"].as_str().unwrap()).collect()
            } else {
                assert!(id.starts_with("RawMessages!"), "{}: panel {id}", path.display());
                vec![config["topicPath"].as_str().unwrap()]
            };
            for p in paths {
                let (topic, field) = p.split_once('.').map_or((p, None), |(t, f)| (t, Some(f)));
                let known =
                    fields.get(topic).unwrap_or_else(|| panic!("{}: {p}: no topic {topic}", path.display()));
                assert!(
                    of_model(topic, model),
                    "{}: {p}: not a topic of a {} graph",
                    path.display(),
                    model.name()
                );
                if let Some(f) = field {
                    assert!(
                        known.contains(f),
                        "{}: {p}: {topic} has no field {f} ({known:?})",
                        path.display()
                    );
                }
                plotted_topics.insert(topic);
            }
        }
        assert!(plotted_topics.contains(state_topic(model)), "{}: the state is not plotted", path.display());
    }
}
