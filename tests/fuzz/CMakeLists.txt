# Fuzz targets (issue 8). Each target_<name>.c defines LLVMFuzzerTestOneInput (fuzz.h).
# SKIN_FUZZ=ON (clang): libFuzzer binaries fuzz_<name>, run by tools/fuzz.sh.
# Otherwise: fuzz_<name>_replay binaries that run the target over its seed corpus
# (tests/fuzz/corpus/<name>/) and every regression input there, as ctest fuzz_replay_<name>,
# and ctest fuzz_cli_<name> gives the same files to the skinvdb binary (cli_corpus.sh).
function(skin_fuzz_target name)
  if(SKIN_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.c)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    # Linked as C++: clang's C link leaves out UBSan's C++ runtime (__ubsan_vptr_type_cache),
    # so the C++ OpenImageIO module, opened with dlopen, failed to load and every image
    # input was refused before OpenImageIO saw it.
    set_target_properties(fuzz_${name} PROPERTIES LINKER_LANGUAGE CXX)
  else()
    add_executable(fuzz_${name} fuzz_${name}.c replay.c)
    # The NanoVDB seeds are generated (each grid is >= 270 KB: an upper node's table),
    # the committed corpus holds the small crafted and regression inputs.
    if(name STREQUAL "nvdb")
      add_test(NAME fuzz_replay_${name} COMMAND sh -c "mkdir -p tmp/fuzz_nvdb && '$<TARGET_FILE:make_nvdb>' tmp/fuzz_nvdb && '$<TARGET_FILE:fuzz_nvdb>' '${CMAKE_CURRENT_SOURCE_DIR}/corpus/nvdb' tmp/fuzz_nvdb"
               WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    else()
      add_test(NAME fuzz_replay_${name} COMMAND fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    endif()
    # lsan.supp: leaks inside libraries on corrupt input that skinvdb cannot fix (each explained there)
    set(lsan "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
    set_tests_properties(fuzz_replay_${name} PROPERTIES ENVIRONMENT "TMPDIR=${CMAKE_BINARY_DIR}/tests/tmp;${lsan}")
    # The same corpus through the skinvdb binary and the subcommands that read that kind of
    # file: a clean refusal after a memory error fails here (cli_corpus.sh). In the sanitizer
    # build only: that is where a memory error shows, and the Release build's 100 s of it
    # caught nothing the sanitizer build does not (the in-process replay above runs in both).
    if(SKIN_SANITIZE)
      add_test(NAME fuzz_cli_${name}
               COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_corpus.sh $<TARGET_FILE:skinvdb> ${name} $<TARGET_FILE:make_nvdb>)
      set_tests_properties(fuzz_cli_${name} PROPERTIES ENVIRONMENT "SKIN_TEST_TMP=${CMAKE_BINARY_DIR}/tests/tmp;${lsan}"
                           SKIP_RETURN_CODE 77) # tests/CMakeLists.txt's skip policy (a missing oiiotool)
    endif()
  endif()
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
endfunction()

skin_fuzz_target(scene skin_scene)
skin_fuzz_target(nvdb skin_voxel)
skin_fuzz_target(mesh skin_mesh)
skin_fuzz_target(mtl skin_mesh)
skin_fuzz_target(image skin_io)
skin_fuzz_target(lut skin_lut)
skin_fuzz_target(exr skin_film skin_io)
skin_fuzz_target(envmap skin_render)
skin_fuzz_target(vdb skin_voxelize)
skin_fuzz_target(sidecar skin_voxelize)
skin_fuzz_target(mlp skin_lut)
# voxelize/vdb_adapter.h is the voxelize library's own header, found from the source root.
target_include_directories(fuzz_vdb PRIVATE ${PROJECT_SOURCE_DIR})
