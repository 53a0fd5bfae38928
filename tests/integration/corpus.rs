//! One snapshot per (stage, file) over `specs/*.mtl` and `tests/fixtures/ok/*.mtl`.

use std::path::Path;

use mtlc::ir::print;

fn lowered_ir(path: &Path) -> String {
    let src = std::fs::read_to_string(path).unwrap();
    let name = crate::file_name(path);
    match mtlc::cli::front(&src) {
        Ok(l) if l.warnings.is_empty() => print::mission(&l.mission),
        Ok(l) => format!(
            "{}--- warnings\n{}",
            print::mission(&l.mission),
            crate::render(&l.warnings, &name, &src)
        ),
        Err(d) => panic!("{}", crate::render(&d, &name, &src)),
    }
}

fn check_report(path: &Path) -> String {
    let rel = path
        .strip_prefix(env!("CARGO_MANIFEST_DIR"))
        .unwrap()
        .to_string_lossy()
        .into_owned();
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = mtlc::cli::run(
        ["mtlc", "--color", "never", "check", rel.as_str()],
        &mut out,
        &mut err,
    );
    assert_eq!(
        code,
        mtlc::cli::Exit::Valid,
        "{}",
        String::from_utf8_lossy(&err)
    );
    String::from_utf8(out).unwrap()
}

#[test]
fn ir() {
    insta::glob!("../../specs", "*.mtl", |p| insta::assert_snapshot!(
        lowered_ir(p)
    ));
    insta::glob!("../fixtures/ok", "*.mtl", |p| insta::assert_snapshot!(
        lowered_ir(p)
    ));
}

#[test]
fn check() {
    insta::glob!("../../specs", "*.mtl", |p| insta::assert_snapshot!(
        check_report(p)
    ));
    insta::glob!("../fixtures/ok", "*.mtl", |p| insta::assert_snapshot!(
        check_report(p)
    ));
}

#[test]
fn paper_has_the_six_specs_and_section_v_parameters() {
    let src =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/specs/paper.mtl")).unwrap();
    let m = mtlc::cli::front(&src).unwrap().mission;
    let names: Vec<&str> = m.specs.iter().map(|s| s.name.value.as_str()).collect();
    assert_eq!(
        names,
        [
            "s1_phi1", "s1_phi2", "s1_phi3", "s2_phi1", "s2_phi2", "s2_phi3"
        ]
    );
    let p = &m.params;
    assert_eq!(p.ts.as_ref().unwrap().value, 0.5);
    assert_eq!(p.horizon.as_ref().unwrap().value, 20);
    assert_eq!(p.eta.as_ref().unwrap().value, 4.0);
    let dbar: Vec<f64> = m.explorers.iter().map(|e| e.dbar.value).collect();
    assert_eq!(dbar, [0.04, 0.03, 0.02]);
    let relay = m.relay.as_ref().unwrap();
    assert_eq!(relay.model.a[(3, 6)], 9.81);
    assert_eq!(relay.model.a[(4, 5)], -9.81);
    assert_eq!(m.service_axes.as_ref().unwrap().value, [0, 1]);
}
