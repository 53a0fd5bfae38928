//! "Did you mean" hints by edit distance.

/// The candidate closest to `name` by edit distance, if it is close enough to be a likely typo
/// (distance at most a third of the name's length, and at least 1). Ties go to the first
/// candidate in the given order.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let limit = (name.chars().count() / 3).max(1);
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = distance(name, c);
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

/// Levenshtein distance, case-insensitive (so `ts` suggests `Ts`).
fn distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.to_lowercase().chars().collect();
    let b: Vec<char> = b.to_lowercase().chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur.push(sub.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_close_names_only() {
        assert_eq!(did_you_mean("Tss", ["Ts", "N", "eta"]), Some("Ts"));
        assert_eq!(did_you_mean("ts", ["Ts", "N"]), Some("Ts"));
        assert_eq!(did_you_mean("zzzz", ["Ts", "N", "eta"]), None);
        assert_eq!(did_you_mean("G3", ["G1", "D"]), Some("G1"));
    }
}
