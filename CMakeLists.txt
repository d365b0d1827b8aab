cmake_minimum_required(VERSION 3.25)
project(ntraycer VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_BINARY_DIR)
  message(FATAL_ERROR "In-source builds are not supported: use cmake -S . -B build")
endif()

option(NT_NATIVE "Compile for this machine's CPU (-march=native) instead of portable x86-64-v2" OFF)
option(NT_WERROR "Treat warnings as errors" OFF)
set(NT_SANITIZE "" CACHE STRING "Sanitizers to enable, e.g. address,undefined")
option(NT_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)

find_package(glm CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(OpenImageIO CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
# Debian 12's OpenImageIO config lists /usr/include/opencv4 among its include folders even when
# OpenCV is not installed; drop include folders that do not exist instead of pulling in OpenCV.
foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(dirs OpenImageIO::OpenImageIO ${prop})
  if(dirs)
    set(kept "")
    foreach(d IN LISTS dirs)
      if(EXISTS "${d}")
        list(APPEND kept "${d}")
      endif()
    endforeach()
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${prop} "${kept}")
  endif()
endforeach()
find_package(TBB CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(doctest CONFIG REQUIRED)
find_package(TinyGLTF CONFIG REQUIRED)
find_package(draco CONFIG REQUIRED)  # KHR_draco_mesh_compression (libdraco-dev)
find_package(meshoptimizer CONFIG REQUIRED)  # EXT_meshopt_compression (libmeshoptimizer-dev)
find_package(tinyobjloader CONFIG REQUIRED)

add_library(nt_options INTERFACE)
target_compile_options(nt_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
# No contraction of a*b+c into fused multiply-adds: the watertight triangle test needs its edge
# functions rounded the same way for both triangles that share an edge, and the four-wide SSE
# test must compute the scalar test's bits. With -DNT_NATIVE=ON (FMA available) GCC's default
# (-ffp-contract=fast) broke both: 11 misses at shared vertices, BVH != brute force (tests).
target_compile_options(nt_options INTERFACE -ffp-contract=off)
# Math functions need not set errno (nothing reads it): a square root is then one instruction,
# without the test of its argument and the call to sqrtf that sets errno for a negative one
# (39 such calls in the render kernel). Every result is the same IEEE value.
target_compile_options(nt_options INTERFACE -fno-math-errno)
if(NT_WERROR)
  target_compile_options(nt_options INTERFACE -Werror)
endif()
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  if(NT_NATIVE)
    target_compile_options(nt_options INTERFACE -march=native)
  else()
    target_compile_options(nt_options INTERFACE -march=x86-64-v2)
  endif()
endif()
if(NT_SANITIZE)
  # GCC 12 reports false maybe-uninitialized warnings on std::variant moves under -fsanitize.
  target_compile_options(nt_options INTERFACE -fsanitize=${NT_SANITIZE} -fno-omit-frame-pointer)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(nt_options INTERFACE -Wno-maybe-uninitialized)
  endif()
  target_link_options(nt_options INTERFACE -fsanitize=${NT_SANITIZE})
endif()
if(NT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "NT_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage instrumentation everywhere; only the fuzz executables link libFuzzer's main.
  target_compile_options(nt_options INTERFACE -fsanitize=fuzzer-no-link)
endif()
string(REPLACE "-O2" "-O3" CMAKE_CXX_FLAGS_RELEASE "${CMAKE_CXX_FLAGS_RELEASE}")
string(REPLACE "-O2" "-O3" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")
if(NOT CMAKE_CXX_FLAGS_RELEASE MATCHES "-O3")
  set(CMAKE_CXX_FLAGS_RELEASE "${CMAKE_CXX_FLAGS_RELEASE} -O3")
endif()

configure_file(include/ntraycer/version.h.in ${CMAKE_BINARY_DIR}/generated/ntraycer/version.h @ONLY)

file(GLOB_RECURSE NT_LIB_SOURCES CONFIGURE_DEPENDS src/core/*.cpp src/geometry/*.cpp src/accel/*.cpp
     src/material/*.cpp src/scene/*.cpp src/io/*.cpp src/render/*.cpp
     src/job/*.cpp)
add_library(ntraycer_lib STATIC ${NT_LIB_SOURCES})
target_include_directories(ntraycer_lib PUBLIC include ${CMAKE_BINARY_DIR}/generated)
target_compile_definitions(ntraycer_lib PUBLIC GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)
find_package(Threads REQUIRED)
target_link_libraries(ntraycer_lib PUBLIC glm::glm nlohmann_json::nlohmann_json TBB::tbb
                      Threads::Threads ${CMAKE_DL_LIBS} nt_options
                      PRIVATE TinyGLTF::TinyGLTF tinyobjloader::tinyobjloader draco::draco
                              meshoptimizer::meshoptimizer)

# Image modules, loaded on demand (include/ntraycer/io/image_module.h) and built next to the
# executables: lib<name>.so from <source>, linked to <library>.
function(nt_image_module name source library)
  add_library(${name} MODULE ${source})
  target_include_directories(${name} PRIVATE include)
  target_link_libraries(${name} PRIVATE ${library} nt_options)
  set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}
                        PREFIX "lib" CXX_VISIBILITY_PRESET hidden)
  add_dependencies(ntraycer_lib ${name})
endfunction()
# OpenImageIO: linking it into the executables made every process start 0.4 s slower.
nt_image_module(ntraycer_oiio src/oiio/oiio_module.cpp OpenImageIO::OpenImageIO)
# .exr through the OpenEXR library: its 10 shared libraries load in milliseconds, where
# OpenImageIO's 261 cost 0.36 s of CPU beside every .exr render.
nt_image_module(ntraycer_exr src/exr/exr_module.cpp OpenEXR::OpenEXR)

# Large allocations on transparent huge pages (see the file); compiled into every executable,
# except where sanitizers or libFuzzer bring their own allocator.
if(NOT NT_SANITIZE AND NOT NT_FUZZ)
  target_sources(ntraycer_lib INTERFACE ${CMAKE_SOURCE_DIR}/src/alloc/huge_pages.cpp)
endif()

# The command line: one file per subcommand over the library (src/app/).
file(GLOB NT_APP_SOURCES CONFIGURE_DEPENDS src/app/*.cpp)
add_executable(ntraycer ${NT_APP_SOURCES})
target_link_libraries(ntraycer PRIVATE ntraycer_lib CLI11::CLI11)

add_executable(ntraycer_bench bench/bench.cpp)
target_link_libraries(ntraycer_bench PRIVATE ntraycer_lib CLI11::CLI11)
# Optional reference tracer for the benchmark only (never for the renderer): Debian's libembree-dev.
find_package(embree 3 CONFIG QUIET)
if(embree_FOUND)
  target_sources(ntraycer_bench PRIVATE bench/embree_backend.cpp)
  target_compile_definitions(ntraycer_bench PRIVATE NT_HAVE_EMBREE)
  target_link_libraries(ntraycer_bench PRIVATE embree)
  message(STATUS "ntraycer_bench: Embree ${embree_VERSION} comparison enabled")
endif()

if(NT_FUZZ)
  foreach(target scene_json gltf glb obj)
    add_executable(fuzz_${target} fuzz/fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE ntraycer_lib)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    target_compile_definitions(fuzz_${target} PRIVATE NT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    target_link_libraries(fuzz_${target} PRIVATE nlohmann_json::nlohmann_json)
  endforeach()
endif()

enable_testing()
file(GLOB NT_TEST_SOURCES CONFIGURE_DEPENDS tests/unit/*.cpp)
add_executable(ntraycer_tests ${NT_TEST_SOURCES})
target_link_libraries(ntraycer_tests PRIVATE ntraycer_lib doctest::doctest)
target_compile_definitions(ntraycer_tests PRIVATE NT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
include(doctest)
doctest_discover_tests(ntraycer_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
# A filter that selects no case fails (tests/unit/test_main.cpp), so a test name that CTest
# splits or mangles cannot pass vacuously; this entry checks the guard itself.
add_test(NAME unit.empty_filter_fails COMMAND ntraycer_tests --test-case=no-such-test-case)
set_tests_properties(unit.empty_filter_fails PROPERTIES WILL_FAIL TRUE)

# The geometry and BVH tests once more with FMA instructions enabled (-mavx2 -mfma win over the
# -march=x86-64-v2 default), where this CPU has FMA (Release builds; the sanitizer build skips it): they fail if multiply-add contraction
# creeps back into the watertight or four-wide triangle tests (it did with -DNT_NATIVE=ON before
# -ffp-contract=off). The code under test is inlined into these translation units.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND EXISTS /proc/cpuinfo AND NOT NT_NATIVE AND NOT NT_SANITIZE
   AND NOT NT_FUZZ)
  file(STRINGS /proc/cpuinfo nt_cpu_flags REGEX "^flags" LIMIT_COUNT 1)
  if(nt_cpu_flags MATCHES " fma( |$)" AND nt_cpu_flags MATCHES " avx2( |$)")
    add_executable(ntraycer_fma_tests tests/unit/test_main.cpp tests/unit/test_geometry.cpp
                                      tests/unit/test_accel.cpp)
    target_compile_options(ntraycer_fma_tests PRIVATE -mavx2 -mfma)
    target_link_libraries(ntraycer_fma_tests PRIVATE ntraycer_lib doctest::doctest)
    target_compile_definitions(ntraycer_fma_tests PRIVATE NT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    add_test(NAME geometry.fma_build COMMAND ntraycer_fma_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  endif()
endif()

find_program(NT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT NT_PYTHON)
  find_program(NT_PYTHON NAMES python3 REQUIRED)
endif()
# Every C++ file as clang-format (the repository's .clang-format) writes it.
find_program(NT_CLANG_FORMAT NAMES clang-format)
if(NT_CLANG_FORMAT)
  add_test(NAME style.clang_format COMMAND bash ${CMAKE_SOURCE_DIR}/tests/check_format.sh ${CMAKE_SOURCE_DIR})
endif()
# No module includes one above it (docs/architecture.md).
add_test(NAME style.module_layers COMMAND ${NT_PYTHON} ${CMAKE_SOURCE_DIR}/tests/check_layers.py ${CMAKE_SOURCE_DIR})
# The documents that must agree with the code: the scene format's tables with the schema, the
# command-line reference with every subcommand's --help.
add_test(NAME docs.scene_format_matches_schema
         COMMAND ${NT_PYTHON} ${CMAKE_SOURCE_DIR}/tools/gen_scene_format.py --check ${CMAKE_SOURCE_DIR})
add_test(NAME docs.links_resolve COMMAND ${NT_PYTHON} ${CMAKE_SOURCE_DIR}/tests/check_doc_links.py ${CMAKE_SOURCE_DIR})
add_test(NAME docs.cli_matches_help
         COMMAND ${NT_PYTHON} ${CMAKE_SOURCE_DIR}/tests/check_cli_doc.py $<TARGET_FILE:ntraycer> ${CMAKE_SOURCE_DIR})
add_test(NAME schema.scenes_validate
         COMMAND ${NT_PYTHON} ${CMAKE_SOURCE_DIR}/tests/validate_scenes.py ${CMAKE_SOURCE_DIR})
add_test(NAME cli.exit_codes_and_outputs
         COMMAND ${NT_PYTHON} ${CMAKE_SOURCE_DIR}/tests/cli_test.py $<TARGET_FILE:ntraycer>
                 ${CMAKE_SOURCE_DIR})
add_test(NAME cli.interrupts_resume_parts_limits
         COMMAND ${NT_PYTHON} ${CMAKE_SOURCE_DIR}/tests/reliability_test.py $<TARGET_FILE:ntraycer>
                 ${CMAKE_SOURCE_DIR})
# Hostile input and failing disks (tests/hostile): one CTest per class of attack or accident.
foreach(nt_class nesting not_regular_files instancing_graph texture_header parse_memory
                 no_internal_error signal_while_loading full_disk stale_temp_files
                 output_paths_first bad_values interrupted_metadata)
  add_test(NAME hostile.${nt_class}
           COMMAND ${NT_PYTHON} ${CMAKE_SOURCE_DIR}/tests/hostile/hostile_test.py ${nt_class}
                   $<TARGET_FILE:ntraycer> ${CMAKE_SOURCE_DIR})
endforeach()
add_test(NAME cli.corrupted_files
         COMMAND ${NT_PYTHON} ${CMAKE_SOURCE_DIR}/tests/corrupt_test.py $<TARGET_FILE:ntraycer>
                 ${CMAKE_SOURCE_DIR})
if(NT_FUZZ)
  # Replay the fuzzers' regression files (every crash found) and seed folders once each.
  set(NT_FUZZ_DIRS_scene_json tests/data/fuzz/scene_json scenes scenes/hard tests/data/bad)
  set(NT_FUZZ_DIRS_gltf tests/data/fuzz/gltf assets/blender tests/data/gltf tests/data/bad_models)
  set(NT_FUZZ_DIRS_glb tests/data/fuzz/glb assets/blender tests/data/gltf tests/data/bad_models)
  set(NT_FUZZ_DIRS_obj tests/data/fuzz/obj assets/blender tests/data/gltf tests/data/bad_models)
  foreach(target scene_json gltf glb obj)
    add_test(NAME fuzz.${target}.regressions
             COMMAND fuzz_${target} -runs=0 ${NT_FUZZ_DIRS_${target}}
             WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  endforeach()
  # A fuzzer run that ends normally leaves no temporary file behind (each target writes its
  # input to TMPDIR/ntraycer-fuzz-PID.ext): run one in an empty TMPDIR, which must stay empty.
  add_test(NAME fuzz.no_temp_file_left
           COMMAND sh -c "d=$(mktemp -d) && TMPDIR=$d \"$0\" -runs=0 \"$1\" && left=$(ls -A \"$d\") && rm -rf \"$d\" && if [ -n \"$left\" ]; then echo \"left behind: $left\"; exit 1; fi"
                   $<TARGET_FILE:fuzz_obj> ${CMAKE_SOURCE_DIR}/tests/data/fuzz/obj)
endif()
add_test(NAME bench.smoke COMMAND ntraycer_bench --triangles 20000 --ray-count 20000)
# The renderer's own queries (RenderScene) against the bench's tracer, ray by ray, on a mesh large
# enough for leaves costed in groups of four (fails unless hit, t and blocked agree on every ray).
add_test(NAME bench.renderer_agreement
         COMMAND ntraycer_bench --triangles 70000 --foliage 0.5 --ray-kind incoherent --ray-count 30000 --renderer)
if(embree_FOUND)
  # Ray-by-ray agreement with Embree (fails if more than 1 in 10,000 rays differ other than ties).
  add_test(NAME bench.embree_agreement
           COMMAND ntraycer_bench --triangles 50000 --foliage 0.5 --ray-kind incoherent
                   --ray-count 50000 --embree)
  # The same against Embree's AVX2 code (NT_EMBREE_CONFIG reaches its device configuration;
  # max_isa caps the ISA, so the test runs on CPUs without AVX2 too).
  add_test(NAME bench.embree_agreement_avx2
           COMMAND ntraycer_bench --triangles 50000 --foliage 0.5 --ray-kind incoherent
                   --ray-count 50000 --embree)
  set_tests_properties(bench.embree_agreement_avx2 PROPERTIES ENVIRONMENT "NT_EMBREE_CONFIG=max_isa=avx2")
  # Against Embree's robust mode (RTC_SCENE_FLAG_ROBUST: its robust node test and watertight
  # triangles), the guarantees our traversal gives: a second Embree scene in the same run
  # (--embree-robust-too), whose disagreements count as the default's do.
  add_test(NAME bench.embree_robust_agreement
           COMMAND ntraycer_bench --triangles 50000 --foliage 0.5 --ray-kind incoherent
                   --ray-count 50000 --embree --embree-robust-too)
  # Our traversal over a tree from Embree's builder (--embree-tree) finds Embree's hits: the
  # conversion of Embree's tree into our nodes and leaves loses no primitive.
  add_test(NAME bench.embree_tree_agreement
           COMMAND ntraycer_bench --triangles 50000 --foliage 0.5 --ray-kind incoherent
                   --ray-count 50000 --embree --embree-tree)
  # A mesh 1e6 from the origin: where Embree (default or robust) and we differ, the exact hit
  # (float64, every triangle) must be ours, and robust Embree must not differ.
  add_test(NAME bench.embree_far_origin
           COMMAND ${NT_PYTHON} ${CMAKE_SOURCE_DIR}/tools/embree_far_origin.py
                   --bench $<TARGET_FILE:ntraycer_bench> --triangles 100000 --rays 100000
                   --out ${CMAKE_BINARY_DIR}/far_origin --check)
endif()
