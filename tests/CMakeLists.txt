# One folder of tests per module; each folder's CMakeLists.txt calls quadnav_add_test.
# QUADNAV_TEST_MODULES (CMakeLists.txt, resolved into quadnav_test_modules) chooses the folders; the
# order is the modules' order.

# The numerics the tests share (matrix exponentials and NEES of their sizes, eigenvalues), compiled
# once (support/numerics.hpp); built only where a test executable links it.
add_library(quadnav_test_numerics STATIC EXCLUDE_FROM_ALL support/numerics.cpp)
target_link_libraries(quadnav_test_numerics PUBLIC quadnav::math)
target_include_directories(quadnav_test_numerics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
quadnav_target_flags(quadnav_test_numerics)
foreach(module IN LISTS QUADNAV_ALL_TEST_MODULES)
  if(module IN_LIST quadnav_test_modules AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    # (read by quadnav_add_test in the folder's scope)
    set(quadnav_release_only_part OFF)
    if(NOT QUADNAV_SANITIZE AND module IN_LIST QUADNAV_SANITIZER_RUN_TEST_MODULES)
      set(quadnav_release_only_part ON)
    endif()
    add_subdirectory(${module})
  endif()
endforeach()
