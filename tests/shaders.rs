//! Every WGSL shader parses and validates with naga, so shader errors fail the build's
//! tests even on a machine without any GPU.

use asdplan::gpu::SHADERS;

#[test]
fn every_shader_validates_and_has_its_entry_point() {
    for s in SHADERS {
        let module = naga::front::wgsl::parse_str(s.source)
            .unwrap_or_else(|e| panic!("{}: {}", s.name, e.emit_to_string(s.source)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}: {}", s.name, e.emit_to_string(s.source)));
        let ep = module
            .entry_points
            .iter()
            .find(|e| e.name == s.entry_point)
            .unwrap_or_else(|| panic!("{}: no entry point {}", s.name, s.entry_point));
        assert_eq!(ep.workgroup_size, [s.workgroup_size, 1, 1], "{}", s.name);
    }
}
