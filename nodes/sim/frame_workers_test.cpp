// FrameWorkers (frame_workers.hpp): jobs run on the workers, errors come back, and the workers
// run at the requested lower priority (the sim node's worker_nice) while the caller keeps its own.
#include "frame_workers.hpp"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <stdexcept>
#include <string>

namespace tofpipe::nodes {
namespace {

int own_nice() {
  errno = 0;
  return getpriority(PRIO_PROCESS, static_cast<id_t>(gettid()));
}

TEST(FrameWorkers, WorkersRunAtTheRequestedNiceAndTheCallerKeepsItsOwn) {
  const int caller = own_nice();
  const int want = std::min(caller + 7, 19);
  FrameWorkers workers(2, 7);
  int seen[2] = {-100, -100};
  for (std::size_t w = 0; w < 2; ++w) workers.assign(w, [&seen, w] { seen[w] = own_nice(); });
  for (std::size_t w = 0; w < 2; ++w) {
    std::string error;
    ASSERT_TRUE(workers.wait(w, error));
    EXPECT_EQ(error, "");
    EXPECT_EQ(seen[w], want) << "worker " << w;
  }
  EXPECT_EQ(own_nice(), caller);
}

int own_policy() {
  int policy = -1;
  sched_param param{};
  (void)pthread_getschedparam(pthread_self(), &policy, &param);
  return policy;
}

TEST(FrameWorkers, IdleSchedulingPutsTheWorkersUnderSchedIdleAndTheCallerKeepsItsPolicy) {
  const int caller = own_policy();
  ASSERT_NE(caller, SCHED_IDLE);
  FrameWorkers workers(2, 0, true);
  int seen[2] = {-1, -1};
  for (std::size_t w = 0; w < 2; ++w) workers.assign(w, [&seen, w] { seen[w] = own_policy(); });
  for (std::size_t w = 0; w < 2; ++w) {
    std::string error;
    ASSERT_TRUE(workers.wait(w, error));
    EXPECT_EQ(seen[w], SCHED_IDLE) << "worker " << w;
  }
  EXPECT_EQ(own_policy(), caller);
  FrameWorkers normal(1);
  int policy = -1;
  normal.assign(0, [&policy] { policy = own_policy(); });
  std::string error;
  ASSERT_TRUE(normal.wait(0, error));
  EXPECT_EQ(policy, caller);
}

TEST(FrameWorkers, NiceZeroLeavesThePriorityAndErrorsComeBack) {
  const int caller = own_nice();
  FrameWorkers workers(1);
  int seen = -100;
  workers.assign(0, [&seen] { seen = own_nice(); });
  std::string error;
  ASSERT_TRUE(workers.wait(0, error));
  EXPECT_EQ(seen, caller);
  workers.assign(0, [] { throw std::runtime_error("frame 3: no light"); });
  ASSERT_TRUE(workers.wait(0, error));
  EXPECT_EQ(error, "frame 3: no light");
  EXPECT_FALSE(workers.wait(0, error));  // idle: nothing assigned
}

}  // namespace
}  // namespace tofpipe::nodes
