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

/// Edit distance counting an insertion, a deletion, a substitution or a swap of two adjacent
/// characters as one edit (optimal string alignment), case-insensitive (so `ts` suggests `Ts`
/// and `relya` suggests `relay`).
fn distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.to_lowercase().chars().collect();
    let b: Vec<char> = b.to_lowercase().chars().collect();
    // d[i][j]: distance between a[..i] and b[..j]; two rows back are kept for swaps.
    let mut before: Vec<usize> = Vec::new();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            let mut d = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d = d.min(before[j - 2] + 1);
            }
            cur[j] = d;
        }
        before = std::mem::replace(&mut prev, cur);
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
        assert_eq!(did_you_mean("relya", ["region", "relay"]), Some("relay"));
        assert_eq!(did_you_mean("spce", ["spec", "param"]), Some("spec"));
        assert_eq!(distance("abc", "abc"), 0);
        assert_eq!(distance("", "abc"), 3);
        assert_eq!(distance("kitten", "sitting"), 3);
    }
}
