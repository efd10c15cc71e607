//! Every WGSL shader parses and validates with naga, so shader errors fail the build's
//! tests even on a machine without any GPU.

use asdplan::evaluation::gpu::SHADERS;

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
        assert_eq!(ep.workgroup_size, s.workgroup_size, "{}", s.name);
    }
}

/// The value of a scalar `const` of the shader, as naga reads it.
fn shader_const(source: &str, name: &str) -> naga::Literal {
    let module = naga::front::wgsl::parse_str(source).expect("parses");
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no const {name}"));
    match module.global_expressions[c.init] {
        naga::Expression::Literal(l) => l,
        ref e => panic!("const {name} is not a literal: {e:?}"),
    }
}

#[test]
fn the_shader_constants_match_their_rust_twins() {
    use asdplan::evaluation::gpu::layout;
    let src = SHADERS[0].source;
    assert_eq!(
        shader_const(src, "EXP_CUTOFF"),
        naga::Literal::F32(layout::EXP_CUTOFF_F32)
    );
    assert_eq!(
        shader_const(src, "WG"),
        naga::Literal::U32(layout::WORKGROUP_SIZE)
    );
    for (name, bit) in [
        ("INFEASIBLE", layout::INFEASIBLE),
        ("OUT_OF_DOMAIN", layout::OUT_OF_DOMAIN),
        ("COLLISION", layout::COLLISION),
        ("LAND", layout::LAND),
        ("TOO_STEEP", layout::TOO_STEEP),
    ] {
        assert_eq!(shader_const(src, name), naga::Literal::U32(bit), "{name}");
    }
}

#[test]
fn the_f32_exp_cutoff_leaves_the_core_factor_exactly_one() {
    use asdplan::evaluation::gpu::layout::EXP_CUTOFF_F32;
    // At and beyond the cutoff 1 - exp(-x) is 1 in f32, so skipping the exp changes nothing.
    for x in [EXP_CUTOFF_F32, EXP_CUTOFF_F32 * 1.5, 40.0] {
        assert_eq!(1.0f32 - (-x).exp(), 1.0, "x = {x}");
    }
    // And the cutoff is not wastefully wide: at 16 the factor still differs from 1.
    assert!(1.0f32 - (-16.0f32).exp() < 1.0);
}

#[test]
fn the_level_set_shader_validates_with_its_entry_point_and_the_hosts_record() {
    use asdplan::planning::levelset::gpu::{SOURCE, StageRecord, WORKGROUP};
    let module = naga::front::wgsl::parse_str(SOURCE)
        .unwrap_or_else(|e| panic!("levelset.wgsl: {}", e.emit_to_string(SOURCE)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("levelset.wgsl: {}", e.emit_to_string(SOURCE)));
    let names: Vec<&str> = module
        .entry_points
        .iter()
        .map(|e| e.name.as_str())
        .collect();
    assert_eq!(names, ["stage"]);
    let ep = &module.entry_points[0];
    assert_eq!(ep.workgroup_size, [WORKGROUP, WORKGROUP, 1]);
    // The WGSL `Stage` is the host's `StageRecord`, byte for byte.
    let (_, stage) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some("Stage"))
        .unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let handle = module.types.get(stage).unwrap();
    assert_eq!(
        layouter[handle].size as usize,
        std::mem::size_of::<StageRecord>()
    );
}
