#include "loop/external_planner.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <optional>

#include "core/errors.h"
#include "core/json_doc.h"
#include "core/labels.h"
#include "planner/plan_input.h"

extern char** environ;

namespace simip::loop {
namespace {

// Open loop: one observation, one plan. Closed loop: then an observation after every step.
constexpr const char* kProtocol = "simip-planner/2";
constexpr const char* kClosedLoopProtocol = "simip-planner/3";

const std::pair<const char*, planner::ObservationChannel> kChannelNames[] = {
    {"depth", planner::kChannelDepth}, {"instance", planner::kChannelInstance},
    {"class", planner::kChannelClass}, {"affordance", planner::kChannelAffordance},
    {"part", planner::kChannelPart},   {"amodal", planner::kChannelAmodal},
    {"names", planner::kChannelNames}};

/// Netpbm: P6 for 8-bit BGR images (written as RGB), P5 for 8- or 16-bit (big-endian) ones.
void WriteNetpbm(const std::string& path, const cv::Mat& m) {
  std::string out;
  const bool rgb = m.type() == CV_8UC3;
  const bool wide = m.depth() == CV_16U;
  out += (rgb ? "P6\n" : "P5\n") + std::to_string(m.cols) + " " + std::to_string(m.rows) + "\n" +
         (wide ? "65535\n" : "255\n");
  out.reserve(out.size() + m.total() * m.elemSize());
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x) {
      if (rgb) {
        const cv::Vec3b p = m.at<cv::Vec3b>(y, x);
        out.push_back(static_cast<char>(p[2]));
        out.push_back(static_cast<char>(p[1]));
        out.push_back(static_cast<char>(p[0]));
      } else if (wide) {
        const uint16_t v = m.at<uint16_t>(y, x);
        out.push_back(static_cast<char>(v >> 8));
        out.push_back(static_cast<char>(v & 0xff));
      } else {
        out.push_back(static_cast<char>(m.at<uchar>(y, x)));
      }
    }
  }
  WriteFileAtomic(path, out);
}

/// Raw float32, little-endian, row-major from the top row.
void WriteF32(const std::string& path, const cv::Mat& m) {
  CV_Assert(m.type() == CV_32FC1 && m.isContinuous());
  WriteFileAtomic(
      path, std::string_view(reinterpret_cast<const char*>(m.data), m.total() * sizeof(float)));
}

/// A child process with a pipe to its stdin and one from its stdout.
class Child {
 public:
  Child(const std::string& cmd, const std::string& stderr_path) {
    int in[2], out[2];
    if (pipe(in) != 0 || pipe(out) != 0) throw ExternalPlannerError("pipe: " + Errno());
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, in[0], 0);
    posix_spawn_file_actions_adddup2(&fa, out[1], 1);
    posix_spawn_file_actions_addopen(&fa, 2, stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    for (int fd : {in[0], in[1], out[0], out[1]}) posix_spawn_file_actions_addclose(&fa, fd);
    const char* argv[] = {"sh", "-c", cmd.c_str(), nullptr};
    const int rc = posix_spawn(&pid_, "/bin/sh", &fa, nullptr, const_cast<char**>(argv), environ);
    posix_spawn_file_actions_destroy(&fa);
    close(in[0]);
    close(out[1]);
    to_ = in[1];
    from_ = out[0];
    if (rc != 0) {
      pid_ = -1;
      throw ExternalPlannerError("cannot start /bin/sh: " + std::string(std::strerror(rc)));
    }
    signal(SIGPIPE, SIG_IGN);  // a planner that exits early must not kill simip
  }
  ~Child() {
    if (to_ >= 0) close(to_);
    if (from_ >= 0) close(from_);
    if (pid_ > 0) {
      // Give it a moment to exit on EOF, then make sure.
      for (int i = 0; i < 200; ++i) {
        if (waitpid(pid_, nullptr, WNOHANG) == pid_) return;
        usleep(10000);
      }
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  void Send(const std::string& line) {
    std::string s = line + "\n";
    size_t done = 0;
    while (done < s.size()) {
      const ssize_t n = write(to_, s.data() + done, s.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw ExternalPlannerError("the planner closed its input (" + Errno() + ")");
      done += static_cast<size_t>(n);
    }
  }
  void CloseInput() {
    close(to_);
    to_ = -1;
  }

  /// The next line of its stdout, waiting until `deadline`.
  std::string ReadLine(std::chrono::steady_clock::time_point deadline, const char* waiting_for) {
    for (;;) {
      const size_t nl = buf_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        return line;
      }
      if (buf_.size() > (64u << 20)) throw ExternalPlannerError("a reply line over 64 MiB");
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                            deadline - std::chrono::steady_clock::now())
                            .count();
      if (left <= 0) throw ExternalPlannerError(std::string("timeout waiting for ") + waiting_for);
      pollfd p{from_, POLLIN, 0};
      const int r = poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000)));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) continue;
      char chunk[65536];
      const ssize_t n = read(from_, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        int status = 0;
        std::string how = "closed its output";
        if (waitpid(pid_, &status, 0) == pid_) {
          pid_ = -1;
          if (WIFEXITED(status)) how = "exited with status " + std::to_string(WEXITSTATUS(status));
          if (WIFSIGNALED(status)) how = "was killed by signal " + std::to_string(WTERMSIG(status));
        }
        throw ExternalPlannerError("the planner " + how + " before sending " + waiting_for);
      }
      buf_.append(chunk, static_cast<size_t>(n));
    }
  }

 private:
  static std::string Errno() { return std::strerror(errno); }
  pid_t pid_ = -1;
  int to_ = -1, from_ = -1;
  std::string buf_;
};

JsonNode ParseReply(const std::string& line, const char* what) {
  try {
    return ParseJson(line, what);
  } catch (const InputError& e) {
    throw ExternalPlannerError(std::string("malformed ") + what + ": " + e.what());
  }
}

/// The last non-empty line of the planner's stderr, for the error message.
std::string LastLine(const std::string& path) {
  std::ifstream f(path);
  std::string line, last;
  while (std::getline(f, line)) {
    if (!line.empty()) last = line;
  }
  return last.size() > 300 ? last.substr(0, 300) + "…" : last;
}

}  // namespace

unsigned ChannelsFromNames(const std::vector<std::string>& names) {
  unsigned bits = 0;
  for (const std::string& n : names) {
    bool found = false;
    for (const auto& [name, bit] : kChannelNames) {
      if (n == name) {
        bits |= bit;
        found = true;
      }
    }
    if (!found && n != "rgb") throw ExternalPlannerError("unknown channel \"" + n + "\"");
  }
  return bits;
}

Json WriteObservationFiles(const planner::Observation& obs, const std::string& dir) {
  MakeDirs(dir);
  const View& v = obs.view;
  Json j = {{"dir", dir},
            {"width", v.rgb.cols},
            {"height", v.rgb.rows},
            {"camera", CameraToJson(v.camera)}};
  WriteNetpbm(dir + "/rgb.ppm", v.rgb);
  j["rgb"] = "rgb.ppm";
  if (obs.has(planner::kChannelDepth) && !v.depth.empty()) {
    WriteF32(dir + "/depth.f32", v.depth);
    j["depth"] = "depth.f32";
  }
  const std::pair<const char*, const cv::Mat*> labels[] = {{"instance", &v.instance},
                                                           {"class", &v.class_id},
                                                           {"affordance", &v.affordance},
                                                           {"part", &v.part}};
  for (const auto& [name, m] : labels) {
    if (m->empty()) continue;
    WriteNetpbm(dir + "/" + name + ".pgm", *m);
    j[name] = std::string(name) + ".pgm";
  }
  if (obs.has(planner::kChannelNames)) {
    Json objects = Json::object(), parts = Json::object();
    for (const auto& [id, name] : obs.identity.objects) objects[std::to_string(id)] = name;
    for (const auto& [id, name] : obs.identity.compartments) parts[std::to_string(id)] = name;
    j["names"] = {{"objects", objects}, {"box", obs.identity.box}, {"compartments", parts}};
  }
  return j;
}

std::shared_ptr<const ExternalPlanner> FixedPlanner(planner::Plan plan) {
  auto p = std::make_shared<ExternalPlanner>();
  p->name = "execute";
  p->plan = [plan](const ObserveFn&, uint64_t) { return plan; };
  return p;
}

namespace {

// A planner process for one run: kept between requests when it plans in closed loop.
struct Session {
  std::unique_ptr<Child> child;
  bool closed_loop = false;
  unsigned channels = 0;
  uint64_t seed = 0;
};

// The plan of a reply: `{"plan": {...}}`, or `{"step": {...}}` (a plan of that one step).
planner::Plan PlanOfReply(const std::string& line, const JsonNode& reply, const std::string& name,
                          uint64_t seed) {
  const JsonNode* plan = reply.Find("plan");
  try {
    planner::Plan out;
    if (plan) {
      out = planner::PlanFromJson(*plan, "plan reply");
    } else {
      const Json j = Json::parse(line);
      const Json one = {{"status", "solved"}, {"steps", Json::array({j.at("step")})}};
      out = planner::PlanFromJson(ParseJson(one.dump(), "step reply"), "step reply");
    }
    out.method = name;
    out.seed = seed;
    return out;
  } catch (const InputError& e) {
    throw ExternalPlannerError(std::string("invalid plan: ") + e.what());
  }
}

}  // namespace

std::shared_ptr<const ExternalPlanner> CommandPlanner(std::string cmd, std::string work_dir,
                                                      double timeout_s, std::string name) {
  auto p = std::make_shared<ExternalPlanner>();
  p->name = std::move(name);
  auto session = std::make_shared<Session>();
  const std::string err_path = work_dir + "/stderr.txt";
  auto deadline_of = [timeout_s] {
    return std::chrono::steady_clock::now() +
           std::chrono::milliseconds(static_cast<long long>(timeout_s * 1000.0));
  };
  auto with_stderr = [err_path](const ExternalPlannerError& e) {
    const std::string last = LastLine(err_path);
    return ExternalPlannerError(std::string(e.what()) +
                                (last.empty() ? "" : " (its stderr: " + last + ")"));
  };
  p->next = [session, work_dir, deadline_of, with_stderr, p_name = p->name](
                const ObserveFn& observe, int executed) -> std::optional<planner::Plan> {
    if (!session->closed_loop || !session->child) return std::nullopt;
    try {
      char sub[32];
      std::snprintf(sub, sizeof sub, "/observation_%02d", executed);
      Json request = {{"type", "observe"}, {"executed", executed}, {"seed", session->seed}};
      request["observation"] = WriteObservationFiles(observe(session->channels), work_dir + sub);
      session->child->Send(request.dump());
      const std::string waiting = "its reply after step " + std::to_string(executed);
      const std::string line = session->child->ReadLine(deadline_of(), waiting.c_str());
      const JsonNode reply = ParseReply(line, "reply");
      if (const JsonNode* e = reply.Find("error")) {
        throw ExternalPlannerError("the planner reported: " +
                                   (e->type == JsonNode::Type::kString ? e->string : "error"));
      }
      if (reply.Find("continue")) return std::nullopt;
      if (reply.Find("done")) {
        planner::Plan done;
        done.method = p_name;
        done.seed = session->seed;
        return done;
      }
      if (!reply.Find("plan") && !reply.Find("step")) {
        throw ExternalPlannerError(
            "the reply has none of \"plan\", \"step\", \"continue\", \"done\", \"error\"");
      }
      return PlanOfReply(line, reply, p_name, session->seed);
    } catch (const ExternalPlannerError& e) {
      session->child.reset();
      throw with_stderr(e);
    }
  };
  p->plan = [cmd, work_dir, session, err_path, deadline_of, with_stderr, p_name = p->name](
                const ObserveFn& observe, uint64_t seed) {
    MakeDirs(work_dir);
    const auto deadline = deadline_of();
    try {
      session->child = std::make_unique<Child>(cmd, err_path);
      Child& child = *session->child;
      const JsonNode hello = ParseReply(child.ReadLine(deadline, "its hello line"), "hello line");
      const JsonNode* proto = hello.Find("protocol");
      const bool known = proto && proto->type == JsonNode::Type::kString &&
                         (proto->string == kProtocol || proto->string == kClosedLoopProtocol);
      if (!known) {
        throw ExternalPlannerError(std::string("the hello line must say \"protocol\": \"") +
                                   kProtocol + "\" (one plan) or \"" + kClosedLoopProtocol +
                                   "\" (closed loop); plans give the gripper's poses "
                                   "(docs/protocol.md)");
      }
      session->closed_loop = proto->string == kClosedLoopProtocol;
      session->seed = seed;
      std::vector<std::string> names;
      if (const JsonNode* ch = hello.Find("channels")) {
        for (const JsonNode& n : ch->items) {
          if (n.type != JsonNode::Type::kString)
            throw ExternalPlannerError("\"channels\" is a list of names");
          names.push_back(n.string);
        }
      }
      session->channels = ChannelsFromNames(names);
      const planner::Observation obs = observe(session->channels);
      Json request = {{"type", "plan"}, {"seed", seed}};
      request["observation"] = WriteObservationFiles(obs, work_dir + "/observation");
      // Kept beside the files, so that a planner can be replayed by hand on this request.
      WriteFileAtomic(work_dir + "/request.json", request.dump() + "\n");
      child.Send(request.dump());
      const std::string line = child.ReadLine(deadline, "its plan");
      const JsonNode reply = ParseReply(line, "plan reply");
      if (!session->closed_loop) {
        child.CloseInput();
        session->child.reset();
      }
      if (const JsonNode* e = reply.Find("error")) {
        throw ExternalPlannerError("the planner reported: " +
                                   (e->type == JsonNode::Type::kString ? e->string : "error"));
      }
      if (!reply.Find("plan") && !(session->closed_loop && reply.Find("step"))) {
        throw ExternalPlannerError("the reply has neither \"plan\" nor \"error\"");
      }
      return PlanOfReply(line, reply, p_name, seed);
    } catch (const ExternalPlannerError& e) {
      session->child.reset();
      throw with_stderr(e);
    }
  };
  return p;
}

}  // namespace simip::loop
