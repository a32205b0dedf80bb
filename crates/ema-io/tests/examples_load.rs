//! Every configuration shipped in `examples/` loads, so a command the
//! README or a file's own header shows runs as written.

use ema_sim::Fidelity;

#[test]
fn every_shipped_configuration_loads() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("the examples directory") {
        let path = entry.expect("a directory entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            ema_io::load::load_config(&path, Fidelity::Averaged, 0)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            n += 1;
        }
    }
    assert!(n >= 3, "{n} configurations found");
}
