// One scenario trial on the SimRobot from start to end, for the commands that run one headless
// (`run-trial`, `make-video --scenario`): build the fear module, run, wait, shut down.
#pragma once

#include <cstdint>
#include <string>

#include "core/config/config_loader.hpp"
#include "core/pipeline/event_bus.hpp"
#include "core/pipeline/trial_record.hpp"

namespace startle::cli {

enum class OnAbort { Throw, Return };

// Events go to `bus` (flushed before returning). Throws std::runtime_error when the trial does
// not finish in time, or when it is aborted and on_abort is Throw.
pipeline::TrialRecord run_scenario_trial(const config::Config& cfg, pipeline::EventBus& bus, const std::string& scenario,
                                         std::uint64_t seed, OnAbort on_abort = OnAbort::Throw);

}  // namespace startle::cli
