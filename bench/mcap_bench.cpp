// MCAP writer/reader cost. The recorder's budget is 10 % of one core for
// every topic of a 1 kHz loop (~10 messages per ms); these give the per-message cost of
// Writer::write (chunking, indexes, CRC, zstd, fdatasync at each chunk close) against a
// baseline measured in the same run: appending the same bytes to a buffer. Payloads are real
// serialized PlantState / ControllerStatus samples (the fixture fillers) so zstd sees real data.
// Files go to /dev/shm if present (disk latency is not the writer's cost) and to /tmp.
//   build/bin/bench_mcap --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "common/mcap/mcap.h"
#include "tools/mcap/fill.h"

namespace {

std::vector<std::string> payloads() {
  skyarm::mcap::tools::Filler f(5);
  std::vector<std::string> v;
  for (const auto& t : skyarm::mcap::tools::filled_types()) {
    if (t.schema_name == "skyarm/msg/PlantState" || t.schema_name == "skyarm/msg/ControllerStatus") {
      for (int i = 0; i < 64; ++i) v.push_back(t.make_payload(f));
    }
  }
  return v;
}

std::string bench_dir(bool shm) {
  return shm && std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
}

void BM_Baseline_AppendToBuffer(benchmark::State& state) {
  const auto p = payloads();
  std::string buf;
  std::size_t i = 0, bytes = 0;
  for (auto _ : state) {
    const std::string& d = p[i++ % p.size()];
    if (buf.size() > (1u << 20)) buf.clear();
    buf += d;
    bytes += d.size();
    benchmark::DoNotOptimize(buf.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_Baseline_AppendToBuffer);

void BM_Write(benchmark::State& state, skyarm::mcap::Compression c, bool shm) {
  const auto p = payloads();
  const std::string path = bench_dir(shm) + "/skyarm_bench_" + std::to_string(::getpid()) + ".mcap";
  std::size_t bytes = 0;
  {
    skyarm::mcap::WriterOptions o;
    o.compression = c;
    skyarm::mcap::Writer w(path, o);
    const auto ch = w.add_channel(w.add_schema("skyarm/msg/PlantState", "ros2msg", "uint8 x\n"), "t", "cdr");
    skyarm::mcap::Message m;
    m.channel_id = ch;
    std::uint64_t t = 0;
    std::size_t i = 0;
    for (auto _ : state) {
      m.data = p[i++ % p.size()];
      m.log_time = m.publish_time = t += 1000000;
      m.sequence = static_cast<std::uint32_t>(i);
      w.write(m);
      bytes += m.data.size();
    }
    w.close();
    state.counters["file_MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  }
  std::remove(path.c_str());
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}
BENCHMARK_CAPTURE(BM_Write, none_shm, skyarm::mcap::Compression::kNone, true);
BENCHMARK_CAPTURE(BM_Write, zstd_shm, skyarm::mcap::Compression::kZstd, true);
BENCHMARK_CAPTURE(BM_Write, none_disk, skyarm::mcap::Compression::kNone, false);
BENCHMARK_CAPTURE(BM_Write, zstd_disk, skyarm::mcap::Compression::kZstd, false);

void BM_Read(benchmark::State& state, skyarm::mcap::Compression c) {
  const auto p = payloads();
  const std::string path = bench_dir(true) + "/skyarm_bench_read_" + std::to_string(::getpid()) + ".mcap";
  {
    skyarm::mcap::WriterOptions o;
    o.compression = c;
    skyarm::mcap::Writer w(path, o);
    const auto ch = w.add_channel(w.add_schema("x", "ros2msg", "uint8 x\n"), "t", "cdr");
    skyarm::mcap::Message m;
    m.channel_id = ch;
    for (std::size_t i = 0; i < 100000; ++i) {
      m.data = p[i % p.size()];
      m.log_time = i;
      w.write(m);
    }
  }
  std::uint64_t messages = 0;
  for (auto _ : state) {
    skyarm::mcap::Reader r(path);
    while (auto m = r.next()) {
      benchmark::DoNotOptimize(m->data.data());
      ++messages;
    }
  }
  std::remove(path.c_str());
  state.counters["messages_per_s"] = benchmark::Counter(static_cast<double>(messages), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_Read, none, skyarm::mcap::Compression::kNone)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Read, zstd, skyarm::mcap::Compression::kZstd)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
