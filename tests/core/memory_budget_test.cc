#include "twintex/core/memory_budget.h"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

namespace twintex {
namespace {

TEST(MemoryBudgetTest, DefaultIsAQuarterOfTheMachineWithinOneToTwoGiB) {
  const size_t g = size_t(1) << 30, d = MemoryBudget::DefaultBytes();
  EXPECT_GE(d, g);
  EXPECT_LE(d, 2 * g);
  if (MemoryBudget::PhysicalBytes() >= 8 * g) {
    EXPECT_EQ(d, 2 * g);
  }
  const MemoryBudget b{g};
  EXPECT_LT(b.photo_bytes() + b.plane_bytes(), g);  // room for the rest
}

TEST(MemoryGateTest, AdmitsWhatFitsAndHoldsBackTheRestUntilReleased) {
  MemoryGate gate(100);
  auto a = gate.Admit(60);
  auto b = gate.Admit(40);  // 100 of 100
  std::atomic<bool> admitted{false};
  std::thread waiter([&] {
    auto c = gate.Admit(30);
    admitted = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_FALSE(admitted);  // 130 > 100: waits
  b.reset();               // 60 in use: 30 fits
  waiter.join();
  EXPECT_TRUE(admitted);
  EXPECT_EQ(gate.peak_admitted(), 100u);
}

TEST(MemoryGateTest, ALargerItemRunsAloneRatherThanNever) {
  MemoryGate gate(100);
  { auto big = gate.Admit(500); }  // nothing else running: admitted
  auto small = gate.Admit(10);
  std::atomic<bool> admitted{false};
  std::thread waiter([&] {
    auto big = gate.Admit(500);
    admitted = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_FALSE(admitted);  // waits for the small one
  small.reset();
  waiter.join();
  EXPECT_TRUE(admitted);
}

// A larger item running alone borrows from another share (the photo cache shrinks), gives it
// back when done, and nothing joins it meanwhile.
TEST(MemoryGateTest, ALargerItemBorrowsAndGivesBack) {
  std::vector<size_t> lent;
  MemoryGate gate(100, 50, [&](size_t bytes) { lent.push_back(bytes); });
  EXPECT_EQ(gate.largest_item(), 150u);
  auto big = gate.Admit(130);
  ASSERT_EQ(lent, std::vector<size_t>{30});
  std::atomic<bool> admitted{false};
  std::thread waiter([&] {
    auto small = gate.Admit(10);  // 140 would fit 150, but not beside borrowed memory
    admitted = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_FALSE(admitted);
  big.reset();
  waiter.join();
  EXPECT_TRUE(admitted);
  EXPECT_EQ(lent, (std::vector<size_t>{30, 0}));
  { auto huge = gate.Admit(1000); }  // lends at most what is borrowable
  EXPECT_EQ(lent, (std::vector<size_t>{30, 0, 50, 0}));
}

// An item whose working set shrinks gives the rest back at once: a waiting item starts beside
// it instead of after it.
TEST(MemoryGateTest, AShrunkItemLetsAWaitingOneStartBesideIt) {
  MemoryGate gate(100);
  auto a = gate.Admit(70);
  std::atomic<bool> admitted{false};
  std::thread waiter([&] {
    auto b = gate.Admit(50);
    admitted = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_FALSE(admitted);  // 120 > 100
  a->ShrinkTo(80);         // 130: still waits
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(admitted);
  EXPECT_EQ(a->bytes(), 70u);  // never grows
  a->ShrinkTo(40);             // 90 fits
  waiter.join();
  EXPECT_TRUE(admitted);
  EXPECT_EQ(a->bytes(), 40u);
  EXPECT_EQ(gate.peak_admitted(), 90u);
  a.reset();
  auto c = gate.Admit(100);  // everything was given back
  EXPECT_EQ(gate.peak_admitted(), 100u);
}

// A larger item running alone on borrowed memory gives it back once it has shrunk into the
// limit, and others may join it from then on.
TEST(MemoryGateTest, ALargerItemGivesBackWhatItBorrowedWhenItShrinks) {
  std::vector<size_t> lent;
  MemoryGate gate(100, 50, [&](size_t bytes) { lent.push_back(bytes); });
  auto big = gate.Admit(140);
  ASSERT_EQ(lent, std::vector<size_t>{40});
  big->ShrinkTo(120);  // still on borrowed memory
  EXPECT_EQ(lent, std::vector<size_t>{40});
  big->ShrinkTo(60);
  EXPECT_EQ(lent, (std::vector<size_t>{40, 0}));
  auto small = gate.Admit(40);  // 100 of 100, beside it
  big.reset();
  EXPECT_EQ(lent, (std::vector<size_t>{40, 0}));
}

// Two tasks on two threads, the second waiting for the first's memory: its thread works on the
// first one's parallel loop meanwhile (the task is suspended, not its thread blocked).
TEST(MemoryGateTest, AWaitingTaskLendsItsThreadToTheAdmittedWork) {
  MemoryGate gate(100);
  tbb::task_arena arena(2);
  std::atomic<bool> first_admitted{false}, first_done{false}, second_after_first{false};
  std::mutex mutex;
  std::set<std::thread::id> threads;  // that ran the first task's loop
  arena.execute([&] {
    tbb::task_group tasks;
    tasks.run([&] {
      auto admitted = gate.Admit(80);
      first_admitted = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the second one arrives
      tbb::this_task_arena::isolate([&] {
        tbb::parallel_for(0, 64, [&](int) {
          {
            std::lock_guard lock(mutex);
            threads.insert(std::this_thread::get_id());
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        });
      });
      first_done = true;
    });
    tasks.run([&] {
      while (!first_admitted) std::this_thread::yield();
      auto admitted = gate.Admit(80);  // 160 > 100: waits for the first
      second_after_first = first_done.load();
    });
    tasks.wait();
  });
  EXPECT_TRUE(second_after_first);
  EXPECT_EQ(threads.size(), 2u);
}

}  // namespace
}  // namespace twintex
