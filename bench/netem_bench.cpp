// What the netem decorator costs the thread that calls send(): one RTPS-sized datagram through
// the UDPv4 sender resource, bare and decorated. Sends go to 127.0.0.1 on a port nobody
// listens on (an unconnected UDP sendto succeeds regardless).
//   plain UDP            the undecorated UDPv4 sender resource (the syscall)
//   pass-through         decorated, empty spec: destination copy + the same syscall
//   decide+drop          loss=1: filter, loss draw under the lock, no syscall
//   decide+enqueue       delay=60s: draw, payload copy, heap push (the queue thread sleeps)
#include <benchmark/benchmark.h>

#include <memory>
#include <stdexcept>
#include <vector>

// netem_transport.h first: Fast DDS's LocatorList.hpp does not compile on its own in 2.9.
#include "common/netem/netem_transport.h"

#include <fastdds/rtps/common/LocatorList.hpp>
#include <fastdds/rtps/network/SenderResource.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

namespace {

namespace rtps = eprosima::fastdds::rtps;
namespace frtps = eprosima::fastrtps::rtps;

constexpr std::uint32_t kDatagramBytes = 200;  // a SkyArm state sample with RTPS headers

struct Channel {
  std::unique_ptr<rtps::TransportInterface> transport;
  rtps::SendResourceList resources;
  frtps::LocatorList_t destinations;
  std::shared_ptr<skyarm::netem::NetemCounters> counters;
};

frtps::Locator_t loopback(std::uint16_t port) {
  frtps::Locator_t locator;
  locator.kind = LOCATOR_KIND_UDPv4;
  frtps::IPLocator::setIPv4(locator, 127, 0, 0, 1);
  locator.port = port;
  return locator;
}

/// A transport with its output channel open; `spec` null = plain UDPv4.
Channel open_channel(const char* spec) {
  Channel c;
  auto udp = std::make_shared<rtps::UDPv4TransportDescriptor>();
  if (spec) {
    skyarm::netem::NetemTransportDescriptor descriptor(udp, skyarm::netem::parse_netem_spec(spec));
    c.counters = descriptor.counters;
    c.transport.reset(descriptor.create_transport());
  } else {
    c.transport.reset(udp->create_transport());
  }
  const frtps::Locator_t destination = loopback(7);  // discard port: nothing listens
  if (!c.transport->init() || !c.transport->OpenOutputChannel(c.resources, destination) || c.resources.empty()) {
    throw std::runtime_error("cannot open a UDPv4 output channel");
  }
  c.destinations.push_back(destination);
  return c;
}

void run(benchmark::State& state, const char* spec) {
  Channel c = open_channel(spec);
  std::vector<frtps::octet> datagram(kDatagramBytes, 0x5A);
  const auto timeout = std::chrono::steady_clock::now() + std::chrono::hours(1);
  for (auto _ : state) {
    frtps::Locators begin(c.destinations.begin());
    frtps::Locators end(c.destinations.end());
    benchmark::DoNotOptimize(c.resources.front()->send(datagram.data(), kDatagramBytes, &begin, &end, timeout));
  }
  if (c.counters) {
    state.counters["delayed"] = static_cast<double>(c.counters->delayed.load());
    state.counters["dropped_overflow"] = static_cast<double>(c.counters->dropped_overflow.load());
  }
}

void BM_PlainUdp(benchmark::State& state) { run(state, nullptr); }
void BM_NetemPassThrough(benchmark::State& state) { run(state, ""); }
void BM_NetemDecideDrop(benchmark::State& state) { run(state, "loss=1"); }
void BM_NetemDecideEnqueue(benchmark::State& state) {
  // 200000 queued x (200 B + entry) stays far below the limits: nothing overflows.
  run(state, "delay=60s,limit=1000000,limit_bytes=1000000000");
}

BENCHMARK(BM_PlainUdp);
BENCHMARK(BM_NetemPassThrough);
BENCHMARK(BM_NetemDecideDrop);
BENCHMARK(BM_NetemDecideEnqueue)->Iterations(200000);

}  // namespace
