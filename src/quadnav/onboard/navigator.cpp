#include "quadnav/onboard/navigator.hpp"

namespace quadnav {
namespace onboard {

void navigator_init(Navigator& n, const NavNominal& x0, const float P0_upper[kNavPSize]) {
  n = Navigator{};
  nav_init(n.state, x0, P0_upper);
}

bool navigator_background(const NavigatorParams& prm, Navigator& n) {
  if (!n.handed_ready) return false;
  // The foreground does not touch `handed` until the next handover, one period away: the step
  // ends well inside it (docs/onboard.md, "Schedule"), overruns counts the other case.
  const NavImu imu = nav_imu_from_counts(prm.nav, n.handed);
  NavMeasurements m;
  nav_measurements_from_counts(prm.nav, n.handed, m);
  nav_step(n.state, prm.nav, imu, m);
  position_control_step(prm.control, n.control, n.state.x, n.state.R, n.reference, imu.dt_s, n.handed_roll_units,
                        n.handed_pitch_units, n.next);
  n.handed_ready = false;
  ++n.steps;
  return true;
}

}  // namespace onboard
}  // namespace quadnav
