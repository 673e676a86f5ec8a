//! The shore side's typed errors. Each prints as one line naming the file
//! or flag, what was found and what was expected.

use std::path::PathBuf;

/// Why a shore command could not do its work.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ShoreError {
    /// A flag's value refused (`what` says what was given and expected).
    #[error("{key}: {what}")]
    Arg { key: &'static str, what: String },
    /// A file's content refused (a lake outline, or one the boat cannot
    /// hold; sample points); `file` is named once known.
    #[error("{}{what}", file.as_ref().map(|f| format!("{}: ", f.display())).unwrap_or_default())]
    Content { file: Option<PathBuf>, what: String },
    /// An event log refused for a review (a boat's, or one that does not
    /// belong with the others).
    #[error("{}: {what}", file.display())]
    Log { file: PathBuf, what: String },
    /// An event log that cannot be read.
    #[error(transparent)]
    EventLog(#[from] onboard::boat::event_log::ReadError),
    /// A picture could not be drawn at `path` (a file, or the folder of
    /// a mission's pictures).
    #[error("{}: {what}", path.display())]
    Picture { path: PathBuf, what: String },
    /// A review needs at least one event log.
    #[error("no event logs given")]
    NoLogs,
    /// A file or folder could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The sample database failed.
    #[error("{}: {source}", path.display())]
    Db {
        path: PathBuf,
        source: rusqlite::Error,
    },
    /// A map folder refused (on reading it, or on reading back one the
    /// import wrote).
    #[error(transparent)]
    Map(#[from] onboard::boat::map_file::MapFileError),
    /// A result could not be written as JSON.
    #[error("{what}: {source}")]
    Json {
        what: &'static str,
        source: serde_json::Error,
    },
}

impl ShoreError {
    /// `source` while reading or writing `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> ShoreError {
        let path = path.into();
        move |source| ShoreError::Io { path, source }
    }

    /// A file's content refused, the file not yet known.
    pub fn content(what: impl Into<String>) -> ShoreError {
        ShoreError::Content {
            file: None,
            what: what.into(),
        }
    }

    /// The same error, naming `file` when it did not yet.
    pub fn in_file(self, file: &std::path::Path) -> ShoreError {
        match self {
            ShoreError::Content { file: None, what } => ShoreError::Content {
                file: Some(file.to_path_buf()),
                what,
            },
            other => other,
        }
    }
}
