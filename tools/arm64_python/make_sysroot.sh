#!/usr/bin/env bash
# An aarch64 Python 3 with numpy in a folder, run on x86_64 by qemu-user:
#   qemu-aarch64 -L ROOT ROOT/usr/bin/python3.11
# so that FMPy's own loading code can be tried on ARM Linux (tests/test_arm_archive.py).
# Debian's arm64 packages are downloaded and unpacked, not installed: nothing of the host
# changes but the arm64 architecture added to dpkg's list (needed to download them). Root.
# Usage: tools/arm64_python/make_sysroot.sh [ROOT]   (default /opt/uam-cosim-arm64-python)
set -euo pipefail
root="${1:-/opt/uam-cosim-arm64-python}"
if [ -x "$root/usr/bin/python3.11" ]; then exit 0; fi
packages=(libc6 libgcc-s1 libstdc++6 libgfortran5 python3.11-minimal libpython3.11-minimal
          libpython3.11-stdlib libexpat1 zlib1g libffi8 libbz2-1.0 liblzma5 libcrypt1 libuuid1
          libssl3 python3-numpy libblas3 liblapack3)
if ! dpkg --print-foreign-architectures | grep -qx arm64; then
    dpkg --add-architecture arm64
    apt-get update -qq
fi
debs="$(mktemp -d)"
trap 'rm -rf "$debs" "$root.partial"' EXIT
# apt-get download writes into the current folder; _apt needs to be able to write there.
chmod 777 "$debs"
download() { ( cd "$debs" && apt-get download -qq "${packages[@]/%/:arm64}" python3-attr ); }
download || { apt-get update -qq && download; }     # package lists older than the archive
rm -rf "$root.partial"
mkdir -p "$root.partial"
for deb in "$debs"/*.deb; do dpkg-deb -x "$deb" "$root.partial"; done
# the alternatives that installing libblas3 and liblapack3 would have made
ln -s blas/libblas.so.3 "$root.partial/usr/lib/aarch64-linux-gnu/libblas.so.3"
ln -s lapack/liblapack.so.3 "$root.partial/usr/lib/aarch64-linux-gnu/liblapack.so.3"
mv "$root.partial" "$root"
