//! The fuzz targets' properties (`props.rs`, shared with `fuzz/`) as bounded property tests:
//! 10 000 cases per reader (valid files with random edits, and random bytes), seconds each, and
//! every input the fuzzer ever failed on (`tests/readers/regressions/<target>/`).

mod props;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

/// Cases per reader (the issue asks for at least 10^4).
const CASES: u32 = 10_000;

/// A valid file with up to eight random edits (replace, insert or delete a byte; half of the
/// inserted bytes are structural characters of the format), or random bytes.
fn mutated(seeds: Vec<Vec<u8>>, special: &'static [u8]) -> impl Strategy<Value = Vec<u8>> {
    let edits = prop::collection::vec((any::<usize>(), 0u8..3, any::<u8>(), any::<bool>()), 0..8);
    let edited = (prop::sample::select(seeds), edits).prop_map(move |(mut bytes, edits)| {
        for (pos, kind, byte, structural) in edits {
            let b = if structural {
                special[usize::from(byte) % special.len()]
            } else {
                byte
            };
            let at = if bytes.is_empty() {
                0
            } else {
                pos % (bytes.len() + 1)
            };
            match kind {
                0 if at < bytes.len() => bytes[at] = b,
                1 => bytes.insert(at, b),
                _ if at < bytes.len() => {
                    bytes.remove(at);
                }
                _ => bytes.push(b),
            }
        }
        bytes
    });
    prop_oneof![8 => edited, 2 => prop::collection::vec(any::<u8>(), 0..256)]
}

fn run(name: &str, strategy: impl Strategy<Value = Vec<u8>>, check: fn(&[u8])) {
    let mut runner = TestRunner::new(Config {
        cases: CASES,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261225),
        ..Config::default()
    });
    let result = runner.run(&strategy, |bytes| {
        check(&bytes);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
}

const YAML: &[u8] = b"image: map.pgm\nmode: trinary\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\n\
negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

#[test]
fn map_yaml_keeps_its_properties() {
    let seeds = vec![
        YAML.to_vec(),
        b"image: m.png\nresolution: 0.1\norigin: [0, 0, 1.57]\nnegate: 1\noccupied_thresh: 0.9\nfree_thresh: 0.1\nmode: scale\n".to_vec(),
        b"{image: m.pgm, resolution: 5e-2, origin: [1, 2, 3], negate: 0, occupied_thresh: 0.65, free_thresh: 0.2, mode: raw}\n".to_vec(),
    ];
    run(
        "map YAML",
        mutated(seeds, b":-[],{}&*!|>'\"#\n 0.e"),
        props::map_yaml,
    );
}

fn png_seed() -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, 4, 3);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&[0, 254, 205, 100, 254, 254, 0, 0, 205, 205, 1, 255])
            .unwrap();
    }
    out
}

#[test]
fn map_images_keep_their_properties() {
    let mut p5 = b"P5\n4 3\n255\n".to_vec();
    p5.extend_from_slice(&[0, 254, 205, 100, 254, 254, 0, 0, 205, 205, 1, 255]);
    let seeds = vec![
        p5,
        b"P2\n# a comment\n3 2\n255\n0 254 205\n100 254 0\n".to_vec(),
        b"P5\n2 2\n65535\n\x00\x01\xff\xfe\x80\x00\x00\x00".to_vec(),
        png_seed(),
    ];
    run(
        "map image",
        mutated(seeds, b"P25 \n#0123456789"),
        props::map_image,
    );
}

#[test]
fn scenario_files_keep_their_properties() {
    let seeds = vec![
        include_bytes!("../../scenarios/default.toml").to_vec(),
        include_bytes!("../../scenarios/case2.toml").to_vec(),
        include_bytes!("../../scenarios/tour.toml").to_vec(),
        include_bytes!("../../scenarios/faults.toml").to_vec(),
    ];
    run(
        "scenario TOML",
        mutated(seeds, b"=[]{}.,\"'\n #-0123456789e"),
        props::scenario_toml,
    );
}

#[test]
fn path_files_keep_their_properties() {
    let seeds = vec![
        b"x,y\n0,0\n1,0.5\n2,1\n".to_vec(),
        b"0.0, 0.0\n\n3e0,-1\n".to_vec(),
    ];
    run(
        "path CSV",
        mutated(seeds, b",\n\r -.e0123456789naif"),
        props::path_csv,
    );
}

const QP: &[u8] = br#"{"P": [[2, 0.5, 0, 0], [0.5, 1, 0, 0], [0, 0, 3, 1], [0, 0, 1, 2]],
"q": [-1, 0.3, 0.2, -2], "c0": 0.5, "lb": [-1, -1, null, -2], "ub": [1, 0.4, 2, null],
"G": [[1, 1, 0, 0], [0, 0, 1, -1], [0.5, 0, 0, 1]], "h": [1, 0.5, 0.2]}"#;

#[test]
fn qp_files_keep_their_properties() {
    run(
        "QP JSON",
        mutated(vec![QP.to_vec()], b"[]{},:\"-.e0123456789null"),
        props::qp_json,
    );
}

const NMPC: &[u8] = br#"{"z0": [0, 0, 0.1], "r": [[0, 0, 0], [0.02, 0, 0], [0.04, 0.001, 0.01],
[0.06, 0.003, 0.02], [0.08, 0.006, 0.03]], "u_ref": [0.4, 0.1], "dt": 0.05,
"u_prev": [0.3, 0], "v_max": 0.2, "w_max": 0.5}"#;

#[test]
fn nmpc_files_keep_their_properties() {
    run(
        "NMPC JSON",
        mutated(vec![NMPC.to_vec()], b"[]{},:\"-.e0123456789"),
        props::nmpc_json,
    );
}

#[test]
fn solvers_keep_their_properties_on_arbitrary_finite_qps() {
    run(
        "solvers",
        prop::collection::vec(any::<u8>(), 0..600),
        props::solvers,
    );
}

/// Every input a fuzz target failed on, kept under `regressions/<target>/`, run again.
#[test]
fn inputs_the_fuzzer_found_stay_fixed() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/readers/regressions");
    type Check = fn(&[u8]);
    let targets: [(&str, Check); 8] = [
        ("map_yaml", props::map_yaml),
        ("map_pgm", props::map_image),
        ("map_png", props::map_image),
        ("scenario_toml", props::scenario_toml),
        ("path_csv", props::path_csv),
        ("qp_json", props::qp_json),
        ("nmpc_json", props::nmpc_json),
        ("solvers", props::solvers),
    ];
    let mut ran = 0;
    for (name, check) in targets
        .into_iter()
        .chain([("solvers", props::solvers as fn(&[u8]))])
    {
        let Ok(entries) = std::fs::read_dir(dir.join(name)) else {
            continue;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            check(&std::fs::read(&path).unwrap());
            ran += 1;
        }
    }
    assert!(ran > 0, "no regression inputs under {}", dir.display());
}
