//! The text readers at the boundary, the Carmen log and the relations file, on lines with one
//! field replaced by anything and perhaps cut short after it: they never panic, and an error
//! names the line that was changed (the others are valid).

#![allow(clippy::panic)]

use proptest::prelude::*;
use rosi_odom::OdomError;
use rosi_odom::clf::parse_clf;
use rosi_odom::relations::parse_relations;

/// A valid log: a comment, a parameter, odometry and scans of both kinds.
const LOG: [&str; 6] = [
    "# a comment",
    "PARAM robot_use_laser on nohost 0",
    "ODOM 1.0 2.0 0.5 0.1 0.0 0.0 70.1 nohost 0.0",
    "FLASER 4 1.0 2.0 3.0 4.0 0 0 0 1.0 2.0 0.5 70.2 nohost 0.1",
    "FLASER 2 1.5 2.5 0 0 0 1.1 2.0 0.5 70.3 nohost 0.2",
    "ROBOTLASER1 0 -0.5 0.5 0.25 81.9 0.01 0 3 1.5 2.5 3.5 2 7 8 1.1 2.0 0.5 1.0 2.0 0.5 0.3 0.0 \
     0.2 0.1 0.0 70.4 nohost 0.3",
];

/// A valid relations file.
const RELATIONS: [&str; 3] = [
    "# t1 t2 x y z roll pitch yaw",
    "1.0 2.0 0.1 0.0 0.0 0.0 0.0 0.1",
    "2.0 3.0 0.1 0.0 0.0 0.0 0.0 0.1",
];

/// A field: numbers of every size and sign, integers past `usize::MAX`, words, or any
/// characters but the separators.
fn field() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| v.to_string()),
        any::<u64>().prop_map(|v| v.to_string()),
        any::<i64>().prop_map(|v| v.to_string()),
        (0u64..64).prop_map(|k| (u64::MAX - k).to_string()),
        Just("18446744073709551616".to_owned()),
        prop::sample::select(vec![
            "nan",
            "inf",
            "-inf",
            "1e999",
            "FLASER",
            "ROBOTLASER1",
            "ODOM",
            "",
            "-"
        ])
        .prop_map(str::to_owned),
        "[^ \t\r\n]{0,12}",
    ]
}

/// `lines` with field `which` of line `line` (indices wrap) replaced by `value`, and the line
/// cut to its first `keep` fields (wrapping; never before the replaced one); the changed
/// line's 1-based number.
fn replaced(
    lines: &[&str],
    line: usize,
    which: usize,
    value: &str,
    keep: usize,
) -> (String, usize) {
    let line = line % lines.len();
    let text = lines
        .iter()
        .enumerate()
        .map(|(i, l)| {
            if i != line {
                return (*l).to_owned();
            }
            let mut fields: Vec<&str> = l.split_ascii_whitespace().collect();
            let k = which % fields.len();
            fields[k] = value;
            fields.truncate((k + 1).max(keep % (fields.len() + 1)));
            fields.join(" ")
        })
        .collect::<Vec<_>>()
        .join("\n");
    (text, line + 1)
}

/// The line an error names; every error of these readers is a parse error.
fn error_line(e: OdomError) -> usize {
    match e {
        OdomError::Parse { line, .. } => line,
        other => panic!("not a parse error: {other}"),
    }
}

/// A reader: its error on a text, if any.
type Reader = fn(&str) -> Option<OdomError>;

/// Each reader with its valid text: the log's, the relations'.
const READERS: [(&[&str], Reader); 2] = [
    (&LOG, |text| parse_clf(text.as_bytes()).err()),
    (&RELATIONS, |text| parse_relations(text.as_bytes()).err()),
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 4096, ..ProptestConfig::default() })]

    #[test]
    fn a_text_with_one_field_changed_parses_or_names_its_line(
        reader in 0..READERS.len(),
        line in any::<usize>(),
        which in any::<usize>(),
        value in field(),
        keep in any::<usize>(),
    ) {
        let (lines, parse) = READERS[reader];
        let (text, changed) = replaced(lines, line, which, &value, keep);
        if let Some(e) = parse(&text) {
            prop_assert_eq!(error_line(e), changed, "{}", text);
        }
    }
}

/// The properties can fail: the valid texts parse, and a changed count is caught, on a whole
/// line and on the count alone.
#[test]
fn the_valid_texts_parse_and_a_bad_count_is_named() {
    let log = parse_clf(LOG.join("\n").as_bytes()).expect("a valid log");
    assert_eq!((log.scans.len(), log.odometry.len()), (3, 1));
    assert_eq!(
        parse_relations(RELATIONS.join("\n").as_bytes())
            .map(|r| r.len())
            .ok(),
        Some(2)
    );
    // The beam counts of both scans (FLASER's first field, ROBOTLASER1's eighth).
    for (line, which) in [(3, 1), (5, 8)] {
        for keep in [0, 2] {
            let (text, changed) = replaced(&LOG, line, which, &(usize::MAX - 8).to_string(), keep);
            assert_eq!(
                parse_clf(text.as_bytes()).map_err(error_line).err(),
                Some(changed)
            );
        }
    }
}
