//! The viewer's own WGSL (the display pass) parses and validates with naga, without a GPU.

#[test]
fn the_display_pass_validates() {
    let module =
        naga::front::wgsl::parse_str(gpucv_viewer::present::PRESENT_WGSL).unwrap_or_else(|e| {
            panic!(
                "present.wgsl: {}",
                e.emit_to_string(gpucv_viewer::present::PRESENT_WGSL)
            )
        });
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("present.wgsl: {e:?}"));
    assert!(module.entry_points.iter().any(|e| e.name == "main"));
}
