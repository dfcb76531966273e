#include <gtest/gtest.h>

#include "fovea/core/errors.hpp"
#include "fovea/foxglove/send_queue.hpp"

namespace fovea::foxglove {
namespace {

DataMessage data(std::uint32_t sub, std::size_t bytes) {
  return {message_data_header(sub, 0), std::make_shared<const std::vector<std::uint8_t>>(bytes)};
}

std::uint32_t sub_of(const Outgoing& out) {
  return std::get<DataMessage>(out).header[1];
}

TEST(FoxgloveSendQueue, TextsGoFirst) {
  SendQueue q;
  q.push_data(data(1, 10));
  q.push_text("status");
  auto first = q.pop();
  ASSERT_TRUE(first);
  EXPECT_EQ(std::get<std::string>(*first), "status");
  auto second = q.pop();
  ASSERT_TRUE(second);
  EXPECT_EQ(sub_of(*second), 1u);
  EXPECT_FALSE(q.pop());
  EXPECT_TRUE(q.empty());
}

TEST(FoxgloveSendQueue, DropsTheOldestWhenFullAndWarnsOncePerEpisode) {
  SendQueue q({3, 1 << 20, 8});
  for (std::uint32_t i = 1; i <= 3; ++i) {
    const auto r = q.push_data(data(i, 10));
    EXPECT_EQ(r.dropped, 0u);
    EXPECT_FALSE(r.warn);
  }
  auto r = q.push_data(data(4, 10));
  EXPECT_EQ(r.dropped, 1u);
  EXPECT_TRUE(r.warn);
  r = q.push_data(data(5, 10));
  EXPECT_EQ(r.dropped, 1u);
  EXPECT_FALSE(r.warn);  // the same episode
  EXPECT_EQ(q.dropped_data(), 2u);
  EXPECT_EQ(q.data_messages(), 3u);
  std::vector<std::uint32_t> order;
  while (auto out = q.pop()) order.push_back(sub_of(*out));
  EXPECT_EQ(order, (std::vector<std::uint32_t>{3, 4, 5}));  // the newest kept
  for (std::uint32_t i = 1; i <= 3; ++i) q.push_data(data(i, 10));
  r = q.push_data(data(9, 10));
  EXPECT_TRUE(r.warn);  // drained in between: a new episode
}

TEST(FoxgloveSendQueue, BoundsBytes) {
  SendQueue q({100, 1000, 8});
  q.push_data(data(1, 400));
  q.push_data(data(2, 400));
  EXPECT_EQ(q.data_bytes(), 2 * (400 + kMessageDataHeaderBytes));
  const auto r = q.push_data(data(3, 400));
  EXPECT_EQ(r.dropped, 1u);
  EXPECT_LE(q.data_bytes(), 1000u);
  const auto huge = q.push_data(data(4, 5000));  // larger than the bound on its own
  EXPECT_EQ(huge.dropped, 1u);
  EXPECT_EQ(q.data_messages(), 2u);
}

TEST(FoxgloveSendQueue, BoundsTexts) {
  SendQueue q({4, 1 << 20, 2});
  EXPECT_TRUE(q.push_text("a"));
  EXPECT_TRUE(q.push_text("b"));
  EXPECT_FALSE(q.push_text("c"));
  EXPECT_EQ(q.dropped_texts(), 1u);
}

TEST(FoxgloveSendQueue, LimitsAreValidated) {
  EXPECT_THROW((QueueLimits{0, 1 << 20, 8}.validate()), ConfigError);
  EXPECT_THROW((QueueLimits{4, 10, 8}.validate()), ConfigError);
  EXPECT_NO_THROW(QueueLimits{}.validate());
}

}  // namespace
}  // namespace fovea::foxglove
