#!/usr/bin/env bash
# The plugins of tests/plugins built as someone outside apfsim builds one: `cmake --install`
# of BUILD into WORK/prefix, then each plugin with plain `cc -shared -fPIC -I WORK/prefix/include`
# (the installed controller.h, nothing of libapfsim: no -l, no rpath). Checks that the header
# is installed, that no plugin needs a symbol of libapfsim (its undefined symbols hold no
# apf_ name) nor links it. Writes the error tests' configurations next to the plugins (their
# control.plugin is relative: taken from the config file's directory).
#
# usage: build_plugins.sh BUILD SOURCE WORK
set -euo pipefail
build=$1 source=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" >"$work/install.log"
[ -e "$prefix/include/apfsim/controller.h" ] || { echo "FAIL: controller.h not installed"; exit 1; }
cc_plugin() { # NAME SOURCE [FLAGS...]
  local name=$1 src=$2
  shift 2
  cc -shared -fPIC -I"$prefix/include" "$@" "$src" -o "$work/$name.so" -lm
  if nm -D --undefined-only "$work/$name.so" | grep -q ' apf_'; then
    echo "FAIL: $name.so needs apf_ symbols:"; nm -D --undefined-only "$work/$name.so" | grep ' apf_'; exit 1
  fi
  if ldd "$work/$name.so" | grep -q libapfsim; then echo "FAIL: $name.so links libapfsim"; exit 1; fi
}
cc_plugin gradient "$source/examples/controllers/gradient.c"
cc_plugin flocking "$source/examples/controllers/flocking.c"
cc_plugin no_compute "$source/tests/plugins/bad_plugin.c" -DBAD_NO_COMPUTE
cc_plugin bad_abi "$source/tests/plugins/bad_plugin.c" -DBAD_ABI
cc_plugin bad_init "$source/tests/plugins/bad_plugin.c" -DBAD_INIT
cc_plugin bad_compute "$source/tests/plugins/bad_plugin.c" -DBAD_COMPUTE
echo "6 plugins built with cc -shared -fPIC -I $prefix/include, none needing libapfsim"
# the error tests' configurations: three robots of case 2's kind, control given on line 4
config() { # NAME PLUGIN [SETTINGS]
  cat >"$work/$1.cfg" <<CFG
simulation: { t_end = 0.1; steps = 100; output_dir = "out"; };
potential:  { type = "quadratic"; target = [2.0, 2.0]; };
formation:  { stiffness = 30.0; edges = "complete"; rest_length = 1.0; };
control:    { law = "plugin"; gain = 1.0; damping = 1.0; plugin = "$2";
              plugin_settings = { ${3:-} }; };
robots = ( { name = "A"; position = [0.0, 0.0]; },
           { name = "B"; position = [1.0, 0.0]; },
           { name = "C"; position = [0.5, 0.866]; } );
CFG
}
config missing_file no_such_plugin.so
config missing_symbol no_compute.so
config abi_mismatch bad_abi.so
config init_fails bad_init.so
config compute_fails bad_compute.so
config settings_wrong_type gradient.so 'gain = "fast";'
config settings_good gradient.so 'gain = 2;'
