//! Checks on recorded bags shared by the MCAP end-to-end tests (included with `#[path]`).

use rosi_bag::Bag;
use rosi_bag::recorder::RecordSummary;
use std::path::Path;

/// Nothing lost: the recorder saw no gap on any topic, and each topic it heard has as many
/// messages in the bag at `path` as its publisher sent.
pub fn assert_nothing_lost(summary: &RecordSummary, path: &Path) {
    assert_eq!(summary.lost(), 0, "{summary}");
    let info = Bag::open(path).unwrap().info().unwrap();
    for t in summary.topics.iter().filter(|t| t.published > 0) {
        assert_eq!(t.recorded, t.published, "{}", t.topic);
        assert_eq!(
            info.topic(t.topic).unwrap().count,
            t.published,
            "{}",
            t.topic
        );
    }
}
