# The Python module (docs/python.md): package `hapticloc` in <build>/python/hapticloc, the compiled
# part `_hapticloc` beside its pure-Python files. For Debian's /usr/bin/python3 with pybind11 and numpy.
set(Python3_EXECUTABLE ${HAPTICLOC_PYTHON})
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(WARNING "hapticloc: Python module not built (needs ${HAPTICLOC_PYTHON}, python3-dev and pybind11-dev: "
                  "bash scripts/setup.sh installs them)")
  return()
endif()

set(_pkg ${PROJECT_BINARY_DIR}/python/hapticloc)
pybind11_add_module(hapticloc_python MODULE NO_EXTRAS src/module.cpp)  # no LTO: links in seconds
set_target_properties(hapticloc_python PROPERTIES OUTPUT_NAME _hapticloc LIBRARY_OUTPUT_DIRECTORY ${_pkg})
target_link_libraries(hapticloc_python PRIVATE hapticloc::eval hapticloc_options)
target_compile_definitions(hapticloc_python PRIVATE HAPTICLOC_VERSION="${PROJECT_VERSION}")

# The pure-Python files, copied at build time so an edit is picked up by the next build.
file(GLOB _py CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hapticloc/*.py)
set(_copied)
foreach(_f ${_py})
  get_filename_component(_n ${_f} NAME)
  add_custom_command(OUTPUT ${_pkg}/${_n} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_f} ${_pkg}/${_n}
                     DEPENDS ${_f} VERBATIM)
  list(APPEND _copied ${_pkg}/${_n})
endforeach()
add_custom_target(hapticloc_python_files ALL DEPENDS ${_copied})
add_dependencies(hapticloc_python hapticloc_python_files)

# Installed under the prefix where Debian's interpreter looks (/usr/local/lib/python3.X/dist-packages for
# the default prefix), or into HAPTICLOC_PYTHON_INSTALL_DIR (relative to the prefix, or absolute; set at the top).
install(TARGETS hapticloc_python LIBRARY DESTINATION ${HAPTICLOC_PYTHON_INSTALL_DIR}/hapticloc)
install(FILES ${_py} DESTINATION ${HAPTICLOC_PYTHON_INSTALL_DIR}/hapticloc)

# pytest over python/tests (label "python": the sanitizer stage leaves it out). ctest fails on any
# non-zero exit, including pytest's 5 (nothing collected).
if(HAPTICLOC_BUILD_TESTS)
  add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python PROPERTIES LABELS python
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;HAPTICLOC_CLI=$<TARGET_FILE:hapticloc_cli>;MPLBACKEND=Agg")
endif()
