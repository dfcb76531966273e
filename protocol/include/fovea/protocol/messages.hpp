#pragma once
// The wire messages of fovea's two links, defined once (docs/protocol.md is their reference):
//   sensor link  sensor <-> foveation node: samples out, mirror plans back (paper Figure 3,
//                green and red arrows);
//   robot link   foveation node <-> robot clients: frames, saliency maps and regions of
//                interest out (yellow and blue arrows), user input back (Figure 1, yellow).
// Every message travels in one frame (codec.hpp): a 20-byte header (magic, version, type,
// payload length, CRC32 of the payload, CRC32 of the header) and a little-endian payload.
//
// Units and frames follow the core types: seconds of the sensor clock, radians in sensor axes
// (REP 103: x forward, y left, z up), metres. The structs are plain data; the codec checks
// every field on decoding (see codec.hpp for what "valid" means per field).

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "fovea/core/frame.hpp"
#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/saliency.hpp"
#include "fovea/core/sample.hpp"
#include "fovea/core/scan_geometry.hpp"

namespace fovea::protocol {

/// The protocol version every header carries. A peer speaking another version is refused
/// (the decoder reports a fatal error and the connection is closed).
constexpr std::uint8_t kProtocolVersion = 2;

/// Message types; the value is the header's type byte.
enum class MessageType : std::uint8_t {
  // sensor -> node
  sensor_hello = 0x01,
  frame_start = 0x02,
  sample_batch = 0x03,
  frame_end = 0x04,
  // node -> sensor
  controller_hello = 0x10,
  mirror_plan = 0x11,
  // sensor -> node, answers
  plan_ack = 0x12,
  plan_rejected = 0x13,
  controller_refused = 0x14,
  // node -> client
  node_hello = 0x20,
  range_frame = 0x22,
  saliency = 0x23,
  region_of_interest = 0x24,
  user_input_reply = 0x26,
  input_in_force = 0x27,
  // client -> node
  subscribe = 0x21,
  user_input = 0x25,
};

/// "sensor_hello", ...; "unknown" for a value that is not a MessageType.
const char* to_string(MessageType type) noexcept;
/// True when `value` is one of the MessageType values above.
bool is_message_type(std::uint8_t value) noexcept;

// ---------------------------------------------------------------------------- sensor link

/// Sensor -> node, first message on every connection: the scanner's configuration, from which
/// the node derives the same ScanGeometry (so it knows lines, sample slots and timing).
struct SensorHello {
  std::string sensor_name;       ///< free text, e.g. "fovea-sim robot-crossing"
  ScannerConfig scanner;         ///< every field as ScannerConfig documents (degrees, Hz, s)
  double speed = 1.0;            ///< sensor seconds per wall-clock second (> 0)
  bool has_truth = false;        ///< samples carry ground truth
  std::uint64_t frames = 0;      ///< frames the sensor will stream; 0 = endless
  std::uint64_t next_frame = 0;  ///< number of the next frame it will start
};

/// Node -> sensor, first message of a node: claims control of the sensor.
struct ControllerHello {
  std::string node_name;  ///< free text, shown in the sensor's refusal to a second node
};

/// Sensor -> node: a frame begins. ScanInfo::plan is the plan the sensor scans it with.
struct FrameStart {
  ScanInfo info;
};

/// Sensor -> node: samples of one frame, normally one scan line, in time order. On the wire
/// each sample has its own timestamp, line, index, angles, range, intensity, validity and
/// truth; Sample::frame is not sent per sample (it is the low 32 bits of `frame`).
struct SampleBatch {
  std::uint64_t frame = 0;
  std::vector<Sample> samples;
};

/// Sensor -> node: the frame is complete; `sample_count` samples were sent for it (a receiver
/// that counts fewer knows samples were lost).
struct FrameEnd {
  std::uint64_t frame = 0;
  std::uint32_t sample_count = 0;
  double end_time_s = 0.0;  ///< sensor clock
};

/// Node -> sensor: the plan for zoomed frame `target_frame`. The sensor scans that slot with
/// the newest valid plan (highest sequence) that arrived before the slot began.
struct MirrorPlanMessage {
  std::uint64_t target_frame = 0;
  MirrorPlan plan;  ///< kind zoomed; sequence and source_uniform_frame as the node set them
};

/// Sensor -> node: a plan was accepted for its slot.
struct PlanAck {
  std::uint64_t sequence = 0;
  std::uint64_t target_frame = 0;
  /// Sensor wall clock, milliseconds, from writing the last sample of the plan's source
  /// uniform frame to receiving the plan (the plan latency, measured on one clock); negative
  /// when the sensor did not send that frame (e.g. after a reconnect).
  double latency_ms = -1.0;
  /// Milliseconds of wall clock left before the target slot begins (the deadline margin).
  double slack_ms = 0.0;
};

enum class PlanRejectReason : std::uint8_t {
  invalid_plan = 1,     ///< check_plan() refused it (text says why)
  late = 2,             ///< the target slot had already begun: a deadline miss
  not_zoomed_slot = 3,  ///< target frame is a uniform slot
  too_early = 4,        ///< target further ahead than the sensor keeps plans
  not_controller = 5,   ///< sent before ControllerHello was accepted
};
const char* to_string(PlanRejectReason reason) noexcept;

/// Sensor -> node: a plan was not accepted.
struct PlanRejected {
  std::uint64_t sequence = 0;
  std::uint64_t target_frame = 0;
  PlanRejectReason code = PlanRejectReason::invalid_plan;
  std::string reason;  ///< human-readable
};

/// Sensor -> node: this connection may not control the sensor (another node does); the
/// sensor closes the connection after sending it.
struct ControllerRefused {
  std::string reason;
};

// ----------------------------------------------------------------------------- robot link

/// Node -> client, first message on every connection.
struct NodeHello {
  std::string node_name;
  bool sensor_connected = false;
  ScannerConfig scanner;  ///< of the sensor the node is connected to (defaults when none yet)
};

/// Stream selection bits of Subscribe::streams.
constexpr std::uint8_t kStreamFrames = 1;    ///< range frames (uniform and zoomed)
constexpr std::uint8_t kStreamSaliency = 2;  ///< saliency maps of uniform frames
constexpr std::uint8_t kStreamRoi = 4;       ///< regions of interest chosen
constexpr std::uint8_t kStreamAll = kStreamFrames | kStreamSaliency | kStreamRoi;

/// Client -> node: start sending these streams (may be sent again to change them).
struct Subscribe {
  std::string client_name;
  std::uint8_t streams = kStreamAll;  ///< bits above; other bits are an error
};

/// Which user input the node is applying (reported in every frame it sends).
struct InputState {
  std::uint32_t input_id = 0;         ///< request id of the last accepted input; 0 = start-up
  std::string attention;              ///< attention algorithm in force
  bool heuristics = true;             ///< background-model heuristics on
  bool roi_active = false;            ///< an explicit region of interest is being scanned
  ElevationInterval roi;              ///< radians, sensor axes; meaningful when roi_active
  std::uint32_t roi_frames_left = 0;  ///< uniform frames left; 0 with roi_active = until withdrawn
  std::uint64_t since_frame = 0;      ///< first uniform frame processed with this input
};

/// Node -> client: one received frame (uniform or zoomed) with its line elevations, the plan
/// it was scanned with and its completeness. Frame::truth and Frame::missing are sent when
/// non-empty.
struct RangeFrame {
  Frame frame;
  InputState input;                      ///< the user input in force when it was processed
  std::uint64_t ready_ns = 0;            ///< node's steady clock when the frame was assembled
  std::uint64_t dropped_for_client = 0;  ///< frames dropped for this client so far
};

/// Node -> client: the saliency map of a uniform frame.
struct SaliencyMessage {
  SaliencyMap map;
};

enum class RoiSource : std::uint8_t {
  attention = 0,  ///< chosen by attention + planner
  user = 1,       ///< an explicit band from user input
};

/// Node -> client: the region of interest chosen from a uniform frame and what became of it.
struct RegionOfInterest {
  std::uint64_t uniform_frame = 0;
  std::uint64_t target_frame = 0;  ///< the zoomed frame the plan steers
  std::uint64_t plan_sequence = 0;
  RoiSource source = RoiSource::attention;
  bool salient = false;                    ///< something was found (user bands: always true)
  bool plan_sent = false;                  ///< false: it would have arrived late (deadline miss)
  std::vector<ElevationInterval> regions;  ///< radians, top first
};

enum class UserInputKind : std::uint8_t {
  set_attention = 1,   ///< algorithm + parameters (name = value)
  set_heuristics = 2,  ///< heuristics on/off
  roi_band = 3,        ///< sample `band` densely for `frames` uniform frames (0 = until withdrawn)
  withdraw = 4,        ///< back to the node's start-up settings (band withdrawn)
};
const char* to_string(UserInputKind kind) noexcept;

/// One named parameter, e.g. {"attention.background.match_sigmas", 2.5}.
struct Parameter {
  std::string name;
  double value = 0.0;
};

/// Client -> node: steering (paper Figure 1, "input from the user"). Only the fields of `kind`
/// travel: set_attention: algorithm, parameters; set_heuristics: heuristics; roi_band: band,
/// frames; withdraw: nothing.
struct UserInput {
  std::uint32_t request_id = 0;  ///< chosen by the client, echoed in the reply; > 0
  UserInputKind kind = UserInputKind::withdraw;
  std::string algorithm;
  std::vector<Parameter> parameters;
  bool heuristics = true;
  ElevationInterval band;  ///< radians, top > bottom
  std::uint32_t frames = 0;
};

/// Node -> client: the answer to a UserInput.
struct UserInputReply {
  std::uint32_t request_id = 0;
  bool accepted = false;
  std::string reason;  ///< why it was refused; what will happen when accepted
};

/// Node -> client: the input in force changed.
struct InputInForce {
  InputState state;
};

using Message =
    std::variant<SensorHello, ControllerHello, FrameStart, SampleBatch, FrameEnd, MirrorPlanMessage,
                 PlanAck, PlanRejected, ControllerRefused, NodeHello, Subscribe, RangeFrame,
                 SaliencyMessage, RegionOfInterest, UserInput, UserInputReply, InputInForce>;

/// The header type of a message.
MessageType type_of(const Message& message) noexcept;

}  // namespace fovea::protocol
