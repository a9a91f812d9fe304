# Google Benchmark programs, run by scripts/bench (never by ctest).
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE quadnav_all benchmark::benchmark)
  quadnav_target_flags(${name})
  quadnav_use_pch(${name} quadnav_pch_module)
endforeach()
