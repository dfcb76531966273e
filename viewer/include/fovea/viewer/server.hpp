#pragma once
// The live viewer's server: HTTP for the page's own files and a WebSocket at /ws that
// sends the latest Snapshot (binary, snapshot.hpp) and receives control requests (small JSON
// text messages, docs/viewer.md "Controls"). Built on Boost.Beast; its one I/O thread is
// private to the server.
//
// The loop's side is two calls that never wait on the network:
//   publish(snapshot)  latest wins: the snapshot replaces any one not yet taken by the server
//                      thread (counted as dropped); a slow page likewise only ever gets the
//                      newest one (counted per page as dropped too).
//   poll_control()     the next control request the pages sent, if any (a bounded queue; when
//                      full, a new request is refused with an error acknowledgement).
// and acknowledge(id, ...) to tell every page what became of a request.
//
// Security: binds 127.0.0.1 unless told otherwise; answers GET (and HEAD) for "/",
// "/index.html", "/app.js", "/style.css" and the WebSocket upgrade at "/ws" only: every other
// path is 404, every other method 405; request headers are bounded (8 KiB), bodies refused
// (> 0 bytes: 413), incoming WebSocket messages bounded (ViewerConfig::max_control_bytes:
// larger ones close the socket with "message too big"), at most max_clients pages at once.
//
// Thread safety: publish, poll_control, acknowledge, stats and port may be called from any
// thread. Construction throws std::runtime_error when the address cannot be bound, and
// ConfigError for a bad config. The destructor stops the thread and closes every connection.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "fovea/viewer/snapshot.hpp"

namespace fovea::viewer {

struct ViewerConfig {
  std::string address = "127.0.0.1";     ///< IPv4/IPv6 literal to listen on
  int port = 8080;                       ///< [0, 65535]; 0 = an ephemeral port (see port())
  std::size_t max_control_bytes = 4096;  ///< largest WebSocket message accepted, [64, 65536]
  int max_clients = 8;                   ///< concurrent WebSocket pages, [1, 64]
  std::size_t control_queue = 64;        ///< pending control requests, [1, 4096]
  void validate() const;                 ///< throws ConfigError("viewer.<field>", ...)
};

/// Parses "HOST:PORT" (e.g. "127.0.0.1:8080", "[::1]:0") into address and port. Throws
/// ConfigError("viewer.listen", ...) when malformed.
ViewerConfig parse_listen(const std::string& host_port);

/// One control request from a page. Which fields are set depends on kind.
struct Control {
  enum class Kind { set, pause, resume, step };
  std::uint64_t id = 0;  ///< the page's request id, echoed in the acknowledgement
  Kind kind = Kind::set;
  // kind == set: every field present in the request (absent fields keep their value)
  std::optional<std::string> attention;
  std::optional<bool> heuristics;
  std::optional<std::string> planner;
  std::optional<double> threshold;
  std::optional<double> sigma_deg;
  std::optional<double> margin_deg;
};

/// Parses one control message (docs/viewer.md). Returns the reason when it is not one.
/// Values are not range-checked here (the loop's config validation does that and its error is
/// acknowledged back); types and names of fields are.
std::optional<Control> parse_control(const std::string& text, std::string* error);

struct ViewerStats {
  std::uint64_t published = 0;          ///< publish() calls
  std::uint64_t dropped_unsent = 0;     ///< replaced before the server thread took them
  std::uint64_t encoded = 0;            ///< snapshots encoded and offered to the pages
  std::uint64_t sent = 0;               ///< snapshot messages written to pages (all pages)
  std::uint64_t dropped_slow_page = 0;  ///< replaced while a page was still receiving
  std::uint64_t controls = 0;           ///< well-formed control requests queued
  std::uint64_t refused = 0;            ///< malformed, oversized or over-queue requests
  std::uint64_t http_requests = 0;
  std::uint64_t not_found = 0;  ///< 404 answers
  int clients = 0;              ///< WebSocket pages connected now
};

class ViewerServer {
 public:
  explicit ViewerServer(const ViewerConfig& config);
  ~ViewerServer();
  ViewerServer(const ViewerServer&) = delete;
  ViewerServer& operator=(const ViewerServer&) = delete;

  /// The bound port (the ephemeral one when config.port was 0).
  int port() const noexcept;

  /// Latest wins; sets snapshot.sequence. Never blocks on the network (a short lock).
  void publish(Snapshot snapshot);
  /// The next control request, if any. Never blocks.
  std::optional<Control> poll_control();
  /// Sends {"ack": id, "ok": ok, "frame": frame, "message": message} to every page.
  void acknowledge(std::uint64_t id, bool ok, std::uint64_t frame, const std::string& message);

  ViewerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fovea::viewer
