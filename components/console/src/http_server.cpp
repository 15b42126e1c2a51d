#include <nsteer/console/http_server.hpp>

#include <sys/socket.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <httplib.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <nsteer/console/page.hpp>
#include <nsteer/console/web_assets.hpp>

namespace nsteer::console {

namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kClientTimeout = std::chrono::seconds(5);  // a viewer that stopped polling for this long is gone
constexpr std::size_t kMaxClientIdLength = 64;
// A stream with no new snapshot for this long gets a comment line: a viewer that went away is
// noticed (the write fails) and its worker thread freed.
constexpr auto kStreamKeepAlive = std::chrono::milliseconds(1000);

// With a charset the type is not one httplib compresses: its brotli compression of every state
// document (browsers accept br) took 15 % of a core at 20 Hz; the documents are small and
// mostly served over loopback or a lab LAN.
constexpr const char* kJson = "application/json; charset=utf-8";

void send_json(httplib::Response& res, int status, const std::string& body) {
  res.status = status;
  res.set_content(body, kJson);
}

void send_error(httplib::Response& res, int status, const std::string& message) {
  send_json(res, status, nlohmann::json{{"error", message}}.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

bool valid_client_id(const std::string& id) {
  return !id.empty() && id.size() <= kMaxClientIdLength &&
         std::all_of(id.begin(), id.end(), [](unsigned char c) { return std::isalnum(c) || c == '-' || c == '_'; });
}

// No inline script, no style attributes; an inline stylesheet only with this response's nonce
// (the page's, page.hpp; empty: none).
std::string content_security_policy(const std::string& style_nonce) {
  std::string style = "style-src 'self'";
  if (!style_nonce.empty()) style += " 'nonce-" + style_nonce + "'";
  return "default-src 'self'; img-src 'self' blob: data:; " + style + "; script-src 'self'; frame-ancestors 'none'";
}

std::string remote_of(const httplib::Request& req) { return req.remote_addr + ":" + std::to_string(req.remote_port); }

}  // namespace

std::string events_to_json(const std::deque<LoggedEvent>& events, std::uint64_t since, std::uint64_t last_id) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& e : events) {
    if (e.id <= since) continue;
    list.push_back({{"id", e.id},
                    {"stamp", e.stamp},
                    {"severity", severity_name(e.severity)},
                    {"node", e.node},
                    {"text", e.text}});
  }
  nlohmann::json out = {{"last_id", last_id}, {"events", std::move(list)}};
  return out.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

HttpServer::HttpServer(HttpOptions options, SharedSnapshot& snapshot, CommandGate& gate)
    : options_(std::move(options)), snapshot_(snapshot), gate_(gate), server_(std::make_unique<httplib::Server>()) {
  auto& svr = *server_;
  // Enough workers for every admitted viewer (a browser keeps about two connections busy)
  // plus command and spare ones. One request per connection: httplib 0.11 waits for the next
  // request on a kept-alive connection by polling every 10 ms, which costs more CPU than a new
  // loopback connection per request; a connection that never sends is let go after 1 s.
  const std::size_t workers = 2 * options_.max_clients + 4;
  svr.new_task_queue = [workers] { return new httplib::ThreadPool(workers); };
  svr.set_keep_alive_timeout(1);
  svr.set_keep_alive_max_count(1);
  svr.set_read_timeout(2, 0);
  svr.set_write_timeout(2, 0);
  svr.set_payload_max_length(options_.max_body_bytes);  // longer bodies: 413
  svr.set_tcp_nodelay(true);
  svr.set_default_headers({
      {"Cache-Control", "no-store"},
      {"X-Content-Type-Options", "nosniff"},
      {"X-Frame-Options", "DENY"},  // no clickjacking of START / STOP
      {"Content-Security-Policy", content_security_policy("")},
      {"Referrer-Policy", "no-referrer"},
  });
  // No response compression at all (the page's files are compressed per request too): the
  // request is httplib's own non-const object, handed to this hook as const.
  svr.set_pre_routing_handler([](const httplib::Request& req, httplib::Response&) {
    const_cast<httplib::Request&>(req).headers.erase("Accept-Encoding");
    return httplib::Server::HandlerResponse::Unhandled;
  });
  svr.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;  // our own handlers already said why
    send_error(res, res.status, "HTTP " + std::to_string(res.status) + " for " + req.method + " " + req.path);
  });
  svr.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
    send_error(res, 500, "internal error");
  });

  for (const auto& asset : web_assets()) {
    if (asset.path == "/") continue;  // the page itself: below
    svr.Get(std::string(asset.path), [this, &asset](const httplib::Request&, httplib::Response& res) {
      const auto text = asset_text(asset.file);
      if (!text) return send_error(res, 404, "not in web_root: " + std::string(asset.file));
      res.set_content(*text, std::string(asset.content_type).c_str());
    });
  }
  // The page: index.html filled in (page.hpp) with the stylesheet, under a nonce of its own that
  // this response's policy names, and the newest frame as a data: URL with its seq; before the
  // first frame, the <img> asks /api/image (404) and the script takes over.
  svr.Get("/", [this](const httplib::Request&, httplib::Response& res) {
    const auto html = asset_text("index.html");
    const auto css = asset_text("console.css");
    if (!html || !css) return send_error(res, 404, std::string("not in web_root: ") + (html ? "console.css" : "index.html"));
    const Snapshot s = snapshot_.get();
    const auto data = s.frame ? jpeg(s.frame) : nullptr;
    const std::string nonce = csp_nonce();
    try {
      const std::string page = fill_template(*html, {{"style_nonce", nonce},
                                                     {"console_css", *css},
                                                     {"first_frame_src", data ? "data:image/jpeg;base64," + base64(*data) : "/api/image"},
                                                     {"first_frame_seq", data ? std::to_string(s.frame->seq) : ""}});
      res.headers.erase("Content-Security-Policy");  // the default one has no nonce
      res.set_header("Content-Security-Policy", content_security_policy(nonce));
      res.set_content(page, "text/html; charset=utf-8");
    } catch (const std::invalid_argument& e) {
      send_error(res, 500, e.what());  // a web_root page that does not fit this server
    }
  });

  // The viewer's id (?client=, else its address) when it may be served; otherwise the refusal
  // (400 for a malformed id, 503 past max_clients) is already in `res`.
  auto admit = [this](const httplib::Request& req, httplib::Response& res) -> std::optional<std::string> {
    std::string id = req.has_param("client") ? req.get_param_value("client") : req.remote_addr;
    if (req.has_param("client") && !valid_client_id(id)) {
      send_error(res, 400, "client id must be 1-64 of [A-Za-z0-9_-]");
      return std::nullopt;
    }
    if (!admit_client(id)) {
      res.set_header("Retry-After", "5");
      send_error(res, 503, "too many clients (max_clients " + std::to_string(options_.max_clients) + ")");
      return std::nullopt;
    }
    return id;
  };

  svr.Get("/api/state", [this, admit](const httplib::Request& req, httplib::Response& res) {
    const auto admitted = admit(req, res);
    if (!admitted) return;
    const std::string id = *admitted;
    const auto state = snapshot_.get().state_json;
    if (!state) return send_error(res, 503, "no state yet");
    send_json(res, 200, *state);
  });

  // The state pushed as Server-Sent Events, one `data:` line per snapshot the node publishes
  // (state_rate_hz): no request per update, no round trip. Each stream holds one worker thread
  // for as long as the viewer watches, so there are at most max_clients streams (the pool has
  // 2 max_clients + 4 workers: commands always find one).
  svr.Get("/api/stream", [this, admit](const httplib::Request& req, httplib::Response& res) {
    const auto admitted = admit(req, res);
    if (!admitted) return;
    const std::string id = *admitted;
    if (streams_.fetch_add(1) >= options_.max_clients) {
      streams_.fetch_sub(1);
      res.set_header("Retry-After", "5");
      return send_error(res, 503, "too many streams (max_clients " + std::to_string(options_.max_clients) + ")");
    }
    // Counted open while any copy of the provider lives (httplib may copy it): the count drops
    // once, when the last copy goes with the connection.
    struct Stream {
      explicit Stream(std::atomic<std::size_t>& count) : open(count) {}
      ~Stream() { open.fetch_sub(1); }
      Stream(const Stream&) = delete;
      Stream& operator=(const Stream&) = delete;
      std::atomic<std::size_t>& open;
      std::uint64_t seen = 0;
      const std::string* sent = nullptr;  // the document last sent (kept alive by `state`)
      std::shared_ptr<const std::string> state;
      bool first = true;
    };
    auto stream = std::make_shared<Stream>(streams_);
    res.status = 200;
    res.set_header("X-Accel-Buffering", "no");
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, id, stream](std::size_t /*offset*/, httplib::DataSink& sink) {
          if (stopping_.load()) return false;
          std::string out;
          if (stream->first) {
            stream->first = false;
            out = "retry: 1000\n\n";  // the browser reconnects after 1 s when the stream breaks
          }
          const Snapshot s = snapshot_.wait_newer(stream->seen, kStreamKeepAlive);
          if (stopping_.load()) return false;
          admit_client(id);  // a streaming viewer keeps its place
          if (s.state_json && s.state_json.get() != stream->sent) {
            stream->state = s.state_json;
            stream->sent = s.state_json.get();
            out += "data: ";
            out += *s.state_json;  // one line: the document is dumped without newlines
            out += "\n\n";
          } else if (out.empty()) {
            out = ":\n\n";  // nothing new: a comment, so a gone viewer is noticed
          }
          return sink.write(out.data(), out.size());
        });
  });

  svr.Get("/api/events", [this](const httplib::Request& req, httplib::Response& res) {
    std::uint64_t since = 0;
    if (req.has_param("since")) {
      const std::string text = req.get_param_value("since");
      if (text.empty() || text.size() > 19 || !std::all_of(text.begin(), text.end(), ::isdigit)) {
        return send_error(res, 400, "since must be a non-negative integer");
      }
      since = std::stoull(text);
    }
    const Snapshot s = snapshot_.get();
    if (!s.events) return send_json(res, 200, events_to_json({}, since, 0));
    send_json(res, 200, events_to_json(*s.events, since, s.last_event_id));
  });

  svr.Get("/api/image", [this](const httplib::Request& req, httplib::Response& res) {
    const Snapshot s = snapshot_.get();
    std::shared_ptr<const Frame> frame = s.frame;
    if (req.has_param("seq")) {
      const std::string text = req.get_param_value("seq");
      if (text.empty() || text.size() > 10 || !std::all_of(text.begin(), text.end(), ::isdigit)) {
        return send_error(res, 400, "seq must be a non-negative integer");
      }
      const auto seq = std::stoull(text);
      for (const auto& f : s.frames) {
        if (f->seq == seq) frame = f;
      }
    }
    if (!frame) return send_error(res, 404, "no image yet");
    const auto data = jpeg(frame);
    if (!data) return send_error(res, 500, "image encoding failed");
    res.set_header("X-Image-Seq", std::to_string(frame->seq));
    res.set_header("X-Image-Stamp", std::to_string(frame->stamp));
    res.set_content(*data, "image/jpeg");
  });

  svr.Post("/api/command", [this](const httplib::Request& req, httplib::Response& res) {
    CommandRequest request;
    request.body = req.body;
    request.content_type = req.get_header_value("Content-Type");
    request.authorization = req.get_header_value("Authorization");
    request.origin = req.get_header_value("Origin");
    request.host = req.get_header_value("Host");
    request.remote = remote_of(req);
    const GateResult r = gate_.check_and_submit(request);
    if (r.status == 401) res.set_header("WWW-Authenticate", "Bearer");
    if (r.status == 202) {
      send_json(res, 202, nlohmann::json{{"ok", true}, {"message", r.message}}.dump());
    } else {
      send_error(res, r.status, r.message);
    }
  });
  const auto method_not_allowed = [](const httplib::Request& req, httplib::Response& res) {
    res.set_header("Allow", "POST");
    send_error(res, 405, req.method + " not allowed on /api/command; use POST");
  };
  svr.Get("/api/command", method_not_allowed);
  svr.Put("/api/command", method_not_allowed);
  svr.Delete("/api/command", method_not_allowed);
  svr.Patch("/api/command", method_not_allowed);

  svr.set_socket_options([](int sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));  // restart at once after TIME_WAIT
  });
  port_ = options_.port == 0 ? svr.bind_to_any_port(options_.bind_address)
                             : (svr.bind_to_port(options_.bind_address, options_.port) ? options_.port : -1);
  if (port_ <= 0 && options_.port != 0 && options_.free_port_if_in_use) {
    port_ = svr.bind_to_any_port(options_.bind_address);
    fell_back_ = port_ > 0;
  }
  if (port_ <= 0) {
    throw std::runtime_error("cannot listen on " + options_.bind_address + ":" + std::to_string(options_.port) +
                             " (address not local or port in use?)");
  }
}

HttpServer::~HttpServer() { stop(); }

void HttpServer::start() {
  if (thread_.joinable()) return;
  thread_ = std::thread([this] { server_->listen_after_bind(); });
  // httplib's stop() does nothing before the accept loop runs: wait for it, so a stop() right
  // after start() cannot leave the thread listening forever.
  const auto deadline = Clock::now() + std::chrono::seconds(2);
  while (!server_->is_running() && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::microseconds(200));
}

void HttpServer::stop() {
  stopping_.store(true);
  snapshot_.wake_all();  // streams waiting for the next snapshot end now
  server_->stop();
  if (thread_.joinable()) thread_.join();
}

bool HttpServer::admit_client(const std::string& id) {
  const auto now = Clock::now();
  std::lock_guard lock(clients_mutex_);
  std::erase_if(clients_, [&](const auto& kv) { return now - kv.second > kClientTimeout; });
  auto it = clients_.find(id);
  if (it == clients_.end()) {
    if (clients_.size() >= options_.max_clients) return false;
    clients_.emplace(id, now);
  } else {
    it->second = now;
  }
  return true;
}

std::size_t HttpServer::clients() const {
  const auto now = Clock::now();
  std::lock_guard lock(clients_mutex_);
  return static_cast<std::size_t>(
      std::count_if(clients_.begin(), clients_.end(), [&](const auto& kv) { return now - kv.second <= kClientTimeout; }));
}

std::optional<std::string> HttpServer::asset_text(std::string_view file) const {
  if (options_.web_root.empty()) {
    for (const auto& asset : web_assets())
      if (asset.file == file) return std::string(asset.body);
    return std::nullopt;
  }
  std::ifstream in(options_.web_root + "/" + std::string(file), std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::shared_ptr<const std::string> HttpServer::jpeg(const std::shared_ptr<const Frame>& frame) {
  // One encoding per frame however many viewers ask; encoded on demand, so nobody watching costs nothing.
  std::lock_guard lock(jpeg_mutex_);
  if (jpeg_ && jpeg_frame_ == frame) return jpeg_;
  try {
    const cv::Mat image(static_cast<int>(frame->height), static_cast<int>(frame->width), CV_8UC1,
                        const_cast<std::uint8_t*>(frame->mono8.data()));
    std::vector<std::uint8_t> bytes;
    if (!cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, options_.jpeg_quality})) return nullptr;
    jpeg_ = std::make_shared<const std::string>(bytes.begin(), bytes.end());
    jpeg_frame_ = frame;
    return jpeg_;
  } catch (const std::exception&) {
    return nullptr;
  }
}

}  // namespace nsteer::console
