// Who writes. Every rank of an MPI job runs the same command (ranks.h), so the outputs that
// every rank would compute alike (tables, journals, summaries) are written by rank 0 alone; the
// files a task makes while it runs on another rank (a prepared packing, a point's fields, a
// batch job's log) are written by the rank that runs it, onto the job folder all ranks share.
// Outside MPI the one process writes everything.
#pragma once

namespace triaxcal::calibrate::distributed {

// Whether this thread writes the outputs it is about to write: on rank 0, always; elsewhere only
// inside a task that this rank runs (TaskOutputs).
bool ThisThreadWritesOutputs();

// While alive, the current thread writes what its task makes (task_distribution.cpp sets it
// around each task it runs).
class TaskOutputs {
 public:
  TaskOutputs();
  ~TaskOutputs();
  TaskOutputs(const TaskOutputs&) = delete;
  TaskOutputs& operator=(const TaskOutputs&) = delete;

 private:
  bool before_;
};

}  // namespace triaxcal::calibrate::distributed
