//! What the real-client tests share: the binary under test, and whether pymavlink is there.

use std::process::Command;

/// The `vfrcas` binary built for these tests.
pub fn vfrcas() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vfrcas"))
}

/// python3 can import pymavlink; when it cannot, the test is skipped (said on standard
/// error), unless `VFRCAS_REQUIRE_CLIENTS` is set (`.ci/run` sets it): then it fails.
pub fn pymavlink_available() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import pymavlink"])
        .status()
        .is_ok_and(|s| s.success());
    if !ok && std::env::var_os("VFRCAS_REQUIRE_CLIENTS").is_some() {
        panic!("VFRCAS_REQUIRE_CLIENTS is set but python3 cannot import pymavlink");
    }
    if !ok {
        eprintln!("skipped: python3 with pymavlink is not installed (.ci/run installs it)");
    }
    ok
}
