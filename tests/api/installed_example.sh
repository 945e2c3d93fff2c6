#!/usr/bin/env bash
# apfsim as a project outside it uses it: `cmake --install` of BUILD into a fresh prefix,
# then examples/ configured and built against that installed package (find_package(apfsim)
# with only the prefix on CMAKE_PREFIX_PATH: no build tree, no package registry), and the
# example run on 3 ranks into OUT. Also checks that the installed libapfsim.so exports only
# apf_ functions and that apfsim.pc links a program.
#
# The example also runs tests/configs/swarm_10k.cfg (10^4 robots) into OUT_swarm_10k.
#
# usage: installed_example.sh BUILD SOURCE WORK OUT MPIEXEC NP_FLAG
set -euo pipefail
build=$1 source=$2 work=$3 out=$4 mpiexec=$5 np_flag=$6
rm -rf "$work" "$out"
mkdir -p "$work"
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" >"$work/install.log"
for f in include/apfsim/apfsim.h lib/libapfsim.a lib/cmake/apfsim/apfsimConfig.cmake lib/pkgconfig/apfsim.pc; do
  [ -e "$prefix/$f" ] || { echo "FAIL: $f not installed"; exit 1; }
done
[ -e "$prefix/lib/libapfsim.so" ] || { echo "FAIL: libapfsim.so not installed"; exit 1; }
# only the API: every defined dynamic symbol is apf_..., or the linker's own
others=$(nm -D --defined-only "$prefix/lib/libapfsim.so" | awk '{print $3}' | grep -v -E '^(apf_|_edata$|_end$|__bss_start$|_init$|_fini$)' || true)
[ -z "$others" ] || { echo "FAIL: libapfsim.so exports more than the API:"; echo "$others" | head; exit 1; }
echo "libapfsim.so exports $(nm -D --defined-only "$prefix/lib/libapfsim.so" | grep -c ' apf_') apf_ functions and nothing else"

cmake -S "$source/examples" -B "$work/examples" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF >"$work/configure.log"
found=$(grep '^apfsim_DIR' "$work/examples/CMakeCache.txt" | cut -d= -f2)
case "$found" in
  "$prefix"/*) echo "examples: apfsim found at $found" ;;
  *) echo "FAIL: the examples found apfsim at '$found', not in $prefix"; exit 1 ;;
esac
cmake --build "$work/examples" >"$work/build.log"
# pkg-config's flags build the same program
PKG_CONFIG_PATH=$prefix/lib/pkgconfig
export PKG_CONFIG_PATH
cc "$source/examples/case2.c" -o "$work/case2_pc" $(pkg-config --cflags --libs apfsim) -Wl,-rpath,"$prefix/lib"
ldd "$work/case2_pc" | grep "$prefix/lib/libapfsim.so" || { echo "FAIL: case2_pc does not use the installed library"; exit 1; }
ldd "$work/examples/case2" | grep "$prefix/lib/libapfsim.so" || { echo "FAIL: case2 does not use the installed library"; exit 1; }
if ldd "$work/examples/case2_static" | grep -q libapfsim; then echo "FAIL: case2_static loads libapfsim.so"; exit 1; fi
nm "$work/examples/case2_static" | grep ' T apf_open_file$' >/dev/null || { echo "FAIL: case2_static holds no apf_open_file"; exit 1; }
"$mpiexec" "$np_flag" 3 "$work/examples/case2" configs/case2_navigation.cfg "$out"
# and a 10^4-robot swarm (compared with the executable's by the tests after this one)
rm -rf "${out}_swarm_10k"
"$mpiexec" "$np_flag" 3 "$work/examples/case2" tests/configs/swarm_10k.cfg "${out}_swarm_10k"
# the static library's program writes the same files
"$mpiexec" "$np_flag" 3 "$work/examples/case2_static" configs/case2_navigation.cfg "$work/static_case2" >/dev/null
for f in "$out"/Robot*.dat "$out"/diagnostics.dat; do
  cmp "$f" "$work/static_case2/$(basename "$f")" || { echo "FAIL: case2_static's $(basename "$f") differs"; exit 1; }
done
echo "case2_static (libapfsim.a): the same Robot*.dat and diagnostics.dat"
