# ulog: a reader of PX4's ULog files written after the public format specification, and the
# import of a PX4 flight log as a quadnav log (records: sensors.csv, reference.csv, meta.yaml;
# docs/log-format.md, "Importing a PX4 ULog").
file(GLOB ulog_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(ulog SOURCES ${ulog_sources} DEPS quadnav::io quadnav::records quadnav::math Eigen3::Eigen)
