//! From pest pairs to the AST. The grammar guarantees the shape of the pairs; a pair of an
//! unexpected shape is reported as an internal error, never a panic.

use pest::Parser as _;
use pest::iterators::Pair;

use super::ast::*;
use super::errors;
use crate::diag::{Diagnostic, Diagnostics, Span, codes};

/// The pest parser generated from `grammar/mission.pest`.
#[derive(pest_derive::Parser)]
#[grammar = "grammar/mission.pest"]
pub struct MissionParser;

type Res<T> = Result<T, Diagnostic>;

/// Parses a whole mission file.
///
/// The generated parser recurses once per nesting level with large frames (in debug builds
/// about 100 KiB per bracket level), so it runs on a scoped thread with a `PARSER_STACK`-byte
/// stack; a pre-scan (E0108) bounds the depth first, so that stack always suffices and the
/// smaller recursion of the later stages fits on any thread.
pub fn parse(src: &str) -> Result<Mission, Diagnostics> {
    if let Some(d) = errors::nesting(src) {
        return Err(d.into());
    }
    std::thread::scope(|scope| {
        let worker = std::thread::Builder::new()
            .name("mtlc-parse".into())
            .stack_size(PARSER_STACK)
            .spawn_scoped(scope, || parse_unbounded(src));
        match worker.map(|w| w.join()) {
            Ok(Ok(result)) => result,
            _ => Err(bug(Span::default(), "parser thread").into()),
        }
    })
}

/// Stack of the parser thread, in bytes.
const PARSER_STACK: usize = 64 << 20;

/// Most syntax errors reported for one file.
pub const MAX_SYNTAX_ERRORS: usize = 50;

/// Parses, recovering from each syntax error at the next declaration: the failed declaration is
/// blanked out (bytes replaced by spaces, line breaks kept, so later spans stay right) and the
/// file parsed again, until it parses or [`MAX_SYNTAX_ERRORS`] are found. Errors of the whole
/// file (an unterminated comment, unbalanced delimiters) stop at the first.
fn parse_unbounded(src: &str) -> Result<Mission, Diagnostics> {
    if let Some(d) = errors::whole_file(src) {
        return Err(d.into());
    }
    let mut text = src.to_string();
    let mut diags = Diagnostics::new();
    loop {
        match MissionParser::parse(Rule::file, &text) {
            Ok(mut pairs) => {
                let file = pairs.next().ok_or_else(|| bug(Span::default(), "file"))?;
                let mut decls = Vec::new();
                for pair in inner(file) {
                    if pair.as_rule() == Rule::EOI {
                        break;
                    }
                    match decl(pair) {
                        Ok(d) => decls.push(d),
                        Err(d) => diags.push(d),
                    }
                }
                return if diags.is_empty() {
                    Ok(Mission { decls })
                } else {
                    Err(in_source_order(diags))
                };
            }
            Err(e) => {
                diags.push(errors::from_pest(&text, &e));
                let pos = errors::position(&text, &e);
                let Some(skip) = errors::recovery(&text, pos) else {
                    return Err(in_source_order(diags));
                };
                if diags.len() >= MAX_SYNTAX_ERRORS {
                    return Err(in_source_order(diags));
                }
                blank(&mut text, skip);
            }
        }
    }
}

/// The diagnostics ordered by the start of their primary label (the grammar's errors are found
/// before the number literals' of the declarations that parsed).
fn in_source_order(diags: Diagnostics) -> Diagnostics {
    let mut v = diags.into_vec();
    v.sort_by_key(|d| d.labels.first().map_or(0, |l| l.span.start));
    v.into_iter().collect()
}

/// Replaces the bytes of `range` by spaces, keeping line breaks (`range` lies on character
/// boundaries, so the text stays UTF-8).
fn blank(text: &mut String, range: std::ops::Range<usize>) {
    let blanked: String = text[range.clone()]
        .chars()
        .flat_map(|c| {
            let fill = if c == '\n' { '\n' } else { ' ' };
            std::iter::repeat_n(fill, c.len_utf8())
        })
        .collect();
    text.replace_range(range, &blanked);
}

fn span(p: &Pair<'_, Rule>) -> Span {
    Span::from(p.as_span())
}

fn bug(span: Span, what: &str) -> Diagnostic {
    Diagnostic::error(
        codes::E0000_BUG,
        format!("unexpected parse tree at `{what}`"),
    )
    .with_label(span, "while reading this")
    .with_help("this is a bug in mtlc; please report it with the input file")
}

fn next<'a>(
    it: &mut impl Iterator<Item = Pair<'a, Rule>>,
    at: Span,
    what: &str,
) -> Res<Pair<'a, Rule>> {
    it.next().ok_or_else(|| bug(at, what))
}

/// The children of `p` without punctuation (`=`, braces, brackets, parentheses, commas, `;`),
/// which the grammar names only so that syntax errors can say which one was expected.
fn inner(p: Pair<'_, Rule>) -> impl Iterator<Item = Pair<'_, Rule>> {
    p.into_inner().filter(|q| {
        !matches!(
            q.as_rule(),
            Rule::eq
                | Rule::lbrace
                | Rule::rbrace
                | Rule::lparen
                | Rule::rparen
                | Rule::lbrack
                | Rule::rbrack
                | Rule::comma
                | Rule::semi
        )
    })
}

fn ident(p: Pair<'_, Rule>) -> Ident {
    Ident {
        name: p.as_str().to_string(),
        span: span(&p),
    }
}

fn decl(p: Pair<'_, Rule>) -> Res<Decl> {
    let sp = span(&p);
    let rule = p.as_rule();
    let mut it = inner(p);
    Ok(match rule {
        Rule::const_decl | Rule::param_decl => {
            let name = ident(next(&mut it, sp, "name")?);
            let value = expr(next(&mut it, sp, "value")?)?;
            if rule == Rule::const_decl {
                Decl::Const {
                    name,
                    value,
                    span: sp,
                }
            } else {
                Decl::Param {
                    name,
                    value,
                    span: sp,
                }
            }
        }
        Rule::signal_decl => Decl::Signal {
            names: names(next(&mut it, sp, "names")?),
            span: sp,
        },
        Rule::goal_decl => Decl::Goal {
            value: vector(next(&mut it, sp, "goal")?)?,
            span: sp,
        },
        Rule::service_decl => {
            let _kw = next(&mut it, sp, "service")?;
            let axes = next(&mut it, sp, "axes")?;
            let asp = span(&axes);
            Decl::ServiceAxes {
                axes: names(next(&mut inner(axes), asp, "axes")?),
                span: sp,
            }
        }
        Rule::let_decl | Rule::spec_decl => {
            let name = ident(next(&mut it, sp, "name")?);
            let formula = formula(next(&mut it, sp, "formula")?)?;
            if rule == Rule::let_decl {
                Decl::Let {
                    name,
                    formula,
                    span: sp,
                }
            } else {
                Decl::Spec {
                    name,
                    formula,
                    span: sp,
                }
            }
        }
        Rule::objective_decl => {
            let mut maximize = false;
            let mut terms = None;
            for q in it {
                match q.as_rule() {
                    Rule::sense => maximize = q.as_str().starts_with("max"),
                    Rule::objective_sum => terms = Some(objective_terms(q)?),
                    _ => {}
                }
            }
            Decl::Objective(Objective {
                maximize,
                terms: terms.ok_or_else(|| bug(sp, "objective terms"))?,
                span: sp,
            })
        }
        Rule::require_decl => {
            let mut strong = None;
            let mut min = None;
            for q in it {
                match q.as_rule() {
                    Rule::view => strong = Some(q.as_str() == "strong"),
                    Rule::expr => min = Some(expr(q)?),
                    _ => {}
                }
            }
            Decl::Require(Require {
                strong,
                min: min.ok_or_else(|| bug(sp, "floor"))?,
                span: sp,
            })
        }
        Rule::relay_decl | Rule::model_decl | Rule::explorer_decl => {
            let kind = match rule {
                Rule::relay_decl => BlockKind::Relay,
                Rule::model_decl => BlockKind::Model,
                _ => BlockKind::Explorer,
            };
            let name = ident(next(&mut it, sp, "block name")?);
            let items = it.map(item).collect::<Res<Vec<_>>>()?;
            Decl::Block {
                kind,
                name,
                items,
                span: sp,
            }
        }
        Rule::region_decl => {
            let name = ident(next(&mut it, sp, "region name")?);
            let shape = shape(next(&mut it, sp, "region shape")?)?;
            Decl::Region {
                name,
                shape,
                span: sp,
            }
        }
        _ => return Err(bug(sp, "declaration")),
    })
}

fn names(p: Pair<'_, Rule>) -> Vec<Ident> {
    inner(p).map(ident).collect()
}

fn item(p: Pair<'_, Rule>) -> Res<Item> {
    let sp = span(&p);
    let rule = p.as_rule();
    let mut it = inner(p);
    Ok(match rule {
        Rule::names_item => Item::Names {
            key: ident(next(&mut it, sp, "key")?),
            names: names(next(&mut it, sp, "names")?),
            span: sp,
        },
        Rule::matrix_item => Item::Matrix {
            key: ident(next(&mut it, sp, "key")?),
            value: matrix(next(&mut it, sp, "matrix")?)?,
            span: sp,
        },
        Rule::bounds_item => {
            let names = names(next(&mut it, sp, "names")?);
            let _in = next(&mut it, sp, "in")?;
            let r = next(&mut it, sp, "range")?;
            let rsp = span(&r);
            let mut ri = inner(r);
            let lo = expr(next(&mut ri, rsp, "lo")?)?;
            let hi = expr(next(&mut ri, rsp, "hi")?)?;
            Item::Bounds {
                names,
                range: Range { lo, hi, span: rsp },
                span: sp,
            }
        }
        Rule::value_item => {
            let key = ident(next(&mut it, sp, "key")?);
            let v = next(&mut it, sp, "value")?;
            let inner = next(&mut inner(v), sp, "value")?;
            let value = if inner.as_rule() == Rule::vector {
                Value::Vector(vector(inner)?)
            } else {
                Value::Expr(expr(inner)?)
            };
            Item::Value {
                key,
                value,
                span: sp,
            }
        }
        _ => return Err(bug(sp, "block item")),
    })
}

/// The signed terms of an `objective_sum`.
fn objective_terms(p: Pair<'_, Rule>) -> Res<Vec<ObjectiveTerm>> {
    let mut out = Vec::new();
    let mut negated = false;
    for q in inner(p) {
        match q.as_rule() {
            Rule::term_sign => negated = q.as_str() == "-",
            _ => {
                out.push(objective_term(q, negated)?);
                negated = false;
            }
        }
    }
    Ok(out)
}

fn objective_term(p: Pair<'_, Rule>, negated: bool) -> Res<ObjectiveTerm> {
    let sp = span(&p);
    let mut coefficient = None;
    let mut kind = None;
    for q in inner(p) {
        let qsp = span(&q);
        match q.as_rule() {
            Rule::coefficient => coefficient = Some(expr(q)?),
            Rule::mul => {}
            Rule::effort_term => {
                let mut norm = None;
                let mut weights = None;
                for a in inner(q) {
                    match a.as_rule() {
                        Rule::norm_name => {
                            norm = Some(match a.as_str() {
                                "1" => NormName::One,
                                "2" => NormName::Two,
                                _ => NormName::Inf,
                            });
                        }
                        Rule::vector => weights = Some(vector(a)?),
                        _ => {}
                    }
                }
                kind = Some(ObjectiveTermKind::Effort { norm, weights });
            }
            Rule::quadratic_term => {
                let mut mats = Vec::new();
                for a in inner(q) {
                    if a.as_rule() == Rule::weight_matrix {
                        let m = inner(a)
                            .find(|x| matches!(x.as_rule(), Rule::matrix | Rule::vector))
                            .ok_or_else(|| bug(qsp, "weight matrix"))?;
                        mats.push(if m.as_rule() == Rule::matrix {
                            WeightMatrix::Full(matrix(m)?)
                        } else {
                            WeightMatrix::Diag(vector(m)?)
                        });
                    }
                }
                let mut mats = mats.into_iter();
                let q = mats.next().ok_or_else(|| bug(qsp, "Q"))?;
                let r = mats.next().ok_or_else(|| bug(qsp, "R"))?;
                kind = Some(ObjectiveTermKind::Quadratic { q, r });
            }
            Rule::robustness_term => {
                let strong = inner(q)
                    .find(|a| a.as_rule() == Rule::view)
                    .map(|a| a.as_str() == "strong");
                kind = Some(ObjectiveTermKind::Robustness { strong });
            }
            _ => return Err(bug(qsp, "objective term")),
        }
    }
    Ok(ObjectiveTerm {
        negated,
        coefficient,
        kind: kind.ok_or_else(|| bug(sp, "objective term"))?,
        span: sp,
    })
}

fn shape(p: Pair<'_, Rule>) -> Res<Shape> {
    let sp = span(&p);
    let rule = p.as_rule();
    let mut it = inner(p);
    Ok(match rule {
        Rule::box_center => Shape::BoxCenter {
            center: vector(next(&mut it, sp, "center")?)?,
            size: vector(next(&mut it, sp, "size")?)?,
        },
        Rule::box_corners => Shape::BoxCorners {
            lo: vector(next(&mut it, sp, "lo")?)?,
            hi: vector(next(&mut it, sp, "hi")?)?,
        },
        Rule::ball => Shape::Ball {
            center: vector(next(&mut it, sp, "center")?)?,
            radius: expr(next(&mut it, sp, "radius")?)?,
        },
        Rule::poly => Shape::Poly {
            h: matrix(next(&mut it, sp, "H")?)?,
            rhs: vector(next(&mut it, sp, "h")?)?,
        },
        _ => return Err(bug(sp, "region shape")),
    })
}

fn vector(p: Pair<'_, Rule>) -> Res<Vector> {
    let sp = span(&p);
    let items = inner(p).map(expr).collect::<Res<Vec<_>>>()?;
    Ok(Vector { items, span: sp })
}

fn matrix(p: Pair<'_, Rule>) -> Res<Matrix> {
    let sp = span(&p);
    let rows = inner(p).map(vector).collect::<Res<Vec<_>>>()?;
    Ok(Matrix { rows, span: sp })
}

fn expr(p: Pair<'_, Rule>) -> Res<Expr> {
    let sp = span(&p);
    match p.as_rule() {
        Rule::expr | Rule::term => {
            let mut it = inner(p);
            let mut acc = expr(next(&mut it, sp, "operand")?)?;
            while let Some(op) = it.next() {
                let op = match op.as_rule() {
                    Rule::add => BinOp::Add,
                    Rule::sub => BinOp::Sub,
                    Rule::mul => BinOp::Mul,
                    _ => BinOp::Div,
                };
                let rhs = expr(next(&mut it, sp, "operand")?)?;
                let span = acc.span.join(rhs.span);
                acc = Expr {
                    kind: ExprKind::Binary {
                        op,
                        lhs: Box::new(acc),
                        rhs: Box::new(rhs),
                    },
                    span,
                };
            }
            Ok(acc)
        }
        Rule::factor => {
            let mut negs = Vec::new();
            let mut operand = None;
            for q in inner(p) {
                if q.as_rule() == Rule::neg {
                    negs.push(span(&q));
                } else {
                    operand = Some(expr(q)?);
                }
            }
            let mut acc = operand.ok_or_else(|| bug(sp, "factor"))?;
            for n in negs.into_iter().rev() {
                let span = n.join(acc.span);
                acc = Expr {
                    kind: ExprKind::Neg(Box::new(acc)),
                    span,
                };
            }
            Ok(acc)
        }
        Rule::primary | Rule::coefficient => {
            let q = next(&mut inner(p), sp, "primary")?;
            match q.as_rule() {
                Rule::number => {
                    let v = q.as_str().parse::<f64>().ok().filter(|v| v.is_finite());
                    let v = v.ok_or_else(|| {
                        Diagnostic::error(
                            codes::E0105_BAD_NUMBER,
                            format!("invalid number `{}`", q.as_str()),
                        )
                        .with_label(sp, "not a finite number")
                        .with_help("write numbers as `12`, `0.5` or `1e-3`")
                    })?;
                    Ok(Expr {
                        kind: ExprKind::Number(v),
                        span: sp,
                    })
                }
                Rule::ident => Ok(Expr {
                    kind: ExprKind::Name(ident(q)),
                    span: sp,
                }),
                Rule::signal_ref => {
                    let mut it = inner(q);
                    let point = point(next(&mut it, sp, "point")?)?;
                    let component = ident(next(&mut it, sp, "component")?);
                    Ok(Expr {
                        kind: ExprKind::Component { point, component },
                        span: sp,
                    })
                }
                _ => {
                    let mut e = expr(q)?;
                    e.span = sp;
                    Ok(e)
                }
            }
        }
        _ => Err(bug(sp, "expression")),
    }
}

fn point(p: Pair<'_, Rule>) -> Res<Point> {
    let sp = span(&p);
    let q = next(&mut inner(p), sp, "point")?;
    let kind = match q.as_rule() {
        Rule::relay_kw => PointKind::Relay,
        Rule::est_point => PointKind::Est(ident(next(&mut inner(q), sp, "explorer")?)),
        Rule::pos_point => PointKind::Pos(ident(next(&mut inner(q), sp, "explorer")?)),
        _ => return Err(bug(sp, "point")),
    };
    Ok(Point { kind, span: sp })
}

fn cmp(p: &Pair<'_, Rule>) -> Cmp {
    match p.as_str() {
        "<" => Cmp::Lt,
        "<=" => Cmp::Le,
        ">" => Cmp::Gt,
        _ => Cmp::Ge,
    }
}

fn interval(p: Pair<'_, Rule>) -> Res<Interval> {
    let sp = span(&p);
    let mut it = inner(p);
    let lo = time(next(&mut it, sp, "interval start")?)?;
    let hi = time(next(&mut it, sp, "interval end")?)?;
    Ok(Interval { lo, hi, span: sp })
}

fn time(p: Pair<'_, Rule>) -> Res<Time> {
    let sp = span(&p);
    let mut it = inner(p);
    let value = expr(next(&mut it, sp, "time")?)?;
    Ok(Time {
        value,
        seconds: it.next().is_some(),
        span: sp,
    })
}

fn optional_interval(p: Pair<'_, Rule>) -> Res<Option<Interval>> {
    inner(p)
        .find(|q| q.as_rule() == Rule::interval)
        .map(interval)
        .transpose()
}

fn formula(p: Pair<'_, Rule>) -> Res<Formula> {
    let sp = span(&p);
    match p.as_rule() {
        Rule::formula => {
            let mut it = inner(p);
            let lhs = formula(next(&mut it, sp, "formula")?)?;
            match it.next() {
                None => Ok(lhs),
                Some(_) => {
                    let rhs = formula(next(&mut it, sp, "implication")?)?;
                    Ok(Formula {
                        kind: FormulaKind::Implies(Box::new(lhs), Box::new(rhs)),
                        span: sp,
                    })
                }
            }
        }
        Rule::disj | Rule::conj => {
            let is_or = p.as_rule() == Rule::disj;
            let mut parts = inner(p).map(formula).collect::<Res<Vec<_>>>()?;
            if parts.len() == 1 {
                return parts.pop().ok_or_else(|| bug(sp, "operand"));
            }
            let kind = if is_or {
                FormulaKind::Or(parts)
            } else {
                FormulaKind::And(parts)
            };
            Ok(Formula { kind, span: sp })
        }
        Rule::until => {
            let mut it = inner(p);
            let lhs = formula(next(&mut it, sp, "until")?)?;
            match it.next() {
                None => Ok(lhs),
                Some(op) => {
                    let since = op.as_rule() == Rule::since_op;
                    let interval = optional_interval(op)?;
                    let (lhs, rhs) = (
                        Box::new(lhs),
                        Box::new(formula(next(&mut it, sp, "until")?)?),
                    );
                    let kind = if since {
                        FormulaKind::Since { lhs, rhs, interval }
                    } else {
                        FormulaKind::Until { lhs, rhs, interval }
                    };
                    Ok(Formula { kind, span: sp })
                }
            }
        }
        Rule::unary => {
            let mut prefixes = Vec::new();
            let mut body = None;
            for q in inner(p) {
                if q.as_rule() == Rule::prefix {
                    prefixes.push(q);
                } else {
                    body = Some(atomic(q)?);
                }
            }
            let mut acc = body.ok_or_else(|| bug(sp, "unary"))?;
            for pre in prefixes.into_iter().rev() {
                let psp = span(&pre);
                let op = next(&mut inner(pre), psp, "prefix")?;
                let boxed = Box::new(acc);
                let span = psp.join(boxed.span);
                let kind = match op.as_rule() {
                    Rule::not => FormulaKind::Not(boxed),
                    Rule::eventually => FormulaKind::Eventually {
                        interval: optional_interval(op)?,
                        body: boxed,
                    },
                    Rule::once => FormulaKind::Once {
                        interval: optional_interval(op)?,
                        body: boxed,
                    },
                    Rule::historically => FormulaKind::Historically {
                        interval: optional_interval(op)?,
                        body: boxed,
                    },
                    Rule::next_op => FormulaKind::Next(boxed),
                    Rule::previous => FormulaKind::Prev(boxed),
                    _ => FormulaKind::Always {
                        interval: optional_interval(op)?,
                        body: boxed,
                    },
                };
                acc = Formula { kind, span };
            }
            Ok(acc)
        }
        _ => Err(bug(sp, "formula")),
    }
}

fn atomic(p: Pair<'_, Rule>) -> Res<Formula> {
    let sp = span(&p);
    let rule = p.as_rule();
    let kind = match rule {
        Rule::tt => FormulaKind::True,
        Rule::ff => FormulaKind::False,
        Rule::service => FormulaKind::Service,
        Rule::service_paper => FormulaKind::ServicePaper,
        Rule::paren => {
            let mut f = formula(next(&mut inner(p), sp, "parenthesised formula")?)?;
            f.span = sp;
            return Ok(f);
        }
        Rule::let_ref => FormulaKind::LetRef(ident(next(&mut inner(p), sp, "name")?)),
        Rule::in_region => {
            let mut it = inner(p);
            let point = point(next(&mut it, sp, "point")?)?;
            let kw = next(&mut it, sp, "in")?;
            let outside = kw.as_rule() == Rule::outside_kw;
            let region = ident(next(&mut it, sp, "region")?);
            FormulaKind::InRegion {
                point,
                region,
                outside,
            }
        }
        Rule::dist => {
            let mut parts: Vec<Pair<'_, Rule>> = inner(p).collect();
            let axes = if parts.first().map(Pair::as_rule) == Some(Rule::axes) {
                let q = parts.remove(0);
                let qsp = span(&q);
                Some(names(next(&mut inner(q), qsp, "axes")?))
            } else {
                None
            };
            let mut it = parts.into_iter();
            let a = point(it.next().ok_or_else(|| bug(sp, "dist"))?)?;
            let b = point(it.next().ok_or_else(|| bug(sp, "dist"))?)?;
            let c = cmp(&it.next().ok_or_else(|| bug(sp, "dist"))?);
            let bound = expr(it.next().ok_or_else(|| bug(sp, "dist"))?)?;
            FormulaKind::Dist {
                axes,
                a,
                b,
                cmp: c,
                bound,
            }
        }
        Rule::compare => {
            let mut it = inner(p);
            let lhs = expr(next(&mut it, sp, "lhs")?)?;
            let c = cmp(&next(&mut it, sp, "comparison")?);
            let rhs = expr(next(&mut it, sp, "rhs")?)?;
            FormulaKind::Compare { lhs, cmp: c, rhs }
        }
        _ => return Err(bug(sp, "atom")),
    };
    Ok(Formula { kind, span: sp })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(src: &str) -> Formula {
        let m = parse(src).unwrap();
        match m.decls.into_iter().last() {
            Some(Decl::Spec { formula, .. }) => formula,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn prefix_binds_tighter_than_until_and_until_tighter_than_and() {
        let f = spec("spec s = !a U b & c;");
        let FormulaKind::And(parts) = f.kind else {
            panic!("{f:?}")
        };
        let FormulaKind::Until { lhs, .. } = &parts[0].kind else {
            panic!("{parts:?}")
        };
        assert!(matches!(lhs.kind, FormulaKind::Not(_)));
    }

    #[test]
    fn implication_is_right_associative_and_loosest() {
        let f = spec("spec s = a | b -> c -> d;");
        let FormulaKind::Implies(l, r) = f.kind else {
            panic!("{f:?}")
        };
        assert!(matches!(l.kind, FormulaKind::Or(_)));
        assert!(matches!(r.kind, FormulaKind::Implies(_, _)));
    }

    #[test]
    fn spans_cover_the_written_text() {
        let src = "spec s = F[0, 2s] (relay.z >= 4);";
        let f = spec(src);
        assert_eq!(&src[f.span.start..f.span.end], "F[0, 2s] (relay.z >= 4)");
        let FormulaKind::Eventually { interval, body } = f.kind else {
            panic!()
        };
        let i = interval.unwrap();
        assert!(!i.lo.seconds && i.hi.seconds);
        assert_eq!(&src[body.span.start..body.span.end], "(relay.z >= 4)");
    }

    #[test]
    fn arithmetic_is_left_associative_with_usual_precedence() {
        let m = parse("const a = 1 - 2 - 3 * -4;").unwrap();
        let Some(Decl::Const { value, .. }) = m.decls.first() else {
            panic!()
        };
        let ExprKind::Binary {
            op: BinOp::Sub,
            lhs,
            rhs,
        } = &value.kind
        else {
            panic!("{value:?}")
        };
        assert!(matches!(lhs.kind, ExprKind::Binary { op: BinOp::Sub, .. }));
        assert!(matches!(rhs.kind, ExprKind::Binary { op: BinOp::Mul, .. }));
    }
}
