// Which process of a job this is. `mpirun -np N triaxcal ...` starts N processes (ranks) that
// all run the same command on the same inputs: each takes the same decisions (the search, the
// sweep's plan, the journal's replay) and the evaluation layer (calibrate/evaluation.h) spreads
// the independent triaxial runs and packing preparations over them, so every rank ends with the
// same results; rank 0 alone writes the outputs (output_role.h). Started without mpirun, or
// built without MPI, a process is rank 0 of 1 and nothing here talks to anyone.
//
// Every MPI call is made from the thread that started the session (MPI_THREAD_FUNNELED); the
// worker threads of a rank only run tests.
#pragma once

#include <string>

namespace triaxcal::calibrate::distributed {

// Starts MPI when this build has it and the process was launched by an MPI launcher (mpirun,
// srun); ends it when destroyed. One per process, in main().
class Session {
 public:
  Session(int* argc, char*** argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

// Whether this binary was built with MPI ("mpi" in `triaxcal --version`).
bool BuiltWithMpi();

// This process's rank and the job's number of ranks (0 and 1 outside MPI).
int Rank();
int Size();
inline bool IsRoot() { return Rank() == 0; }
// The ranks of this job on this machine (this one included; 1 outside MPI).
int RanksOnThisMachine();
inline bool Distributed() { return Size() > 1; }

// Waits until every rank got here.
void Barrier();

// Rank 0's `bytes` on every rank.
std::string BroadcastFromRoot(std::string bytes);

// Point-to-point messages of the task distribution (task_distribution.cpp): tags are its own.
void Send(int to_rank, int tag, const std::string& bytes);
// Blocks until a message with `tag` from `from_rank` arrives.
std::string Receive(int from_rank, int tag);
// A waiting message, if any, received: its sender and tag, and the bytes.
struct Message {
  int from_rank = -1;
  int tag = -1;
  std::string bytes;
};
bool ReceiveAny(Message* message);

// In a process forked from a rank (a batch's job): from now on this process is rank 0 of 1 and
// makes no MPI call.
void LeaveJobInChild();

// Ends every rank of the job with `exit_code` (MPI_Abort); outside MPI, std::exit.
[[noreturn]] void AbortJob(int exit_code);

}  // namespace triaxcal::calibrate::distributed
