//! docs/control.md documents every controller parameter.
use quadsitl::autopilot::control::PARAMS;

#[test]
fn every_parameter_is_in_the_control_doc() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/control.md"))
        .unwrap_or_default();
    for d in PARAMS {
        assert!(
            doc.contains(&format!("`{}`", d.name)),
            "{} missing from docs/control.md",
            d.name
        );
    }
}
