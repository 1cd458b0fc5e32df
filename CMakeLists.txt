cmake_minimum_required(VERSION 3.22)
project(hapticloc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(HAPTICLOC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HAPTICLOC_BUILD_BENCH "Build Google Benchmark targets" ON)
option(HAPTICLOC_CLI_TESTS "Build the tests that run the CLI as a process (tests/cli, tests/robustness_cli)" ON)
option(HAPTICLOC_SLOW_TESTS "Build the paper's experiments as tests (tests/findings, label slow: minutes)" ON)
option(HAPTICLOC_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(HAPTICLOC_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(HAPTICLOC_BUILD_PYTHON "Build the Python module hapticloc into <build>/python (docs/python.md)" ON)
set(HAPTICLOC_PYTHON "/usr/bin/python3" CACHE FILEPATH "Interpreter the Python module is built for (Debian's, with numpy)")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nanoflann REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
# Optional: the per-node/per-block loops run in parallel where it is available (results do not
# depend on the thread count).
find_package(OpenMP COMPONENTS CXX QUIET)

# Warnings and sanitizers apply to our targets only.
add_library(hapticloc_options INTERFACE)
target_compile_options(hapticloc_options INTERFACE -Wall -Wextra -Wpedantic)
if(HAPTICLOC_SANITIZE)
  target_compile_options(hapticloc_options INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(hapticloc_options INTERFACE -fsanitize=address,undefined)
endif()
if(HAPTICLOC_FUZZ)
  # The libraries under test get coverage and ASan/UBSan instrumentation too, so a bug inside a parser is
  # reported where it happens, not only when it reaches the fuzz target.
  target_compile_options(hapticloc_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                         -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(hapticloc_options INTERFACE -fsanitize=address,undefined)
endif()

# One static library per layer; each links only layers to its left:
#   core -> io -> map -> models -> filter   (the runtime: a robot process that localizes links filter only)
#           io -> sim                        (the simulator)
#   filter + sim -> eval                     (experiments, figures, reports)
# hapticloc::hapticloc is the umbrella.
set(_hl_layers)
function(hapticloc_layer name)
  cmake_parse_arguments(L "" "" "DEPS" ${ARGN})
  file(GLOB _srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  if(NOT _srcs)  # a layer still being written: keep the target valid
    set(_srcs ${CMAKE_CURRENT_BINARY_DIR}/empty_${name}.cpp)
    file(WRITE ${_srcs} "// layer ${name} has no sources yet\n")
  endif()
  add_library(hapticloc_${name} STATIC ${_srcs})
  add_library(hapticloc::${name} ALIAS hapticloc_${name})
  set_target_properties(hapticloc_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${name})
  target_include_directories(hapticloc_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
  target_link_libraries(hapticloc_${name} PUBLIC ${L_DEPS} Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:hapticloc_options>)
  set(_hl_layers ${_hl_layers} hapticloc_${name} PARENT_SCOPE)
endfunction()

hapticloc_layer(core)
target_link_libraries(hapticloc_core PUBLIC nlohmann_json::nlohmann_json)
# glibc's vector math library (libmvec, part of libc6-dev): exp, log, sin and cos on 8 or 4 lanes where
# the CPU has AVX2, 16 or 8 where it has AVX-512 (chosen at load time; src/core/vector_math.cpp). GCC only (its function
# multiversioning); other compilers, and x86-64 CPUs without AVX2, use Eigen's packet math.
find_library(HAPTICLOC_LIBMVEC mvec)
if(HAPTICLOC_LIBMVEC AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/core/vector_math.cpp PROPERTIES COMPILE_DEFINITIONS HAPTICLOC_HAVE_LIBMVEC=1)
  target_link_libraries(hapticloc_core PRIVATE mvec)  # by name: installed consumers link -lmvec
  set(HAPTICLOC_USE_LIBMVEC ON)
endif()
hapticloc_layer(io DEPS hapticloc_core)
hapticloc_layer(sim DEPS hapticloc_io)
hapticloc_layer(map DEPS hapticloc_io)
# Header-only and private to the neighbour index: not part of the installed interface.
target_link_libraries(hapticloc_map PRIVATE $<BUILD_INTERFACE:nanoflann::nanoflann>)
hapticloc_layer(models DEPS hapticloc_map)
# The Localizer steps over io's LogRow: io is named, not only reached through models -> map.
hapticloc_layer(filter DEPS hapticloc_models hapticloc_io)
# core/parallel.hpp is core's: every layer (and its tests) compiles its loops with OpenMP.
foreach(_t hapticloc_core hapticloc_models hapticloc_filter)
  if(OpenMP_CXX_FOUND)
    target_link_libraries(${_t} PUBLIC OpenMP::OpenMP_CXX)
  else()
    target_compile_options(${_t} PRIVATE -Wno-unknown-pragmas)
  endif()
endforeach()
hapticloc_layer(eval DEPS hapticloc_filter hapticloc_sim)

add_library(hapticloc INTERFACE)
add_library(hapticloc::hapticloc ALIAS hapticloc)
target_link_libraries(hapticloc INTERFACE ${_hl_layers})

# The CLI: a thin shell, one source per subcommand.
file(GLOB _app_srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/apps/hapticloc/*.cpp)
add_executable(hapticloc_cli ${_app_srcs})
set_target_properties(hapticloc_cli PROPERTIES OUTPUT_NAME hapticloc)
target_link_libraries(hapticloc_cli PRIVATE hapticloc::hapticloc CLI11::CLI11 Threads::Threads hapticloc_options)
# `bench --matrix` runs the NumPy/SciPy reference from the source tree by default (--baseline-script).
target_compile_definitions(hapticloc_cli PRIVATE HAPTICLOC_BASELINE_SCRIPT="${PROJECT_SOURCE_DIR}/bench/baseline.py"
                           HAPTICLOC_VERSION="${PROJECT_VERSION}")
# `report` runs the Python module (python/): from the build tree, else where cmake --install puts it.
include(GNUInstallDirs)
set(_hl_pydir "lib/python3/dist-packages")
execute_process(COMMAND ${HAPTICLOC_PYTHON} -c "import sys; print(f'lib/python{sys.version_info[0]}.{sys.version_info[1]}/dist-packages')"
                OUTPUT_VARIABLE _hl_pydir OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
set(HAPTICLOC_PYTHON_INSTALL_DIR "${_hl_pydir}" CACHE STRING "Where cmake --install puts the Python package hapticloc")
if(IS_ABSOLUTE "${HAPTICLOC_PYTHON_INSTALL_DIR}")
  set(_hl_pyinst "${HAPTICLOC_PYTHON_INSTALL_DIR}")
else()
  set(_hl_pyinst "${CMAKE_INSTALL_PREFIX}/${HAPTICLOC_PYTHON_INSTALL_DIR}")
endif()
target_compile_definitions(hapticloc_cli PRIVATE HAPTICLOC_PYTHON="${HAPTICLOC_PYTHON}"
                           HAPTICLOC_PYTHON_DIRS="${PROJECT_BINARY_DIR}/python:${_hl_pyinst}")
# The report's real-data section reads the recording and its importer from the source tree.
set_source_files_properties(${PROJECT_SOURCE_DIR}/apps/hapticloc/cmd_report.cpp PROPERTIES
                            COMPILE_DEFINITIONS "HAPTICLOC_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")

if(HAPTICLOC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HAPTICLOC_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
    add_subdirectory(bench)
  endif()
endif()
if(HAPTICLOC_FUZZ)
  add_subdirectory(fuzz)
endif()
if(HAPTICLOC_BUILD_PYTHON AND NOT HAPTICLOC_FUZZ AND NOT HAPTICLOC_SANITIZE)
  add_subdirectory(python)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(DIRECTORY include/hapticloc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS ${_hl_layers} hapticloc EXPORT hapticlocTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS hapticloc_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT hapticlocTargets NAMESPACE hapticloc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hapticloc)
configure_package_config_file(cmake/hapticlocConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/hapticlocConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hapticloc)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hapticlocConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hapticlocConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/hapticlocConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hapticloc)
