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
];

const PUNCTUATION: &str = "_+-*/()[]{},;.=<>!&|";

/// Converts a pest failure on `src` into one diagnostic.
pub fn from_pest(src: &str, e: &Error<Rule>) -> Diagnostic {
    if let Some(d) = unterminated_comment(src) {
        return d;
    }
    if let Some(d) = delimiters(src) {
        return d;
    }
    let pos = match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let pos = pos.min(src.len());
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
    if positives.contains(&Rule::semi) {
        let end = src[..pos].trim_end().len();
        return Diagnostic::error(codes::E0103_MISSING_SEMI, "expected `;`")
            .with_label(Span::new(end, end), "add `;` here")
            .with_help("every declaration ends with `;`");
    }
    unexpected(src, pos, e)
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
            b'F' | b'G' | b'U' if word_start && word_end(1) => formula_ops += 1,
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
