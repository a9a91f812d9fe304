# records: the log records (sensor sample, truth/reference row, estimate row), their column
# schemas, CSV readers and writers, and the log metadata that travels with every log
# (docs/log-format.md).
file(GLOB records_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(records SOURCES ${records_sources} DEPS quadnav::io quadnav::math Eigen3::Eigen)
target_compile_definitions(quadnav_records PRIVATE QUADNAV_VERSION="${PROJECT_VERSION}")
