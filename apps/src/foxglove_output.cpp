#include "foxglove_output.hpp"

#include <chrono>
#include <cstdio>

#include "fovea/core/errors.hpp"
#include "fovea/eval/metrics.hpp"
#include "fovea/foxglove/messages.hpp"
#include "fovea/ros/frame_publisher.hpp"

namespace fovea::app {
namespace {

foxglove::ServerConfig server_config(const std::string& listen, bool client_publish) {
  foxglove::ServerConfig c = foxglove::parse_listen(listen);
  if (client_publish) c.client_topics = {std::string(foxglove::kUserInputTopic)};
  return c;
}

}  // namespace

FoxgloveOutput::FoxgloveOutput(const std::string& listen, bool client_publish)
    : config_(server_config(listen, client_publish)),
      server_(config_),
      publisher_(server_, {}, [this](ros::ChannelId id) { return server_.has_subscribers(id); }) {}

FoxgloveOutput::~FoxgloveOutput() {
  {
    std::lock_guard lock(work_mutex_);
    stopping_ = true;
  }
  work_cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void FoxgloveOutput::publish_later(const ros::FrameEvent& event) {
  if (!event.frame || !event.geometry) return;
  Owned owned{deep_copy(*event.frame), *event.geometry, std::nullopt, std::nullopt,
              event.plan_target};
  if (event.saliency) {
    owned.saliency = *event.saliency;
    owned.saliency->saliency = event.saliency->saliency.clone();
  }
  if (event.plan) owned.plan = *event.plan;
  {
    std::lock_guard lock(work_mutex_);
    if (!worker_.joinable()) worker_ = std::thread([this] { work(); });
    if (work_.size() >= 4) {
      work_.pop_front();
      ++dropped_later_;
    }
    work_.push_back(std::move(owned));
  }
  work_cv_.notify_one();
}

void FoxgloveOutput::work() {
  for (;;) {
    Owned o;
    {
      std::unique_lock lock(work_mutex_);
      work_cv_.wait(lock, [&] { return stopping_ || !work_.empty(); });
      if (work_.empty()) return;  // stopping
      o = std::move(work_.front());
      work_.pop_front();
    }
    publish({&o.frame, &o.geometry, o.saliency ? &*o.saliency : nullptr,
             o.plan ? &*o.plan : nullptr, o.plan_target});
  }
}

void FoxgloveOutput::announce() const {
  const bool v6 = config_.address.find(':') != std::string::npos;
  std::printf("foxglove: ws://%s%s%s:%d\n", v6 ? "[" : "", config_.address.c_str(), v6 ? "]" : "",
              server_.port());
  std::fflush(stdout);
}

void FoxgloveOutput::publish(const ros::FrameEvent& event) {
  const auto t0 = std::chrono::steady_clock::now();
  publisher_.publish(event, ros::wall_time_ns());
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::lock_guard lock(mutex_);
  publish_ms_.push_back(ms);
}

void FoxgloveOutput::publish_stats(std::uint64_t frame,
                                   const std::map<std::string, double>& counters) {
  std::map<std::string, double> all = counters;
  const foxglove::ServerStats s = server_.stats();
  all["foxglove.sent"] = static_cast<double>(s.sent);
  all["foxglove.dropped_slow_client"] = static_cast<double>(s.dropped_slow_client);
  all["foxglove.dropped_pending"] = static_cast<double>(s.dropped_pending);
  all["foxglove.clients"] = s.clients;
  publisher_.publish_stats(frame, all, ros::wall_time_ns(), 0);
}

std::vector<double> FoxgloveOutput::publish_ms() const {
  std::lock_guard lock(mutex_);
  return publish_ms_;
}

std::string FoxgloveOutput::summary() const {
  const auto t = eval::summarize_times(publish_ms());
  const foxglove::ServerStats s = server_.stats();
  std::uint64_t dropped_later = 0;
  {
    std::lock_guard lock(work_mutex_);
    dropped_later = dropped_later_;
  }
  char buf[480];
  std::snprintf(buf, sizeof buf,
                "foxglove: publish median %.3f ms, p99 %.3f ms per frame; %llu messages sent, "
                "%llu dropped for slow clients (%llu warnings), %llu dropped before sending, "
                "%llu frames dropped before encoding, %llu client errors, %llu user inputs",
                t.median.value_or(0), t.p99.value_or(0),
                static_cast<unsigned long long>(s.sent),
                static_cast<unsigned long long>(s.dropped_slow_client),
                static_cast<unsigned long long>(s.slow_warnings),
                static_cast<unsigned long long>(s.dropped_pending),
                static_cast<unsigned long long>(dropped_later),
                static_cast<unsigned long long>(s.client_errors),
                static_cast<unsigned long long>(s.publications));
  return buf;
}

RunSteering::RunSteering(loop::FoveationLoop& loop) : loop_(loop) {
  startup_.attention = loop.config().attention;
  startup_.planner = loop.config().planner;
  current_ = startup_;
}

void RunSteering::poll(foxglove::Server& server) {
  while (auto publication = server.poll_publication()) {
    const std::string text(publication->payload.begin(), publication->payload.end());
    std::string error;
    auto input = foxglove::parse_user_input(text, &error);
    if (!input) {
      server.status(publication->client, foxglove::StatusLevel::error, error);
      continue;
    }
    current_.attention = loop_.config().attention;
    current_.planner = loop_.config().planner;
    if (input->kind == protocol::UserInputKind::set_attention && input->algorithm.empty()) {
      input->algorithm = current_.attention.algorithm;
    }
    const runtime::SteeringDecision d =
        runtime::decide_steering(current_, startup_, *input, loop_.geometry());
    if (!d.accepted) {
      server.status(publication->client, foxglove::StatusLevel::error,
                    "user input refused: " + d.reason);
      continue;
    }
    try {
      if (input->kind != protocol::UserInputKind::roi_band) {
        loop_.reconfigure(d.settings.attention, d.settings.planner);
      }
    } catch (const ConfigError& e) {
      server.status(publication->client, foxglove::StatusLevel::error,
                    std::string("user input refused: ") + e.what());
      continue;
    }
    current_ = d.settings;
    if (current_.roi_active) {
      loop_.foveation().set_user_band(current_.roi, current_.roi_frames);
    } else {
      loop_.foveation().clear_user_band();
    }
    server.status(publication->client, foxglove::StatusLevel::info,
                  "user input accepted: " + d.reason);
  }
}

NodeSteering::NodeSteering(const runtime::Endpoint& node, std::string startup_algorithm)
    : startup_algorithm_(std::move(startup_algorithm)) {
  config_.node = node;
  config_.name = "fovea-foxglove";
  config_.streams = protocol::kStreamRoi;  // the replies are what it is for
}

NodeSteering::~NodeSteering() {
  if (client_) client_->stop();
}

void NodeSteering::poll(foxglove::Server& server) {
  while (auto publication = server.poll_publication()) {
    const std::string text(publication->payload.begin(), publication->payload.end());
    std::string error;
    auto input = foxglove::parse_user_input(text, &error);
    if (!input) {
      server.status(publication->client, foxglove::StatusLevel::error, error);
      continue;
    }
    if (input->kind == protocol::UserInputKind::set_attention && input->algorithm.empty()) {
      input->algorithm = startup_algorithm_;
    }
    try {
      if (!client_) {
        client_ = std::make_unique<runtime::RobotClient>(config_);
        client_->start();
      }
      pending_[client_->send_input(*input)] = publication->client;
    } catch (const std::exception& e) {
      client_.reset();
      server.status(publication->client, foxglove::StatusLevel::error,
                    std::string("user input not delivered to the node: ") + e.what());
    }
  }
  if (!client_ || pending_.empty()) return;
  const runtime::ClientStats stats = client_->stats();
  for (; replies_seen_ < stats.replies.size(); ++replies_seen_) {
    const protocol::UserInputReply& r = stats.replies[replies_seen_];
    const auto it = pending_.find(r.request_id);
    if (it == pending_.end()) continue;
    server.status(it->second, r.accepted ? foxglove::StatusLevel::info : foxglove::StatusLevel::error,
                  std::string(r.accepted ? "user input accepted: " : "user input refused: ") +
                      r.reason);
    pending_.erase(it);
  }
}

}  // namespace fovea::app
