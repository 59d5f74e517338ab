// The job runner: worker threads or forked worker processes over a socket each, one writer.
#include "fmp/core/job_runner.h"

#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "fmp/core/error.h"
#include "fmp/core/shutdown.h"

namespace fmp {

const char* workerIsolationName(WorkerIsolation isolation) {
  return isolation == WorkerIsolation::Processes ? "processes" : "threads";
}

WorkerIsolation parseWorkerIsolation(const std::string& text, const std::string& where) {
  if (text == "processes") return WorkerIsolation::Processes;
  if (text == "threads") return WorkerIsolation::Threads;
  throw Error(where + ": expected 'processes' or 'threads', got '" + text + "'");
}

double hardDeadlineOrDefault(double given_s, double budget_s) {
  return given_s > 0 ? given_s : 2.0 * budget_s + 10.0;
}

namespace {

using Clock = std::chrono::steady_clock;

/// Runs one job, turning any exception into a failed outcome.
JobOutcome runOne(const JobFunction& fn, const std::string& factory_error, size_t job) {
  JobOutcome out;
  if (!fn) {
    out.failure = "worker could not start: " + factory_error;
    return out;
  }
  try {
    out.result = fn(job);
    out.ok = true;
  } catch (const std::exception& e) {
    out.failure = e.what();
  } catch (...) {
    out.failure = "unknown exception";
  }
  return out;
}

JobFunction makeOrExplain(const WorkerFactory& make_worker, int worker, std::string& error) {
  try {
    return make_worker(worker);
  } catch (const std::exception& e) {
    error = e.what();
  } catch (...) {
    error = "unknown exception";
  }
  return nullptr;
}

void runThreads(size_t jobs, int workers, const WorkerFactory& make_worker,
                const JobWriter& write) {
  std::atomic<size_t> next{0};
  std::mutex mutex;
  std::condition_variable ready;
  std::deque<std::pair<size_t, JobOutcome>> done;
  int running = workers;
  std::vector<std::thread> threads;
  for (int w = 0; w < workers; ++w) {
    threads.emplace_back([&, w] {
      std::string factory_error;
      const JobFunction fn = makeOrExplain(make_worker, w, factory_error);
      for (size_t i = next++; i < jobs && !shutdownSignal(); i = next++) {
        JobOutcome out = runOne(fn, factory_error, i);
        std::lock_guard<std::mutex> lock(mutex);
        done.emplace_back(i, std::move(out));
        ready.notify_one();
      }
      std::lock_guard<std::mutex> lock(mutex);
      --running;
      ready.notify_one();
    });
  }
  try {
    while (true) {
      std::pair<size_t, JobOutcome> item;
      {
        std::unique_lock<std::mutex> lock(mutex);
        ready.wait(lock, [&] { return !done.empty() || running == 0; });
        if (done.empty()) break;
        item = std::move(done.front());
        done.pop_front();
      }
      write(item.first, std::move(item.second));
    }
  } catch (...) {
    next = jobs;  // the workers stop after their current job
    for (std::thread& t : threads) t.join();
    throw;
  }
  for (std::thread& t : threads) t.join();
  // Each thread finished its current job (written above) and took no other.
  throwIfShutdown("after " + std::to_string(std::min<size_t>(next, jobs)) + " of " +
                  std::to_string(jobs) + " jobs");
}

// ---- processes -------------------------------------------------------------------------------
// Parent -> worker: the job index (8 bytes). Worker -> parent: job index, payload size (8 bytes
// each), then the CBOR of {"r": result} or {"f": failure}. The worker exits when its socket
// closes; it dies with the parent (PR_SET_PDEATHSIG).

bool writeAll(int fd, const void* data, size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::send(fd, p, size, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

bool readAll(int fd, void* data, size_t size) {
  char* p = static_cast<char*>(data);
  while (size > 0) {
    const ssize_t n = ::read(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

[[noreturn]] void workerMain(int fd, int worker, const WorkerFactory& make_worker) {
  std::string factory_error;
  const JobFunction fn = makeOrExplain(make_worker, worker, factory_error);
  uint64_t job = 0;
  while (readAll(fd, &job, sizeof job)) {
    const JobOutcome out = runOne(fn, factory_error, static_cast<size_t>(job));
    std::vector<std::uint8_t> payload;
    try {
      payload = nlohmann::json::to_cbor(out.ok ? nlohmann::json{{"r", out.result}}
                                               : nlohmann::json{{"f", out.failure}});
    } catch (const std::exception& e) {
      payload = nlohmann::json::to_cbor(
          nlohmann::json{{"f", std::string("result not serialisable: ") + e.what()}});
    }
    const uint64_t header[2] = {job, payload.size()};
    if (!writeAll(fd, header, sizeof header) || !writeAll(fd, payload.data(), payload.size()))
      break;
  }
  // No destructors, no atexit handlers, no flushing of buffers inherited from the parent.
  ::_exit(0);
}

struct Worker {
  pid_t pid{-1};
  int fd{-1};
  int index{0};
  std::optional<size_t> job;
  Clock::time_point taken;
  std::vector<std::uint8_t> buffer;
};

std::string describeExit(int status) {
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = ::strsignal(sig);
    return "signal " + std::to_string(sig) + " (" + (name ? name : "unknown") + ")";
  }
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  return "status " + std::to_string(status);
}

class ProcessPool {
 public:
  ProcessPool(const WorkerFactory& make_worker) : make_worker_(make_worker) {}
  ProcessPool(const ProcessPool&) = delete;
  ProcessPool& operator=(const ProcessPool&) = delete;
  ~ProcessPool() {
    for (Worker& w : workers_) stop(w, true);
  }

  Worker& spawn(int index) {
    int fds[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM, 0, fds) != 0)
      throw Error(std::string("job runner: socketpair failed: ") + std::strerror(errno));
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0) {
      ::close(fds[0]);
      ::close(fds[1]);
      throw Error(std::string("job runner: fork failed: ") + std::strerror(errno));
    }
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(1);
      // Shutdown belongs to the parent: a signal sent to the whole process group or job (Ctrl-C,
      // scancel, a time-limit warning) must not kill a worker first, or the parent would store
      // its problem as a crash; the workers die with the parent instead (PR_SET_PDEATHSIG).
      for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGUSR1, SIGUSR2}) ::signal(sig, SIG_IGN);
      ::close(fds[0]);
      // Other workers' sockets must close here, or their EOF would never come.
      for (const Worker& w : workers_) {
        if (w.fd >= 0) ::close(w.fd);
      }
      workerMain(fds[1], index, make_worker_);
    }
    ::close(fds[1]);
    Worker w;
    w.pid = pid;
    w.fd = fds[0];
    w.index = index;
    workers_.push_back(std::move(w));
    return workers_.back();
  }

  /// Closes the socket and reaps the process (killing it first when `kill`); returns its exit text.
  std::string stop(Worker& w, bool kill) {
    if (w.pid < 0) return "";
    if (kill) ::kill(w.pid, SIGKILL);
    if (w.fd >= 0) ::close(w.fd);
    w.fd = -1;
    int status = 0;
    while (::waitpid(w.pid, &status, 0) < 0 && errno == EINTR) {
    }
    w.pid = -1;
    return describeExit(status);
  }

  std::deque<Worker>& workers() { return workers_; }

 private:
  const WorkerFactory& make_worker_;
  std::deque<Worker> workers_;  ///< a deque: references stay valid as replacements are added
};

/// Parses a complete frame at the front of the buffer, if there is one.
std::optional<std::pair<size_t, JobOutcome>> takeFrame(std::vector<std::uint8_t>& buffer) {
  uint64_t header[2];
  if (buffer.size() < sizeof header) return std::nullopt;
  std::memcpy(header, buffer.data(), sizeof header);
  if (buffer.size() < sizeof header + header[1]) return std::nullopt;
  JobOutcome out;
  try {
    const auto begin = buffer.begin() + static_cast<std::ptrdiff_t>(sizeof header);
    const nlohmann::json j =
        nlohmann::json::from_cbor(begin, begin + static_cast<std::ptrdiff_t>(header[1]));
    if (j.contains("r")) {
      out.ok = true;
      out.result = j.at("r");
    } else {
      out.failure = j.at("f").get<std::string>();
    }
  } catch (const std::exception& e) {
    out.failure = std::string("worker answer unreadable: ") + e.what();
  }
  buffer.erase(buffer.begin(),
               buffer.begin() + static_cast<std::ptrdiff_t>(sizeof header + header[1]));
  return std::make_pair(static_cast<size_t>(header[0]), std::move(out));
}

void runProcesses(size_t jobs, const JobRunnerOptions& options, const WorkerFactory& make_worker,
                  const JobWriter& write) {
  ProcessPool pool(make_worker);
  const int count = static_cast<int>(std::min<size_t>(static_cast<size_t>(options.workers), jobs));
  for (int w = 0; w < count; ++w) pool.spawn(w);
  size_t next = 0, written = 0;
  const auto deadline = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(options.hard_deadline_s));
  auto assign = [&](Worker& w) {
    if (next >= jobs || w.pid < 0) return;
    const uint64_t job = next;
    if (!writeAll(w.fd, &job, sizeof job)) return;  // died meanwhile: reaped below, the job stays
    w.job = next++;
    w.taken = Clock::now();
  };
  // A worker that is gone: its job (if any) fails with the reason, and a fresh one replaces it.
  auto replace = [&](Worker& w, const std::string& reason, bool deadline_kill) {
    const int index = w.index;
    const std::optional<size_t> job = w.job;
    w.job.reset();
    if (job) {
      JobOutcome out;
      out.failure = reason;
      out.deadline = deadline_kill;
      ++written;
      write(*job, std::move(out));
    }
    if (next < jobs) assign(pool.spawn(index));
  };
  for (Worker& w : pool.workers()) assign(w);
  while (written < jobs) {
    std::vector<pollfd> fds;
    std::vector<size_t> owner;
    int timeout_ms = -1;
    const Clock::time_point now = Clock::now();
    for (size_t i = 0; i < pool.workers().size(); ++i) {
      Worker& w = pool.workers()[i];
      if (w.pid < 0) continue;
      fds.push_back({w.fd, POLLIN, 0});
      owner.push_back(i);
      if (w.job && options.hard_deadline_s > 0) {
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(w.taken + deadline - now).count();
        const int ms = static_cast<int>(std::max<long long>(0, left) + 1);
        timeout_ms = timeout_ms < 0 ? ms : std::min(timeout_ms, ms);
      }
    }
    if (fds.empty())
      throw Error("job runner: no worker left with " + std::to_string(jobs - written) +
                  " jobs unwritten");
    const int ready = ::poll(fds.data(), fds.size(), timeout_ms);
    if (ready < 0 && errno != EINTR)
      throw Error(std::string("job runner: poll failed: ") + std::strerror(errno));
    if (shutdownSignal()) {
      // Abandon the jobs in flight (nothing of theirs is written); the pool reaps the workers.
      for (Worker& w : pool.workers()) pool.stop(w, true);
      throwIfShutdown("with " + std::to_string(written) + " of " + std::to_string(jobs) +
                      " jobs written");
    }
    for (size_t k = 0; ready > 0 && k < fds.size(); ++k) {
      if (fds[k].revents == 0) continue;
      Worker& w = pool.workers()[owner[k]];
      std::uint8_t chunk[65536];
      const ssize_t n = ::read(w.fd, chunk, sizeof chunk);
      if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
      if (n > 0) {
        w.buffer.insert(w.buffer.end(), chunk, chunk + n);
        while (auto frame = takeFrame(w.buffer)) {
          w.job.reset();
          ++written;
          write(frame->first, std::move(frame->second));
          assign(w);
        }
        continue;
      }
      const std::string how = pool.stop(w, false);  // EOF: the worker died
      replace(w, "worker process died (" + how + ")", false);
    }
    if (options.hard_deadline_s > 0) {
      const Clock::time_point t = Clock::now();
      for (size_t i = 0; i < pool.workers().size(); ++i) {
        Worker& w = pool.workers()[i];
        if (w.pid < 0 || !w.job || t - w.taken < deadline) continue;
        pool.stop(w, true);
        replace(w,
                fmt::format(
                    "worker process killed: no answer {:g} s after it took the job (hard deadline)",
                    options.hard_deadline_s),
                true);
      }
    }
  }
  // Closing the sockets ends the workers; the pool's destructor reaps them.
  for (Worker& w : pool.workers()) pool.stop(w, false);
}

}  // namespace

nlohmann::json jointPathToJson(const std::vector<Eigen::VectorXd>& path) {
  nlohmann::json a = nlohmann::json::array();
  for (const Eigen::VectorXd& q : path)
    a.push_back(std::vector<double>(q.data(), q.data() + q.size()));
  return a;
}

std::vector<Eigen::VectorXd> jointPathFromJson(const nlohmann::json& json) {
  std::vector<Eigen::VectorXd> path;
  for (const nlohmann::json& q : json) {
    const std::vector<double> v = q.get<std::vector<double>>();
    path.push_back(
        Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
  }
  return path;
}

void runJobs(size_t jobs, const JobRunnerOptions& options, const WorkerFactory& make_worker,
             const JobWriter& write) {
  if (options.workers < 1)
    throw Error("--workers must be >= 1, got " + std::to_string(options.workers));
  if (jobs == 0) return;
  if (options.isolation == WorkerIsolation::Threads) {
    runThreads(jobs, options.workers, make_worker, write);
  } else {
    runProcesses(jobs, options, make_worker, write);
  }
}

}  // namespace fmp
