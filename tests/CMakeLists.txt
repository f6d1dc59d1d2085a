if(NOT TRACKSETTLE_RUNTIME_ONLY)
  add_executable(test_dem main.cpp dem/test_contact.cpp dem/test_neighbor.cpp
    dem/test_energy.cpp dem/test_threads.cpp dem/test_scene.cpp dem/test_bonds.cpp dem/test_clumps.cpp dem/test_servo.cpp dem/test_rolling.cpp dem/test_law.cpp dem/test_domain.cpp dem/test_surface.cpp dem/test_adaptive_skin.cpp)
  target_link_libraries(test_dem PRIVATE ts_dem Catch2::Catch2 ts_warnings ts_native)
  # Tests run two at a time on a 2-core machine: OpenMP threads must not spin while waiting, or
# two oversubscribed tests slow each other down many times over.
  catch_discover_tests(test_dem TEST_PREFIX "dem:" PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

  add_executable(test_track main.cpp track/test_grains.cpp track/test_sample.cpp)
  target_link_libraries(test_track PRIVATE ts_track Catch2::Catch2 ts_warnings ts_native)
  catch_discover_tests(test_track TEST_PREFIX "track:" PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE;OMP_NUM_THREADS=1")

  add_executable(test_calibrate main.cpp calibrate/test_fit.cpp calibrate/test_extrapolation.cpp calibrate/test_regime.cpp
  calibrate/test_factors.cpp calibrate/test_intervals.cpp calibrate/test_store_factors.cpp)
  target_link_libraries(test_calibrate PRIVATE ts_calibrate Catch2::Catch2 ts_warnings)
  target_compile_definitions(test_calibrate PRIVATE TRACKSETTLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(test_calibrate PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  catch_discover_tests(test_calibrate TEST_PREFIX "calibrate:")

  add_executable(test_common main.cpp common/test_stage_runner.cpp)
  target_link_libraries(test_common PRIVATE ts_common Catch2::Catch2 ts_warnings)
  catch_discover_tests(test_common TEST_PREFIX "common:")

  add_executable(test_results main.cpp results/test_results_db.cpp)
  target_link_libraries(test_results PRIVATE ts_results Catch2::Catch2 ts_warnings)
  catch_discover_tests(test_results TEST_PREFIX "results:")

  add_executable(test_campaign main.cpp campaign/test_plan.cpp campaign/test_farm.cpp)
  target_link_libraries(test_campaign PRIVATE ts_campaign ts_sim Catch2::Catch2 ts_warnings)
  catch_discover_tests(test_campaign TEST_PREFIX "campaign:")
  # Campaigns on the reduced model: local workers, a killed case, a killed campaign; and under
  # mpirun (exit 77, skipped, where this build has no MPI).
  add_test(NAME campaign:cli
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/campaign/campaign_cli_test.sh $<TARGET_FILE:tracksettle-offline> ${CMAKE_CURRENT_BINARY_DIR}/campaign_cli_out)
  add_test(NAME campaign:kill
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/campaign/campaign_kill_test.sh $<TARGET_FILE:tracksettle-offline> ${CMAKE_CURRENT_BINARY_DIR}/campaign_kill_out local)
  add_test(NAME campaign:mpi
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/campaign/campaign_kill_test.sh $<TARGET_FILE:tracksettle-offline> ${CMAKE_CURRENT_BINARY_DIR}/campaign_mpi_out mpi)
  set_tests_properties(campaign:cli campaign:kill campaign:mpi PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
  set_tests_properties(campaign:mpi PROPERTIES SKIP_RETURN_CODE 77)
  # Two campaign tests at once would each run 2-3 processes on the 2 cores: they run alone.
  set_tests_properties(campaign:kill campaign:mpi PROPERTIES RUN_SERIAL TRUE)

  add_executable(test_fem main.cpp fem/test_fem.cpp)
  target_link_libraries(test_fem PRIVATE ts_fem Catch2::Catch2 ts_warnings ts_native)
  catch_discover_tests(test_fem TEST_PREFIX "fem:" PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

  add_executable(test_coupled main.cpp coupled/test_interface.cpp)
  target_link_libraries(test_coupled PRIVATE ts_coupled Catch2::Catch2 ts_warnings ts_native)
  catch_discover_tests(test_coupled TEST_PREFIX "coupled:" PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE;OMP_NUM_THREADS=1")

  add_test(NAME cli:fem
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/fem_cli_test.sh $<TARGET_FILE:tracksettle-offline> ${CMAKE_CURRENT_BINARY_DIR}/fem_cli_out)

  add_test(NAME cli:fit
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/fit_cli_test.sh $<TARGET_FILE:tracksettle-offline>
            ${PROJECT_SOURCE_DIR}/calibration_data/sun_indraratna_nimbalkar_2016_cyclic_triaxial.csv
            ${CMAKE_CURRENT_BINARY_DIR}/fit_cli_out)

  # The command line on scene files, checked through its CSV output.
  add_test(NAME cli:dem_scenes
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/dem_cli_test.sh $<TARGET_FILE:tracksettle-offline>
            ${CMAKE_CURRENT_SOURCE_DIR}/cli ${CMAKE_CURRENT_BINARY_DIR}/cli_out)
  # SIGKILLs at random points of a checkpointed DEM run: resumable, no torn CSV rows, and the
  # resumed files equal the uninterrupted run's.
  add_test(NAME cli:dem_kill
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/dem_kill_test.sh $<TARGET_FILE:tracksettle-offline>
            ${CMAKE_CURRENT_SOURCE_DIR}/cli ${CMAKE_CURRENT_BINARY_DIR}/dem_kill_out)
  set_tests_properties(cli:dem_kill PROPERTIES TIMEOUT 300)
  add_test(NAME cli:fem_kill
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/fem_kill_test.sh $<TARGET_FILE:tracksettle-offline> ${CMAKE_CURRENT_BINARY_DIR}/fem_kill_out)
  set_tests_properties(cli:fem_kill PROPERTIES TIMEOUT 300)
  # The coupled TPSA model, reduced: outputs, trends, resume, bad configs, and the chain
  # sim -> fit --db -> tracksettle-runtime; and SIGKILLs at random points of a checkpointed run.
  add_test(NAME sim:cli
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim/sim_cli_test.sh $<TARGET_FILE:tracksettle-offline>
            $<TARGET_FILE:tracksettle-runtime> $<TARGET_FILE:tracksettle-traffic> ${CMAKE_CURRENT_BINARY_DIR}/sim_cli_out)
  add_test(NAME sim:kill
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim/sim_kill_test.sh $<TARGET_FILE:tracksettle-offline> ${CMAKE_CURRENT_BINARY_DIR}/sim_kill_out)
  # Discs that leave the box (the model's domain retires them): counted, booked, resumed across.
  add_test(NAME sim:lost
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim/sim_lost_test.sh $<TARGET_FILE:tracksettle-offline> ${CMAKE_CURRENT_BINARY_DIR}/sim_lost_out)
  set_tests_properties(sim:cli sim:kill sim:lost PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
  # The convergence bench's refusals of bad settings (no run: it stops before any work).
  add_test(NAME bench:convergence_args
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench/tpsa_convergence_args_test.sh ${CMAKE_CURRENT_BINARY_DIR}/bench_args_out)
  set_tests_properties(bench:convergence_args PROPERTIES TIMEOUT 60)
  # The demo's reduced variant, end to end (no deps or build step: ctest runs on a built tree).
  add_test(NAME demo:quick COMMAND ${PROJECT_SOURCE_DIR}/tools/demo.sh --quick ${CMAKE_CURRENT_BINARY_DIR}/demo_quick)
  set_tests_properties(demo:quick PROPERTIES TIMEOUT 600
    ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE;TRACKSETTLE_DEMO_NO_BUILD=1;TRACKSETTLE_BUILD_DIR=${PROJECT_BINARY_DIR}"
    PASS_REGULAR_EXPRESSION "demo: done")
  # Sample preparation on the stage runner: stopped twice and resumed equals the uninterrupted
  # run; SIGKILLs at random points leave a resumable checkpoint and the same final files.
  add_test(NAME cli:sample_resume
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/sample_resume_test.sh $<TARGET_FILE:tracksettle-offline>
            ${CMAKE_CURRENT_SOURCE_DIR}/cli ${CMAKE_CURRENT_BINARY_DIR}/sample_resume_out)
  add_test(NAME cli:sample_kill
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/sample_kill_test.sh $<TARGET_FILE:tracksettle-offline>
            ${CMAKE_CURRENT_SOURCE_DIR}/cli ${CMAKE_CURRENT_BINARY_DIR}/sample_kill_out)
  set_tests_properties(cli:sample_resume cli:sample_kill PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
endif()

# The runtime's tests build in the embedded configuration too.
add_executable(test_runtime main.cpp runtime/test_laws.cpp runtime/test_runtime.cpp runtime/test_defects.cpp runtime/test_adversarial.cpp runtime/test_condition_factor.cpp runtime/test_measurement.cpp runtime/test_auth.cpp)
target_link_libraries(test_runtime PRIVATE ts_runtime Catch2::Catch2 ts_warnings)
target_compile_definitions(test_runtime PRIVATE TRACKSETTLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(test_runtime TEST_PREFIX "runtime:")
# The shell tests start the programs by path; in a cross build (tools/build.sh --target
# aarch64) through the emulator, by wrapper scripts.
function(ts_program_for_test var target)
  if(CMAKE_CROSSCOMPILING_EMULATOR)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR "\" \"" emu)
    set(out ${CMAKE_CURRENT_BINARY_DIR}/emulated/${target})
    file(GENERATE OUTPUT ${out} CONTENT "#!/bin/sh\nexec \"${emu}\" \"$<TARGET_FILE:${target}>\" \"$@\"\n"
         FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
    set(${var} ${out} PARENT_SCOPE)
  else()
    set(${var} $<TARGET_FILE:${target}> PARENT_SCOPE)
  endif()
endfunction()
ts_program_for_test(TS_RUNTIME_FOR_TEST tracksettle-runtime)
ts_program_for_test(TS_TRAFFIC_FOR_TEST tracksettle-traffic)
add_test(NAME runtime:e2e_udpm
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/runtime/e2e_udpm.sh ${TS_RUNTIME_FOR_TEST}
          ${TS_TRAFFIC_FOR_TEST} ${CMAKE_CURRENT_BINARY_DIR}/e2e_udpm)
set_tests_properties(runtime:e2e_udpm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
# Spoofing publishers on the daemon's group, with and without keys (require_auth = true).
if(TRACKSETTLE_RUNTIME_ONLY)
  set(TS_PLAN_FOR_TEST -)
else()
  set(TS_PLAN_FOR_TEST $<TARGET_FILE:tracksettle-plan>)
endif()
add_test(NAME runtime:e2e_auth
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/runtime/e2e_auth.sh ${TS_RUNTIME_FOR_TEST}
          ${TS_TRAFFIC_FOR_TEST} ${TS_PLAN_FOR_TEST} ${CMAKE_CURRENT_BINARY_DIR}/e2e_auth)
set_tests_properties(runtime:e2e_auth PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)

# Measured settlement on the Sun et al. (2016) curves, leave one condition out: needs the
# calibrator, so only with the offline part.
if(NOT TRACKSETTLE_RUNTIME_ONLY)
  add_executable(test_assimilation main.cpp runtime/test_assimilation_sun.cpp)
  target_link_libraries(test_assimilation PRIVATE ts_calibrate ts_runtime Catch2::Catch2 ts_warnings)
  target_compile_definitions(test_assimilation PRIVATE TRACKSETTLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(test_assimilation PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  catch_discover_tests(test_assimilation TEST_PREFIX "runtime:")
endif()

# Planning queries (tools/plan) on databases built from known state.
if(NOT TRACKSETTLE_RUNTIME_ONLY)
  add_executable(test_plan main.cpp plan/test_plan.cpp plan/test_report.cpp plan/test_traffic.cpp)
  target_link_libraries(test_plan PRIVATE ts_plan_cmds ts_report ts_traffic Catch2::Catch2 ts_warnings)
  target_include_directories(test_plan PRIVATE ${PROJECT_SOURCE_DIR}/tools/plan)
  target_compile_definitions(test_plan PRIVATE TRACKSETTLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  catch_discover_tests(test_plan TEST_PREFIX "plan:")
endif()
if(NOT TRACKSETTLE_RUNTIME_ONLY)
  add_test(NAME plan:cli
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plan/plan_cli_test.sh $<TARGET_FILE:tracksettle-plan>
            $<TARGET_FILE:tracksettle-runtime> $<TARGET_FILE:tracksettle-traffic> ${CMAKE_CURRENT_BINARY_DIR}/plan_cli)
  set_tests_properties(plan:cli PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
endif()
if(NOT TRACKSETTLE_RUNTIME_ONLY)
  add_test(NAME plan:report_screenshot
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plan/report_screenshot_test.sh $<TARGET_FILE:tracksettle-report>
            $<TARGET_FILE:tracksettle-offline>
            ${PROJECT_SOURCE_DIR}/calibration_data/sun_indraratna_nimbalkar_2016_cyclic_triaxial.csv
            $<TARGET_FILE:tracksettle-runtime> ${CMAKE_CURRENT_BINARY_DIR}/report_screenshot)
  set_tests_properties(plan:report_screenshot PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
if(NOT TRACKSETTLE_RUNTIME_ONLY)
  add_test(NAME plan:report_cli
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plan/report_cli_test.sh $<TARGET_FILE:tracksettle-report>
            $<TARGET_FILE:tracksettle-runtime> ${CMAKE_CURRENT_BINARY_DIR}/report_cli)
  set_tests_properties(plan:report_cli PROPERTIES TIMEOUT 120)
endif()
add_test(NAME plan:traffic_cli
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plan/traffic_cli_test.sh ${TS_TRAFFIC_FOR_TEST}
          ${TS_RUNTIME_FOR_TEST} ${CMAKE_CURRENT_BINARY_DIR}/traffic_cli)
set_tests_properties(plan:traffic_cli PROPERTIES TIMEOUT 120)
