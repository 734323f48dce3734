#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# The installed tree as a studio would use it: `cmake --install BUILD --prefix P`
# gives the programs, libmcw.so.0 with its SONAME, the public headers, the
# CMake and pkg-config packages, man pages and the systemd files; the
# programs run from P and report the project's version; a small program built
# against P (once with find_package, once with pkg-config) decodes an .mcw
# through the public API to the same frames as `mcw decode`; where the Python
# module is built, `import mcw` from P does the same.
#   install_test.sh BUILD_DIR SOURCE_DIR VERSION [SANITIZE [PYTHON_DIR PYTHON]]
# PYTHON_DIR: where the module is installed under P (- or absent: not built);
# PYTHON: the interpreter it is built for.
# SANITIZE (ON for an ASan+UBSan build): the consumer is built with the same
# sanitizers, since an instrumented libmcw.so needs their runtime first.
set -euo pipefail
build=$(cd "${1:?usage: install_test.sh BUILD_DIR SOURCE_DIR VERSION [SANITIZE]}" && pwd)
src=$(cd "${2:?}" && pwd)
version=${3:?}
consumer_flags=""
case "${4:-OFF}" in
  ON|1|TRUE|YES|on|true|yes) consumer_flags="-fsanitize=address,undefined -fno-sanitize=vptr" ;;
esac
python_dir=${5:--}
python=${6:--}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/mcw-install-XXXXXX")
trap 'rm -rf "$tmp"' EXIT
p=$tmp/prefix
fail() { echo "install_test: FAIL: $*" >&2; exit 1; }

echo "== cmake --install $build --prefix $p"
cmake --install "$build" --prefix "$p" >"$tmp/install.log" 2>&1 || { cat "$tmp/install.log" >&2; fail "cmake --install"; }

echo "== the installed files"
for f in bin/mcw bin/mcwd lib/libmcw.so.0 lib/libmcw.so lib/libmcw_ceres.so include/mcw/mcw.h include/mcw/io/io.h include/mcw/base/status.h \
         include/mcw/heap.h lib/cmake/mcw/mcwConfig.cmake lib/cmake/mcw/mcwConfigVersion.cmake \
         lib/cmake/mcw/mcwTargets.cmake lib/pkgconfig/mcw.pc share/man/man1/mcw.1 share/man/man8/mcwd.8 \
         lib/systemd/system/mcwd.service lib/sysusers.d/mcwd.conf etc/mcwd/mcwd.toml share/doc/mcw/LICENSE \
         share/doc/mcw/sample/ATTRIBUTION.md share/doc/mcw/examples/mcwd.tmpfiles.conf; do
  [ -e "$p/$f" ] || fail "$f is not installed"
done
(cd "$p" && find . \( -type f -o -type l \) | sort | sed 's|^\./|  |')
soname=$(objdump -p "$p/lib/libmcw.so.0" | awk '$1 == "SONAME" {print $2}')
[ "$soname" = libmcw.so.0 ] || fail "SONAME is '$soname', not libmcw.so.0"
echo "SONAME $soname"
# (outputs are captured, not piped into grep -q: under pipefail an early
# exit of grep would fail the writer with SIGPIPE)
libs=$(ldd "$p/bin/mcw")
grep -qE "libmcw.so.0 => $p/(bin/\.\./)?lib/libmcw.so.0" <<<"$libs" || { echo "$libs"; fail "bin/mcw does not load the installed libmcw.so.0"; }
# Ceres (and glog, SuiteSparse, LAPACK, BLAS) sit in lib/libmcw_ceres.so,
# which only an encode loads: the programs start without them.
grep -qE "libceres|libglog|libcholmod|liblapack" <<<"$libs" && { echo "$libs"; fail "bin/mcw loads Ceres' libraries at start"; }
grep -q "ExecStart=$p/bin/mcwd " "$p/lib/systemd/system/mcwd.service" || fail "the unit does not start $p/bin/mcwd"
grep -q "@MCW_" "$p/lib/systemd/system/mcwd.service" && fail "the unit still has placeholders"

echo "== versions"
[ "$("$p/bin/mcw" --version)" = "mcw $version" ] || fail "mcw --version: $("$p/bin/mcw" --version)"
[ "$("$p/bin/mcwd" --version)" = "mcwd $version" ] || fail "mcwd --version: $("$p/bin/mcwd" --version)"
"$p/bin/mcw" --version
"$p/bin/mcwd" --version

echo "== the installed mcw encodes and decodes the sample"
# (LD_DEBUG=files names every file the loader opens: the refinement module
# must come from the prefix, not from the build tree.)
LD_DEBUG=files "$p/bin/mcw" encode "$src/tests/data/fox.pc2" -o "$tmp/fox.mcw" --kg 1 -q 2>"$tmp/encode.ld"
grep -qE "file=$p/(bin/\.\./)?lib/libmcw_ceres.so " "$tmp/encode.ld" || { grep libmcw_ceres "$tmp/encode.ld" >&2; fail "the installed mcw did not load $p/lib/libmcw_ceres.so"; }
info=$("$p/bin/mcw" info "$tmp/fox.mcw")
grep -q "written by mcw $version" <<<"$info" || fail "the file does not record mcw $version"
info=$("$p/bin/mcw" info --json "$tmp/fox.mcw")
grep -q "\"encoder\":\"mcw $version\"" <<<"$info" || fail "info --json has no encoder"
"$p/bin/mcw" decode "$tmp/fox.mcw" -o "$tmp/fox-decoded.pc2" -q

echo "== a program built with find_package(mcw)"
cmake -S "$src/tests/release/consumer" -B "$tmp/consumer" -DCMAKE_PREFIX_PATH="$p" -DCMAKE_CXX_FLAGS="$consumer_flags" \
  -DCMAKE_EXE_LINKER_FLAGS="$consumer_flags" >"$tmp/consumer.log" 2>&1 &&
  cmake --build "$tmp/consumer" >>"$tmp/consumer.log" 2>&1 || { cat "$tmp/consumer.log" >&2; fail "CMake consumer build"; }
out=$("$tmp/consumer/mcw_consumer" "$tmp/fox.mcw" "$tmp/fox-decoded.pc2") || fail "CMake consumer: $out"
echo "$out"
[ "$out" = "mcw $version: 290 vertices, 479 frames, identical" ] || fail "CMake consumer printed: $out"

echo "== the same program built with pkg-config"
export PKG_CONFIG_PATH=$p/lib/pkgconfig
[ "$(pkg-config --modversion mcw)" = "$version" ] || fail "pkg-config --modversion mcw: $(pkg-config --modversion mcw)"
# shellcheck disable=SC2046
c++ -std=c++20 $consumer_flags "$src/tests/release/consumer/consumer.cc" -o "$tmp/consumer-pc" $(pkg-config --cflags --libs mcw) \
  -Wl,-rpath,"$(pkg-config --variable=libdir mcw)" || fail "pkg-config consumer build"
out=$("$tmp/consumer-pc" "$tmp/fox.mcw" "$tmp/fox-decoded.pc2") || fail "pkg-config consumer: $out"
echo "$out"
[ "$out" = "mcw $version: 290 vertices, 479 frames, identical" ] || fail "pkg-config consumer printed: $out"

if [ "$python_dir" != - ]; then
  echo "== the installed Python module ($python_dir)"
  module=$(ls "$p/$python_dir"/mcw.*.so 2>/dev/null) || fail "no mcw module in $p/$python_dir"
  libs=$(ldd "$module")
  loaded=$(awk '$1 == "libmcw.so.0" {print $3}' <<<"$libs")
  [ -n "$loaded" ] && [ "$(realpath "$loaded")" = "$(realpath "$p/lib/libmcw.so.0")" ] ||
    { echo "$libs"; fail "the module does not load the installed libmcw.so.0"; }
  echo "$(basename "$module") loads $loaded"
  out=$(PYTHONPATH="$p/$python_dir" "$python" -c '
import sys, numpy as np, mcw
assert mcw.__file__.startswith(sys.argv[3]), mcw.__file__
a, b = mcw.open(sys.argv[1]), mcw.open(sys.argv[2])
same = "identical" if np.array_equal(a[:], b[:]) else "different"
print(f"mcw {mcw.__version__}: {a.vertices} vertices, {len(a)} frames, {same}")
' "$tmp/fox.mcw" "$tmp/fox-decoded.pc2" "$p/$python_dir/") || fail "python: $out"
  echo "$out"
  [ "$out" = "mcw $version: 290 vertices, 479 frames, identical" ] || fail "python printed: $out"
fi

echo "== systemd unit, sysusers entry and man pages"
rc=0
"$src/tests/release/systemd_check.sh" "$p" || rc=$?
# 77: systemd-analyze is not installed (scripts/lib/common.sh installs it).
[ $rc -eq 0 ] || { [ $rc -eq 77 ] && exit 77; fail "systemd_check.sh (exit $rc)"; }
echo "install_test: all checks passed"
