# skinvdb — biophysical skin rendering with sparse voxel grids.
# One build: every dependency through find_package, every source listed by name.
cmake_minimum_required(VERSION 3.20)
project(skinvdb VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SKIN_WERROR "Treat warnings as errors (CI)" OFF)
option(SKIN_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

set(SKIN_WARNINGS -Wall -Wextra -Wshadow -Wno-unused-parameter)
if(SKIN_WERROR)
  list(APPEND SKIN_WARNINGS -Werror)
endif()
add_compile_options("$<$<COMPILE_LANGUAGE:C>:${SKIN_WARNINGS};-Wstrict-prototypes>")
add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:${SKIN_WARNINGS}>")
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options("$<$<COMPILE_LANGUAGE:C>:-fno-math-errno>")
endif()
option(SKIN_FUZZ "Build the fuzz targets as libFuzzer binaries (clang; tools/fuzz.sh)" OFF)
if(SKIN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SKIN_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SKIN_FUZZ needs clang (libFuzzer): CC=clang CXX=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# ---------------------------------------------------------------- dependencies
# Debian ships OpenVDB's find module outside CMake's default search path.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS C)
find_package(OpenEXR 3 CONFIG REQUIRED)
find_package(OpenImageIO 2.4 CONFIG REQUIRED)
find_package(embree 3 REQUIRED)
find_package(OpenVDB REQUIRED COMPONENTS openvdb nanovdb)
find_package(OpenMesh REQUIRED)
find_package(TBB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)

# Debian bug: OpenImageIO's target names /usr/include/opencv4, which is not installed.
foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(dirs OpenImageIO::OpenImageIO ${prop})
  if(dirs)
    list(FILTER dirs EXCLUDE REGEX "opencv4")
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${prop} "${dirs}")
  endif()
endforeach()

# The renderer runs for minutes: let the compiler inline across kernel files.
include(CheckIPOSupported)
check_ipo_supported(RESULT SKIN_IPO OUTPUT ipo_msg LANGUAGES C)
if(SKIN_IPO AND CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT SKIN_SANITIZE)
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION ON)
endif()

set(SKIN_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "The shared/ folder beside the checkout (spectra)")

# ---------------------------------------------------------------- libraries
# skin_host: context, errors, progress, atomic output, the biophysical model.
add_library(skin_host STATIC
  src/host/context.c
  src/host/progress.c
  src/io/atomic_file.c
  src/bio.c
)
target_include_directories(skin_host PUBLIC include)
target_compile_definitions(skin_host PUBLIC SKIN_VERSION="${PROJECT_VERSION}")
target_link_libraries(skin_host PUBLIC m)

# skin_kernel: what runs per sample (phase, interface BSDF, media, tracking). No I/O.
add_library(skin_kernel STATIC
  src/kernel/phase.c
  src/kernel/guide.c
  src/kernel/microfacet.c
  src/kernel/microfacet_albedo.c
  src/kernel/medium.c
  src/kernel/tracking.c
  src/kernel/light.c
)
target_include_directories(skin_kernel PUBLIC include PRIVATE src)
target_link_libraries(skin_kernel PUBLIC m)

# skinvdb_oiio: the OpenImageIO adapter as a module of its own, opened on first use
# (src/adapters/oiio_image.h says why: OIIO's 264 libraries cost 0.3 s per process start).
add_library(skinvdb_oiio MODULE src/adapters/oiio_image.cpp)
target_include_directories(skinvdb_oiio PRIVATE include src)
target_link_libraries(skinvdb_oiio PRIVATE OpenImageIO::OpenImageIO)
set_target_properties(skinvdb_oiio PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# skin_io: images (reading and PNG through the OIIO module, OpenEXRCore for EXR writes).
add_library(skin_io STATIC
  src/io/image.c
  src/io/exr_write.c
  src/io/exr_header.c
  src/io/png_check.c
  src/io/oiio_loader.c
)
target_include_directories(skin_io PUBLIC include PRIVATE src)
find_package(ZLIB REQUIRED)
target_compile_definitions(skin_io PRIVATE SKIN_OIIO_MODULE_PATH="$<TARGET_FILE:skinvdb_oiio>")
target_link_libraries(skin_io PUBLIC skin_host ${CMAKE_DL_LIBS} Threads::Threads PRIVATE OpenEXR::OpenEXRCore ZLIB::ZLIB)
add_dependencies(skin_io skinvdb_oiio)

# skin_mesh: skin meshes (OpenMesh adapter for OBJ/PLY/OFF), welding, checks, inner offset.
add_library(skin_mesh STATIC
  src/host/mesh.c
  src/host/mesh_normals.c
  src/host/mesh_scan.c
  src/adapters/openmesh_load.cpp
)
target_include_directories(skin_mesh PUBLIC include PRIVATE src)
target_link_libraries(skin_mesh PUBLIC skin_host PRIVATE OpenMeshCore)

# skin_lut: the slab simulator (and later the LUT, inversion, regressor).
add_library(skin_lut STATIC
  lut/slab.c
  lut/lut_axis.c
  lut/lut_eval.c
  lut/lut_invert.c
  lut/lut_joint.c
  lut/lut_gamut.c
  lut/lut_uncertainty.c
  lut/guided_filter.c
  lut/colour.c
  lut/mlp.c
  lut/lut_albedo.c

  lut/lut_walk.c
  lut/lut_reweight.c
  lut/lut_build.c
  lut/lut_file.c
)
target_include_directories(skin_lut PUBLIC include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(skin_lut PUBLIC skin_io skin_kernel skin_host PRIVATE OpenMP::OpenMP_C)
# The reweighting kernel's branch-free exponential vectorises only without trapping math.
set_source_files_properties(lut/lut_reweight.c PROPERTIES COMPILE_OPTIONS -fno-trapping-math)

# skin_scene: scene.json → a validated scene description (jansson).
add_library(skin_scene STATIC
  src/host/scene_load.c
  src/host/scene_read.c
)
target_include_directories(skin_scene PUBLIC include)
target_link_libraries(skin_scene PUBLIC skin_host PRIVATE PkgConfig::JANSSON)

# skin_film: pixel accumulation, AOVs, EXR/PNG output of renders, merging partial renders.
add_library(skin_film STATIC
  src/host/film.c
  src/host/film_file.c
  src/host/film_merge.c
)
target_include_directories(skin_film PUBLIC include)
target_link_libraries(skin_film PUBLIC skin_io skin_host)

# skin_render: what the renderer builds from a scene (lights, Embree scene, media) and runs.
add_library(skin_render STATIC
  src/host/envmap.c
  src/host/envmap_studio.c
  src/host/light_set.c
  src/host/shapes.c
  src/host/metrics.c
  src/host/render.c
  src/kernel/integrator.c
)
target_include_directories(skin_render PUBLIC include PRIVATE src)
target_link_libraries(skin_render PUBLIC skin_film skin_scene skin_mesh skin_voxel skin_kernel skin_io skin_host embree PRIVATE OpenMP::OpenMP_C)

# skin_voxelize: mesh + coefficient texture → sdf/melanin/blend/hemoglobin grids (.vdb, .nvdb);
# NanoVDB validation and `info` descriptions. vdb_adapter.cpp is the OpenVDB tree unit,
# vdb_scan.cpp the bounds-checked walk of a .vdb before OpenVDB reads it.
add_library(skin_voxelize STATIC
  voxelize/voxelize.c
  voxelize/nvdb.c
  voxelize/grid_file.c
  voxelize/vdb_adapter.cpp
  voxelize/vdb_scan.cpp
)
target_include_directories(skin_voxelize PUBLIC include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(skin_voxelize PUBLIC skin_mesh skin_voxel skin_io skin_host
  PRIVATE OpenVDB::openvdb OpenVDB::nanovdb TBB::tbb PkgConfig::JANSSON OpenMP::OpenMP_C)
# No link-time optimisation here: it would re-optimise OpenVDB's templates at every link.
set_target_properties(skin_voxelize PROPERTIES INTERPROCEDURAL_OPTIMIZATION OFF)

# skin_voxel: the renderer's validating .nvdb loader and the host build of the voxel volume
# (grids bound, constants in scene units, majorant blocks). The kernel half,
# src/kernel/voxel.c (PNanoVDB sampling and the block DDA), is compiled into skin_kernel:
# medium.c dispatches to it, so every user of the medium links it. PNanoVDB is header-only
# and included as <nanovdb/PNanoVDB.h>, hence the parent of OpenVDB's nanovdb include dir.
get_filename_component(SKIN_NANOVDB_PARENT "${OpenVDB_nanovdb_INCLUDE_DIR}" DIRECTORY)
target_sources(skin_kernel PRIVATE src/kernel/voxel.c)
target_include_directories(skin_kernel PRIVATE ${SKIN_NANOVDB_PARENT})
add_library(skin_voxel STATIC
  src/io/nvdb_load.c
  src/host/voxel_volume.c
)
target_include_directories(skin_voxel PUBLIC include PRIVATE ${SKIN_NANOVDB_PARENT})
target_link_libraries(skin_voxel PUBLIC skin_kernel skin_host PRIVATE PkgConfig::JANSSON OpenMP::OpenMP_C) # jansson: the ink band from the sidecar; OpenMP: the majorant blocks

# skin_edit: biological edits of coefficient textures (tan, vitiligo, freckles, flush,
# oxygenation, thickness, tattoo ink).
add_library(skin_edit STATIC
  src/host/edit.c
)
target_include_directories(skin_edit PUBLIC include)
target_link_libraries(skin_edit PUBLIC skin_io skin_host)

# The edits of skin_edit applied to voxelize's grids (`skinvdb edit head.vdb`), through the
# OpenVDB adapter of skin_voxelize; the per-value rules come from skin_edit.
target_sources(skin_voxelize PRIVATE voxelize/grid_edit.c)
target_link_libraries(skin_voxelize PUBLIC skin_edit)

# The uv medium (SPEC §5.2): the kernel half, src/kernel/uv.c (hashed direction, Embree casts
# to the layer boundaries, the Eq. 8 lerp, texture lookup), is in skin_kernel, which now
# calls Embree; the host build of its volume (boundary scenes, charts, texture, majorants)
# is in skin_render beside render.c.
target_sources(skin_kernel PRIVATE src/kernel/uv.c)
target_link_libraries(skin_kernel PUBLIC embree)
target_sources(skin_render PRIVATE src/host/uv_volume.c)

# skin_report: the voxel-vs-UV comparison report (signed difference, report.json, report.html).
add_library(skin_report STATIC
  src/host/report.c
  src/host/report_diff.c
  src/host/report_html.c
)
target_include_directories(skin_report PUBLIC include)
target_link_libraries(skin_report PUBLIC skin_io skin_host PRIVATE PkgConfig::JANSSON m)

# ---------------------------------------------------------------- the CLI
add_executable(skinvdb
  src/cli/main.c
  src/cli/args.c
  src/cli/json_out.c
  src/cli/cmd_bio.c
  src/cli/cmd_slab.c
  src/cli/cmd_render.c
  src/cli/cmd_envmap.c
  src/cli/cmd_compare.c
  src/cli/cmd_merge.c
  src/cli/cmd_voxelize.c
  src/cli/cmd_info.c
  src/cli/cmd_edit.c

  src/cli/cmd_lut.c

  src/cli/cmd_compare_modes.c
)
target_sources(skinvdb PRIVATE src/cli/cmd_lut_invert.c)
set_property(SOURCE src/cli/cmd_lut_invert.c APPEND PROPERTY COMPILE_DEFINITIONS
  SKIN_MLP_DEFAULT="${CMAKE_SOURCE_DIR}/lut/skin_mlp.bin")
target_include_directories(skinvdb PRIVATE src)
target_link_libraries(skinvdb PRIVATE skin_edit skin_voxelize skin_render skin_lut skin_film skin_scene skin_io skin_kernel skin_host PkgConfig::JANSSON OpenMP::OpenMP_C)
target_compile_definitions(skinvdb PRIVATE SKIN_SHARED_DIR="${SKIN_SHARED_DIR}")
target_link_libraries(skinvdb PRIVATE skin_report)

# ---------------------------------------------------------------- tests
include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
