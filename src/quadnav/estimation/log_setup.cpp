#include "quadnav/estimation/log_setup.hpp"

namespace quadnav::estimation {
namespace {

// The magnetic reference of either setup: a unit vector when the log gives one, else its
// inclination and declination (5-7) with the vector unset (so the angles apply).
template <class Setup>
void apply_field(const records::LogMetadata& meta, Setup& setup) {
  if (!meta.magnetometer) return;
  const records::MagnetometerMetadata& g = *meta.magnetometer;
  if (g.reference_ned) {
    setup.mag_reference_ned = g.reference_ned;
  } else if (g.inclination_rad && g.declination_rad) {
    setup.mag_inclination_rad = *g.inclination_rad;
    setup.mag_declination_rad = *g.declination_rad;
    setup.mag_reference_ned.reset();
  }
}

}  // namespace

void apply_metadata(const records::LogMetadata& meta, FullSetup& setup) {
  if (meta.gravity_m_s2) setup.gravity_m_s2 = *meta.gravity_m_s2;
  if (meta.room) setup.room = *meta.room;
  apply_field(meta, setup);
  for (std::size_t i = 0; i < records::kIrCount; ++i) {
    if (meta.ir[i]) setup.ir_offsets_body_m[i] = meta.ir[i]->offset_body_m;
  }
}

void apply_metadata(const records::LogMetadata& meta, AhrsSetup& setup) {
  if (meta.gravity_m_s2) setup.gravity_m_s2 = *meta.gravity_m_s2;
  if (meta.room) setup.room = *meta.room;
  apply_field(meta, setup);
}

void apply_metadata(const records::LogMetadata& meta, ImuGuardConfig& guard, bool limits) {
  if (meta.gyro.rate_hz) guard.nominal_period_s = 1.0 / *meta.gyro.rate_hz;
  if (!limits) return;
  if (meta.gyro.full_scale) guard.gyro_limit_rad_s = *meta.gyro.full_scale;
  if (meta.accelerometer.full_scale) guard.acc_limit_m_s2 = *meta.accelerometer.full_scale;
}

}  // namespace quadnav::estimation
