//! Prints the time on air of every frame type at SF7/SF9/SF12, 125 kHz,
//! CR 4/5 (the table in `docs/wire-format.md`).
use protocol::frame::{LONG_HEADER_LEN, SHORT_HEADER_LEN};
use protocol::lora::LoraParams;
use protocol::{Farewell, Hello, MIC_LEN, Report, VisitDigest};

fn main() {
    let rows = [
        (
            "Report (short seq)",
            SHORT_HEADER_LEN + 1 + Report::MAX_SIZE + MIC_LEN,
        ),
        (
            "Report (long seq)",
            LONG_HEADER_LEN + 1 + Report::MAX_SIZE + MIC_LEN,
        ),
        (
            "Farewell (short seq)",
            SHORT_HEADER_LEN + 1 + Farewell::MAX_SIZE + MIC_LEN,
        ),
        (
            "Hello (long seq, max)",
            LONG_HEADER_LEN + 1 + Hello::MAX_SIZE + MIC_LEN,
        ),
        (
            "VisitDigest (short seq, max)",
            SHORT_HEADER_LEN + 1 + VisitDigest::MAX_SIZE + MIC_LEN,
        ),
        ("any frame (limit)", protocol::MAX_FRAME_LEN),
    ];
    println!("| frame | bytes | SF7 (ms) | SF9 (ms) | SF12 (ms) |");
    println!("| --- | ---: | ---: | ---: | ---: |");
    for (name, len) in rows {
        let ms = |sf| LoraParams::eu868(sf).airtime(len).as_secs_f64() * 1e3;
        println!(
            "| {name} | {len} | {:.1} | {:.1} | {:.1} |",
            ms(7),
            ms(9),
            ms(12)
        );
    }
}
