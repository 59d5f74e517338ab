// The job runner: every job written once, exact results, crash and hang isolation, writer errors.
#include "fmp/core/job_runner.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <map>
#include <thread>

#include "fmp/core/error.h"

namespace fmp {
namespace {

/// Jobs answer {job, job / 3, pid}; job `segv` raises SIGSEGV, `killed` SIGKILL, `hang` sleeps
/// 60 s, `bad` throws.
struct Behaviour {
  long segv{-1}, killed{-1}, hang{-1}, bad{-1};
};

WorkerFactory factory(Behaviour b) {
  return [b](int) -> JobFunction {
    return [b](size_t job) {
      const long j = static_cast<long>(job);
      if (j == b.segv) ::raise(SIGSEGV);
      if (j == b.killed) ::raise(SIGKILL);
      if (j == b.hang) std::this_thread::sleep_for(std::chrono::seconds(60));
      if (j == b.bad) throw Error("job " + std::to_string(j) + " is bad on purpose");
      return nlohmann::json{
          {"job", job}, {"third", static_cast<double>(job) / 3.0}, {"pid", ::getpid()}};
    };
  };
}

/// No worker process is left: every child was reaped.
bool noChildren() { return ::waitpid(-1, nullptr, WNOHANG) < 0 && errno == ECHILD; }

class JobRunnerTest : public ::testing::TestWithParam<WorkerIsolation> {
 protected:
  JobRunnerOptions options(int workers) const {
    JobRunnerOptions o;
    o.workers = workers;
    o.isolation = GetParam();
    return o;
  }
};

TEST_P(JobRunnerTest, EveryJobIsWrittenOnceWithItsExactResult) {
  std::map<size_t, JobOutcome> seen;
  runJobs(40, options(2), factory({}), [&](size_t job, JobOutcome&& out) {
    EXPECT_EQ(seen.count(job), 0u) << "job " << job << " written twice";
    seen[job] = std::move(out);
  });
  ASSERT_EQ(seen.size(), 40u);
  for (const auto& [job, out] : seen) {
    ASSERT_TRUE(out.ok) << out.failure;
    EXPECT_EQ(out.result.at("job").get<size_t>(), job);
    EXPECT_EQ(out.result.at("third").get<double>(), static_cast<double>(job) / 3.0);  // bit for bit
    if (GetParam() == WorkerIsolation::Processes) {
      EXPECT_NE(out.result.at("pid").get<int>(), ::getpid());
    }
  }
  EXPECT_TRUE(noChildren());
}

TEST_P(JobRunnerTest, AThrowingJobFailsAloneWithItsMessage) {
  Behaviour b;
  b.bad = 3;
  int ok = 0;
  runJobs(8, options(2), factory(b), [&](size_t job, JobOutcome&& out) {
    if (job == 3) {
      EXPECT_FALSE(out.ok);
      EXPECT_EQ(out.failure, "job 3 is bad on purpose");
    } else {
      ok += out.ok;
    }
  });
  EXPECT_EQ(ok, 7);
}

TEST_P(JobRunnerTest, AFailingFactoryFailsEveryJobWithTheReason) {
  const WorkerFactory broken = [](int) -> JobFunction { throw Error("model.pt: cannot read"); };
  int failed = 0;
  runJobs(5, options(2), broken, [&](size_t, JobOutcome&& out) {
    EXPECT_FALSE(out.ok);
    EXPECT_EQ(out.failure, "worker could not start: model.pt: cannot read");
    ++failed;
  });
  EXPECT_EQ(failed, 5);
}

TEST_P(JobRunnerTest, AWriterErrorStopsAndJoinsTheWorkersAndPropagates) {
  int written = 0;
  EXPECT_THROW(runJobs(50, options(2), factory({}),
                       [&](size_t, JobOutcome&&) {
                         if (++written == 3) throw Error("disk full");
                       }),
               Error);
  EXPECT_EQ(written, 3);
  EXPECT_TRUE(noChildren());
}

TEST_P(JobRunnerTest, ZeroWorkersIsRefused) {
  try {
    runJobs(1, options(0), factory({}), [](size_t, JobOutcome&&) {});
    FAIL() << "0 workers accepted";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "--workers must be >= 1, got 0");
  }
}

INSTANTIATE_TEST_SUITE_P(Isolation, JobRunnerTest,
                         ::testing::Values(WorkerIsolation::Processes, WorkerIsolation::Threads),
                         [](const auto& info) {
                           return std::string(workerIsolationName(info.param));
                         });

TEST(JobRunnerProcesses, ACrashedWorkerCostsOneJobAndIsReplaced) {
  Behaviour b;
  b.segv = 2;
  b.killed = 5;
  JobRunnerOptions o;
  o.workers = 2;
  std::map<size_t, JobOutcome> seen;
  runJobs(10, o, factory(b), [&](size_t job, JobOutcome&& out) { seen[job] = std::move(out); });
  ASSERT_EQ(seen.size(), 10u);
  EXPECT_FALSE(seen[5].ok);
  EXPECT_EQ(seen[5].failure, "worker process died (signal 9 (Killed))");
  // A segfault is signal 11; where AddressSanitizer catches it, it reports and aborts (signal 6)
  // or exits (code 1), depending on ASAN_OPTIONS.
  EXPECT_FALSE(seen[2].ok);
  EXPECT_TRUE(seen[2].failure == "worker process died (signal 11 (Segmentation fault))" ||
              seen[2].failure == "worker process died (signal 6 (Aborted))" ||
              seen[2].failure == "worker process died (exit code 1)")
      << seen[2].failure;
  for (size_t j = 0; j < 10; ++j) {
    if (j != 2 && j != 5) {
      EXPECT_TRUE(seen[j].ok) << j << ": " << seen[j].failure;
    }
  }
  EXPECT_TRUE(noChildren());
}

TEST(JobRunnerProcesses, WorkersLeaveShutdownSignalsToTheParent) {
  // scancel and Ctrl-C signal every process of the job: a worker must not die of it first (its
  // job would be stored as a crash); it dies with the parent instead.
  const WorkerFactory signalled = [](int) -> JobFunction {
    return [](size_t job) {
      for (int sig : {SIGTERM, SIGINT, SIGHUP, SIGUSR1}) ::kill(::getpid(), sig);
      return nlohmann::json(job);
    };
  };
  JobRunnerOptions o;
  o.workers = 2;
  int ok = 0;
  runJobs(4, o, signalled, [&](size_t, JobOutcome&& out) { ok += out.ok; });
  EXPECT_EQ(ok, 4);
}

TEST(JobRunnerProcesses, AHungWorkerIsKilledAtTheHardDeadline) {
  Behaviour b;
  b.hang = 1;
  JobRunnerOptions o;
  o.workers = 2;
  o.hard_deadline_s = 0.5;
  std::map<size_t, JobOutcome> seen;
  const auto t0 = std::chrono::steady_clock::now();
  runJobs(6, o, factory(b), [&](size_t job, JobOutcome&& out) { seen[job] = std::move(out); });
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(30));  // not the 60 s sleep
  ASSERT_EQ(seen.size(), 6u);
  EXPECT_FALSE(seen[1].ok);
  EXPECT_EQ(seen[1].failure,
            "worker process killed: no answer 0.5 s after it took the job (hard deadline)");
  EXPECT_TRUE(seen[1].deadline);
  EXPECT_FALSE(seen[0].deadline);
  int ok = 0;
  for (const auto& [job, out] : seen) ok += out.ok;
  EXPECT_EQ(ok, 5);
  EXPECT_TRUE(noChildren());
}

TEST(JobRunnerIsolation, NamesParseAndBadOnesAreRefused) {
  EXPECT_EQ(parseWorkerIsolation("threads"), WorkerIsolation::Threads);
  EXPECT_EQ(parseWorkerIsolation(workerIsolationName(WorkerIsolation::Processes)),
            WorkerIsolation::Processes);
  try {
    parseWorkerIsolation("fork", "settings.json: /isolation");
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "settings.json: /isolation: expected 'processes' or 'threads', got 'fork'");
  }
}

}  // namespace
}  // namespace fmp
