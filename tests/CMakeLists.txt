# Boost.Test suites, one executable per area, each registered with CTest.
#
# A test case decorated `* boost::unit_test::label("long")` (a physics check that needs a large
# scene or a long run: seconds in a release build, minutes under the sanitizers) is registered
# apart, as <name>_long, with the CTest label `long`: the release suite runs it, the sanitized
# suite (scripts/test-sanitized.sh) leaves it out, since the scenes and terms it runs are stepped,
# briefly, by the short cases and by test_shipped_cases. The long entries are given a COST so
# that CTest starts them first. A suite of long cases alone is not built under the sanitizers.
function(spam_test name)
  file(READ ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp source)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${name}.cpp)
  string(REGEX MATCHALL "BOOST_(AUTO|DATA)_TEST_CASE(_TEMPLATE)?\\(" cases "${source}")
  string(REGEX MATCHALL "label\\(\"long\"\\)" long_cases "${source}")
  list(LENGTH cases n_cases)
  list(LENGTH long_cases n_long)
  if(SPAM_SANITIZE AND n_long EQUAL n_cases)
    return()
  endif()
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE spam_app Boost::unit_test_framework spam_warnings)
  target_compile_definitions(${name} PRIVATE BOOST_TEST_DYN_LINK SPAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(n_long EQUAL 0)
    add_test(NAME ${name} COMMAND ${name})
  else()
    if(n_long LESS n_cases)
      add_test(NAME ${name} COMMAND ${name} --run_test=!@long)
    endif()
    add_test(NAME ${name}_long COMMAND ${name} --run_test=@long)
    set_tests_properties(${name}_long PROPERTIES LABELS long COST 100)
  endif()
endfunction()

spam_test(test_integrators)
spam_test(test_minimize)
spam_test(test_neighbour_list)
spam_test(test_domain)
spam_test(test_threads)
spam_test(test_config)
spam_test(test_output)
spam_test(test_engine)
spam_test(test_potentials)
spam_test(test_table_potential)
spam_test(test_mixture)
spam_test(test_thermostats)
spam_test(test_stops)
spam_test(test_checkpoint)
spam_test(test_kernels)
spam_test(test_spam)
spam_test(test_channel_flow)
spam_test(test_hydrostatic_tank)
spam_test(test_two_liquids)
spam_test(test_tank_obstacle)
spam_test(test_moving_bodies)
spam_test(test_particle_sets)
spam_test(test_sod_shock_tube)
spam_test(test_dam_break)
spam_test(test_adaptive_step)
spam_test(test_cavity)
spam_test(test_taylor_green)
spam_test(test_free_expansion_spam)
spam_test(test_column_spam)
spam_test(test_solid)
spam_test(test_rayleigh_benard)
target_link_libraries(test_rayleigh_benard PRIVATE spam_reference)
spam_test(test_bad_input)
spam_test(test_harmonic_chain)
spam_test(test_chain_scenes)
spam_test(test_phi4_heat_flow)
spam_test(test_column_md)
spam_test(test_free_expansion_md)
spam_test(test_nose_hoover_oscillator)
spam_test(test_pressure)
spam_test(test_structure)
spam_test(test_local_fields)
spam_test(test_probes)
spam_test(test_rb_fd)
target_link_libraries(test_rb_fd PRIVATE spam_reference)
spam_test(test_alpha_shape)
target_link_libraries(test_alpha_shape PRIVATE CGAL::CGAL)
spam_test(test_shipped_cases)

# End to end: spam-run on the harmonic chain writes every output file; a typo is refused.
add_test(NAME spam_run_harmonic_chain
         COMMAND ${CMAKE_COMMAND} -DSPAM_RUN=$<TARGET_FILE:spam-run> -DSOURCE=${PROJECT_SOURCE_DIR}
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}/e2e -P ${CMAKE_CURRENT_SOURCE_DIR}/spam_run_e2e.cmake)

# postproc/: the Fig. 4 script draws a PNG from spam-run's thermo files (needs matplotlib).
find_program(SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(SYSTEM_PYTHON)
  add_test(NAME postproc_fig4
           COMMAND ${SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/postproc/fig4_energy_error.py
                   --spam-run $<TARGET_FILE:spam-run> --case ${PROJECT_SOURCE_DIR}/cases/harmonic-chain
                   --out ${CMAKE_CURRENT_BINARY_DIR}/fig4 --check-slope)
  # The work-precision diagrams, reduced (--quick: a 701-atom chain at four time steps per
  # integrator, the 800-particle MD column at two, the 500-particle SPAM column for 20 time units;
  # about 5 s of CPU): every PNG and CSV written, and the chain's phase error converging at each
  # integrator's order (--check). It reads frames with VTK's Python module (python3-vtk9).
  add_test(NAME postproc_work_precision
           COMMAND ${SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/postproc/work_precision.py --quick --check
                   --spam-run $<TARGET_FILE:spam-run> --out ${CMAKE_CURRENT_BINARY_DIR}/wp)
  set_tests_properties(postproc_work_precision PROPERTIES TIMEOUT 120)
  # The benchmark scripts on short runs: Couette at L / dp = 20 (measured 0.2%
  # RMS at worst; 0.5% allowed, as in test_channel_flow) and the dam break at a = 12 dp (6.1%;
  # 10% allowed, as in test_dam_break), each a PNG.
  set(bench_dir ${CMAKE_CURRENT_BINARY_DIR}/benchmark-scripts)
  add_test(NAME postproc_couette_run
           COMMAND spam-run ${PROJECT_SOURCE_DIR}/cases/couette -q --force -o ${bench_dir}/couette --set particles.rows=20
                   --set box.hi=[8.0,20.0] --set terms.0.mirrors.1.offset=-20.0
                   --set stages.0.duration=100 --set stages.0.frame_interval=5)
  add_test(NAME postproc_channel_flow
           COMMAND ${SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/postproc/channel_flow.py ${bench_dir}/couette --width 20
                   --max-rms 0.005 -o ${bench_dir}/couette.png)
  add_test(NAME postproc_dam_break_run
           COMMAND spam-run ${PROJECT_SOURCE_DIR}/cases/dam-break -q --force -o ${bench_dir}/dam-break --set particles.columns=12
                   --set particles.rows=24 --set box.hi=[72.0,36.0] --set terms.0.mirrors.2.offset=-72.0 --set operations.2.position=72.0
                   --set terms.0.gravity.acceleration=[0.0,-0.08333333333333333] --set initial.0.value=1.0022222222222222
                   --set initial.0.gradient=[0.0,-9.259259259259259e-05] --set stages.0.duration=40 --set stages.0.frame_interval=40)
  add_test(NAME postproc_dam_break
           COMMAND ${SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/postproc/dam_break.py ${bench_dir}/dam-break --width 12 --gravity 0.08333333333333333
                   --max-rms 0.10 -o ${bench_dir}/dam-break.png)
  # The dam break of Lobovsky et al. with mirrors and in a tank of wall particles (several
  # particle sets) to t = 4 (before the water reaches the wall), and the script's comparison of
  # the wall's sensor with the experiment's band (long, as below).
  add_test(NAME postproc_dam_break_pressure_run
           COMMAND spam-run ${PROJECT_SOURCE_DIR}/cases/dam-break/lobovsky.toml -q --force -o ${bench_dir}/lobovsky
                   --set stages.0.duration=4 --set stages.0.frame_interval=4)
  add_test(NAME postproc_dam_break_pressure_walls_run
           COMMAND spam-run ${PROJECT_SOURCE_DIR}/cases/dam-break/lobovsky-wall-particles.toml -q --force -o ${bench_dir}/lobovsky-walls
                   --set stages.0.duration=4 --set stages.0.frame_interval=4)
  add_test(NAME postproc_dam_break_pressure
           COMMAND ${SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/postproc/dam_break_pressure.py ${bench_dir}/lobovsky ${bench_dir}/lobovsky-walls
                   -o ${bench_dir}/lobovsky.png)
  # The 3D dam break on a box for its first 100 steps (0.04 s), and the script's comparison with
  # the experiment (its tables and chart; test_dam_break checks the gauges over 0.5 s). Labelled
  # long: 22000 particles are minutes under the sanitizers.
  add_test(NAME postproc_kleefsman_run
           COMMAND spam-run ${PROJECT_SOURCE_DIR}/cases/kleefsman-dam-break -q --force -o ${bench_dir}/kleefsman
                   --set stages.0.duration=1.75 --set stages.0.frame_interval=1.75)
  add_test(NAME postproc_kleefsman
           COMMAND ${SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/postproc/kleefsman.py ${bench_dir}/kleefsman -o ${bench_dir}/kleefsman.png)
  # The Taylor-Green vortex at 50 x 50 over its first 3.2 time units, before the lattice gives:
  # the script's exact decay against the run's to 1e-3 (test_taylor_green measures 3e-4).
  add_test(NAME postproc_taylor_green_run
           COMMAND spam-run ${PROJECT_SOURCE_DIR}/cases/taylor-green -q --force -o ${bench_dir}/taylor-green --set particles.columns=50
                   --set particles.rows=50 --set box.hi=[50.0,50.0] --set terms.0.viscosity.shear=0.5
                   --set initial.0.wavevector=[0.12566370614359174,0.12566370614359174]
                   --set initial.1.wavevector=[0.12566370614359174,-0.12566370614359174]
                   --set initial.2.wavenumber=[0.25132741228718347,0.0] --set initial.3.wavenumber=[0.0,0.25132741228718347]
                   --set terms.0.shifting.coefficient=0 --set stages.0.duration=3.2 --set stages.0.thermo_interval=0.4
                   --set stages.0.frame_interval=3.2)
  add_test(NAME postproc_taylor_green
           COMMAND ${SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/postproc/taylor_green.py ${bench_dir}/taylor-green --max-error 1e-3
                   -o ${bench_dir}/taylor-green.png)
  # The cavity's start-up (t = 2 L / U, before its vortex has formed): the script reads the
  # gauges, prints the table and draws it (test_cavity checks the steady flow against Ghia's).
  add_test(NAME postproc_cavity_run
           COMMAND spam-run ${PROJECT_SOURCE_DIR}/cases/lid-driven-cavity -q --force -o ${bench_dir}/cavity --set stages.0.duration=100
                   --set stages.0.frame_interval=100)
  add_test(NAME postproc_cavity COMMAND ${SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/postproc/cavity.py ${bench_dir}/cavity -o ${bench_dir}/cavity.png)
  set_tests_properties(postproc_cavity_run PROPERTIES FIXTURES_SETUP cavity_run)
  set_tests_properties(postproc_cavity PROPERTIES FIXTURES_REQUIRED cavity_run)
  add_test(NAME postproc_sod_run COMMAND spam-run ${PROJECT_SOURCE_DIR}/cases/shock-tube -q --force -o ${bench_dir}/sod)
  add_test(NAME postproc_sod COMMAND ${SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/postproc/sod.py ${bench_dir}/sod --max-l1 0.006 -o ${bench_dir}/sod.png)
  # MD against SPAM field by field (postproc/compare_fields.py): both column cases at full size
  # (about 20 s and 9 s), the comparison with --check (each column in hydrostatic balance at the
  # release, its scaled density integrating to its area). Labelled long: the sanitized suite
  # steps these cases in test_shipped_cases.
  add_test(NAME postproc_fields_md_run COMMAND spam-run ${PROJECT_SOURCE_DIR}/cases/column-md -q --force -o ${bench_dir}/column-md)
  add_test(NAME postproc_fields_spam_run
           COMMAND spam-run ${PROJECT_SOURCE_DIR}/cases/column-spam-collapse -q --force -o ${bench_dir}/column-spam-collapse)
  add_test(NAME postproc_compare_fields
           COMMAND ${SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/postproc/compare_fields.py ${bench_dir}/column-md ${bench_dir}/column-spam-collapse
                   --check -o ${bench_dir}/collapse_fields.png)
  set_tests_properties(postproc_fields_md_run postproc_fields_spam_run PROPERTIES FIXTURES_SETUP column_fields LABELS long COST 50)
  set_tests_properties(postproc_compare_fields PROPERTIES FIXTURES_REQUIRED column_fields LABELS long)
  set_tests_properties(postproc_taylor_green_run PROPERTIES FIXTURES_SETUP taylor_green_run)
  set_tests_properties(postproc_taylor_green PROPERTIES FIXTURES_REQUIRED taylor_green_run)
  set_tests_properties(postproc_sod_run PROPERTIES FIXTURES_SETUP sod_run)
  set_tests_properties(postproc_sod PROPERTIES FIXTURES_REQUIRED sod_run)
  set_tests_properties(postproc_couette_run PROPERTIES FIXTURES_SETUP couette_run)
  set_tests_properties(postproc_channel_flow PROPERTIES FIXTURES_REQUIRED couette_run)
  set_tests_properties(postproc_dam_break_run PROPERTIES FIXTURES_SETUP dam_break_run)
  set_tests_properties(postproc_dam_break PROPERTIES FIXTURES_REQUIRED dam_break_run)
  set_tests_properties(postproc_dam_break_pressure_run postproc_dam_break_pressure_walls_run PROPERTIES FIXTURES_SETUP lobovsky_run LABELS long)
  set_tests_properties(postproc_dam_break_pressure PROPERTIES FIXTURES_REQUIRED lobovsky_run LABELS long)
  set_tests_properties(postproc_kleefsman_run PROPERTIES FIXTURES_SETUP kleefsman_run LABELS long)
  set_tests_properties(postproc_kleefsman PROPERTIES FIXTURES_REQUIRED kleefsman_run LABELS long)
else()
  # Shown as not run (disabled) rather than left out: the set-up script installs python3.
  add_test(NAME postproc_scripts COMMAND ${CMAKE_COMMAND} -E echo "no /usr/bin/python3: the postproc tests cannot run")
  set_tests_properties(postproc_scripts PROPERTIES DISABLED TRUE)
endif()

# Failing writes (fault injection): exit status 3, the files before whole, --restart exact.
add_test(NAME spam_run_fault
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fault_test.sh $<TARGET_FILE:spam-run> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/fault)

# Kill-anywhere soak: an MD and a SPAM run killed with SIGKILL at random moments and restarted
# each time must end with the outputs of a run never killed (3 kills here; 20 under `long`).
add_test(NAME spam_run_soak
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.sh $<TARGET_FILE:spam-run> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/soak 3)
add_test(NAME spam_run_soak_long
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.sh $<TARGET_FILE:spam-run> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/soak-long 20)
# Labelled `soak`: the sanitized suite leaves them out (three minutes there, and the restart test
# already runs the same restart paths under the sanitizers).
set_tests_properties(spam_run_soak PROPERTIES LABELS soak)
set_tests_properties(spam_run_soak_long PROPERTIES LABELS "long;soak" COST 60)

# Short fuzz runs under the sanitizers (tests/fuzz/replay_main.cpp drives each libFuzzer harness
# without libFuzzer: its seeds and regression inputs, then their mutations for 20 s); the
# ten-minute libFuzzer runs are in tests/fuzz/README.md.
if(SPAM_SANITIZE)
  foreach(harness case_loader checkpoint particle_files mesh)
    add_executable(fuzz_${harness}_replay fuzz/fuzz_${harness}.cpp fuzz/replay_main.cpp)
    target_link_libraries(fuzz_${harness}_replay PRIVATE spam_app)
  endforeach()
  set(fuzz_dir ${CMAKE_CURRENT_SOURCE_DIR}/fuzz)
  file(GLOB shipped_cases ${PROJECT_SOURCE_DIR}/cases/*/*.toml)
  add_test(NAME fuzz_case_loader_short COMMAND fuzz_case_loader_replay 20 1 ${shipped_cases} ${CMAKE_CURRENT_SOURCE_DIR}/bad-cases
                                               ${fuzz_dir}/regressions)
  add_test(NAME fuzz_checkpoint_seeds COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/checkpoint-seeds.sh $<TARGET_FILE:spam-run>
                                              ${CMAKE_CURRENT_BINARY_DIR}/checkpoint-seeds)
  add_test(NAME fuzz_checkpoint_short COMMAND fuzz_checkpoint_replay 20 1 ${CMAKE_CURRENT_BINARY_DIR}/checkpoint-seeds ${fuzz_dir}/regressions)
  set_tests_properties(fuzz_checkpoint_seeds PROPERTIES FIXTURES_SETUP checkpoint_seeds)
  set_tests_properties(fuzz_checkpoint_short PROPERTIES FIXTURES_REQUIRED checkpoint_seeds)
  add_test(NAME fuzz_particle_files_short COMMAND fuzz_particle_files_replay 20 1 ${fuzz_dir}/seeds/particle-files
                                                 ${fuzz_dir}/regressions/particle-files)
  add_test(NAME fuzz_mesh_short COMMAND fuzz_mesh_replay 20 1 ${fuzz_dir}/seeds/meshes ${fuzz_dir}/regressions/meshes)
  # VTK 9.1's XML reader leaks on some damaged files (tests/fuzz/README.md), and more when the
  # driver's allocation limit throws inside it: not spam's leaks.
  set_tests_properties(fuzz_particle_files_short PROPERTIES ENVIRONMENT_MODIFICATION "ASAN_OPTIONS=set:detect_leaks=0:abort_on_error=1")
endif()

# SIGINT / SIGTERM stop a run cleanly with complete outputs.
add_test(NAME spam_run_interrupt
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_test.sh $<TARGET_FILE:spam-run> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/interrupt)

# Checkpoints: SIGKILL or SIGINT mid-run, --restart, and bitwise-identical outputs; damaged
# checkpoints are refused.
add_test(NAME spam_run_restart
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/restart_test.sh $<TARGET_FILE:spam-run> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/restart)

# The domain decomposition: 1-4 ranks under mpirun against one process, and the refusals; where
# MPI was found (scripts/install-deps.sh installs it). Open MPI's own allocations at start-up
# are not spam's leaks.
if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE AND EXISTS /usr/bin/python3)
  add_test(NAME spam_run_mpi
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_test.sh $<TARGET_FILE:spam-run> ${MPIEXEC_EXECUTABLE} ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/mpi)
  # (Release: about 3 minutes. Sanitized, on 4 ranks and the bricks: about 6 minutes of CPU.)
  set_tests_properties(spam_run_mpi PROPERTIES PROCESSORS 2 TIMEOUT 1800)
else()
  add_test(NAME spam_run_mpi COMMAND ${CMAKE_COMMAND} -E echo "no MPI or no /usr/bin/python3: the decomposition test cannot run")
  set_tests_properties(spam_run_mpi PROPERTIES DISABLED TRUE)
endif()

# spam-shape: its command line on a text file and a short SPAM run; bad input exits 2.
add_test(NAME spam_shape_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/shape_cli_test.sh $<TARGET_FILE:spam-shape> $<TARGET_FILE:spam-run>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/shape-cli)

# postproc/render_collapse.py under ParaView's pvpython, headless (xvfb-run), on two tiny runs (an
# 800-particle MD column, 20 + 4 time units; the 640-particle SPAM column, 10 + 6); registered
# only where pvpython and xvfb-run are found (scripts/install-paraview.sh provides both).
find_program(PVPYTHON pvpython)
find_program(XVFB_RUN xvfb-run)
if(PVPYTHON AND XVFB_RUN)
  set(render_dir ${CMAKE_CURRENT_BINARY_DIR}/render)
  add_test(NAME render_collapse_md_run
           COMMAND spam-run ${PROJECT_SOURCE_DIR}/cases/column-md -q -o ${render_dir}/md
                   --set particles.columns=20 --set particles.rows=40 --set box.hi=[20.0,60.0] --set terms.3.position=36.0
                   --set stages.0.duration=20 --set stages.0.frame_interval=20 --set stages.1.duration=4
                   --set stages.1.frame_interval=1)
  add_test(NAME render_collapse_spam_run
           COMMAND spam-run ${PROJECT_SOURCE_DIR}/cases/column-spam-collapse -q -o ${render_dir}/spam
                   --set stages.0.duration=10 --set stages.0.frame_interval=10 --set stages.1.duration=6
                   --set stages.1.frame_interval=2)
  set_tests_properties(render_collapse_md_run render_collapse_spam_run PROPERTIES FIXTURES_SETUP render_runs)
  add_test(NAME render_collapse
           COMMAND ${XVFB_RUN} -a ${PVPYTHON} ${PROJECT_SOURCE_DIR}/postproc/render_collapse.py ${render_dir}/md
                   ${render_dir}/spam -o ${render_dir}/png --md-release 20 --spam-release 10 --times 0 0.15)
  set_tests_properties(render_collapse PROPERTIES FIXTURES_REQUIRED render_runs)
  # postproc/render_3d.py on the 3D tank of wall particles (2 + 2 time units): the liquid clipped
  # open, its free surface, the walls hidden by name; the script refuses a nearly empty image.
  add_test(NAME render_3d_run
           COMMAND spam-run ${PROJECT_SOURCE_DIR}/cases/hydrostatic-tank/wall-particles-3d.toml -q -o ${render_dir}/tank-3d
                   --set stages.0.duration=2 --set stages.0.frame_interval=2 --set stages.1.duration=2 --set stages.1.frame_interval=2)
  set_tests_properties(render_3d_run PROPERTIES FIXTURES_SETUP render_3d_runs)
  add_test(NAME render_3d
           COMMAND ${XVFB_RUN} -a ${PVPYTHON} ${PROJECT_SOURCE_DIR}/postproc/render_3d.py ${render_dir}/tank-3d -o ${render_dir}/png-3d
                   --hide walls)
  set_tests_properties(render_3d PROPERTIES FIXTURES_REQUIRED render_3d_runs)
else()
  # Shown as not run (disabled) rather than left out: scripts/install-paraview.sh provides them.
  add_test(NAME render_collapse COMMAND ${CMAKE_COMMAND} -E echo "no pvpython or xvfb-run: the ParaView render cannot run")
  add_test(NAME render_3d COMMAND ${CMAKE_COMMAND} -E echo "no pvpython or xvfb-run: the ParaView render cannot run")
  set_tests_properties(render_collapse render_3d PROPERTIES DISABLED TRUE)
endif()

# Every test runs on one OpenMP thread: CTest runs as many tests at once as there are cores, and
# two-thread tests side by side oversubscribe them (OpenMP's waiting threads spin: a test then
# took two to three times as long). test_threads sets its own thread counts, up to 3, and is
# given two of CTest's slots.
# Their waiting threads sleep, as spam-run's do (app/src/main.cpp).
get_property(all_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${all_tests} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=PASSIVE")
set_tests_properties(test_threads PROPERTIES PROCESSORS 2)
if(SPAM_SANITIZE AND MPI_CXX_FOUND)
  # Four ranks, and the brick checks' 2 x 2 grids: every exchange path (mpi_test.sh says why).
  set_tests_properties(spam_run_mpi PROPERTIES ENVIRONMENT_MODIFICATION "ASAN_OPTIONS=set:detect_leaks=0;SPAM_MPI_RANKS=set:4")
endif()

# The postproc scripts and the ParaView renders, with the runs they read: label `script`. They
# test Python and pvpython against spam-run's files; the sanitized suite leaves them out, since
# the C++ paths of their runs are stepped there by test_shipped_cases and the scene tests (the
# cavity's run and the work-precision runs alone took about four minutes of CPU under the
# sanitizers).
foreach(t IN LISTS all_tests)
  if(t MATCHES "^(postproc|render)_")
    get_test_property(${t} LABELS labels)
    if(NOT labels)
      set(labels "")
    endif()
    list(APPEND labels script)
    set_tests_properties(${t} PROPERTIES LABELS "${labels}")
  endif()
endforeach()
