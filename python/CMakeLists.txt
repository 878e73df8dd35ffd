# The Python module `clothloop` (docs/python.md): pybind11 bindings of the scene, the
# flattening environment, perception and the planner. Built into build/python (import it with
# PYTHONPATH=build/python), installed into Python's platform site folder (Python3_SITEARCH).

pybind11_add_module(clothloop_python MODULE src/module.cpp src/env.cpp src/convert.cpp)
# The package clothloop/: __init__.py and vector.py (VectorEnv) beside the compiled _clothloop.
set_target_properties(clothloop_python PROPERTIES
  OUTPUT_NAME _clothloop
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/clothloop)
set(package_files clothloop/__init__.py clothloop/vector.py)
foreach(file ${package_files})
  configure_file(${file} ${CMAKE_BINARY_DIR}/python/${file} COPYONLY)
endforeach()
target_link_libraries(clothloop_python PRIVATE clothloop_app yaml-cpp)

# Relative to the install prefix, so `cmake --install build --prefix P` stays inside P; with the
# default prefix /usr/local this is Debian's site folder for local modules,
# /usr/local/lib/python3.11/dist-packages (Python3_SITEARCH).
set(CLOTHLOOP_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where cmake --install puts the Python module (relative: under the prefix)")
install(TARGETS clothloop_python LIBRARY DESTINATION ${CLOTHLOOP_PYTHON_INSTALL_DIR}/clothloop)
install(FILES ${package_files} DESTINATION ${CLOTHLOOP_PYTHON_INSTALL_DIR}/clothloop)

if(CLOTHLOOP_TESTS)
  # The pytest suite against the module just built; label `python` (not in `sanitize`).
  add_test(NAME python.pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python.pytest PROPERTIES
    LABELS python
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CLOTHLOOP_SOURCE_DIR=${PROJECT_SOURCE_DIR};CLOTHLOOP_PROGRAM=$<TARGET_FILE:clothloop>"
    TIMEOUT 600)
endif()
