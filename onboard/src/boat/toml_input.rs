//! TOML input as the boat reads it: errors as one line that names the key
//! (`table.key: what (line N)`), and arrays of an exact length.

/// `e`, from parsing `text`, as one sentence naming the key it is about.
pub(crate) fn named(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().trim().replace('\n', " ");
    let Some(span) = e.span() else {
        return message;
    };
    let start = span.start.min(text.len());
    let line_no = text[..start].matches('\n').count() + 1;
    let lines: Vec<&str> = text.lines().collect();
    let line = lines.get(line_no - 1).map_or("", |l| l.trim());
    // The table the error is in: the line itself if it is a header, else
    // the last header above it.
    let table = lines[..line_no.min(lines.len())]
        .iter()
        .rev()
        .map(|l| l.trim())
        .find_map(header)
        .unwrap_or("");
    let in_table = |key: &str| {
        if table.is_empty() {
            key.to_string()
        } else {
            format!("{table}.{key}")
        }
    };
    if let Some(field) = message
        .strip_prefix("missing field `")
        .and_then(|rest| rest.split('`').next())
    {
        return format!("{}: missing (a required key)", in_table(field));
    }
    match line.split_once('=') {
        Some((key, _)) if header(line).is_none() && !key.trim().is_empty() => {
            format!("{}: {message} (line {line_no})", in_table(key.trim()))
        }
        // A check of the whole table that names one of its keys.
        _ if !table.is_empty() => match message.split_once(": ") {
            Some((key, rest)) if is_key(key) => {
                format!("{table}.{key}: {rest} (line {line_no})")
            }
            _ => format!("{table}: {message} (line {line_no})"),
        },
        _ => format!("{message} (line {line_no}: {line})"),
    }
}

fn is_key(word: &str) -> bool {
    !word.is_empty() && word.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
}

/// The name of a `[table]` header line.
fn header(line: &str) -> Option<&str> {
    let name = line.strip_prefix('[')?.strip_suffix(']')?;
    (!name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"_-.".contains(&b)))
    .then_some(name)
}

/// `[a, b]`, exactly two values: a longer or shorter array is refused,
/// never truncated.
pub(crate) fn exactly_two<'de, D, T>(d: D) -> Result<[T; 2], D::Error>
where
    D: serde::Deserializer<'de>,
    T: serde::Deserialize<'de>,
{
    let values: Vec<T> = serde::Deserialize::deserialize(d)?;
    let n = values.len();
    <[T; 2]>::try_from(values)
        .map_err(|_| serde::de::Error::custom(format!("expected 2 numbers, got {n}")))
}

/// `[[row, col], …]`, each entry exactly two values.
pub(crate) fn pairs<'de, D, T>(d: D) -> Result<Vec<[T; 2]>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: serde::Deserialize<'de>,
{
    let entries: Vec<Vec<T>> = serde::Deserialize::deserialize(d)?;
    entries
        .into_iter()
        .enumerate()
        .map(|(i, values)| {
            let n = values.len();
            <[T; 2]>::try_from(values).map_err(|_| {
                serde::de::Error::custom(format!("entry {i}: expected [row, col], got {n} numbers"))
            })
        })
        .collect()
}
