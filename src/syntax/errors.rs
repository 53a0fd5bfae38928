//! Syntax errors: pest failures turned into [`Diagnostic`]s with a specific code where the defect
//! can be recognised (unterminated comment, unbalanced delimiter, missing `;`, keyword used as a
//! name, invalid character), and a generic "unexpected …" otherwise.

use pest::error::{Error, ErrorVariant, InputLocation};

use super::parser::Rule;
use crate::diag::{Diagnostic, Span, codes};

/// Words reserved by the grammar (they cannot name anything).
pub const KEYWORDS: &[&str] = &[
    "const",
    "param",
    "relay",
    "model",
    "explorer",
    "signal",
    "region",
    "let",
    "spec",
    "true",
    "false",
    "service",
    "service_paper",
    "in",
    "est",
    "pos",
    "dist",
    "box",
    "ball",
    "poly",
    "F",
    "G",
    "U",
    "X",
    "O",
    "H",
    "Y",
    "S",
];

const PUNCTUATION: &str = "_+-*/()[]{},;.=<>!&|";

/// The errors that concern the whole file (an unterminated comment, unbalanced delimiters):
/// when one is found, it is the only syntax error reported, since no declaration boundary can
/// be trusted.
pub fn whole_file(src: &str) -> Option<Diagnostic> {
    unterminated_comment(src).or_else(|| delimiters(src))
}

/// The byte offset at which pest failed.
pub fn position(src: &str, e: &Error<Rule>) -> usize {
    let pos = match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    pos.min(src.len())
}

/// Converts a pest failure on `src` into one diagnostic.
pub fn from_pest(src: &str, e: &Error<Rule>) -> Diagnostic {
    let pos = position(src, e);
    let start = decl_start(src, pos);
    if let Some(d) = foreign(src, start, pos) {
        return d;
    }
    let rest = &src[pos..];
    let Some(c) = rest.chars().next() else {
        return unexpected(src, pos, e);
    };
    if !(c.is_ascii_alphanumeric() || c.is_whitespace() || PUNCTUATION.contains(c)) {
        return Diagnostic::error(
            codes::E0107_INVALID_CHAR,
            format!("invalid character `{}`", c.escape_debug()),
        )
        .with_label(
            Span::new(pos, pos + c.len_utf8()),
            "not part of the language",
        )
        .with_help("names use letters, digits and `_`; see docs/language.md for the operators");
    }
    let word = word_at(rest);
    let positives = positives(e);
    if KEYWORDS.contains(&word) && positives.contains(&Rule::ident) {
        return Diagnostic::error(
            codes::E0106_KEYWORD_AS_NAME,
            format!("`{word}` is a keyword and cannot be used as a name"),
        )
        .with_label(Span::new(pos, pos + word.len()), "reserved word")
        .with_help(format!("choose another name, e.g. `{word}_1`"));
    }
    if let Some(d) = keyword_typo(src, pos, &positives) {
        return d;
    }
    if positives.contains(&Rule::semi) {
        let end = src[..pos].trim_end().len();
        return Diagnostic::error(codes::E0103_MISSING_SEMI, "expected `;`")
            .with_label(Span::new(end, end), "add `;` here")
            .with_help("every declaration ends with `;`");
    }
    unexpected(src, pos, e)
}

/// The words that begin a declaration.
const DECL_WORDS: &[&str] = &[
    "const",
    "param",
    "relay",
    "model",
    "explorer",
    "signal",
    "region",
    "goal",
    "service",
    "let",
    "spec",
    "objective",
    "require",
];

/// The keywords of block items that take a list of names.
const ITEM_WORDS: &[&str] = &["states", "inputs", "outputs", "bounds"];

/// The region shapes.
const SHAPE_WORDS: &[&str] = &["box", "ball", "poly"];

/// A misspelled keyword at `pos` (or just before it, for a block item such as `state x;`,
/// which the grammar reads as the start of `NAME = value`): E0111 with the keyword meant.
fn keyword_typo(src: &str, pos: usize, positives: &[Rule]) -> Option<Diagnostic> {
    let word = word_at(&src[pos..]);
    let starts_word = !word.is_empty() && !word.starts_with(|c: char| c.is_ascii_digit());
    let decl_expected = positives.iter().any(|r| {
        matches!(
            r,
            Rule::const_decl
                | Rule::param_decl
                | Rule::relay_decl
                | Rule::model_decl
                | Rule::explorer_decl
                | Rule::signal_decl
                | Rule::region_decl
                | Rule::goal_decl
                | Rule::service_decl
                | Rule::let_decl
                | Rule::spec_decl
                | Rule::objective_decl
                | Rule::require_decl
                | Rule::EOI
        )
    });
    let shape_expected = positives.iter().any(|r| {
        matches!(
            r,
            Rule::box_center | Rule::box_corners | Rule::ball | Rule::poly
        )
    });
    let item_expected = positives
        .iter()
        .any(|r| matches!(r, Rule::names_item | Rule::names_key | Rule::rbrace));
    let typo = |at: usize, word: &str, what: &str, candidates: &[&'static str]| {
        let meant = crate::lower::did_you_mean(word, candidates.iter().copied())?;
        Some(
            Diagnostic::error(
                codes::E0111_UNKNOWN_KEYWORD,
                format!("unknown {what} `{word}`"),
            )
            .with_label(
                Span::new(at, at + word.len()),
                format!("did you mean `{meant}`?"),
            )
            .with_help(format!("write `{meant}`")),
        )
    };
    if starts_word && !KEYWORDS.contains(&word) {
        if decl_expected {
            return typo(pos, word, "declaration", DECL_WORDS);
        }
        if shape_expected {
            return typo(pos, word, "region shape", SHAPE_WORDS);
        }
        if item_expected {
            return typo(pos, word, "block item", ITEM_WORDS);
        }
        if positives.contains(&Rule::in_kw) {
            return typo(pos, word, "keyword", &["in", "outside"]);
        }
    }
    // `state x, y;` fails at `x`, expecting the `=` of a `NAME = value` item.
    if positives.contains(&Rule::eq) {
        let before = src[..pos].trim_end();
        let n = before
            .bytes()
            .rev()
            .take_while(|b| b.is_ascii_alphanumeric() || *b == b'_')
            .count();
        let prev = &before[before.len() - n..];
        if n > 0 && before.len() < pos && ITEM_WORDS.iter().all(|w| *w != prev) {
            return typo(before.len() - n, prev, "block item", ITEM_WORDS);
        }
    }
    None
}

/// The start of the declaration holding byte `pos`: just after the last `;` or `}` at bracket
/// depth 0 before it (comments skipped), or 0.
pub fn decl_start(src: &str, pos: usize) -> usize {
    let mut start = 0;
    scan(src, |i, c, depth| {
        if i >= pos {
            return false;
        }
        if (c == ';' || c == '}') && depth == 0 {
            start = i + 1;
        }
        true
    });
    start
}

/// Where parsing resumes after a syntax error at `pos`: the range from the start of the failed
/// declaration to its end, which is the next declaration keyword when the parser stopped at one
/// (a missing `;`), else the next `;` or closing `}` at bracket depth 0, else the end of the
/// file. `None` when the range holds nothing to skip.
pub fn recovery(src: &str, pos: usize) -> Option<std::ops::Range<usize>> {
    let start = decl_start(src, pos);
    let mut depth_at_pos = 0;
    scan(src, |i, _, depth| {
        if i >= pos {
            return false;
        }
        depth_at_pos = depth;
        true
    });
    let word = word_at(&src[pos..]);
    let mut end = src.len();
    if depth_at_pos == 0 && pos > start && DECL_WORDS.contains(&word) {
        end = pos;
    } else {
        scan(src, |i, c, depth| {
            if i < pos {
                return true;
            }
            if (c == ';' || c == '}') && depth == 0 {
                end = i + 1;
                return false;
            }
            true
        });
    }
    let skipped = src.get(start..end)?;
    (!skipped.trim().is_empty()).then_some(start..end)
}

/// Calls `f(i, c, depth)` for every character outside comments, in order, with the bracket
/// depth after `c` (saturating at 0), until `f` returns false.
fn scan(src: &str, mut f: impl FnMut(usize, char, usize) -> bool) {
    let mut depth = 0usize;
    let mut it = src.char_indices().peekable();
    while let Some((i, c)) = it.next() {
        if src[i..].starts_with("//") {
            while it.next_if(|&(_, c)| c != '\n').is_some() {}
            continue;
        }
        if src[i..].starts_with("/*") {
            let end = src[i + 2..].find("*/").map_or(src.len(), |n| i + n + 4);
            while it.next_if(|&(j, _)| j < end).is_some() {}
            continue;
        }
        match c {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        if !f(i, c, depth) {
            return;
        }
    }
}

/// One token of a declaration, for recognising other tools' operators.
#[derive(Clone, Copy, Debug)]
struct Tok<'a> {
    at: usize,
    text: &'a str,
}

impl Tok<'_> {
    fn is_word(&self) -> bool {
        self.text
            .starts_with(|c: char| c.is_ascii_alphanumeric() || c == '_')
    }
}

/// The tokens of `src[start..end]` (comments skipped; multi-character operators kept whole).
fn tokens(src: &str, start: usize, end: usize) -> Vec<Tok<'_>> {
    const OPS: &[&str] = &[
        "<->", "<=>", "==", "!=", "&&", "||", "=>", "->", "<=", ">=", "<>", "[]",
    ];
    let mut out = Vec::new();
    let mut i = start;
    while i < end {
        let rest = &src[i..];
        let Some(c) = rest.chars().next() else { break };
        if rest.starts_with("//") {
            i += rest.find('\n').unwrap_or(rest.len());
        } else if let Some(body) = rest.strip_prefix("/*") {
            i += body.find("*/").map_or(rest.len(), |n| n + 4);
        } else if c.is_whitespace() {
            i += c.len_utf8();
        } else if c.is_ascii_alphanumeric() || c == '_' {
            let n = word_at(rest).len();
            out.push(Tok {
                at: i,
                text: &rest[..n],
            });
            i += n;
        } else {
            let n = OPS
                .iter()
                .find(|op| rest.starts_with(*op))
                .map_or(c.len_utf8(), |op| op.len());
            out.push(Tok {
                at: i,
                text: &rest[..n],
            });
            i += n;
        }
    }
    out
}

/// What mtlc writes instead of an operator of another tool: the message and the help.
fn foreign_meaning(tok: &str, formula: bool) -> Option<(&'static str, &'static str)> {
    Some(match tok {
        "&&" => ("`&&` is written `&` in mtlc", "write `a & b`"),
        "||" => ("`||` is written `|` in mtlc", "write `a | b`"),
        "==" => (
            "mtlc has no `==` predicate",
            "compare with `<`, `<=`, `>`, `>=`; for equality write `e >= c & e <= c`",
        ),
        "!=" => ("mtlc has no `!=` predicate", "write `e < c | e > c`"),
        "<->" | "<=>" => (
            "mtlc has no equivalence operator",
            "write `(a -> b) & (b -> a)`",
        ),
        "=>" => ("`=>` is written `->` in mtlc", "write `a -> b`"),
        "~" | "¬" => ("negation is written `!` in mtlc", "write `!a`"),
        "∧" => ("`∧` is written `&` in mtlc", "write `a & b`"),
        "∨" => ("`∨` is written `|` in mtlc", "write `a | b`"),
        "→" => ("`→` is written `->` in mtlc", "write `a -> b`"),
        "≤" => ("`≤` is written `<=` in mtlc", "write `e <= c`"),
        "≥" => ("`≥` is written `>=` in mtlc", "write `e >= c`"),
        "∞" => (
            "an unbounded window has no interval in mtlc",
            "write `F φ` (or `G φ`, `a U b`) for the window [0, ∞)",
        ),
        "<>" | "◇" if formula => ("LTL's eventually is written `F` in mtlc", "write `F φ`"),
        "[]" | "□" if formula => ("LTL's always is written `G` in mtlc", "write `G φ`"),
        _ => return None,
    })
}

/// Word operators of other tools, by how they are used: prefix (`X φ`, `eventually φ`) or
/// infix (`a S b`, `a and b`).
fn foreign_word(word: &str) -> Option<(bool, &'static str, &'static str)> {
    Some(match word {
        "and" => (false, "`and` is written `&` in mtlc", "write `a & b`"),
        "or" => (false, "`or` is written `|` in mtlc", "write `a | b`"),
        "implies" => (false, "`implies` is written `->` in mtlc", "write `a -> b`"),
        "iff" => (
            false,
            "mtlc has no equivalence operator",
            "write `(a -> b) & (b -> a)`",
        ),
        "until" => (
            false,
            "`until` is written `U` in mtlc",
            "write `a U b` or `a U[0, 10] b`",
        ),
        "not" => (true, "`not` is written `!` in mtlc", "write `!a`"),
        "eventually" | "finally" => (
            true,
            "`eventually` is written `F` in mtlc",
            "write `F φ` or `F[0, 10] φ`",
        ),
        "always" | "globally" => (
            true,
            "`always` is written `G` in mtlc",
            "write `G φ` or `G[0, 10] φ`",
        ),
        "next" => (true, "`next` is written `X` in mtlc", "write `X φ`"),
        "prev" | "previous" => (true, "`prev` is written `Y` in mtlc", "write `Y φ`"),
        "once" => (
            true,
            "`once` is written `O` in mtlc",
            "write `O φ` or `O[0, 10] φ`",
        ),
        "historically" => (
            true,
            "`historically` is written `H` in mtlc",
            "write `H φ` or `H[0, 10] φ`",
        ),
        "P" => (true, "`P` (once) is written `O` in mtlc", "write `O φ`"),
        "since" => (
            false,
            "`since` is written `S` in mtlc",
            "write `a S b` or `a S[0, 10] b`",
        ),
        "R" => (
            false,
            "mtlc has no release operator `R`",
            "write `!(!a U !b)` for `a R b`",
        ),
        "W" => (
            false,
            "mtlc has no weak-until operator `W`",
            "write `(a U b) | G a` for `a W b`",
        ),
        _ => return None,
    })
}

/// An operator of another tool in the declaration `src[start..]`, at or before the token at
/// `pos` (E0110), with what mtlc writes instead.
fn foreign(src: &str, start: usize, pos: usize) -> Option<Diagnostic> {
    let end = (pos + token_at(&src[pos..]).len()).min(src.len());
    // A few bytes past the error, so that an operator's operand after it is seen.
    let look = ((end + 64).min(src.len())..=src.len())
        .find(|&i| src.is_char_boundary(i))
        .unwrap_or(src.len());
    let toks = tokens(src, start, look);
    let formula = toks
        .first()
        .is_some_and(|t| t.text == "spec" || t.text == "let");
    let operand_after = |k: usize| {
        toks.get(k + 1)
            .is_some_and(|t| t.is_word() || matches!(t.text, "(" | "[" | "!"))
    };
    let operand_before = |k: usize| {
        k > 0
            && toks
                .get(k - 1)
                .is_some_and(|t| t.is_word() || matches!(t.text, ")" | "]"))
    };
    for (k, t) in toks.iter().enumerate() {
        if t.at >= end {
            break;
        }
        let found = if t.is_word() {
            foreign_word(t.text)
                .filter(|(prefix, _, _)| {
                    formula && operand_after(k) && (*prefix || operand_before(k))
                })
                .map(|(_, m, h)| (m, h))
        } else {
            foreign_meaning(t.text, formula)
        };
        if let Some((message, help)) = found {
            return Some(
                Diagnostic::error(codes::E0110_FOREIGN_OPERATOR, message)
                    .with_label(Span::new(t.at, t.at + t.text.len()), "not an mtlc operator")
                    .with_help(format!(
                        "{help} (see docs/language.md, \"Common mistakes\")"
                    )),
            );
        }
    }
    None
}

fn unexpected(src: &str, pos: usize, e: &Error<Rule>) -> Diagnostic {
    let rest = &src[pos..];
    let (message, span) = if rest.is_empty() {
        ("unexpected end of input".to_string(), Span::new(pos, pos))
    } else {
        let tok = token_at(rest);
        (
            format!("unexpected `{}`", tok.escape_debug()),
            Span::new(pos, pos + tok.len()),
        )
    };
    let mut expected: Vec<&str> = positives(e).iter().map(|r| describe(*r)).collect();
    expected.sort_unstable();
    expected.dedup();
    let help = match expected.as_slice() {
        [] => "see docs/language.md for the syntax".to_string(),
        [one] => format!("expected {one}"),
        many => format!("expected one of {}", many.join(", ")),
    };
    Diagnostic::error(codes::E0101_UNEXPECTED, message)
        .with_label(span, "not expected here")
        .with_help(help)
}

fn positives(e: &Error<Rule>) -> Vec<Rule> {
    match &e.variant {
        ErrorVariant::ParsingError { positives, .. } => positives.clone(),
        ErrorVariant::CustomError { .. } => Vec::new(),
    }
}

fn word_at(rest: &str) -> &str {
    let n = rest
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(rest.len());
    &rest[..n]
}

fn token_at(rest: &str) -> &str {
    let w = word_at(rest);
    if !w.is_empty() {
        return w;
    }
    for op in ["->", "<=", ">=", "/*", "//"] {
        if rest.starts_with(op) {
            return &rest[..op.len()];
        }
    }
    rest.chars().next().map_or("", |c| &rest[..c.len_utf8()])
}

fn describe(r: Rule) -> &'static str {
    match r {
        Rule::ident | Rule::let_ref => "a name",
        Rule::number => "a number",
        Rule::semi => "`;`",
        Rule::eq => "`=`",
        Rule::lbrace => "`{`",
        Rule::rbrace => "`}`",
        Rule::lparen => "`(`",
        Rule::rparen => "`)`",
        Rule::lbrack => "`[`",
        Rule::rbrack => "`]`",
        Rule::comma => "`,`",
        Rule::expr | Rule::term | Rule::factor | Rule::primary | Rule::neg => "an expression",
        Rule::add | Rule::sub | Rule::mul | Rule::div => "an operator",
        Rule::formula
        | Rule::disj
        | Rule::conj
        | Rule::until
        | Rule::unary
        | Rule::prefix
        | Rule::compare
        | Rule::in_region
        | Rule::dist
        | Rule::tt
        | Rule::ff
        | Rule::service
        | Rule::service_paper
        | Rule::paren => "a formula",
        Rule::implies => "`->`",
        Rule::until_op | Rule::u_kw => "`U`",
        Rule::cmp => "a comparison (`<`, `<=`, `>`, `>=`)",
        Rule::interval | Rule::time => "an interval `[a, b]`",
        Rule::seconds => "`s`",
        Rule::vector | Rule::range => "a vector `[..]`",
        Rule::matrix | Rule::row => "a matrix `[..; ..]`",
        Rule::point | Rule::relay_kw | Rule::est_point | Rule::pos_point => {
            "`relay`, `est(..)` or `pos(..)`"
        }
        Rule::signal_ref => "an output component",
        Rule::in_kw => "`in`",
        Rule::names | Rule::axes => "a list of names",
        Rule::names_item
        | Rule::names_key
        | Rule::matrix_item
        | Rule::matrix_key
        | Rule::bounds_item
        | Rule::value_item
        | Rule::model_key
        | Rule::value => "a block item",
        Rule::box_center | Rule::box_corners | Rule::ball | Rule::poly => "a region shape",
        Rule::EOI => "end of input",
        _ => "a declaration",
    }
}

fn unterminated_comment(src: &str) -> Option<Diagnostic> {
    let mut i = 0;
    let b = src.as_bytes();
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            i += src[i..].find('\n').unwrap_or(src.len() - i);
        } else if b[i..].starts_with(b"/*") {
            match src[i + 2..].find("*/") {
                Some(n) => i += n + 4,
                None => {
                    return Some(
                        Diagnostic::error(
                            codes::E0102_UNTERMINATED_COMMENT,
                            "unterminated block comment",
                        )
                        .with_label(Span::new(i, i + 2), "this comment is never closed")
                        .with_help("close the comment with `*/`"),
                    );
                }
            }
        } else {
            i += 1;
        }
    }
    None
}

fn delimiters(src: &str) -> Option<Diagnostic> {
    let mut stack: Vec<(char, usize)> = Vec::new();
    let mut it = src.char_indices().peekable();
    while let Some((i, c)) = it.next() {
        match c {
            '/' if src[i..].starts_with("//") => while it.next_if(|&(_, c)| c != '\n').is_some() {},
            '/' if src[i..].starts_with("/*") => {
                let end = src[i + 2..].find("*/").map_or(src.len(), |n| i + n + 4);
                while it.next_if(|&(j, _)| j < end).is_some() {}
            }
            '(' | '[' | '{' => stack.push((c, i)),
            ')' | ']' | '}' => {
                let want = match c {
                    ')' => '(',
                    ']' => '[',
                    _ => '{',
                };
                match stack.pop() {
                    Some((open, _)) if open == want => {}
                    Some((open, at)) => {
                        return Some(
                            Diagnostic::error(
                                codes::E0104_UNBALANCED,
                                format!("mismatched closing delimiter `{c}`"),
                            )
                            .with_label(Span::new(i, i + 1), "this does not close")
                            .with_label(Span::new(at, at + 1), format!("this `{open}`"))
                            .with_help(format!("close `{open}` with `{}`", closer(open))),
                        );
                    }
                    None => {
                        return Some(
                            Diagnostic::error(
                                codes::E0104_UNBALANCED,
                                format!("unexpected closing delimiter `{c}`"),
                            )
                            .with_label(Span::new(i, i + 1), "nothing to close")
                            .with_help("remove it or add the opening delimiter"),
                        );
                    }
                }
            }
            _ => {}
        }
    }
    stack.pop().map(|(open, at)| {
        Diagnostic::error(
            codes::E0104_UNBALANCED,
            format!("unclosed delimiter `{open}`"),
        )
        .with_label(Span::new(at, at + 1), "never closed")
        .with_help(format!("add `{}`", closer(open)))
    })
}

fn closer(open: char) -> char {
    match open {
        '(' => ')',
        '[' => ']',
        _ => '}',
    }
}

/// Deepest bracket nesting accepted.
pub const MAX_DEPTH: usize = 32;
/// Most formula operators (`->`, `U`, `!`, `F`, `G`) in one declaration, and most arithmetic
/// operators in one comma-separated expression. Chains of these nest in the syntax tree, so the
/// limits bound the recursion depth of every later stage.
pub const MAX_CHAIN: usize = 100;

/// Rejects inputs whose nesting would exhaust the stack of the recursive stages.
pub fn nesting(src: &str) -> Option<Diagnostic> {
    let too_deep = |at: usize, len: usize, what: String| {
        Diagnostic::error(codes::E0108_TOO_DEEP, what)
            .with_label(Span::new(at, at + len), "limit reached here")
            .with_help("split the formula into `let` declarations or simplify the expression")
    };
    let (mut depth, mut formula_ops, mut arith_ops) = (0usize, 0usize, 0usize);
    let b = src.as_bytes();
    let mut i = 0;
    while i < b.len() {
        let rest = &b[i..];
        if rest.starts_with(b"//") {
            i += rest.iter().position(|&c| c == b'\n').unwrap_or(rest.len());
            continue;
        }
        if rest.starts_with(b"/*") {
            i += src[i + 2..].find("*/").map_or(rest.len(), |n| n + 4);
            continue;
        }
        let c = b[i];
        let word_start = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        let word_end = |n: usize| {
            b.get(i + n)
                .is_none_or(|c| !(c.is_ascii_alphanumeric() || *c == b'_'))
        };
        match c {
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Some(too_deep(
                        i,
                        1,
                        format!("brackets nested deeper than {MAX_DEPTH} levels"),
                    ));
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            b';' => {
                formula_ops = 0;
                arith_ops = 0;
            }
            b',' => arith_ops = 0,
            b'-' if b.get(i + 1) == Some(&b'>') => {
                formula_ops += 1;
                i += 1;
            }
            b'!' => formula_ops += 1,
            b'F' | b'G' | b'U' | b'X' | b'O' | b'H' | b'Y' | b'S' if word_start && word_end(1) => {
                formula_ops += 1
            }
            b'+' | b'-' | b'*' | b'/' => arith_ops += 1,
            _ => {}
        }
        if formula_ops > MAX_CHAIN {
            return Some(too_deep(
                i,
                1,
                format!("more than {MAX_CHAIN} formula operators in one declaration"),
            ));
        }
        if arith_ops > MAX_CHAIN {
            return Some(too_deep(
                i,
                1,
                format!("more than {MAX_CHAIN} arithmetic operators in one expression"),
            ));
        }
        i += 1;
    }
    None
}
