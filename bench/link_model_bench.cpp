// The link emulator's model step (link/impairment.hpp) in nanoseconds: what a DDS listener of
// link_node spends per sample before it queues the copy (docs/link.md). The emulator's added
// round trip at delay 0, the DDS hops included, is `teleop bench --sections link`.
// Run: build/bench/link_model_bench (Release).
#include <teleop/link/impairment.hpp>

#include <benchmark/benchmark.h>

#include <cstdint>

namespace {

namespace link = teleop::link;

void Step(benchmark::State& state, const link::ImpairmentParams& p) {
  link::ImpairmentState s = link::MakeImpairmentState(1);
  std::int64_t t = 1'000'000'000;
  for (auto _ : state) {
    t += 1'000'000;
    const link::Decision d = link::Impair(p, s, t, 400);
    benchmark::DoNotOptimize(d);
  }
}

void BM_ImpairDelayZero(benchmark::State& state) { Step(state, link::ImpairmentParams{}); }
BENCHMARK(BM_ImpairDelayZero);

void BM_ImpairEveryEffect(benchmark::State& state) {
  link::ImpairmentParams p;
  p.delay = 0.02;
  p.jitter = 0.002;
  p.jitter_kind = link::JitterKind::kNormal;
  p.loss = 0.1;
  p.loss_model = link::LossModel::kGilbertElliott;
  p.burst_length = 4.0;
  p.duplicate = 0.01;
  p.bandwidth = 1e6;
  Step(state, p);
}
BENCHMARK(BM_ImpairEveryEffect);

}  // namespace

BENCHMARK_MAIN();
