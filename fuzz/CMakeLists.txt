# libFuzzer targets for every parser (clang only): -DHAPTICLOC_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++
# Build only these (`--target hapticloc_fuzz`); scripts/test.sh runs each briefly, docs/errors.md has the long run.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HAPTICLOC_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
add_custom_target(hapticloc_fuzz)
foreach(target fuzz_log_reader fuzz_sidecar fuzz_map_file fuzz_sim_config fuzz_option_values)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE hapticloc::map hapticloc::sim hapticloc_options)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  add_dependencies(hapticloc_fuzz ${target})
endforeach()
# The option layer of the CLI: its strict parsers and the shared filter/model options.
target_sources(fuzz_option_values PRIVATE ${PROJECT_SOURCE_DIR}/apps/hapticloc/options.cpp)
target_include_directories(fuzz_option_values PRIVATE ${PROJECT_SOURCE_DIR}/apps/hapticloc)
target_link_libraries(fuzz_option_values PRIVATE hapticloc::eval CLI11::CLI11)
