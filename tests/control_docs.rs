//! docs/control.md documents every controller parameter with its current default.
use quadsitl::autopilot::control::PARAMS;

#[test]
fn every_parameter_is_in_the_control_doc() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/control.md"))
        .unwrap_or_default();
    for d in PARAMS {
        let row = format!("| `{}` | {:?} |", d.name, d.default);
        assert!(
            doc.contains(&row),
            "docs/control.md lacks the row `{row}` (missing or a stale default)"
        );
    }
}
