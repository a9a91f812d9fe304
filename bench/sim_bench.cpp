// Closed-loop simulator throughput (issue 2, item 8): simulated seconds per wall second for the
// default flight, complete model, RK4 at 1 kHz, controller at 100 Hz, one thread, no file output.

#include <ctime>

#include <benchmark/benchmark.h>

#include "quadnav/sim/scenario.hpp"
#include "quadnav/sim/simulator.hpp"

namespace {

// CPU time of this thread [s]: on a shared machine the wall clock also counts the other jobs.
double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void run_default_flight(benchmark::State& state, bool with_sensors) {
  quadnav::sim::Scenario s = quadnav::sim::default_scenario();
  if (!with_sensors) {
    s.sensors.gyro.enabled = s.sensors.accel.enabled = s.sensors.mag.enabled = false;
    for (auto& ir : s.sensors.ir) ir.enabled = false;
  }
  double simulated_s = 0.0;
  const double cpu_start_s = thread_cpu_s();
  for (auto _ : state) {
    quadnav::sim::Simulator sim(s);
    sim.run();
    benchmark::DoNotOptimize(sim.truth().position_ned_m.data());
    simulated_s += static_cast<double>(sim.time_us()) * 1e-6;
  }
  const double cpu_s = thread_cpu_s() - cpu_start_s;
  // "real_time_factor" = simulated seconds per wall second; "real_time_factor_cpu" = per second
  // of this thread's CPU time (the figure that holds on a loaded machine).
  state.counters["real_time_factor"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.counters["real_time_factor_cpu"] = benchmark::Counter(cpu_s > 0.0 ? simulated_s / cpu_s : 0.0);
}

void BM_DefaultFlightComplete(benchmark::State& state) { run_default_flight(state, false); }
void BM_DefaultFlightCompleteWithSensors(benchmark::State& state) { run_default_flight(state, true); }

}  // namespace

BENCHMARK(BM_DefaultFlightComplete)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DefaultFlightCompleteWithSensors)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
