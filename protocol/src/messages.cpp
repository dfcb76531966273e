#include "fovea/protocol/messages.hpp"

#include <type_traits>

namespace fovea::protocol {

const char* to_string(MessageType type) noexcept {
  switch (type) {
    case MessageType::sensor_hello:
      return "sensor_hello";
    case MessageType::frame_start:
      return "frame_start";
    case MessageType::sample_batch:
      return "sample_batch";
    case MessageType::frame_end:
      return "frame_end";
    case MessageType::controller_hello:
      return "controller_hello";
    case MessageType::mirror_plan:
      return "mirror_plan";
    case MessageType::plan_ack:
      return "plan_ack";
    case MessageType::plan_rejected:
      return "plan_rejected";
    case MessageType::controller_refused:
      return "controller_refused";
    case MessageType::node_hello:
      return "node_hello";
    case MessageType::subscribe:
      return "subscribe";
    case MessageType::range_frame:
      return "range_frame";
    case MessageType::saliency:
      return "saliency";
    case MessageType::region_of_interest:
      return "region_of_interest";
    case MessageType::user_input:
      return "user_input";
    case MessageType::user_input_reply:
      return "user_input_reply";
    case MessageType::input_in_force:
      return "input_in_force";
  }
  return "unknown";
}

bool is_message_type(std::uint8_t value) noexcept {
  return std::string_view(to_string(static_cast<MessageType>(value))) != "unknown";
}

const char* to_string(PlanRejectReason reason) noexcept {
  switch (reason) {
    case PlanRejectReason::invalid_plan:
      return "invalid_plan";
    case PlanRejectReason::late:
      return "late";
    case PlanRejectReason::not_zoomed_slot:
      return "not_zoomed_slot";
    case PlanRejectReason::too_early:
      return "too_early";
    case PlanRejectReason::not_controller:
      return "not_controller";
  }
  return "unknown";
}

const char* to_string(UserInputKind kind) noexcept {
  switch (kind) {
    case UserInputKind::set_attention:
      return "set_attention";
    case UserInputKind::set_heuristics:
      return "set_heuristics";
    case UserInputKind::roi_band:
      return "roi_band";
    case UserInputKind::withdraw:
      return "withdraw";
  }
  return "unknown";
}

MessageType type_of(const Message& message) noexcept {
  return std::visit(
      [](const auto& m) -> MessageType {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, SensorHello>)
          return MessageType::sensor_hello;
        else if constexpr (std::is_same_v<T, ControllerHello>)
          return MessageType::controller_hello;
        else if constexpr (std::is_same_v<T, FrameStart>)
          return MessageType::frame_start;
        else if constexpr (std::is_same_v<T, SampleBatch>)
          return MessageType::sample_batch;
        else if constexpr (std::is_same_v<T, FrameEnd>)
          return MessageType::frame_end;
        else if constexpr (std::is_same_v<T, MirrorPlanMessage>)
          return MessageType::mirror_plan;
        else if constexpr (std::is_same_v<T, PlanAck>)
          return MessageType::plan_ack;
        else if constexpr (std::is_same_v<T, PlanRejected>)
          return MessageType::plan_rejected;
        else if constexpr (std::is_same_v<T, ControllerRefused>)
          return MessageType::controller_refused;
        else if constexpr (std::is_same_v<T, NodeHello>)
          return MessageType::node_hello;
        else if constexpr (std::is_same_v<T, Subscribe>)
          return MessageType::subscribe;
        else if constexpr (std::is_same_v<T, RangeFrame>)
          return MessageType::range_frame;
        else if constexpr (std::is_same_v<T, SaliencyMessage>)
          return MessageType::saliency;
        else if constexpr (std::is_same_v<T, RegionOfInterest>)
          return MessageType::region_of_interest;
        else if constexpr (std::is_same_v<T, UserInput>)
          return MessageType::user_input;
        else if constexpr (std::is_same_v<T, UserInputReply>)
          return MessageType::user_input_reply;
        else {
          static_assert(std::is_same_v<T, InputInForce>);
          return MessageType::input_in_force;
        }
      },
      message);
}

}  // namespace fovea::protocol
