//! Plain-text layout for terminals: columns aligned on character counts (task names and
//! arrows are not ASCII), two spaces between columns, no trailing blanks.

/// A header line and one line per row, each ending in a newline. Columns in `right` are
/// right-aligned, the others left-aligned; a row shorter than the header leaves its last
/// columns empty.
pub fn aligned_table<S: AsRef<str>>(header: &[&str], rows: &[Vec<S>], right: &[usize]) -> String {
    let mut width: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for row in rows {
        for (k, cell) in row.iter().enumerate().take(width.len()) {
            width[k] = width[k].max(cell.as_ref().chars().count());
        }
    }
    let line = |cells: &mut dyn Iterator<Item = &str>| {
        let mut l = String::new();
        for (k, cell) in cells.enumerate() {
            if k > 0 {
                l.push_str("  ");
            }
            let pad = " ".repeat(width[k].saturating_sub(cell.chars().count()));
            if right.contains(&k) {
                l.push_str(&pad);
                l.push_str(cell);
            } else {
                l.push_str(cell);
                l.push_str(&pad);
            }
        }
        let mut l = l.trim_end().to_string();
        l.push('\n');
        l
    };
    let mut out = line(&mut header.iter().copied());
    for row in rows {
        out.push_str(&line(&mut row.iter().map(AsRef::as_ref).take(width.len())));
    }
    out
}

/// `1h 02m`, `3m 12s`, `45.2s`.
pub fn duration(seconds: f64) -> String {
    let s = seconds.max(0.0);
    if s < 60.0 {
        format!("{s:.1}s")
    } else if s < 3600.0 {
        format!("{}m {:02}s", (s / 60.0) as u64, (s % 60.0) as u64)
    } else {
        format!(
            "{}h {:02}m",
            (s / 3600.0) as u64,
            ((s % 3600.0) / 60.0) as u64
        )
    }
}

/// A word for a shell command line: quoted only when it needs to be.
pub fn shell_word(s: &str) -> String {
    shlex::try_quote(s).map_or_else(|_| s.to_string(), |q| q.into_owned())
}

/// `+0.23`, `−0.10` (a minus sign, not a hyphen; no sign on a value that rounds to zero
/// but `+`).
pub fn signed(x: f64, decimals: usize) -> String {
    let text = format!("{:.*}", decimals, x.abs());
    let zero = text.chars().all(|c| c == '0' || c == '.');
    if x < 0.0 && !zero {
        format!("−{text}")
    } else {
        format!("+{text}")
    }
}

/// A name made safe as a file name: ASCII letters, digits, `-` and `_` kept, anything
/// else `_`.
pub fn file_stem(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{aligned_table, duration};

    #[test]
    fn durations_read_well() {
        assert_eq!(duration(45.24), "45.2s");
        assert_eq!(duration(192.0), "3m 12s");
        assert_eq!(duration(3725.0), "1h 02m");
    }

    #[test]
    fn columns_align_on_characters_not_bytes() {
        let rows = vec![
            vec!["1".to_string(), "grasp → stack".into(), "60".into()],
            vec!["10".to_string(), "a".into(), "1200".into()],
        ];
        let t = aligned_table(&["#", "chain", "episodes"], &rows, &[0, 2]);
        assert_eq!(
            t,
            " #  chain          episodes\n 1  grasp → stack        60\n10  a                  1200\n"
        );
    }
}
