// common/supervision/stall_watch.h: a loop top past its wait by more than stall_after is a
// stall, a listener sees it overdue before the loop does, and recovery lasts its time.

#include <chrono>

#include <gtest/gtest.h>

#include "common/supervision/stall_watch.h"

namespace skyarm::supervision {
namespace {

using std::chrono::milliseconds;

TEST(StallWatch, ALoopBackWithinItsWaitPlusStallAfterIsNoStall) {
  StallWatch w(milliseconds(50), milliseconds(100));
  EXPECT_FALSE(w.top(milliseconds(0)));  // the first top: nothing to compare with
  w.waiting(milliseconds(10));
  EXPECT_FALSE(w.top(milliseconds(60)));  // 50 ms past a 10 ms wait: not more than stall_after
  EXPECT_FALSE(w.top(milliseconds(110)));  // no wait asked: 50 ms late exactly
}

TEST(StallWatch, ALoopBackLaterIsAStallOfWhatItOverslept) {
  StallWatch w(milliseconds(50), milliseconds(100));
  w.top(milliseconds(1000));
  w.waiting(milliseconds(10));
  EXPECT_FALSE(w.overdue(milliseconds(1060)));
  EXPECT_TRUE(w.overdue(milliseconds(1061)));  // a listener now leaves the decision to the loop
  const auto stalled = w.top(milliseconds(1300));
  ASSERT_TRUE(stalled);
  EXPECT_EQ(*stalled, milliseconds(290));
  EXPECT_FALSE(w.overdue(milliseconds(1301)));  // the top reset the reference
}

TEST(StallWatch, RecoveryLastsItsTime) {
  StallWatch w(milliseconds(50), milliseconds(100));
  EXPECT_FALSE(w.recovering(milliseconds(5)));
  w.recover_from(milliseconds(2000));
  EXPECT_TRUE(w.recovering(milliseconds(2000)));
  EXPECT_TRUE(w.recovering(milliseconds(2099)));
  EXPECT_FALSE(w.recovering(milliseconds(2100)));
}

}  // namespace
}  // namespace skyarm::supervision
