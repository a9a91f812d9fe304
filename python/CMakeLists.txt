# The Python module `import quadnav` (docs/python.md): the extension _quadnav (pybind11, from
# Debian's pybind11-dev) and the package python/quadnav/, laid out in the build tree as
# build/python/quadnav/ (PYTHONPATH=build/python) and installed into
# PREFIX/lib/python3.X/site-packages/quadnav/ (QUADNAV_PYTHON_INSTALL_DIR). For /usr/bin/python3,
# as the project's other Python (design "Dependencies").
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
find_package(Python3 3.11 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.10 CONFIG)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "quadnav: no Python module (scripts/setup installs pybind11-dev and python3-dev)")
  return()
endif()

# One translation unit. NO_EXTRAS: no link-time optimisation (it doubled the link for nothing the
# module's thin calls gain). pybind11's and Python's headers come from imported targets, so they are
# included as system headers and the project's warnings (-Werror, -Wconversion, ...) see only ours.
pybind11_add_module(quadnav_python MODULE NO_EXTRAS quadnav_module.cpp)
set(QUADNAV_PYTHON_DIR ${PROJECT_BINARY_DIR}/python)
set_target_properties(quadnav_python PROPERTIES OUTPUT_NAME _quadnav
                      LIBRARY_OUTPUT_DIRECTORY ${QUADNAV_PYTHON_DIR}/quadnav)
target_link_libraries(quadnav_python PRIVATE quadnav_replay quadnav_sim)
quadnav_target_flags(quadnav_python)
# The modules' archives are compiled as position-independent code, so that this shared object can
# link them (quadnav_module_pic, cmake/QuadnavModule.cmake: -fPIC with -fno-semantic-interposition,
# which keeps calls within a module direct); their symbols are hidden in the module
# (--exclude-libs), which exports only PyInit__quadnav.
target_link_options(quadnav_python PRIVATE -Wl,--exclude-libs,ALL)

# The package beside the extension, so that build/python is importable as it is installed.
configure_file(quadnav/__init__.py ${QUADNAV_PYTHON_DIR}/quadnav/__init__.py COPYONLY)

set(QUADNAV_PYTHON_INSTALL_DIR
    ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages
    CACHE STRING "Where `cmake --install` puts the package quadnav/, relative to the prefix")
install(TARGETS quadnav_python LIBRARY DESTINATION ${QUADNAV_PYTHON_INSTALL_DIR}/quadnav)
install(FILES quadnav/__init__.py DESTINATION ${QUADNAV_PYTHON_INSTALL_DIR}/quadnav)

# tests/python/test_*.py: unittest, with /usr/bin/python3 and the build tree's package; one ctest
# test per file (label python).
if(QUADNAV_BUILD_TESTS AND NOT QUADNAV_SANITIZE)
  file(GLOB python_tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
  foreach(test_file IN LISTS python_tests)
    get_filename_component(test_name ${test_file} NAME_WE)
    add_test(NAME Python.${test_name}
             COMMAND ${Python3_EXECUTABLE} -B -m unittest -v ${test_name}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/tests/python)
    set_tests_properties(Python.${test_name} PROPERTIES LABELS python TIMEOUT 300
      ENVIRONMENT "PYTHONPATH=${QUADNAV_PYTHON_DIR};QUADNAV_EXE=$<TARGET_FILE:quadnav>;QUADNAV_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
