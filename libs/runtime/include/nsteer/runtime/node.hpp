// The Node / Context API (DESIGN.md §4).
//
// A component's logic is a Node. In its constructor it declares, through a Context, the
// topics it reads and writes and its periodic timers; it reads time only from ctx.now(); its
// callbacks are never called concurrently. The Node never sees the transport: the same Node
// runs under the DdsExecutor (components/dds, real time) and the SimExecutor (virtual time).
//
//   class Echo : public Node {
//    public:
//     explicit Echo(Context& ctx) : ctx_(ctx) {
//       out_ = ctx.writer<Msg>("demo/out", Qos::state);
//       ctx.subscribe<Msg>("demo/in", Qos::state, [this](const Msg& m) { out_.write(m); });
//       ctx.every(from_seconds(0.5), [this] { ... });
//     }
//   };
//
// A display that only needs the newest value of a fast topic polls it instead of subscribing:
// no callback and no wake-up of the node's thread per sample; the node takes the newest sample
// on its own timer (DEVELOPING.md, "Polled inputs"):
//
//   status_ = ctx.poll<Status>("control/status", Qos::sensor);
//   ctx.every(from_seconds(0.05), [this] { if (auto s = status_.take_latest()) show(*s); });
//
// Messages are passed type-erased (std::type_index + shared_ptr<const void>); executors map the
// C++ type to its wire type through a registry they are given, so libs/ never includes Fast DDS.
#pragma once

#include <concepts>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <typeindex>
#include <utility>
#include <vector>

#include <nsteer/runtime/qos.hpp>
#include <nsteer/runtime/status.hpp>
#include <nsteer/runtime/time.hpp>

namespace nsteer::runtime {

// Who a node is: from the launch file.
struct NodeInfo {
  std::string name;       // unique in the launch file, e.g. "tracker"
  std::string component;  // e.g. "target_tracker"
  std::string backend;    // e.g. "sim"; empty for components without backends
  std::string host;       // launch-file host name
};

struct SampleInfo {
  Nanos receive_time = 0;  // executor clock when the sample reached the node
};

enum class Direction { read, write };

// One topic a node declared: what a component's README documents and a test checks.
struct TopicDecl {
  std::string topic;
  std::type_index type;
  Qos qos;
  Direction direction;
};

namespace detail {

using Message = std::shared_ptr<const void>;

struct TopicKey {
  std::string topic;
  std::type_index type;
  Qos qos;
};

class WriterPort {
 public:
  virtual ~WriterPort() = default;
  // Never throws; returns false when the sample could not be handed to the transport.
  virtual bool write(Message message) = 0;
};

using ReaderFn = std::function<void(const void* message, const SampleInfo& info)>;

class PollPort {
 public:
  virtual ~PollPort() = default;
  // Takes every sample that arrived since the last call and returns the newest (nullptr when none
  // came), its info in `info`. The older ones are dropped: each sample is returned at most once.
  // Called from the node's callbacks only; never throws.
  virtual Message take_latest(SampleInfo& info) = 0;
};

template <class T>
concept HasSeq = requires(T& m) { m.seq(std::uint32_t{}); };

}  // namespace detail

// Typed writer. Obtained from Context::writer(); empty (valid() == false) until then.
template <class T>
class Writer {
 public:
  Writer() = default;

  // Publishes msg. Fills `seq` (per-writer counter from 0) when T has one; `stamp` is the
  // caller's job because only the caller knows when the measurement was taken.
  bool write(T msg) {
    if (!port_) return false;
    if constexpr (detail::HasSeq<T>) msg.seq(next_seq_++);
    return port_->write(std::make_shared<const T>(std::move(msg)));
  }

  bool valid() const { return static_cast<bool>(port_); }
  std::uint32_t written() const { return next_seq_; }

 private:
  friend class Context;
  explicit Writer(std::shared_ptr<detail::WriterPort> port) : port_(std::move(port)) {}
  std::shared_ptr<detail::WriterPort> port_;
  std::uint32_t next_seq_ = 0;
};

// Typed polled reader (Context::poll): the newest sample on demand. Empty until then.
template <class T>
class Poller {
 public:
  Poller() = default;

  // The newest sample that arrived since the last take (nullptr: none came; samples in between
  // are skipped). The executor rejects malformed samples as for a subscription: never returned.
  std::shared_ptr<const T> take_latest(SampleInfo* info = nullptr) {
    if (!port_) return nullptr;
    SampleInfo i;
    auto m = port_->take_latest(i);
    if (m && info != nullptr) *info = i;
    return std::static_pointer_cast<const T>(m);
  }

  bool valid() const { return static_cast<bool>(port_); }

 private:
  friend class Context;
  explicit Poller(std::shared_ptr<detail::PollPort> port) : port_(std::move(port)) {}
  std::shared_ptr<detail::PollPort> port_;
};

class Context {
 public:
  virtual ~Context() = default;
  Context() = default;
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  virtual const NodeInfo& info() const = 0;

  // The executor's clock (ns): wall clock under DDS, virtual time in simulation.
  virtual Nanos now() const = 0;

  template <class T>
  Writer<T> writer(std::string_view topic, Qos qos) {
    detail::TopicKey key{std::string(topic), std::type_index(typeid(T)), qos};
    declared_.push_back({key.topic, key.type, qos, Direction::write});
    return Writer<T>(make_writer(key));
  }

  // callback: void(const T&) or void(const T&, const SampleInfo&).
  template <class T, class F>
  void subscribe(std::string_view topic, Qos qos, F&& callback) {
    detail::TopicKey key{std::string(topic), std::type_index(typeid(T)), qos};
    declared_.push_back({key.topic, key.type, qos, Direction::read});
    detail::ReaderFn fn;
    if constexpr (std::is_invocable_v<F, const T&, const SampleInfo&>) {
      fn = [cb = std::forward<F>(callback)](const void* m, const SampleInfo& i) {
        cb(*static_cast<const T*>(m), i);
      };
    } else {
      static_assert(std::is_invocable_v<F, const T&>,
                    "subscribe callback must take (const T&) or (const T&, const SampleInfo&)");
      fn = [cb = std::forward<F>(callback)](const void* m, const SampleInfo&) {
        cb(*static_cast<const T*>(m));
      };
    }
    make_reader(key, std::move(fn));
  }

  // A reader without a callback: the node takes the newest sample when it wants it
  // (Poller::take_latest), e.g. on its display timer. Declared (declared()) as a read.
  template <class T>
  Poller<T> poll(std::string_view topic, Qos qos) {
    detail::TopicKey key{std::string(topic), std::type_index(typeid(T)), qos};
    declared_.push_back({key.topic, key.type, qos, Direction::read});
    return Poller<T>(make_poller(key));
  }

  // Calls callback every `period` ns, first at now() + period.
  virtual void every(Nanos period, std::function<void()> callback) = 0;

  // Reports on system/event (and the executor's log). Never throws.
  virtual void event(Severity severity, std::string text) = 0;

  // The state this node's heartbeat reports.
  virtual void set_state(NodeState state, std::string detail = {}) = 0;

  // Asks the executor to stop: for a node whose job is done (e.g. insertion_runner after one
  // insertion). Every node then gets on_shutdown() as on a signal. Under DDS the process exits
  // with exit_code (the first request wins); in simulation run_until() returns at once and
  // SimExecutor::stop_request() tells who asked and why. Never throws.
  virtual void request_stop(int exit_code, std::string reason) = 0;

  const std::vector<TopicDecl>& declared() const { return declared_; }

 protected:
  virtual std::shared_ptr<detail::WriterPort> make_writer(const detail::TopicKey& key) = 0;
  virtual void make_reader(const detail::TopicKey& key, detail::ReaderFn callback) = 0;
  // Both executors implement it; the default is for a Context that has no polled readers.
  virtual std::shared_ptr<detail::PollPort> make_poller(const detail::TopicKey& key) {
    throw std::logic_error("topic '" + key.topic + "': this executor has no polled readers (Context::poll)");
  }

 private:
  std::vector<TopicDecl> declared_;
};

// Base of every component's logic. Callbacks are declared in the constructor.
class Node {
 public:
  virtual ~Node() = default;
  // After every node of the executor exists, before the first timer or message.
  virtual void on_start() {}
  // Before the executor stops: put the hardware in a safe state. Never throws.
  virtual void on_shutdown() {}
};

}  // namespace nsteer::runtime
