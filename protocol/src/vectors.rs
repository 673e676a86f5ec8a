//! Byte-exact test vectors, one per message type: the values, the key and
//! the frames they seal to. A changed byte here is a wire-format change
//! (bump [`crate::PROTOCOL_VERSION`]). The fuzz harness is seeded with them.

use crate::PROTOCOL_VERSION;
use crate::frame::{Header, SeqForm};
use crate::message::{
    Cell, CellVisit, DIGEST_CELLS, Farewell, FarewellReason, Health, Hello, Message, Move,
    RadioHealth, Report, Trace, VisitDigest,
};
use crate::mic::FleetKey;

/// The key all vectors are sealed with: bytes 0x00..=0x0f.
pub const KEY: FleetKey = FleetKey([
    0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0a, 0x0b, 0x0c, 0x0d, 0x0e, 0x0f,
]);

/// The fleet id of all vectors.
pub const FLEET: u8 = 0x2a;

/// One test vector.
#[derive(Debug, Clone)]
pub struct Vector {
    pub name: &'static str,
    pub header: Header,
    pub message: Message,
    pub frame: &'static [u8],
}

fn header(sender: u8, seq: u32, form: SeqForm) -> Header {
    Header {
        version: PROTOCOL_VERSION,
        fleet: FLEET,
        sender,
        seq,
        form,
    }
}

/// A Report from boat 2 at (5, 6), short sequence form.
pub fn report() -> Vector {
    Vector {
        name: "report",
        header: header(2, 0x0001_0105, SeqForm::Short),
        message: Message::Report(Report {
            step: 37,
            cell: Cell { row: 5, col: 6 },
            battery: 27,
            trace: Trace {
                health: Health::Active,
                fallback: false,
                next: Move::E,
                history: [
                    Move::E,
                    Move::SE,
                    Move::S,
                    Move::Stay,
                    Move::N,
                    Move::NE,
                    Move::W,
                    Move::NW,
                ],
            },
            radio: RadioHealth::Degraded,
        }),
        frame: &REPORT_FRAME,
    }
}

/// A Farewell from boat 1 whose battery ends at (11, 8).
pub fn farewell() -> Vector {
    Vector {
        name: "farewell",
        header: header(1, 0x0003_0200, SeqForm::Short),
        message: Message::Farewell(Farewell {
            step: 200,
            cell: Cell { row: 11, col: 8 },
            reason: FarewellReason::BatteryEmpty,
        }),
        frame: &FAREWELL_FRAME,
    }
}

/// The first frame of boat 0's epoch 1: a Hello, long sequence form.
pub fn hello() -> Vector {
    Vector {
        name: "hello",
        header: header(0, 0x0001_0000, SeqForm::Long),
        message: Message::Hello(Hello {
            protocol_version: PROTOCOL_VERSION,
            fleet_id: FLEET,
            boot_epoch: 1,
            model_fingerprint: [0xde, 0xad, 0xbe, 0xef],
            map_fingerprint: [0xca, 0xfe, 0x14, 0x10],
        }),
        frame: &HELLO_FRAME,
    }
}

/// A full VisitDigest chunk from boat 3 (the largest frame we send).
pub fn visit_digest() -> Vector {
    let mut cells = heapless::Vec::<CellVisit, DIGEST_CELLS>::new();
    for i in 0..DIGEST_CELLS as u8 {
        let cell = if i == 5 {
            CellVisit {
                age: CellVisit::NEVER,
                visits: 0,
            }
        } else {
            CellVisit {
                age: i * 3,
                visits: i % 6,
            }
        };
        // Capacity is DIGEST_CELLS: this push cannot fail.
        let _ = cells.push(cell);
    }
    Vector {
        name: "visit_digest",
        header: header(3, 0x0002_0042, SeqForm::Short),
        message: Message::VisitDigest(VisitDigest {
            step: 99,
            first_water_cell: 300,
            cells,
        }),
        frame: &DIGEST_FRAME,
    }
}

/// All vectors.
pub fn all() -> [Vector; 4] {
    [report(), farewell(), hello(), visit_digest()]
}

#[rustfmt::skip]
const REPORT_FRAME: [u8; 17] = [
    0x22, 0x2a, 0x05, 0x00, 0x25, 0x05, 0x06, 0x1b, 0x01, 0xbd, 0xb4, 0x13,
    0x01, 0x0f, 0x87, 0xd2, 0xe6,
];
#[rustfmt::skip]
const FAREWELL_FRAME: [u8; 12] = [
    0x21, 0x2a, 0x00, 0x01, 0xc8, 0x0b, 0x08, 0x00, 0xc3, 0xdc, 0x82, 0x23,
];
#[rustfmt::skip]
const HELLO_FRAME: [u8; 22] = [
    0x28, 0x2a, 0x00, 0x01, 0x00, 0x00, 0x02, 0x02, 0x2a, 0x01, 0xde, 0xad,
    0xbe, 0xef, 0xca, 0xfe, 0x14, 0x10, 0x37, 0x2a, 0x01, 0x2c,
];
#[rustfmt::skip]
const DIGEST_FRAME: [u8; 44] = [
    0x23, 0x2a, 0x42, 0x03, 0x63, 0xac, 0x02, 0x10, 0x00, 0x00, 0x03, 0x01,
    0x06, 0x02, 0x09, 0x03, 0x0c, 0x04, 0xff, 0x00, 0x12, 0x00, 0x15, 0x01,
    0x18, 0x02, 0x1b, 0x03, 0x1e, 0x04, 0x21, 0x05, 0x24, 0x00, 0x27, 0x01,
    0x2a, 0x02, 0x2d, 0x03, 0xd1, 0x09, 0xa9, 0xd3,
];
