// Sweep throughput (issue 6 item 6): filter runs per second of the 60-s default flight with the
// full filter and all six IR sensors, on 1 and 2 threads. One benchmark iteration is a sweep of
// one set x `kRuns` runs (each run flies its own seeded flight and estimates it once, so a run
// here costs a flight plus a filter pass; in a 63-set sweep the flight is shared by 63 runs).
// Wall time (UseRealTime): the threads are the sweep's own workers. The rank/condition analysis
// (one more flight and 60 SVDs per set, once per sweep) is left out: these are the filter runs.
//
//   build-sweep/bench/sweep_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <cstdint>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "quadnav/sweep/sweep.hpp"

namespace {

constexpr std::uint64_t kRuns = 4;

// Runs the sweep of `sets` x `runs` with state.range(0) threads, the filter alone (no rank analysis).
void run_sweep_benchmark(benchmark::State& state, std::vector<quadnav::estimation::IrMask> sets, std::uint64_t runs) {
  quadnav::sweep::SweepConfig config = quadnav::sweep::default_sweep_config();
  config.sets = std::move(sets);
  config.runs = runs;
  quadnav::sweep::RunOptions options;
  options.threads = static_cast<unsigned>(state.range(0));
  options.observability = false;
  std::size_t done = 0;
  for (auto _ : state) {
    const auto result = quadnav::sweep::run_sweep(config, options);
    benchmark::DoNotOptimize(result.runs.data());
    done += result.runs.size();
  }
  state.counters["runs_per_s"] = benchmark::Counter(static_cast<double>(done), benchmark::Counter::kIsRate);
}

void BM_SweepSixIr(benchmark::State& state) { run_sweep_benchmark(state, {quadnav::estimation::kAllIr}, kRuns); }
BENCHMARK(BM_SweepSixIr)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// The shared-flight case: one flight, the six-IR set and 7 more sets estimated on it (8 filter
// runs per flight), as in a many-set sweep.
void BM_SweepEightSetsOneFlight(benchmark::State& state) {
  run_sweep_benchmark(state, {0x3F, 0x1F, 0x17, 0x1D, 0x35, 0x15, 0x2F, 0x3E}, 1);
}
BENCHMARK(BM_SweepEightSetsOneFlight)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
