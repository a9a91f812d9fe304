# End-to-end tests of the command-line program: they run the built `quadnav` binary.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
quadnav_add_test(apps_test SOURCES ${test_sources} DEPS quadnav::io quadnav::math quadnav::records quadnav::ulog LABELS apps COST 5)
target_compile_definitions(apps_test PRIVATE QUADNAV_EXE="$<TARGET_FILE:quadnav>")
set_source_files_properties(program_files_test.cpp PROPERTIES COMPILE_DEFINITIONS QUADNAV_PROJECT_VERSION="${PROJECT_VERSION}")
add_dependencies(apps_test quadnav)

# The plotting helpers of tools/report.py and plot_sweep.py on synthetic data (report_figures_test.py,
# docs/report.md, "Tests"): robust limits, one legend a figure, the chi-square bands, the track views.
# Python alone: in the Release tree only (the sanitizer tree would run the same script again).
if(NOT QUADNAV_SANITIZE)
  add_test(NAME ReportFigures.PlottingHelpers
           COMMAND /usr/bin/python3 -B ${CMAKE_CURRENT_SOURCE_DIR}/report_figures_test.py)
  set_tests_properties(ReportFigures.PlottingHelpers PROPERTIES LABELS apps TIMEOUT 60)
endif()

# The page of `quadnav view` in headless Chromium (view_browser_test.py, docs/view.md): in the
# Release tree only; the sanitizer tree runs the page's generator in apps_test (ViewCli), not a browser.
if(NOT QUADNAV_SANITIZE)
  add_test(NAME ViewBrowser.PageLoadsAndDrawsTheVehicleWhereTheLogSays
           COMMAND /usr/bin/python3 -B ${CMAKE_CURRENT_SOURCE_DIR}/view_browser_test.py
                   --quadnav $<TARGET_FILE:quadnav> --work ${CMAKE_CURRENT_BINARY_DIR}/view_browser)
  set_tests_properties(ViewBrowser.PageLoadsAndDrawsTheVehicleWhereTheLogSays PROPERTIES LABELS "apps;browser" TIMEOUT 120)
endif()

# The installed tree (install_test.py; docs/architecture.md, "Build"): cmake --install into a
# temporary prefix, the installed program's simulate, report and view from outside the source tree,
# and a downstream project built with find_package(quadnav). In the Release tree only: installing
# copies files, which the sanitizers do not check, and a downstream project would have to be built
# with the sanitizer tree's compiler and runtime.
if(NOT QUADNAV_SANITIZE)
  add_test(NAME Install.InstalledProgramReportsAndDownstreamProjectBuilds
           COMMAND /usr/bin/python3 -B ${CMAKE_CURRENT_SOURCE_DIR}/install_test.py
                   --build ${PROJECT_BINARY_DIR} --source ${PROJECT_SOURCE_DIR} --version ${PROJECT_VERSION}
                   --libdir ${CMAKE_INSTALL_LIBDIR} --cmake ${CMAKE_COMMAND} --cxx ${CMAKE_CXX_COMPILER}
                   "--generator=${CMAKE_GENERATOR}" "--make-program=${CMAKE_MAKE_PROGRAM}"
                   "--python=$<TARGET_EXISTS:quadnav_python>")
  set_tests_properties(Install.InstalledProgramReportsAndDownstreamProjectBuilds PROPERTIES
                       LABELS "apps;install" TIMEOUT 180 COST 20)
endif()
