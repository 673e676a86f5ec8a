//! A figure the code defines and the documents quote is tested here: every
//! place docs/ names the map capacity (`MAX_CELLS`, "the N-cell
//! capacity", "the boat's N") says the code's number, and the fleet size
//! limit (`MAX_BOATS`) likewise.

use onboard::no_heap::capacity::{MAX_BOATS, MAX_CELLS};

fn docs() -> Vec<(String, String)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "md") {
            let text = std::fs::read_to_string(&path).unwrap();
            out.push((path.display().to_string(), text));
        }
    }
    assert!(out.len() >= 10, "{out:?}");
    out
}

/// The number right before `marker` in `line`, if any.
fn number_before(line: &str, marker: &str) -> Vec<u64> {
    line.match_indices(marker)
        .filter_map(|(i, _)| {
            let head = line[..i].trim_end_matches([' ', '-']);
            let digits: String = head
                .chars()
                .rev()
                .take_while(|c| c.is_ascii_digit())
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect();
            digits.parse().ok()
        })
        .collect()
}

#[test]
fn the_documents_quote_the_codes_capacity() {
    let mut quoted = 0;
    for (path, text) in docs() {
        for line in text.lines() {
            for n in
                number_before(line, "cell capacity")
                    .into_iter()
                    .chain(number_before(line, "cells (`MAX_CELLS`"))
                    .chain(line.split("`MAX_CELLS` = ").skip(1).filter_map(|t| {
                        t.split(|c: char| !c.is_ascii_digit()).next()?.parse().ok()
                    }))
            {
                assert_eq!(n, MAX_CELLS as u64, "{path}: {line}");
                quoted += 1;
            }
            for n in number_before(line, "boats (`MAX_BOATS`)") {
                assert_eq!(n, MAX_BOATS as u64, "{path}: {line}");
            }
        }
    }
    assert!(quoted >= 3, "the capacity is quoted {quoted} times");
}
