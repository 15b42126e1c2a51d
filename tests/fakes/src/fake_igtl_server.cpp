#include <nsteer/fakes/fake_igtl_server.hpp>

namespace nsteer::fakes {

namespace igtl = devices::igtl;

FakeIgtlServer::FakeIgtlServer(std::uint16_t port) {
  listener_ = devices::TcpListener::listen(port);
  port_ = listener_.port();
  thread_.start([this] { step(); });
}

FakeIgtlServer::~FakeIgtlServer() { thread_.stop(); }

void FakeIgtlServer::step() {
  bool connected;
  {
    std::lock_guard lock(mutex_);
    connected = client_.state() == devices::TcpStream::State::connected;
  }
  if (!connected) {
    devices::TcpStream s = listener_.accept(1'000'000);
    std::lock_guard lock(mutex_);
    if (s.state() == devices::TcpStream::State::connected) {
      client_ = std::move(s);
      ++connections_;
    }
    return;
  }
  devices::wait_readable(-1, 500'000);
  std::lock_guard lock(mutex_);
  std::array<std::uint8_t, 256> sink{};
  for (;;) {  // the client sends nothing we need; notice when it goes away
    const auto r = client_.read(sink);
    if (r.kind == devices::IoResult::ok) continue;
    if (r.kind != devices::IoResult::would_block) client_.close();
    break;
  }
  for (auto& m : queue_) client_.write(m);
  queue_.clear();
}

void FakeIgtlServer::send_image(const igtl::Image& image, const std::string& device, double timestamp_s,
                                std::uint16_t version, bool corrupt_crc) {
  auto bytes = igtl::encode_image_message(image, device, igtl::to_igtl_timestamp(timestamp_s), version);
  if (corrupt_crc) bytes[57] ^= 0x01;
  std::lock_guard lock(mutex_);
  queue_.push_back(std::move(bytes));
}

void FakeIgtlServer::send_raw(std::vector<std::uint8_t> bytes) {
  std::lock_guard lock(mutex_);
  queue_.push_back(std::move(bytes));
}

void FakeIgtlServer::drop_connection() {
  std::lock_guard lock(mutex_);
  client_.close();
}

bool FakeIgtlServer::client_connected() const {
  std::lock_guard lock(mutex_);
  return client_.state() == devices::TcpStream::State::connected;
}

int FakeIgtlServer::connections() const {
  std::lock_guard lock(mutex_);
  return connections_;
}

std::size_t FakeIgtlServer::pending() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

igtl::Image make_test_image(std::uint16_t width, std::uint16_t height, float spacing_mm) {
  igtl::Image im;
  im.size = {width, height, 1};
  im.subvolume_size = im.size;
  im.matrix = {spacing_mm, 0, 0, 0, spacing_mm, 0, 0, 0, spacing_mm, 1.5f, -2.5f, 40.0f};
  im.data.resize(std::size_t{width} * height);
  for (std::size_t v = 0; v < height; ++v)
    for (std::size_t u = 0; u < width; ++u) im.data[v * width + u] = static_cast<std::uint8_t>((u + 3 * v) & 0xFF);
  return im;
}

}  // namespace nsteer::fakes
