# Controller plugins (control.law = "plugin", include/apfsim/controller.h, docs/api.md): the
# plugins built from the installed package with plain cc (build_plugins.sh: no link against
# libapfsim), examples/controllers/gradient.c byte for byte the built-in gradient law (case 2
# and a spread swarm on 3 ranks), examples/controllers/flocking.c against numpy and on 1, 2, 3
# ranks, and the errors: a missing file, a missing symbol, another ABI version, a failing
# init, a wrongly typed plugin setting (each with the file, line and key, every rank exiting
# by itself before any step), a failing compute.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(dir ${APFSIM_TEST_OUT}/plugins)
set(work ${dir}/work)
set(case2 configs/case2_navigation.cfg)

apfsim_checked_test(plugins_build EXPECT_STDOUT "6 plugins built with cc -shared -fPIC -I .*, none needing libapfsim"
                    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build_plugins.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                            ${work})
set_tests_properties(plugins_build PROPERTIES FIXTURES_SETUP plugins_built TIMEOUT 600)
set(plugin_tests)

# the gradient law re-implemented: case 2 (its navigation function, the gradient law) on 3 ranks
apfsim_mpi_test(plugins_case2_builtin 3 -q ${case2} --set control.law=gradient -o ${dir}/case2_builtin)
apfsim_mpi_test(plugins_case2_gradient 3 -q ${case2} --set control.law=plugin
                --set control.plugin=${work}/gradient.so -o ${dir}/case2_gradient)
add_test(NAME plugins_case2_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/case2_builtin
                 ${dir}/case2_gradient)
apfsim_checked_test(plugins_case2_diagnostics EXPECT_STDOUT "16001 rows, 7 law-independent columns identical"
                    COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/diagnostics_columns.py
                            ${dir}/case2_builtin/diagnostics.dat ${dir}/case2_gradient/diagnostics.dat)
set_tests_properties(plugins_case2_builtin plugins_case2_gradient PROPERTIES FIXTURES_SETUP plugins_case2)
set_tests_properties(plugins_case2_identical plugins_case2_diagnostics PROPERTIES FIXTURES_REQUIRED plugins_case2)
list(APPEND plugin_tests plugins_case2_builtin plugins_case2_gradient plugins_case2_identical plugins_case2_diagnostics)

# a restart: the plugin is loaded and initialized again from the checkpoint's configuration,
# and a stateless law (gradient.so) continues into the same files as the run without a stop
apfsim_mpi_test(plugins_restart_full 2 -q ${case2} --set control.law=plugin --set control.plugin=${work}/gradient.so
                --set simulation.t_end=1 --set simulation.steps=2000 --set simulation.checkpoint_every=700
                -o ${dir}/restart_full)
apfsim_checked_test(plugins_restart_continued
                    COMMAND sh -c "rm -rf \"$1\" && cp -r \"$0\" \"$1\" && exec \"$2\" \"$3\" 2 \"$4\" -q --restart \"$1/checkpoint.bin\""
                            ${dir}/restart_full ${dir}/restart_continued ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG}
                            $<TARGET_FILE:apfsim>)
add_test(NAME plugins_restart_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/restart_full
                 ${dir}/restart_continued)
set_tests_properties(plugins_restart_full PROPERTIES FIXTURES_SETUP plugins_restart_run)
set_tests_properties(plugins_restart_continued PROPERTIES FIXTURES_REQUIRED plugins_restart_run
                     FIXTURES_SETUP plugins_restarted)
set_tests_properties(plugins_restart_identical PROPERTIES FIXTURES_REQUIRED plugins_restarted)
list(APPEND plugin_tests plugins_restart_full plugins_restart_continued plugins_restart_identical)

# ... and through ARKode (adaptive Dormand-Prince: the plugin at every right-hand side's t)
apfsim_mpi_test(plugins_arkode_builtin 3 -q configs/case2_arkode.cfg --set control.law=gradient -o ${dir}/arkode_builtin)
apfsim_mpi_test(plugins_arkode_gradient 3 -q configs/case2_arkode.cfg --set control.law=plugin
                --set control.plugin=${work}/gradient.so -o ${dir}/arkode_gradient)
add_test(NAME plugins_arkode_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/arkode_builtin
                 ${dir}/arkode_gradient)
set_tests_properties(plugins_arkode_builtin plugins_arkode_gradient PROPERTIES FIXTURES_SETUP plugins_arkode)
set_tests_properties(plugins_arkode_identical PROPERTIES FIXTURES_REQUIRED plugins_arkode)
list(APPEND plugin_tests plugins_arkode_builtin plugins_arkode_gradient plugins_arkode_identical)

# ... and on a spread swarm (a 20 x 20 grid with radius edges: each rank makes its share,
# the plugin sees its owned robots and their ghosts) on 3 ranks
set(grid configs/swarm_grid_1000.cfg --set robots.rows=20 --set robots.cols=20 --set simulation.t_end=0.2
         --set simulation.steps=200 --set simulation.output_every=10 --set simulation.output_format=text)
apfsim_mpi_test(plugins_grid_builtin 3 -q ${grid} -o ${dir}/grid_builtin)
apfsim_mpi_test(plugins_grid_gradient 3 -q ${grid} --set control.law=plugin --set control.plugin=${work}/gradient.so
                -o ${dir}/grid_gradient)
add_test(NAME plugins_grid_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/grid_builtin
                 ${dir}/grid_gradient)
set_tests_properties(plugins_grid_builtin plugins_grid_gradient PROPERTIES FIXTURES_SETUP plugins_grid)
set_tests_properties(plugins_grid_identical PROPERTIES FIXTURES_REQUIRED plugins_grid)
list(APPEND plugin_tests plugins_grid_builtin plugins_grid_gradient plugins_grid_identical)

# ... and a 10^4-robot spread swarm (100 x 100 grid) on 3 ranks
set(swarm configs/swarm_grid_1000.cfg --set robots.rows=100 --set robots.cols=100 --set simulation.t_end=0.1
          --set simulation.steps=100 --set simulation.output_every=10 --set simulation.output_format=text)
apfsim_mpi_test(plugins_swarm_1e4_builtin 3 -q ${swarm} -o ${dir}/swarm_builtin)
apfsim_mpi_test(plugins_swarm_1e4_gradient 3 -q ${swarm} --set control.law=plugin
                --set control.plugin=${work}/gradient.so -o ${dir}/swarm_gradient)
add_test(NAME plugins_swarm_1e4_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/swarm_builtin
                 ${dir}/swarm_gradient)
set_tests_properties(plugins_swarm_1e4_builtin plugins_swarm_1e4_gradient PROPERTIES FIXTURES_SETUP plugins_swarm)
set_tests_properties(plugins_swarm_1e4_identical PROPERTIES FIXTURES_REQUIRED plugins_swarm)
list(APPEND plugin_tests plugins_swarm_1e4_builtin plugins_swarm_1e4_gradient plugins_swarm_1e4_identical)

# the flocking law (Olfati-Saber 2006, algorithm 1): configs/plugins/flocking.cfg on 1, 2, 3
# ranks, the same files; the 3-rank run against numpy's integration and the law's properties
set(flocking configs/plugins/flocking.cfg --set control.plugin=${work}/flocking.so)
foreach(ranks 1 2 3)
  apfsim_mpi_test(plugins_flocking_np${ranks} ${ranks} -q ${flocking} -o ${dir}/flocking_np${ranks})
  set_tests_properties(plugins_flocking_np${ranks} PROPERTIES FIXTURES_SETUP plugins_flocking)
  list(APPEND plugin_tests plugins_flocking_np${ranks})
endforeach()
add_test(NAME plugins_flocking_ranks_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/flocking_np1
                 ${dir}/flocking_np2 ${dir}/flocking_np3)
apfsim_checked_test(plugins_flocking_numpy EXPECT_STDOUT "flocking_check: 0 failures"
                    COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/flocking_check.py ${dir}/flocking_np3)
set_tests_properties(plugins_flocking_ranks_identical plugins_flocking_numpy PROPERTIES FIXTURES_REQUIRED
                     plugins_flocking)
list(APPEND plugin_tests plugins_flocking_ranks_identical plugins_flocking_numpy)

# errors: FILE:4: control.plugin: ..., every rank exiting 1 by itself, before any step (no
# Robot*.dat row is written: the run's directory is never prepared)
function(plugin_error name message)
  apfsim_rank_test(plugins_error_${name} 3 "${name}.cfg:4: control.plugin: .*${message}"
                   REJECT "Robot" ARGS -q ${work}/${name}.cfg -o ${dir}/error_${name})
  set_tests_properties(plugins_error_${name} PROPERTIES FIXTURES_REQUIRED plugins_built LABELS plugins)
endfunction()
plugin_error(missing_file "no_such_plugin.so: No such file or directory")
plugin_error(missing_symbol "no_compute.so: the plugin does not export apf_controller_compute")
plugin_error(abi_mismatch "bad_abi.so: the plugin was built for controller ABI version 3, apfsim's is 2")
plugin_error(init_fails "bad_init.so: the plugin's init failed: the test plugin refuses to start")
plugin_error(settings_wrong_type "gradient.so: the plugin's init failed: .*settings_wrong_type.cfg:5: control.plugin_settings.gain: expected a number, got a string")
# a compute that fails: the run stops at that step with the plugin's message
apfsim_checked_test(plugins_error_compute_fails STATUS 1
                    EXPECT "compute failed at t = 0.01.*: the test plugin gives up at t = 0.01"
                           "the controller plugin's compute failed"
                    COMMAND ${APFSIM_MPIRUN} 3 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:apfsim> ${MPIEXEC_POSTFLAGS} -q
                            ${work}/compute_fails.cfg -o ${dir}/error_compute_fails)
# a setting read by the plugin: plugin_settings.gain = 2 is control.gain = 2 of the built-in law
apfsim_mpi_test(plugins_settings_good 3 -q ${work}/settings_good.cfg -o ${dir}/settings_good)
apfsim_mpi_test(plugins_settings_builtin 3 -q ${work}/settings_good.cfg --set control.law=gradient
                --set control.gain=2 --set control.plugin=none -o ${dir}/settings_builtin)
add_test(NAME plugins_settings_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/settings_builtin
                 ${dir}/settings_good)
set_tests_properties(plugins_settings_good plugins_settings_builtin PROPERTIES FIXTURES_SETUP plugins_settings)
set_tests_properties(plugins_settings_identical PROPERTIES FIXTURES_REQUIRED plugins_settings)
list(APPEND plugin_tests plugins_error_compute_fails plugins_settings_good plugins_settings_builtin
     plugins_settings_identical)

set_property(TEST ${plugin_tests} APPEND PROPERTY FIXTURES_REQUIRED plugins_built)
set_property(TEST plugins_build ${plugin_tests} APPEND PROPERTY LABELS plugins)

# the settings' own checks (no plugin loaded): a plugin without the plugin law, the plugin
# law without a plugin, the schemes that evaluate u outside the pass
apfsim_run_test(plugins_config_plugin_without_law 1 STATUS 1
                EXPECT "control.plugin: a plugin is named but control.law is not \"plugin\""
                ARGS --check ${case2} --set control.plugin=x.so)
apfsim_run_test(plugins_config_law_without_plugin 1 STATUS 1
                EXPECT "control.plugin: control.law = \"plugin\" needs the controller's shared object"
                ARGS --check ${case2} --set control.law=plugin)
apfsim_run_test(plugins_config_step_coupling 1 STATUS 1
                EXPECT "simulation.coupling: a plugin's control is evaluated at every stage"
                ARGS --check configs/plugins/flocking.cfg --set simulation.coupling=step)
apfsim_run_test(plugins_config_settings_set 1 EXPECT_STDOUT "    a = 4[^.]" "    v = .1[.]0, 2[.]0.[^0-9]"
                ARGS --check configs/plugins/flocking.cfg --set control.plugin_settings.a=4
                     --set control.plugin_settings.v=[1,2])
set_property(TEST plugins_config_plugin_without_law plugins_config_law_without_plugin plugins_config_step_coupling
             plugins_config_settings_set APPEND PROPERTY LABELS plugins quick)
# under the sanitizers: the loader's paths (each refusal, a failing compute, the settings),
# a plugin's run on a spread swarm and with ghosts of a list (the ABI's arrays read)
apfsim_sanitize(plugins_build plugins_error_missing_file plugins_error_missing_symbol plugins_error_abi_mismatch
                plugins_error_init_fails plugins_error_settings_wrong_type plugins_error_compute_fails
                plugins_grid_gradient plugins_flocking_np3 plugins_settings_good)
