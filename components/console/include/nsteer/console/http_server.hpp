// The console's HTTP side (cpp-httplib, Debian's libcpp-httplib-dev). It runs on threads of
// its own and never calls the node's Context: it reads the latest Snapshot the node published
// (a mutex-protected set of immutable pointers) and hands commands to the CommandGate, which
// the node drains on its timer.
//
// Endpoints (README.md has the JSON):
//   GET  /, /console.js, /console.css   the page (embedded at build time, or from web_root); /
//                                       with its stylesheet and the newest frame inline (page.hpp)
//   GET  /api/state?client=ID           state document; 503 past max_clients distinct viewers
//   GET  /api/stream?client=ID          the same documents pushed as Server-Sent Events, one per
//                                       snapshot (what the page uses); 503 past max_clients viewers
//                                       or streams
//   GET  /api/events?since=N            event log entries with id > N
//   GET  /api/image[?seq=N]             frame N if still kept, else the one shown (paired with its
//                                       overlay), as JPEG (headers X-Image-Seq, X-Image-Stamp); 404
//                                       before the first
//   POST /api/command                   {"command":"STOP"}; 202 queued, 4xx/5xx refused
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <nsteer/console/command_gate.hpp>
#include <nsteer/console/console_model.hpp>

namespace httplib {
class Server;
}

namespace nsteer::console {

// What the node last published for the HTTP side.
struct Snapshot {
  std::shared_ptr<const std::string> state_json;
  std::shared_ptr<const std::deque<LoggedEvent>> events;
  std::uint64_t last_event_id = 0;
  std::shared_ptr<const Frame> frame;                      // the one shown (paired with its overlay)
  std::vector<std::shared_ptr<const Frame>> frames;        // every kept one, for GET /api/image?seq=N
};

class SharedSnapshot {
 public:
  void set(Snapshot s) {
    {
      std::lock_guard lock(mutex_);
      snapshot_ = std::move(s);
      ++version_;
    }
    changed_.notify_all();
  }
  Snapshot get() const {
    std::lock_guard lock(mutex_);
    return snapshot_;
  }
  // Waits until a snapshot newer than `seen` is published, `timeout` passes or wake_all();
  // returns the current snapshot and sets `seen` to its version.
  Snapshot wait_newer(std::uint64_t& seen, std::chrono::milliseconds timeout) const {
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, timeout, [&] { return version_ != seen || woken_; });
    seen = version_;
    return snapshot_;
  }
  void wake_all() {
    {
      std::lock_guard lock(mutex_);
      woken_ = true;
    }
    changed_.notify_all();
  }

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  Snapshot snapshot_;
  std::uint64_t version_ = 0;
  bool woken_ = false;  // stopping: no more waits
};

struct HttpOptions {
  std::string bind_address = "127.0.0.1";
  int port = 8080;  // 0: any free port
  bool free_port_if_in_use = false;  // `port` taken: listen on any free port instead of failing
  std::size_t max_clients = 8;
  std::size_t max_body_bytes = 1024;
  int jpeg_quality = 80;
  std::string web_root;  // empty: the embedded page
};

// Events with id > since, oldest first, as JSON.
std::string events_to_json(const std::deque<LoggedEvent>& events, std::uint64_t since, std::uint64_t last_id);

class HttpServer {
 public:
  // Binds at once; throws std::runtime_error naming address and port when it cannot. Never
  // shares a port: the socket has SO_REUSEADDR only (httplib's default adds SO_REUSEPORT, with
  // which a second console on the same port would bind too and get half the connections).
  HttpServer(HttpOptions options, SharedSnapshot& snapshot, CommandGate& gate);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  void start();  // serves on a thread of its own
  void stop();   // idempotent; joins
  int port() const { return port_; }
  bool fell_back() const { return fell_back_; }  // `port` was taken and another one was picked
  std::size_t clients() const;  // distinct viewers seen in the last few seconds
  std::size_t streams() const { return streams_.load(); }  // open /api/stream connections

 private:
  bool admit_client(const std::string& id);  // false past max_clients
  std::shared_ptr<const std::string> jpeg(const std::shared_ptr<const Frame>& frame);
  std::optional<std::string> asset_text(std::string_view file) const;  // embedded, or web_root's; nullopt: none

  HttpOptions options_;
  SharedSnapshot& snapshot_;
  CommandGate& gate_;
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  int port_ = 0;
  bool fell_back_ = false;
  std::atomic<bool> stopping_{false};
  std::atomic<std::size_t> streams_{0};

  mutable std::mutex clients_mutex_;
  std::map<std::string, std::chrono::steady_clock::time_point> clients_;

  std::mutex jpeg_mutex_;
  std::shared_ptr<const Frame> jpeg_frame_;
  std::shared_ptr<const std::string> jpeg_;
};

}  // namespace nsteer::console
