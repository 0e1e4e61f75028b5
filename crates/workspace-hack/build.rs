// A build script, so that cargo resolves the crate's build-dependencies (the features the
// workspace's build scripts and proc-macros need) too.
fn main() {}
