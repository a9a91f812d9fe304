# calibration: raw counts <-> SI (App. C), IR preprocessing and (9-1), magnetometer throttle
# correction, fitting of the calibration constants (thesis 9-1, App. C, 10-2).
file(GLOB calibration_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(calibration SOURCES ${calibration_sources}
                   DEPS quadnav::math quadnav::io quadnav::records quadnav::telemetry Eigen3::Eigen)
