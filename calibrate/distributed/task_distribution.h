// Independent tasks spread over the ranks of an MPI job (ranks.h), as ForEachConcurrently
// (calibrate/evaluation.h) spreads them over one process's threads.
//
// Every rank calls DistributeTasks with the same tasks (the same count and meaning of each
// index). Rank 0 hands out indices one at a time, in `order`, to whichever rank (itself
// included) has a worker free; each rank runs its indices on `workers` threads; a finished task's
// bytes go to rank 0, which passes them to `on_result` at once (a journal line is written as
// soon as its run ends). When every task is done, every other rank receives all the bytes and
// calls `on_result` in the order rank 0 did, so every rank ends in the same state.
//
// Like ForEachConcurrently: `proceed` (asked on rank 0 before each index is handed out) false
// hands out no more; a task that throws stops the handing out, and once the started tasks end
// every rank throws the first failure (a ConfigError as a ConfigError, anything else as
// std::runtime_error, with its message). Tasks never handed out have no bytes.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace triaxcal::calibrate::distributed {

using Task = std::function<std::string(std::size_t index)>;
using TaskResult = std::function<void(std::size_t index, const std::string& bytes)>;

std::vector<std::optional<std::string>> DistributeTasks(std::size_t count, int workers,
                                                        const Task& task,
                                                        const TaskResult& on_result,
                                                        const std::function<bool()>& proceed,
                                                        const std::vector<std::size_t>& order);

}  // namespace triaxcal::calibrate::distributed
