//! Every WGSL kernel, in every specialisation gpucv compiles, parses and validates with naga.
//! Runs without a GPU.

use gpucv::kernels::{preprocess, validate, Kernel, PixelKind, Spec};

#[test]
fn every_kernel_specialisation_validates() {
    // The families declare their kernels' specialisations (gpucv::kernel_specs); every kernel
    // of the registry must be declared by one, so none escapes validation.
    let specs = gpucv::kernel_specs();
    for &k in Kernel::ALL {
        assert!(
            specs.iter().any(|(s, _)| *s == k),
            "{} declares no specialisation",
            k.name()
        );
    }
    let mut failures = Vec::new();
    for (k, spec) in &specs {
        if let Err(e) = validate(*k, spec) {
            failures.push(format!("{e}"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} failed:\n{}",
        failures.len(),
        specs.len(),
        failures.join("\n")
    );
}

#[test]
fn every_shader_file_is_registered() {
    // One kernel per file: each .wgsl outside shaders/shared must be a Kernel.
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/shaders");
    let mut files = Vec::new();
    for family in std::fs::read_dir(root).unwrap() {
        let family = family.unwrap().path();
        if family.file_name().unwrap() == "shared" {
            continue;
        }
        for f in std::fs::read_dir(&family).unwrap() {
            let p = f.unwrap().path();
            let name = format!(
                "{}/{}",
                family.file_name().unwrap().to_string_lossy(),
                p.file_stem().unwrap().to_string_lossy()
            );
            files.push(name);
        }
    }
    for f in &files {
        assert!(
            Kernel::ALL.iter().any(|k| k.name() == f),
            "shaders/{f}.wgsl is not in the kernel registry"
        );
    }
    assert_eq!(files.len(), Kernel::ALL.len());
}

#[test]
fn shared_code_is_imported_once() {
    // filter2d imports load_src, which imports image, which imports border: each appears once.
    let spec = gpucv::kernel_specs()
        .into_iter()
        .find(|(k, _)| *k == Kernel::Filter2d)
        .unwrap()
        .1;
    let src = preprocess(Kernel::Filter2d, &spec).unwrap().source;
    assert_eq!(src.matches("fn border_index(").count(), 1);
    assert_eq!(src.matches("struct ImageParams").count(), 1);
    let _ = Spec::px(PixelKind::Gray);
}

#[test]
fn a_shader_error_names_file_and_line() {
    // Validate a spec that leaves MEDIAN_R undefined: its first use is in the shared module
    // that median.wgsl imports, and the error must name that file and line.
    let err = validate(Kernel::Median, &Spec::px(PixelKind::Gray))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("shaders/shared/median_network.wgsl:7"),
        "{err}"
    );
}

#[test]
fn a_variant_import_resolves_to_its_module() {
    // stereo/aggregate_lanes imports `lanes`: the subgroup variant gets shuffles, the
    // workgroup variant workgroup memory, from the same kernel source.
    let subgroup = Spec::plain()
        .with("LANES", gpucv::kernels::SpecValue::U32(8))
        .with("WORDS", gpucv::kernels::SpecValue::U32(8))
        .with_import("lanes", "lanes_subgroup");
    let workgroup = Spec::plain()
        .with("LANES", gpucv::kernels::SpecValue::U32(8))
        .with("WORDS", gpucv::kernels::SpecValue::U32(8))
        .with_import("lanes", "lanes_workgroup");
    let a = validate(Kernel::StereoAggregateLanes, &subgroup)
        .unwrap()
        .source;
    let b = validate(Kernel::StereoAggregateLanes, &workgroup)
        .unwrap()
        .source;
    assert!(a.contains("subgroupShuffle") && !a.contains("var<workgroup> lane_exchange"));
    assert!(b.contains("var<workgroup> lane_exchange") && !b.contains("subgroupShuffle"));
    // An alias to a module that does not exist is an error naming it.
    let err = preprocess(
        Kernel::StereoAggregateLanes,
        &Spec::plain().with_import("lanes", "lanes_nowhere"),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("lanes_nowhere"), "{err}");
}

#[test]
fn the_core_imports_no_family() {
    // Layers point one way: the core modules use each other and nothing built on them.
    let core = ["gpu", "kernels", "image", "recording", "pool", "error"];
    let src = concat!(env!("CARGO_MANIFEST_DIR"), "/src");
    let mut modules: Vec<String> = Vec::new();
    for e in std::fs::read_dir(src).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        if name != "lib" && name != "bin" {
            modules.push(name);
        }
    }
    assert!(modules.iter().any(|m| m == "stereo"), "{modules:?}");
    for c in core {
        let text = std::fs::read_to_string(format!("{src}/{c}.rs")).unwrap();
        for m in modules.iter().filter(|m| !core.contains(&m.as_str())) {
            for pattern in [format!("crate::{m}"), format!("super::{m}")] {
                assert!(
                    !text.contains(&pattern),
                    "src/{c}.rs refers to `{pattern}`: the core must not depend on a family"
                );
            }
        }
    }
}
