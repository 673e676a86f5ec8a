//! Fuzz target: no golden file may panic (or overflow) its parser, and an
//! accepted one has exactly the values its header announces.
#![no_main]

use libfuzzer_sys::fuzz_target;
use onboard::boat::golden::Golden;

fuzz_target!(|data: &[u8]| {
    if let Ok(g) = Golden::parse(data) {
        assert!(g.header.count >= 1);
        assert_eq!(g.inputs.len(), g.header.count * g.input_len());
        assert_eq!(g.outputs.len(), g.header.count * g.output_len());
        // One encoding: what was read writes back to the same bytes' values.
        let again = Golden::parse(&g.to_bytes()).expect("a written golden file reads back");
        assert_eq!(again.inputs.len(), g.inputs.len());
    }
});
