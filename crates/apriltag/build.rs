//! Links the AprilTag 3 C library when the `detector` feature is on.

fn main() {
    #[cfg(feature = "detector")]
    if let Err(e) = pkg_config::Config::new().atleast_version("3.1").probe("apriltag") {
        panic!(
            "reachline-apriltag's `detector` feature needs the AprilTag 3 C library \
             (Debian: apt install libapriltag-dev): {e}"
        );
    }
}
