#include <nsteer/runtime/sim_executor.hpp>

#include <optional>

#include <gtest/gtest.h>

namespace nsteer::runtime {
namespace {

// A plain message with the generated types' accessor shape (stamp, seq).
struct Sample {
  std::int64_t stamp_ = 0;
  std::uint32_t seq_ = 0;
  double value = 0.0;
  std::int64_t stamp() const { return stamp_; }
  void stamp(std::int64_t s) { stamp_ = s; }
  std::uint32_t seq() const { return seq_; }
  void seq(std::uint32_t s) { seq_ = s; }
};

constexpr Nanos kMs = 1'000'000;

// Publishes a sample stamped with the measurement time every `period`.
class Source : public Node {
 public:
  Source(Context& ctx, Nanos period) : ctx_(ctx) {
    out_ = ctx.writer<Sample>("demo/sample", Qos::sensor);
    ctx.every(period, [this] {
      Sample s;
      s.stamp(ctx_.now());
      s.value = static_cast<double>(count_++);
      out_.write(s);
    });
  }

 private:
  Context& ctx_;
  Writer<Sample> out_;
  int count_ = 0;
};

struct Received {
  Nanos at;
  Sample sample;
};

class Sink : public Node {
 public:
  explicit Sink(Context& ctx) {
    ctx.subscribe<Sample>("demo/sample", Qos::sensor,
                          [this](const Sample& s, const SampleInfo& info) { got.push_back({info.receive_time, s}); });
  }
  std::vector<Received> got;
};

TEST(SimExecutor, TimersFireAtTheirPeriodAndMessagesArriveInOrder) {
  SimExecutor sim;
  sim.add<Source>({"src", "test", "", ""}, 10 * kMs);
  auto& sink = sim.add<Sink>({"sink", "test", "", ""});
  sim.run_until(100 * kMs);
  ASSERT_EQ(sink.got.size(), 10u);
  for (std::size_t i = 0; i < sink.got.size(); ++i) {
    EXPECT_EQ(sink.got[i].sample.stamp(), static_cast<Nanos>(i + 1) * 10 * kMs);
    EXPECT_EQ(sink.got[i].at, sink.got[i].sample.stamp());  // no latency configured
    EXPECT_EQ(sink.got[i].sample.seq(), i);                 // writer numbers its samples from 0
  }
  EXPECT_EQ(sim.now(), 100 * kMs);
}

TEST(SimExecutor, LatencyDelaysEverySample) {
  SimExecutor sim;
  sim.set_link("demo/sample", {.latency = 350 * kMs});
  sim.add<Source>({"src", "test", "", ""}, 110 * kMs);
  auto& sink = sim.add<Sink>({"sink", "test", "", ""});
  sim.run_until(2000 * kMs);
  ASSERT_FALSE(sink.got.empty());
  for (const auto& r : sink.got) EXPECT_EQ(r.at - r.sample.stamp(), 350 * kMs);
  // Samples written after t = 1650 ms are still in flight.
  EXPECT_EQ(sink.got.size(), 15u);
}

TEST(SimExecutor, JitterNeverReordersAWritersSamples) {
  SimExecutor sim({.seed = 7});
  sim.set_link("demo/sample", {.latency = 5 * kMs, .jitter = 30 * kMs});
  sim.add<Source>({"src", "test", "", ""}, 1 * kMs);
  auto& sink = sim.add<Sink>({"sink", "test", "", ""});
  sim.run_until(1000 * kMs);
  ASSERT_GT(sink.got.size(), 900u);
  Nanos max_delay = 0;
  for (std::size_t i = 1; i < sink.got.size(); ++i) {
    EXPECT_GT(sink.got[i].sample.value, sink.got[i - 1].sample.value);
    EXPECT_GE(sink.got[i].at, sink.got[i - 1].at);
    max_delay = std::max(max_delay, sink.got[i].at - sink.got[i].sample.stamp());
  }
  EXPECT_GE(sink.got.front().at - sink.got.front().sample.stamp(), 5 * kMs);
  EXPECT_GT(max_delay, 20 * kMs);  // the jitter is really applied
}

TEST(SimExecutor, DropsFollowTheConfiguredProbability) {
  SimExecutor sim({.seed = 3});
  sim.set_link("demo/sample", {.drop_probability = 0.2});
  sim.add<Source>({"src", "test", "", ""}, 1 * kMs);
  auto& sink = sim.add<Sink>({"sink", "test", "", ""});
  sim.run_until(10'000 * kMs);
  const auto c = sim.counters("demo/sample");
  EXPECT_EQ(c.written, 10'000u);
  EXPECT_EQ(c.delivered + c.dropped, c.written);
  EXPECT_EQ(c.delivered, sink.got.size());
  // Binomial(10000, 0.2): sd = 40; 5 sd either side.
  EXPECT_NEAR(static_cast<double>(c.dropped), 2000.0, 200.0);
}

// A link changed mid-run applies to the samples written from then on: `at` silences a topic at
// a chosen virtual time (how the fault-injection tests kill a node's output), in flight samples
// still arrive.
TEST(SimExecutor, AtChangesALinkMidRun) {
  SimExecutor sim;
  sim.set_link("demo/sample", {.latency = 5 * kMs});
  sim.add<Source>({"src", "test", "", ""}, 10 * kMs);
  auto& sink = sim.add<Sink>({"sink", "test", "", ""});
  sim.at(52 * kMs, [&] { sim.set_link("demo/sample", {.drop_probability = 1.0}); });
  sim.run_until(200 * kMs);
  ASSERT_EQ(sink.got.size(), 5u);  // written at 10..50 ms
  EXPECT_EQ(sink.got.back().sample.stamp(), 50 * kMs);
  EXPECT_EQ(sink.got.back().at, 55 * kMs);
  EXPECT_EQ(sim.counters("demo/sample").dropped, 15u);  // 60..200 ms
  EXPECT_THROW(sim.at(100 * kMs, [] {}), std::invalid_argument);  // in the past
  EXPECT_THROW(sim.at(300 * kMs, nullptr), std::invalid_argument);
}

std::vector<double> run_with_seed(std::uint64_t seed) {
  SimExecutor sim({.seed = seed});
  sim.set_link("demo/sample", {.latency = 1 * kMs, .jitter = 3 * kMs, .drop_probability = 0.3});
  sim.add<Source>({"src", "test", "", ""}, 1 * kMs);
  auto& sink = sim.add<Sink>({"sink", "test", "", ""});
  sim.run_until(500 * kMs);
  std::vector<double> out;
  for (const auto& r : sink.got) {
    out.push_back(r.sample.value);
    out.push_back(static_cast<double>(r.at));
  }
  return out;
}

TEST(SimExecutor, SameSeedSameRunDifferentSeedDifferentRun) {
  EXPECT_EQ(run_with_seed(11), run_with_seed(11));
  EXPECT_NE(run_with_seed(11), run_with_seed(12));
}

TEST(SimExecutor, EventsAtTheSameTimeRunInSchedulingOrder) {
  SimExecutor sim;
  Context& ctx = sim.make_context({"probe", "test", "", ""});
  std::vector<int> order;
  ctx.every(10 * kMs, [&] { order.push_back(1); });
  ctx.every(10 * kMs, [&] { order.push_back(2); });
  ctx.every(5 * kMs, [&] { order.push_back(3); });
  sim.run_until(10 * kMs);
  EXPECT_EQ(order, (std::vector<int>{3, 1, 2, 3}));
}

TEST(SimExecutor, TwoTypesOnOneTopicIsADeclarationError) {
  SimExecutor sim;
  Context& ctx = sim.make_context({"probe", "test", "", ""});
  ctx.writer<Sample>("demo/x", Qos::state);
  EXPECT_THROW(ctx.subscribe<int>("demo/x", Qos::state, [](const int&) {}), std::logic_error);
}

TEST(SimExecutor, ContextRecordsDeclaredTopicsAndEvents) {
  SimExecutor sim;
  sim.add<Source>({"src", "test", "", ""}, 1 * kMs);
  Context& probe = sim.make_context({"probe", "test", "", ""});
  probe.subscribe<Sample>("demo/sample", Qos::sensor, [](const Sample&) {});
  ASSERT_EQ(probe.declared().size(), 1u);
  EXPECT_EQ(probe.declared()[0].topic, "demo/sample");
  EXPECT_EQ(probe.declared()[0].direction, Direction::read);
  std::vector<std::string> sunk;
  sim.set_event_sink([&](const EventRecord& e) { sunk.push_back(e.node + ":" + e.text); });
  probe.event(Severity::warn, "hello");
  ASSERT_EQ(sim.events().size(), 1u);
  EXPECT_EQ(sim.events()[0].severity, Severity::warn);
  EXPECT_EQ(sunk, (std::vector<std::string>{"probe:hello"}));
}

TEST(SimExecutor, BadLinkIsRejected) {
  SimExecutor sim;
  EXPECT_THROW(sim.set_link("a", {.latency = -1}), std::invalid_argument);
  EXPECT_THROW(sim.set_link("a", {.drop_probability = 1.5}), std::invalid_argument);
}

// A codec that encodes Sample as text, to check the executor delivers the decoded copy.
class TextCodec final : public Codec {
 public:
  const std::string& type_name() const override { return name_; }
  bool serialize(const void* m, std::vector<std::uint8_t>& bytes) const override {
    const auto* s = static_cast<const Sample*>(m);
    // A negative value goes out malformed (the polled-reader test's bad input).
    const std::string text = s->value < 0 ? std::string("garbage")
                                          : std::to_string(s->stamp()) + " " + std::to_string(s->seq()) + " " +
                                                std::to_string(s->value);
    bytes.assign(text.begin(), text.end());
    ++encoded;
    return true;
  }
  std::shared_ptr<void> deserialize(const std::vector<std::uint8_t>& bytes) const override {
    auto s = std::make_shared<Sample>();
    std::string text(bytes.begin(), bytes.end());
    long long stamp = 0;
    unsigned seq = 0;
    double v = 0;
    if (std::sscanf(text.c_str(), "%lld %u %lf", &stamp, &seq, &v) != 3) return nullptr;
    s->stamp(stamp);
    s->seq(seq);
    s->value = v + 1000.0;  // marks the copy as decoded
    return s;
  }
  mutable int encoded = 0;

 private:
  std::string name_ = "Sample";
};

class TextCodecs final : public CodecRegistry {
 public:
  const Codec* find(std::type_index t) const override { return t == typeid(Sample) ? &codec : nullptr; }
  TextCodec codec;
};

TEST(SimExecutor, CodecRoundTripDeliversTheDecodedMessage) {
  TextCodecs codecs;
  SimExecutor sim({.codecs = &codecs});
  sim.add<Source>({"src", "test", "", ""}, 1 * kMs);
  auto& sink = sim.add<Sink>({"sink", "test", "", ""});
  sim.run_until(3 * kMs);
  ASSERT_EQ(sink.got.size(), 3u);
  EXPECT_DOUBLE_EQ(sink.got[2].sample.value, 1002.0);
  EXPECT_EQ(codecs.codec.encoded, 3);
  Context& ctx = sim.make_context({"probe", "test", "", ""});
  EXPECT_THROW(ctx.writer<int>("demo/int", Qos::state), std::logic_error);  // no codec for int
}

// Polls demo/sample every `period` (Context::poll): what each take returned, when.
class PollSink : public Node {
 public:
  PollSink(Context& ctx, Nanos period) : ctx_(ctx) {
    in_ = ctx.poll<Sample>("demo/sample", Qos::sensor);
    ctx.every(period, [this] {
      SampleInfo info;
      auto s = in_.take_latest(&info);
      takes.push_back({ctx_.now(), s ? std::optional<Received>(Received{info.receive_time, *s}) : std::nullopt});
    });
  }
  struct Take {
    Nanos at;
    std::optional<Received> got;
  };
  std::vector<Take> takes;

 private:
  Context& ctx_;
  Poller<Sample> in_;
};

// Checks every take of a PollSink against the closed form: deliveries at 7k + 0.5 ms (k >= 1,
// value k - 1); a take at t returns the newest delivered before t if it was not returned yet,
// else nothing. Returns how many takes returned a sample.
int check_takes(const PollSink& poll, long last_k) {
  long previous = 0;  // the k of the last sample returned
  int returned = 0;
  for (const auto& t : poll.takes) {
    const long newest = (t.at - kMs / 2) / (7 * kMs);
    if (newest == previous) {
      EXPECT_FALSE(t.got) << "take at " << t.at << " ns returned sample " << t.got->sample.value << " again";
      continue;
    }
    if (!t.got) {
      ADD_FAILURE() << "take at " << t.at << " ns returned nothing: sample " << newest - 1 << " lost";
      continue;
    }
    EXPECT_DOUBLE_EQ(t.got->sample.value, static_cast<double>(newest - 1)) << "at " << t.at;
    EXPECT_EQ(t.got->sample.stamp(), newest * 7 * kMs);
    EXPECT_EQ(t.got->at, newest * 7 * kMs + kMs / 2);  // receive time: its delivery, not the take
    previous = newest;
    ++returned;
  }
  EXPECT_EQ(previous, last_k) << "the last sample written was never returned";
  return returned;
}

TEST(SimExecutor, APolledReaderReturnsTheNewestSampleOnceAndLosesNone) {
  SimExecutor sim;
  sim.set_link("demo/sample", {.latency = kMs / 2});  // deliveries at 7k + 0.5 ms: never at a take
  sim.add<Source>({"src", "test", "", ""}, 7 * kMs);
  auto& slow = sim.add<PollSink>({"slow", "test", "", ""}, 10 * kMs);  // skips some samples
  auto& fast = sim.add<PollSink>({"fast", "test", "", ""}, 3 * kMs);   // often finds none
  auto& sink = sim.add<Sink>({"sink", "test", "", ""});  // a subscription beside them sees every one
  sim.run_until(200 * kMs);
  ASSERT_EQ(sink.got.size(), 28u);
  ASSERT_EQ(slow.takes.size(), 20u);
  ASSERT_EQ(fast.takes.size(), 66u);
  EXPECT_EQ(check_takes(slow, 28), 20);  // every 10 ms window holds one or two deliveries
  EXPECT_EQ(check_takes(fast, 28), 28);  // a 3 ms window holds at most one: each returned once
  EXPECT_EQ(sim.counters("demo/sample").delivered, 3u * 28u);
}

// Writes the values it is given, one per period.
class ScriptedSource : public Node {
 public:
  ScriptedSource(Context& ctx, Nanos period, std::vector<double> values) : ctx_(ctx), values_(std::move(values)) {
    out_ = ctx.writer<Sample>("demo/sample", Qos::sensor);
    ctx.every(period, [this] {
      if (next_ >= values_.size()) return;
      Sample s;
      s.stamp(ctx_.now());
      s.value = values_[next_++];
      out_.write(s);
    });
  }

 private:
  Context& ctx_;
  Writer<Sample> out_;
  std::vector<double> values_;
  std::size_t next_ = 0;
};

TEST(SimExecutor, APolledReaderNeverReturnsAMalformedSampleAndItIsCounted) {
  TextCodecs codecs;
  SimExecutor sim({.codecs = &codecs});
  // Samples at 10, 20, 30, 40 ms; takes at 15, 25, 35, 45 ms (5 ms phase from the first timer).
  sim.add<ScriptedSource>({"src", "test", "", ""}, 10 * kMs, std::vector<double>{1.0, -1.0, 3.0, -1.0});
  sim.run_until(5 * kMs);
  auto& poll = sim.add<PollSink>({"poll", "test", "", ""}, 10 * kMs);
  sim.run_until(50 * kMs);
  ASSERT_EQ(poll.takes.size(), 4u);
  ASSERT_TRUE(poll.takes[0].got);
  EXPECT_DOUBLE_EQ(poll.takes[0].got->sample.value, 1001.0);  // the decoded copy
  EXPECT_FALSE(poll.takes[1].got) << "a malformed sample, or sample 1 again";
  ASSERT_TRUE(poll.takes[2].got);
  EXPECT_DOUBLE_EQ(poll.takes[2].got->sample.value, 1003.0);
  EXPECT_FALSE(poll.takes[3].got);
  const auto c = sim.counters("demo/sample");
  EXPECT_EQ(c.written, 4u);
  EXPECT_EQ(c.codec_failures, 2u);  // counted as for a subscription
  EXPECT_EQ(c.delivered, 2u);
}

TEST(SimExecutor, APolledReaderOfAnotherTypeIsADeclarationError) {
  SimExecutor sim;
  Context& ctx = sim.make_context({"probe", "test", "", ""});
  ctx.writer<Sample>("demo/sample", Qos::sensor);
  EXPECT_THROW(ctx.poll<int>("demo/sample", Qos::sensor), std::logic_error);
  auto p = ctx.poll<Sample>("demo/sample", Qos::sensor);
  EXPECT_TRUE(p.valid());
  EXPECT_EQ(p.take_latest(), nullptr);
  EXPECT_EQ(ctx.declared().back().direction, Direction::read);
  Poller<Sample> empty;
  EXPECT_FALSE(empty.valid());
  EXPECT_EQ(empty.take_latest(), nullptr);
}

}  // namespace
}  // namespace nsteer::runtime
