#!/usr/bin/env bash
# Builds twinlab against Rapier with the project's multibody mass-matrix patch
# (sparse-mass-matrix.patch, next to this script), on demand and outside the default build:
#
#   bench/rapier-patch/build.sh [--test] [extra cargo build arguments]
#
# 1. `cargo fetch` puts the published rapier3d crate (the version Cargo.lock names) into
#    cargo's own registry cache;
# 2. its source is copied into target/rapier-patch/rapier3d-<version> and the diff is applied
#    there (`patch -p1`; the copy is made fresh on every call);
# 3. twinlab is built with Cargo's `--config 'patch.crates-io.rapier3d.path="…"'` in the
#    workspace's target directory (every other dependency is reused: only Rapier and what
#    depends on it compile), and the binary is copied to target/rapier-patched/release/twinlab.
#    The next default build relinks target/release/twinlab against the published crate.
#
# With --test, the patched crate's own unit tests of the change are run first
# (`restricted_products_equal_the_dense_ones_bit_for_bit`). Cargo.lock is restored
# afterwards: the patched build is never what the repository locks.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"
run_tests=0
if [[ ${1:-} == "--test" ]]; then
    run_tests=1
    shift
fi
cargo fetch --quiet
version=$(cargo metadata --format-version 1 --locked |
    python3 -c 'import json,sys; print(next(p["version"] for p in json.load(sys.stdin)["packages"] if p["name"] == "rapier3d"))')
registry_src=${CARGO_HOME:-$HOME/.cargo}/registry/src
published=$(find "$registry_src" -maxdepth 2 -type d -name "rapier3d-$version" | head -n 1)
if [[ -z $published ]]; then
    echo "rapier3d $version is not in cargo's registry cache ($registry_src) after cargo fetch" >&2
    exit 1
fi
work=target/rapier-patch
patched=$work/rapier3d-$version
rm -rf "$patched"
mkdir -p "$work"
cp -r "$published" "$patched"
chmod -R u+w "$patched"
patch --quiet -p1 -d "$patched" < bench/rapier-patch/sparse-mass-matrix.patch
echo "patched rapier3d $version from $published into $patched" >&2

cp Cargo.lock "$work/Cargo.lock.saved"
trap 'cp "$root/$work/Cargo.lock.saved" "$root/Cargo.lock"' EXIT
config="patch.crates-io.rapier3d.path=\"$root/$patched\""
if [[ $run_tests == 1 ]]; then
    (cd "$patched" && cargo test --quiet --lib --target-dir "$root/target/rapier-patched" restricted_product)
fi
cargo build --release --bin twinlab --config "$config" "$@"
mkdir -p target/rapier-patched/release
cp target/release/twinlab target/rapier-patched/release/twinlab
echo "target/rapier-patched/release/twinlab"
