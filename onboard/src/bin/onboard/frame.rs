//! `onboard frame decode|encode`: debugging captured radio traffic.
//!
//! `decode` authenticates each frame with the fleet key and prints it as one
//! JSON object per line; `encode` is its inverse. A short-sequence frame
//! carries only 8 bits of its sequence number, so decoding one needs
//! context: either an earlier frame of the same sender on the command line
//! (a Hello, or any long-form frame), or `--seq-hint`.

use clap::Subcommand;
use protocol::frame::{self, Header, SeqForm};
use protocol::{FleetKey, MAX_BOATS, MAX_FRAME_LEN, Message, PROTOCOL_VERSION, Receiver};
use serde::{Deserialize, Serialize};

#[derive(Subcommand)]
pub enum FrameCommand {
    /// Decode frames (hex) in capture order; prints one JSON object per frame.
    Decode {
        /// The fleet key, 32 hex digits.
        #[arg(long)]
        key: String,
        /// Refuse frames of any other fleet id (default: accept the id the
        /// frame carries).
        #[arg(long)]
        fleet: Option<u8>,
        /// A full sequence number near the ones captured, to rebuild short
        /// sequence numbers of senders not heard in a long-form frame.
        #[arg(long)]
        seq_hint: Option<u32>,
        /// The frames, as hex, in the order they were received.
        #[arg(required = true)]
        frames: Vec<String>,
    },
    /// Encode a frame from its JSON form (as `decode` prints it); prints hex.
    Encode {
        /// The fleet key, 32 hex digits.
        #[arg(long)]
        key: String,
        /// `{"fleet":…,"sender":…,"seq":…,"message":{…}}`; `form` ("short" or
        /// "long") is optional.
        json: String,
    },
}

/// The JSON form of one frame.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrameJson {
    #[serde(default = "protocol_version")]
    version: u8,
    fleet: u8,
    sender: u8,
    seq: u32,
    /// Printed by `decode`; if given to `encode` it must match `seq`.
    #[serde(default)]
    epoch: Option<u16>,
    #[serde(default)]
    form: Option<Form>,
    /// Printed by `decode`; if given to `encode` it must match the result.
    #[serde(default)]
    length: Option<usize>,
    message: Message,
}

fn protocol_version() -> u8 {
    PROTOCOL_VERSION
}

#[derive(Serialize, Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum Form {
    Short,
    Long,
}

/// Why `onboard frame` refused its input (one line each).
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    #[error("--key is not hex: {0}")]
    KeyNotHex(hex::FromHexError),
    #[error("--key must be 16 bytes (32 hex digits), got {0}")]
    KeyLength(usize),
    /// Frames that did not open, each with its index and reason.
    #[error("{}", .0.join("; "))]
    Frames(Vec<String>),
    #[error("invalid frame JSON: {0}")]
    Json(serde_json::Error),
    #[error("\"epoch\": {given} disagrees with \"seq\": {seq} (epoch {epoch})")]
    Epoch { given: u16, seq: u32, epoch: u16 },
    #[error("\"length\": {given} but the frame is {sealed} bytes")]
    Length { given: usize, sealed: usize },
    #[error(transparent)]
    Seal(protocol::Error),
}

pub fn run(cmd: FrameCommand) -> Result<(), FrameError> {
    match cmd {
        FrameCommand::Decode {
            key,
            fleet,
            seq_hint,
            frames,
        } => decode(&parse_key(&key)?, fleet, seq_hint, &frames),
        FrameCommand::Encode { key, json } => {
            println!("{}", encode(&parse_key(&key)?, &json)?);
            Ok(())
        }
    }
}

fn parse_key(text: &str) -> Result<FleetKey, FrameError> {
    let bytes = hex::decode(text.trim()).map_err(FrameError::KeyNotHex)?;
    let key: [u8; 16] = bytes
        .try_into()
        .map_err(|b: Vec<u8>| FrameError::KeyLength(b.len()))?;
    Ok(FleetKey(key))
}

fn decode(
    key: &FleetKey,
    fleet: Option<u8>,
    seq_hint: Option<u32>,
    frames: &[String],
) -> Result<(), FrameError> {
    let mut receiver: Option<Receiver> = None;
    let mut failures = Vec::new();
    for (index, text) in frames.iter().enumerate() {
        let bytes = match hex::decode(text.trim()) {
            Ok(b) => b,
            Err(e) => {
                failures.push(format!("frame {}: not hex: {e}", index + 1));
                continue;
            }
        };
        let rx = receiver.get_or_insert_with(|| {
            // The fleet id is the frame's second byte; without --fleet we
            // take it from the first frame.
            let id = fleet.or_else(|| bytes.get(1).copied()).unwrap_or(0);
            let mut rx = Receiver::new(key.clone(), id, MAX_BOATS as u8);
            if let Some(hint) = seq_hint {
                for sender in 0..MAX_BOATS as u8 {
                    rx.prime(sender, hint);
                }
            }
            rx
        });
        match rx.open(&bytes) {
            Ok(opened) => {
                let json = FrameJson {
                    version: opened.header.version,
                    fleet: opened.header.fleet,
                    sender: opened.header.sender,
                    seq: opened.header.seq,
                    epoch: Some(opened.header.epoch()),
                    form: Some(match opened.header.form {
                        SeqForm::Short => Form::Short,
                        SeqForm::Long => Form::Long,
                    }),
                    length: Some(bytes.len()),
                    message: opened.message,
                };
                // Plain data: serialising it cannot fail.
                println!("{}", serde_json::to_string(&json).unwrap_or_default());
            }
            Err(e) => failures.push(format!("frame {}: {e}", index + 1)),
        }
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(FrameError::Frames(failures))
    }
}

fn encode(key: &FleetKey, json: &str) -> Result<String, FrameError> {
    let parsed: FrameJson = serde_json::from_str(json).map_err(FrameError::Json)?;
    let form = match parsed.form {
        Some(Form::Short) => SeqForm::Short,
        Some(Form::Long) => SeqForm::Long,
        None => frame::default_form(&parsed.message, parsed.seq),
    };
    let header = Header {
        version: parsed.version,
        fleet: parsed.fleet,
        sender: parsed.sender,
        seq: parsed.seq,
        form,
    };
    if let Some(epoch) = parsed.epoch
        && epoch != header.epoch()
    {
        return Err(FrameError::Epoch {
            given: epoch,
            seq: header.seq,
            epoch: header.epoch(),
        });
    }
    let mut out = [0u8; MAX_FRAME_LEN];
    let n = frame::seal(key, &header, &parsed.message, &mut out).map_err(FrameError::Seal)?;
    if let Some(length) = parsed.length
        && length != n
    {
        return Err(FrameError::Length {
            given: length,
            sealed: n,
        });
    }
    Ok(hex::encode(&out[..n]))
}
