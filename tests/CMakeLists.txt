# Unit tests mirror the modules; each binary prints "N passed, N failed".
function(skin_unit_test name source)
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE ${ARGN})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "SKIN_SHARED_DIR=${SKIN_SHARED_DIR};SKIN_SOURCE_DIR=${CMAKE_SOURCE_DIR};SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp")
endfunction()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

skin_unit_test(test_bio test_bio.c skin_host)
skin_unit_test(test_phase kernel/test_phase.c skin_kernel)
skin_unit_test(test_guide kernel/test_guide.c skin_kernel)
skin_unit_test(test_texture kernel/test_texture.c skin_kernel)
skin_unit_test(test_microfacet kernel/test_microfacet.c skin_kernel)
skin_unit_test(test_tracking kernel/test_tracking.c skin_kernel)
skin_unit_test(test_image io/test_image.c skin_io)
skin_unit_test(test_slab lut/test_slab.c skin_lut)
skin_unit_test(test_lut lut/test_lut.c skin_lut)
skin_unit_test(test_lut_spacing lut/test_lut_spacing.c skin_lut)
add_test(NAME cli_lut COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lut/test_lut_cli.sh $<TARGET_FILE:skinvdb>)
set_tests_properties(cli_lut PROPERTIES ENVIRONMENT "SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp")
skin_unit_test(test_render render/test_render.c skin_render skin_lut)
skin_unit_test(test_voxel_render render/test_voxel_render.c skin_render skin_voxelize)
if(SKIN_SANITIZE) # an eighth of the samples under the sanitizers (agreement still asserted, power not)
  set_property(TEST test_voxel_render APPEND PROPERTY ENVIRONMENT "SKIN_VOXEL_TEST_SPP_DIVISOR=8")
endif()
skin_unit_test(test_metrics host/test_metrics.c skin_render)
skin_unit_test(test_trends render/test_trends.c skin_render)
skin_unit_test(test_scene host/test_scene.c skin_scene)
skin_unit_test(test_film host/test_film.c skin_film Threads::Threads)
# make_parts writes partial renders through skin_film for the merge test (no render yet).
add_executable(make_parts host/make_parts.c)
target_link_libraries(make_parts PRIVATE skin_film)
add_test(NAME cli_merge COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_merge.sh $<TARGET_FILE:skinvdb> $<TARGET_FILE:make_parts>)
set_tests_properties(cli_merge PROPERTIES ENVIRONMENT "SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp")
skin_unit_test(test_light kernel/test_light.c skin_render)
skin_unit_test(test_mesh host/test_mesh.c skin_mesh)

# film_stats: pooled means of render files within their noise, for the command-line tests
# (tests/cli/film_stats.c); the scripts find it through $SKIN_FILM_STATS.
add_executable(film_stats cli/film_stats.c)
target_link_libraries(film_stats PRIVATE skin_film)
set(SKIN_FILM_STATS_ENV "SKIN_FILM_STATS=$<TARGET_FILE:film_stats>")

# Command-line behaviour: exit codes, one-line errors, no partial outputs.
add_test(NAME cli_errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh $<TARGET_FILE:skinvdb>)
set_tests_properties(cli_errors PROPERTIES ENVIRONMENT "SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp;${SKIN_FILM_STATS_ENV}")

# Distributed rendering on localhost with GNU parallel (by seed and by crop, then merge).
add_test(NAME cli_parallel COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_parallel.sh $<TARGET_FILE:skinvdb>)
set_tests_properties(cli_parallel PROPERTIES ENVIRONMENT "SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp;${SKIN_FILM_STATS_ENV}")

# make_nvdb writes the analytic NanoVDB fixtures (NanoVDB's header-only GridBuilder);
# test_voxel runs it into its temporary folder first.
add_executable(make_nvdb kernel/make_nvdb.cpp)
target_link_libraries(make_nvdb PRIVATE OpenVDB::nanovdb Threads::Threads)
skin_unit_test(test_voxel kernel/test_voxel.c skin_voxel)
target_compile_definitions(test_voxel PRIVATE SKIN_MAKE_NVDB="$<TARGET_FILE:make_nvdb>")
add_dependencies(test_voxel make_nvdb)
skin_unit_test(test_voxel_ink kernel/test_voxel_ink.c skin_voxelize skin_voxel)
skin_unit_test(test_voxel_ink_render render/test_voxel_ink_render.c skin_render skin_voxelize)

skin_unit_test(test_voxelize voxelize/test_voxelize.c skin_voxelize)
# The CLI: outputs read by vdb_print / nanovdb_print, info, error convention.
add_test(NAME cli_voxelize COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/voxelize/test_voxelize_cli.sh $<TARGET_FILE:skinvdb>)
set_tests_properties(cli_voxelize PROPERTIES ENVIRONMENT "SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp;SKIN_SOURCE_DIR=${CMAKE_SOURCE_DIR}")

# Tests take a real table from $SKIN_TEST_LUT when it is set; by default an analytic
# stand-in table (tests/lut/lut_fixture.h).
skin_unit_test(test_colour lut/test_colour.c skin_lut)
skin_unit_test(test_lut_eval lut/test_lut_eval.c skin_lut)
skin_unit_test(test_lut_invert lut/test_lut_invert.c skin_lut skin_io)
skin_unit_test(test_mlp lut/test_mlp.c skin_lut)
target_compile_definitions(test_lut_invert PRIVATE SKIN_TEST_HAVE_LUT_READ=1)
# The same tests on a real (reduced) table built by `lut build` first (a ctest fixture).
add_test(NAME lut_real_table COMMAND skinvdb lut build --melanin-bins 41 --blend-bins 6 --hemoglobin-bins 41
         --paths 65536 -o ${CMAKE_CURRENT_BINARY_DIR}/tmp/real_small.lut)
set_tests_properties(lut_real_table PROPERTIES FIXTURES_SETUP real_lut)
add_test(NAME test_lut_invert_real COMMAND test_lut_invert)
set_tests_properties(test_lut_invert_real PROPERTIES FIXTURES_REQUIRED real_lut
  ENVIRONMENT "SKIN_TEST_LUT=${CMAKE_CURRENT_BINARY_DIR}/tmp/real_small.lut;SKIN_SHARED_DIR=${SKIN_SHARED_DIR};SKIN_SOURCE_DIR=${CMAKE_SOURCE_DIR};SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp")

add_subdirectory(fuzz)

# Every broken file of tests/bad_inputs/ through every subcommand that reads its kind.
add_test(NAME bad_inputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs/run.sh $<TARGET_FILE:skinvdb>)
set_tests_properties(bad_inputs PROPERTIES ENVIRONMENT "SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp")

# SIGINT / SIGKILL during writers, a full disk, the render memory budget.
add_test(NAME cli_faults COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_faults.sh $<TARGET_FILE:skinvdb>)
set_tests_properties(cli_faults PROPERTIES ENVIRONMENT "SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp;SKIN_SOURCE_DIR=${CMAKE_SOURCE_DIR}")

skin_unit_test(test_edit host/test_edit.c skin_edit)
add_test(NAME cli_edit COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_edit_cli.sh $<TARGET_FILE:skinvdb>)
set_tests_properties(cli_edit PROPERTIES ENVIRONMENT "SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp")
skin_unit_test(test_grid_edit voxelize/test_grid_edit.c skin_voxelize skin_render skin_edit)
target_include_directories(test_grid_edit PRIVATE ${CMAKE_SOURCE_DIR})
add_test(NAME cli_edit_grid COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/voxelize/test_edit_grid_cli.sh $<TARGET_FILE:skinvdb>)
set_tests_properties(cli_edit_grid PROPERTIES ENVIRONMENT "SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp")

skin_unit_test(test_uv render/test_uv.c skin_render skin_voxelize)
if(SKIN_SANITIZE) # fewer samples under the sanitizers (the test still asserts, with more noise)
  set_property(TEST test_uv APPEND PROPERTY ENVIRONMENT "SKIN_UV_TEST_SPP=96")
endif()

skin_unit_test(test_uv_ink render/test_uv_ink.c skin_render skin_voxelize)

# skinvdb compare-modes: identical modes, voxel vs homogeneous report files, bad input.
add_test(NAME cli_compare_modes COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_compare_modes.sh $<TARGET_FILE:skinvdb>)
set_tests_properties(cli_compare_modes PROPERTIES ENVIRONMENT "SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp;${SKIN_FILM_STATS_ENV}")
if(SKIN_SANITIZE) # an eighth of the samples of the voxel-against-homogeneous run (agreement still asserted)
  set_property(TEST cli_compare_modes APPEND PROPERTY ENVIRONMENT "SKIN_TEST_SPP_DIVISOR=8")
endif()

# The main job end to end at toy sizes (under the sanitizers in the ASan build).
add_test(NAME cli_pipeline COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_pipeline.sh $<TARGET_FILE:skinvdb>)
set_tests_properties(cli_pipeline PROPERTIES ENVIRONMENT "SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp;SKIN_SOURCE_DIR=${CMAKE_SOURCE_DIR};${SKIN_FILM_STATS_ENV}")
if(SKIN_SANITIZE) # an eighth of the samples of its statistical renders (agreement still asserted)
  set_property(TEST cli_pipeline APPEND PROPERTY ENVIRONMENT "SKIN_TEST_SPP_DIVISOR=8")
endif()
# valgrind memcheck where it can run: the voxel tests (NanoVDB grids read from C through
# PNanoVDB, the accessors, the block DDA) link no OpenImageIO, whose libhwy stops valgrind.
if(NOT SKIN_SANITIZE)
  find_program(SKIN_VALGRIND valgrind)
  if(SKIN_VALGRIND)
    add_test(NAME memcheck_voxel COMMAND ${SKIN_VALGRIND} --tool=memcheck --error-exitcode=3 --quiet $<TARGET_FILE:test_voxel>)
    # a tenth of the transmittance samples: the same code paths under valgrind (test_voxel.c)
    set_tests_properties(memcheck_voxel PROPERTIES ENVIRONMENT
      "SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp;SKIN_VOXEL_TEST_SAMPLE_DIVISOR=10")
  endif()
endif()

# tests/fixtures.c: the scene files, voxelize and render calls and film comparisons the render tests share.
add_library(skin_test_fixtures STATIC fixtures.c)
target_include_directories(skin_test_fixtures PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(skin_test_fixtures PUBLIC skin_render skin_voxelize)
foreach(t test_render test_trends test_voxel_render test_voxel_ink test_voxel_ink_render test_uv test_uv_ink)
  target_link_libraries(${t} PRIVATE skin_test_fixtures)
endforeach()

# The default estimator (chromatic flights + volume NEE) against the previous one, every light and mode.
skin_unit_test(test_estimators render/test_estimators.c skin_test_fixtures)
if(SKIN_SANITIZE) # an eighth of the samples under the sanitizers (agreement still asserted, power not)
  set_property(TEST test_estimators APPEND PROPERTY ENVIRONMENT "SKIN_ESTIMATOR_TEST_SPP_DIVISOR=8")
endif()

# Lights, diffuse objects, normal maps, Russian roulette and the hero estimator against closed forms.
skin_unit_test(test_analytic render/test_analytic.c skin_test_fixtures)
if(SKIN_SANITIZE) # an eighth of the samples under the sanitizers (agreement still asserted, power not)
  set_property(TEST test_analytic APPEND PROPERTY ENVIRONMENT "SKIN_ANALYTIC_TEST_SPP_DIVISOR=8")
endif()

# tools/blender_import_vdb.py in Debian's Blender: grids, placement, a Cycles still, bad input.
# Release only: under the sanitizers it would add Blender's run time and watch only voxelize.
if(NOT SKIN_SANITIZE)
  add_test(NAME cli_blender COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_blender.sh $<TARGET_FILE:skinvdb>)
  set_tests_properties(cli_blender PROPERTIES LABELS blender
    ENVIRONMENT "SKIN_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp;SKIN_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endif()

# --- skip policy (begin; keep last: it covers every test above)
# A test that cannot run (part of) itself here — a tool or data file missing — exits 77 and
# is reported "Skipped" (tests/harness.h SKIN_SKIP, tests/cli/lib.sh skin_skip); under CI=true
# the same test fails instead. Never "0 passed, 0 failed" with exit 0.
get_property(skin_all_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${skin_all_tests} PROPERTIES SKIP_RETURN_CODE 77)
