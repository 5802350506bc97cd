#pragma once

#include <memory>
#include <string>

#include "loop/closed_loop.h"

namespace simip::loop {

/// `simip execute`: the given plan, whatever the observation.
std::shared_ptr<const ExternalPlanner> FixedPlanner(planner::Plan plan);

/// `--planner-cmd CMD`: a planner process speaking the JSON-lines protocol of docs/protocol.md,
/// started once per run with `/bin/sh -c CMD`. It declares the channels it reads, receives one
/// observation (files under `work_dir`) and answers with a plan. No reply within `timeout_s`
/// seconds, an exit before the reply, or a malformed reply throws ExternalPlannerError (the
/// run's failure class `planner_error`). The planner's stderr is kept in `work_dir`/stderr.txt.
/// `name` is the run's method name.
std::shared_ptr<const ExternalPlanner> CommandPlanner(std::string cmd, std::string work_dir,
                                                      double timeout_s = 60.0,
                                                      std::string name = "external");

/// Channel names of the protocol ("depth", "instance", "class", "affordance", "part", "amodal",
/// "names") as ObservationChannel bits; throws ExternalPlannerError on an unknown name.
unsigned ChannelsFromNames(const std::vector<std::string>& names);

/// Writes the observation's images under `dir` (rgb.ppm, depth.f32, instance.pgm, …: only what
/// it holds) and returns the protocol's "observation" object naming them.
Json WriteObservationFiles(const planner::Observation& obs, const std::string& dir);

}  // namespace simip::loop
