// make_current_thread_realtime(): SCHED_FIFO for the deadline path, or a reason why not.

#include <gtest/gtest.h>
#include <sched.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "fovea/core/errors.hpp"
#include "fovea/runtime/node.hpp"
#include "fovea/runtime/scheduling.hpp"
#include "fovea/runtime/sensor_server.hpp"
#include "harness.hpp"

namespace fovea::runtime {
namespace {

/// The calling thread's policy and priority as the kernel has them (pthread_getschedparam may
/// answer from glibc's cache, which a new thread copies from its creator).
int current_policy(int* priority) {
  sched_param param{};
  sched_getparam(0, &param);
  *priority = param.sched_priority;
  return sched_getscheduler(0) & ~SCHED_RESET_ON_FORK;
}

TEST(Scheduling, ZeroLeavesTheThreadAlone) {
  std::thread t([] {
    int before_priority = 0, after_priority = 0;
    const int before = current_policy(&before_priority);
    EXPECT_EQ(make_current_thread_realtime(0), "");
    EXPECT_EQ(current_policy(&after_priority), before);
    EXPECT_EQ(after_priority, before_priority);
  });
  t.join();
}

TEST(Scheduling, OutOfRangePrioritiesAreRefusedWithTheRange) {
  std::thread t([] {
    EXPECT_EQ(make_current_thread_realtime(-1), "SCHED_FIFO priority -1: outside 1..49");
    EXPECT_EQ(make_current_thread_realtime(50), "SCHED_FIFO priority 50: outside 1..49");
    int p = 0;
    EXPECT_EQ(current_policy(&p), SCHED_OTHER);
  });
  t.join();
}

TEST(Scheduling, GrantedMeansFifoAtThatPriorityRefusedSaysWhy) {
  std::thread t([] {
    const std::string why = make_current_thread_realtime(7);
    int p = 0;
    const int policy = current_policy(&p);
    if (why.empty()) {
      EXPECT_EQ(policy, SCHED_FIFO);
      EXPECT_EQ(p, 7);
      // A thread it creates is not real-time.
      std::thread child([] {
        int q = 0;
        EXPECT_EQ(current_policy(&q), SCHED_OTHER);
        EXPECT_EQ(q, 0);
      });
      child.join();
    } else {
      // Unprivileged: the thread keeps ordinary scheduling and the reason names the remedy.
      EXPECT_EQ(policy, SCHED_OTHER);
      EXPECT_NE(why.find("SCHED_FIFO priority 7: "), std::string::npos) << why;
      EXPECT_NE(why.find("needs root, CAP_SYS_NICE"), std::string::npos) << why;
    }
  });
  t.join();
}

TEST(Scheduling, ConfigsRefusePrioritiesOutsideTheRange) {
  NodeConfig node;
  node.sensor = {"127.0.0.1", 9};
  node.realtime_priority = 50;
  try {
    node.validate();
    FAIL() << "accepted 50";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("node.realtime_priority"), std::string::npos);
  }
  SensorServerConfig sensor;
  sensor.realtime_priority = -2;
  try {
    sensor.validate();
    FAIL() << "accepted -2";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sensor_server.realtime_priority"), std::string::npos);
  }
}

/// Threads of this process under SCHED_FIFO (field 41 of /proc/self/task/<tid>/stat is 1).
int fifo_threads() {
  int n = 0;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream in(task.path() / "stat");
    std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto close = stat.rfind(')');  // the command name may contain spaces
    if (close == std::string::npos) continue;
    std::istringstream fields(stat.substr(close + 2));  // from field 3 (state)
    std::string field;
    for (int i = 3; i <= 41 && fields >> field; ++i) {
      if (i == 41 && field == "1") ++n;
    }
  }
  return n;
}

TEST(Scheduling, NodeAndSensorPutTheirDeadlinePathUnderFifoOrSayWhyNot) {
  const int before = fifo_threads();
  auto sc = test::sensor_config(4.0, 20);
  sc.realtime_priority = 5;
  SensorServer sensor(test::scene_source(), sc);
  sensor.start();
  auto nc = test::node_config(sensor.port());
  nc.realtime_priority = 5;
  FoveationNode node(nc);
  node.start();
  ASSERT_TRUE(node.wait_connected(std::chrono::seconds(20)));
  const NodeStats n = node.stats();
  const SensorServerStats s = sensor.stats();
  const int during = fifo_threads();
  node.stop();
  sensor.stop();
  if (n.realtime) {
    // Receiver, attention and client threads; the sensor's I/O thread; not its scanner, and not
    // the threads these create (OpenCV's workers).
    EXPECT_TRUE(s.realtime) << s.realtime_error;
    EXPECT_EQ(during - before, 4);
    EXPECT_EQ(n.realtime_error, "");
  } else {
    EXPECT_NE(n.realtime_error.find("needs root, CAP_SYS_NICE"), std::string::npos);
    EXPECT_FALSE(s.realtime);
    EXPECT_NE(s.realtime_error.find("needs root, CAP_SYS_NICE"), std::string::npos);
    EXPECT_EQ(during, before);
  }
}

}  // namespace
}  // namespace fovea::runtime
