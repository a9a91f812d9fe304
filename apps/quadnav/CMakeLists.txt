file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(quadnav ${app_sources})
target_link_libraries(quadnav PRIVATE quadnav_all CLI11::CLI11 fmt::fmt)
quadnav_target_flags(quadnav)
# `quadnav report` and `sweep` run tools/report.py and plot_sweep.py, `view` reads web/ (below): from
# PREFIX/share/quadnav/ when installed beside PREFIX/bin/quadnav, else from the source and build
# trees (these definitions); QUADNAV_TOOLS_DIR and QUADNAV_WEB_DIR override at run time (data_files.cpp).
target_compile_definitions(quadnav PRIVATE QUADNAV_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
set(QUADNAV_INSTALL_DATA_DIR ${CMAKE_INSTALL_DATADIR}/quadnav)
if(IS_ABSOLUTE ${CMAKE_INSTALL_BINDIR} OR IS_ABSOLUTE ${QUADNAV_INSTALL_DATA_DIR})
  set(data_from_bin ${CMAKE_INSTALL_FULL_DATADIR}/quadnav)
else()
  file(RELATIVE_PATH data_from_bin /${CMAKE_INSTALL_BINDIR} /${QUADNAV_INSTALL_DATA_DIR})
endif()
target_compile_definitions(quadnav PRIVATE QUADNAV_DATA_FROM_BIN="${data_from_bin}")
# The program's sources compile as two unity translation units (CMake UNITY_BUILD): each file
# instantiated CLI11's and fmt's templates again, 11-17 s apiece, ~130 s of CPU per build tree;
# together they take ~35 s (docs/architecture.md, "Build"). Two batches keep both cores busy, however
# many sources there are.
list(LENGTH app_sources app_source_count)
math(EXPR unity_batch "(${app_source_count} + 1) / 2")
set_target_properties(quadnav PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${unity_batch})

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

# quadnav --version: the project's VERSION and the commit of the git checkout it was configured in
# ("" outside a checkout or without git). CMake configures again when the checkout's HEAD or its
# branch moves, so that the commit is the built one's; only build_info.cpp recompiles then.
set(QUADNAV_GIT_COMMIT "")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --show-toplevel WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE toplevel OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc ERROR_QUIET)
  if(rc EQUAL 0 AND toplevel STREQUAL PROJECT_SOURCE_DIR)
    execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                    OUTPUT_VARIABLE QUADNAV_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --symbolic-full-name HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                    OUTPUT_VARIABLE ref OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(ref STREQUAL "")
      set(ref HEAD)
    endif()
    execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --path-format=absolute --git-path HEAD --git-path packed-refs
                            --git-path ${ref} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                    OUTPUT_VARIABLE git_files OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    string(REPLACE "\n" ";" git_files "${git_files}")
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${git_files})
  endif()
endif()
set(QUADNAV_BUILD_VERSION ${PROJECT_VERSION})
if(QUADNAV_GIT_COMMIT)
  string(APPEND QUADNAV_BUILD_VERSION " (${QUADNAV_GIT_COMMIT})")
endif()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/build_info.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp @ONLY)
target_sources(quadnav PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp)
target_include_directories(quadnav PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp PROPERTIES
  SKIP_UNITY_BUILD_INCLUSION ON SKIP_PRECOMPILE_HEADERS ON)

# cmake --install BUILD --prefix PREFIX (docs/architecture.md, "Build"): the program, the scripts it
# runs, the viewer's page with three.js, and the configs users start from, under PREFIX/share/quadnav/
# where the program looks first; the modules' libraries and headers are installed by
# quadnav_add_module (cmake/QuadnavModule.cmake).
install(TARGETS quadnav RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/tools/report.py ${PROJECT_SOURCE_DIR}/tools/plot_sweep.py
              ${PROJECT_SOURCE_DIR}/tools/atomic_file.py
        DESTINATION ${QUADNAV_INSTALL_DATA_DIR}/tools)
install(FILES ${web_outputs} DESTINATION ${QUADNAV_INSTALL_DATA_DIR}/web)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs/ DESTINATION ${QUADNAV_INSTALL_DATA_DIR}/configs
        FILES_MATCHING PATTERN "*.yaml")
