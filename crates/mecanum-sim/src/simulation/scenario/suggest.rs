//! "Did you mean ...?" for misspelt keys and names.

/// Adds "did you mean `x`?" to serde's "unknown field/variant `y`, expected
/// one of ..." messages when one of the allowed names is within two edits
/// (three for names of six letters or more), or the same letters spelt
/// differently (`wheelspace` for `wheel-space`).
pub fn with_suggestion(message: &str) -> String {
    let Some(rest) = message
        .strip_prefix("unknown field `")
        .or_else(|| message.strip_prefix("unknown variant `"))
    else {
        return message.to_string();
    };
    let Some((given, allowed)) = rest.split_once('`') else {
        return message.to_string();
    };
    let candidates: Vec<&str> = allowed.split('`').skip(1).step_by(2).collect();
    let squash = |s: &str| -> String {
        s.chars()
            .filter(|c| c.is_alphanumeric())
            .flat_map(char::to_lowercase)
            .collect()
    };
    let best = candidates
        .iter()
        .map(|c| {
            let d = if squash(c) == squash(given) {
                0
            } else {
                edit_distance(&given.to_lowercase(), &c.to_lowercase())
            };
            (d, *c)
        })
        .min_by_key(|(d, _)| *d);
    match best {
        Some((d, c)) if d <= 2 || (d <= 3 && given.chars().count() >= 6) => {
            format!("{message}; did you mean `{c}`?")
        }
        _ => message.to_string(),
    }
}

/// Levenshtein distance.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut previous = row[0];
        row[0] = i + 1;
        for j in 0..b.len() {
            let substitution = previous + usize::from(ca != b[j]);
            previous = row[j + 1];
            row[j + 1] = substitution.min(row[j] + 1).min(row[j + 1] + 1);
        }
    }
    row[b.len()]
}
