//! The text log of `onboard run`: `env_logger` on stderr, in the form
//! journald reads under systemd.

use std::io::Write as _;

use log::Level;

/// The logger of `onboard run`: `RUST_LOG` filters (default `info`). On a
/// terminal or a file each line is `TIME LEVEL text`; when stderr is the
/// journal (systemd sets `JOURNAL_STREAM`), `<priority>text`: journald
/// reads the priority and adds the time itself.
pub fn init() {
    let journal = std::env::var_os("JOURNAL_STREAM").is_some();
    let mut builder =
        env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("info"));
    if journal {
        builder.format(|buf, r| {
            let priority = match r.level() {
                Level::Error => 3,
                Level::Warn => 4,
                Level::Info => 6,
                Level::Debug | Level::Trace => 7,
            };
            writeln!(buf, "<{priority}>{}", r.args())
        });
    } else {
        builder.format(|buf, r| {
            writeln!(
                buf,
                "{} {:<5} {}",
                buf.timestamp_millis(),
                r.level(),
                r.args()
            )
        });
    }
    // Only fails if a logger is already set (it is not).
    let _ = builder.try_init();
}
