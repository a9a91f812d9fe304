# End-to-end tests of the command-line program: they run the built `quadnav` binary.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
quadnav_add_test(apps_test SOURCES ${test_sources} DEPS quadnav::io quadnav::math quadnav::records LABELS apps COST 5)
target_compile_definitions(apps_test PRIVATE QUADNAV_EXE="$<TARGET_FILE:quadnav>")
add_dependencies(apps_test quadnav)

# The page of `quadnav view` in headless Chromium (view_browser_test.py, docs/view.md): in the
# Release tree only; the sanitizer tree runs the page's generator in apps_test (ViewCli), not a browser.
if(NOT QUADNAV_SANITIZE)
  add_test(NAME ViewBrowser.PageLoadsAndDrawsTheVehicleWhereTheLogSays
           COMMAND /usr/bin/python3 -B ${CMAKE_CURRENT_SOURCE_DIR}/view_browser_test.py
                   --quadnav $<TARGET_FILE:quadnav> --work ${CMAKE_CURRENT_BINARY_DIR}/view_browser)
  set_tests_properties(ViewBrowser.PageLoadsAndDrawsTheVehicleWhereTheLogSays PROPERTIES LABELS "apps;browser" TIMEOUT 120)
endif()
