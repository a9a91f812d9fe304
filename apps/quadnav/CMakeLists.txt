file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(quadnav ${app_sources})
target_link_libraries(quadnav PRIVATE quadnav_all CLI11::CLI11 fmt::fmt)
quadnav_target_flags(quadnav)
# `quadnav report` runs tools/report.py from the source tree (QUADNAV_TOOLS_DIR overrides at run time).
target_compile_definitions(quadnav PRIVATE QUADNAV_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
# The program's sources compile as two unity translation units (CMake UNITY_BUILD): each file
# instantiated CLI11's and fmt's templates again, 11-17 s apiece, ~130 s of CPU per build tree;
# together they take ~35 s (docs/architecture.md, "Build"). Two batches keep both cores busy (14 sources).
set_target_properties(quadnav PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 7)

# `quadnav view` (docs/view.md) reads its page from one directory of the build tree, web/: the
# template and script of view/, and three.js, pinned by view/package-lock.json and installed from
# the npm registry with `npm ci` (scripts/setup installs npm). QUADNAV_WEB_DIR overrides it at run time.
set(QUADNAV_WEB_DIR ${PROJECT_BINARY_DIR}/web)
set(view_dir ${CMAKE_CURRENT_SOURCE_DIR}/view)
target_compile_definitions(quadnav PRIVATE QUADNAV_WEB_DIR="${QUADNAV_WEB_DIR}")
add_custom_command(OUTPUT ${QUADNAV_WEB_DIR}/viewer.html ${QUADNAV_WEB_DIR}/viewer.js
  COMMAND ${CMAKE_COMMAND} -E make_directory ${QUADNAV_WEB_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy ${view_dir}/viewer.html ${view_dir}/viewer.js ${QUADNAV_WEB_DIR}/
  DEPENDS ${view_dir}/viewer.html ${view_dir}/viewer.js
  COMMENT "quadnav view: the page's template and script")
set(web_outputs ${QUADNAV_WEB_DIR}/viewer.html ${QUADNAV_WEB_DIR}/viewer.js)
find_program(QUADNAV_NPM npm)
if(QUADNAV_NPM)
  add_custom_command(OUTPUT ${QUADNAV_WEB_DIR}/three.module.min.js
    COMMAND ${CMAKE_COMMAND} -E make_directory ${QUADNAV_WEB_DIR}/npm
    COMMAND ${CMAKE_COMMAND} -E copy ${view_dir}/package.json ${view_dir}/package-lock.json ${QUADNAV_WEB_DIR}/npm/
    COMMAND ${QUADNAV_NPM} ci --prefix ${QUADNAV_WEB_DIR}/npm --ignore-scripts --no-audit --no-fund --loglevel=error
    COMMAND ${CMAKE_COMMAND} -E copy ${QUADNAV_WEB_DIR}/npm/node_modules/three/build/three.module.min.js ${QUADNAV_WEB_DIR}/
    DEPENDS ${view_dir}/package.json ${view_dir}/package-lock.json
    COMMENT "quadnav view: three.js from the npm registry (npm ci, view/package-lock.json)")
  list(APPEND web_outputs ${QUADNAV_WEB_DIR}/three.module.min.js)
else()
  message(WARNING "npm not found: `quadnav view` gets no three.js (scripts/setup installs npm)")
endif()
add_custom_target(quadnav_web ALL DEPENDS ${web_outputs})
add_dependencies(quadnav quadnav_web)
