// The three programs as separate processes: `fovea sensor`,
// `fovea node` and `fovea client` on ephemeral loopback ports, 240 frames at an accelerated
// clock. Checks what the in-process integration test checks, through the programs' own exit
// codes, output and --stats-json files: plans reach the sensor before their slots (every plan
// is acknowledged or counted late on both sides), the zoomed frames were scanned with them,
// the client received every frame the node offered it or counted its drops, and the books
// balance. Every process is bounded by --duration and killed if it outlives the test's
// deadline. Loopback only.

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fovea/io/range_sequence.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A child process running the fovea binary with stdout and stderr in `log`.
class Child {
 public:
  Child(const std::vector<std::string>& args, const fs::path& log) : log_(log) {
    std::vector<std::string> argv_s{FOVEA_BINARY};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) pid_ = -1;
  }
  ~Child() {
    if (running()) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  bool started() const { return pid_ > 0; }
  bool running() const { return pid_ > 0 && !status_; }

  /// The port of the first "listening ... on 127.0.0.1:PORT" line of the log, waiting for it.
  std::optional<int> wait_port(std::chrono::milliseconds timeout) {
    static const std::regex re(R"(listening (for clients )?on 127\.0\.0\.1:([0-9]+))");
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      std::smatch m;
      const std::string text = read_file(log_);
      if (std::regex_search(text, m, re)) return std::stoi(m[2].str());
      if (!poll()) return std::nullopt;  // exited without listening
      std::this_thread::sleep_for(20ms);
    }
    return std::nullopt;
  }

  /// The exit code once the process ends within `timeout` (SIGKILL and nullopt otherwise).
  std::optional<int> wait_exit(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (poll() && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(20ms);
    if (running()) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      status_ = -1;
      return std::nullopt;
    }
    return WIFEXITED(*status_) ? std::optional<int>(WEXITSTATUS(*status_)) : std::nullopt;
  }

  void interrupt() {
    if (running()) kill(pid_, SIGINT);
  }
  std::string log() const { return read_file(log_); }

 private:
  /// true while running
  bool poll() {
    if (!running()) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) status_ = status;
    return running();
  }
  pid_t pid_ = -1;
  std::optional<int> status_;
  fs::path log_;
};

/// The status line of GET `path` from 127.0.0.1:port ("" when nothing answered).
std::string http_status(int port, const std::string& path) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return "";
  timeval timeout{5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string answer;
  if (connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0) {
    const std::string request =
        "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
    if (send(fd, request.data(), request.size(), 0) == static_cast<ssize_t>(request.size())) {
      char buffer[256];
      const ssize_t n = recv(fd, buffer, sizeof buffer, 0);
      if (n > 0) answer.assign(buffer, static_cast<std::size_t>(n));
    }
  }
  close(fd);
  return answer.substr(0, answer.find("\r\n"));
}

class ProcessesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("fovea-processes-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  nlohmann::json json(const std::string& name) {
    return nlohmann::json::parse(read_file(dir_ / name));
  }
  fs::path dir_;
};

constexpr int kFrames = 240;

TEST_F(ProcessesTest, SensorNodeClientOverLoopbackBalanceTheirBooks) {
  const std::string frames = std::to_string(kFrames);
  // --scanner-nice 0 (as tests/runtime's harness): the scanner thread at its default niceness
  // of +10 starves under a loaded machine (CTest's other tests, a build) and the 240 frames
  // then do not fit the 60 s.
  Child sensor({"sensor", "--scene", "robot-crossing", "--listen", "127.0.0.1:0", "--speed", "4",
                "--frames", frames, "--duration", "60", "--scanner-nice", "0", "--stats-json",
                (dir_ / "sensor.json").string()},
               dir_ / "sensor.log");
  ASSERT_TRUE(sensor.started());
  const auto sensor_port = sensor.wait_port(20s);
  ASSERT_TRUE(sensor_port) << sensor.log();

  Child node({"node", "--sensor", "127.0.0.1:" + std::to_string(*sensor_port), "--listen",
              "127.0.0.1:0", "--frames", frames, "--duration", "60", "--no-reconnect",
              "--client-queue", "512", "--http", "127.0.0.1:0", "--stats-json",
              (dir_ / "node.json").string()},
             dir_ / "node.log");
  ASSERT_TRUE(node.started());
  const auto node_port = node.wait_port(20s);
  ASSERT_TRUE(node_port) << node.log();
  // The node's live viewer serves its page, and nothing else.
  std::smatch viewer;
  const std::string node_log = node.log();
  ASSERT_TRUE(std::regex_search(node_log, viewer,
                                std::regex(R"(viewer on http://127\.0\.0\.1:([0-9]+)/)")))
      << node_log;
  const int viewer_port = std::stoi(viewer[1].str());
  EXPECT_EQ(http_status(viewer_port, "/"), "HTTP/1.1 200 OK");
  EXPECT_EQ(http_status(viewer_port, "/../etc/passwd"), "HTTP/1.1 404 Not Found");

  Child client({"client", "--node", "127.0.0.1:" + std::to_string(*node_port), "--duration", "60",
                "--save", (dir_ / "saved").string(), "--ply", "--stats-json",
                (dir_ / "client.json").string()},
               dir_ / "client.log");
  ASSERT_TRUE(client.started());

  EXPECT_EQ(sensor.wait_exit(90s), 0) << sensor.log();
  EXPECT_EQ(node.wait_exit(30s), 0) << node.log();
  // The client follows the node: when the node ends, its link closes and the client stops.
  const auto client_rc = client.wait_exit(15s);
  ASSERT_TRUE(client_rc.has_value()) << client.log();
  EXPECT_EQ(*client_rc, 0) << client.log();

  const auto s = json("sensor.json");
  const auto n = json("node.json");
  const auto c = json("client.json");

  // The sensor streamed every slot, to one controller, without losing a message.
  EXPECT_EQ(s["frames_streamed"], kFrames);
  EXPECT_EQ(s["samples_sent"], kFrames * 80 * 450);
  EXPECT_EQ(s["dropped_messages"], 0);
  EXPECT_EQ(s["rejected_messages"], 0);
  EXPECT_EQ(s["controllers"]["accepted"], 1);

  // Every frame was assembled whole; one plan per uniform frame that attention processed.
  EXPECT_EQ(n["frames"]["total"], kFrames);
  EXPECT_EQ(n["frames"]["incomplete"], 0);
  EXPECT_EQ(n["rejected_messages"], 0);
  const auto computed = n["plans"]["computed"].get<std::uint64_t>();
  EXPECT_EQ(computed + n["deadline_misses"]["attention_drops"].get<std::uint64_t>(),
            kFrames / 2u);
  EXPECT_EQ(computed, n["plans"]["sent"].get<std::uint64_t>() +
                          n["deadline_misses"]["not_sent_late"].get<std::uint64_t>() +
                          n["plans"]["not_sent_unlinked"].get<std::uint64_t>());
  // Plans before their deadlines: what the node sent the sensor received; each was accepted
  // (it arrived before its slot began) or rejected, on both sides alike.
  EXPECT_EQ(s["plans"]["received"], n["plans"]["sent"]);
  EXPECT_EQ(s["plans"]["accepted"], n["plans"]["acked"]);
  EXPECT_EQ(s["plans"]["rejected"], n["plans"]["rejected"]);
  EXPECT_EQ(s["plans"]["late"], n["deadline_misses"]["rejected_late"]);
  EXPECT_GT(n["plans"]["acked"].get<std::uint64_t>(), 0u);
  // The zoomed frames were scanned with those plans: both sides agree which ones.
  EXPECT_EQ(s["zoomed_with_plan"], n["frames"]["zoomed_with_plan"]);
  EXPECT_EQ(n["frames"]["zoomed_with_plan"].get<std::uint64_t>() +
                n["frames"]["zoomed_fallback"].get<std::uint64_t>(),
            kFrames / 2u);
  EXPECT_LE(n["frames"]["zoomed_with_plan"].get<std::uint64_t>(),
            s["plans"]["accepted"].get<std::uint64_t>());
  // A slot missed by the node is missed by the sensor: every miss of the sensor is a zoomed slot
  // that got no plan in time, and the node counted each plan it could not deliver.
  EXPECT_EQ(s["deadline_misses"].get<std::uint64_t>() +
                s["startup_fallbacks"].get<std::uint64_t>(),
            n["frames"]["zoomed_fallback"].get<std::uint64_t>());

  // The client received every frame the node offered it, or was told of the drop.
  const auto offered = n["clients"]["frames_offered"].get<std::uint64_t>();
  EXPECT_EQ(offered, n["clients"]["frames_delivered"].get<std::uint64_t>() +
                         n["clients"]["frames_dropped"].get<std::uint64_t>() +
                         n["clients"]["frames_discarded"].get<std::uint64_t>());
  // A frame whose write was under way when the node closed the link counts as discarded, though
  // its bytes may have reached the client whole.
  const auto delivered = n["clients"]["frames_delivered"].get<std::uint64_t>();
  const auto received = c["frames"]["total"].get<std::uint64_t>();
  EXPECT_GE(received, delivered);
  EXPECT_LE(received, delivered + n["clients"]["frames_discarded"].get<std::uint64_t>());
  EXPECT_EQ(c["dropped_by_node"], n["clients"]["frames_dropped"]);
  EXPECT_GT(c["frames"]["total"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(c["rejected_messages"], 0);
  EXPECT_EQ(c["save_errors"], 0);

  // What the client saved is a range sequence the reader accepts, with a PLY per frame.
  const auto saved = c["saved_frames"].get<std::uint64_t>();
  EXPECT_EQ(saved, c["frames"]["total"].get<std::uint64_t>());
  const fovea::io::RangeSequenceReader reader(dir_ / "saved");
  EXPECT_EQ(reader.meta().frames, saved);
  std::uint64_t plys = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir_ / "saved")) {
    if (e.path().extension() == ".ply") ++plys;
  }
  EXPECT_EQ(plys, saved);
}

TEST_F(ProcessesTest, BadAddressesAndRefusedConnectionsExitNonZeroWithAReason) {
  Child bad_listen({"sensor", "--scene", "0", "--listen", "127.0.0.1:notaport"},
                   dir_ / "a.log");
  EXPECT_NE(bad_listen.wait_exit(20s).value_or(-1), 0);
  EXPECT_NE(bad_listen.log().find("--listen"), std::string::npos) << bad_listen.log();

  // A port nothing listens on: bind one, learn it, close it again.
  Child refused({"node", "--sensor", "127.0.0.1:1", "--listen", "127.0.0.1:0",
                 "--connect-timeout", "1", "--no-reconnect"},
                dir_ / "b.log");
  const auto rc = refused.wait_exit(20s);
  ASSERT_TRUE(rc.has_value()) << refused.log();
  EXPECT_NE(*rc, 0);
  EXPECT_NE(refused.log().find("127.0.0.1:1"), std::string::npos) << refused.log();

  Child client({"client", "--node", "localhost-but-not:1"}, dir_ / "c.log");
  EXPECT_NE(client.wait_exit(20s).value_or(-1), 0);
  EXPECT_FALSE(client.log().empty());
}

}  // namespace
