//! A grid larger than the host can hold is a one-line error naming what it needed and what
//! there is, never an allocation abort: a 1024³ scene under a 2 GB address-space limit.

mod common;

use common::{dir, one_line_error};

#[test]
fn a_grid_beyond_the_hosts_memory_is_a_clear_error() {
    let d = dir("memory", "big");
    let scene = d.join("big.toml");
    std::fs::write(&scene, "size = [1024, 1024, 1024]\nsteps = 1\n[[shape]]\nkind = \"box\"\nmin = [0, 0, 0]\nmax = [1023, 3, 1023]\n").unwrap();
    let out_file = d.join("out.npy");
    let script = format!(
        "ulimit -v 2000000 && exec \"$0\" simulate --scene {} --steps 1 --backend cpu --out-density {}",
        scene.display(),
        out_file.display()
    );
    let out = std::process::Command::new("bash")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_loam"))
        .env("XDG_RUNTIME_DIR", "/tmp")
        .output()
        .unwrap();
    one_line_error(&out, "not enough host memory for the grid's state: it needs 20480 MiB");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("MiB is available"), "says what there is: {err}");
    assert!(!out_file.exists(), "nothing written");
}
