#include "calibrate/distributed/ranks.h"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#ifdef TRIAXCAL_HAVE_MPI
#include <mpi.h>
#endif

namespace triaxcal::calibrate::distributed {

namespace {

int g_rank = 0;
int g_size = 1;
int g_node_size = 1;

#ifdef TRIAXCAL_HAVE_MPI
bool g_started = false;
MPI_Comm g_comm = MPI_COMM_NULL;  // our own copy of MPI_COMM_WORLD: no library shares its tags

// Launched by an MPI launcher: Open MPI's mpirun, or a PMI/PMIx one (srun, MPICH's hydra).
// Without one, MPI_Init would start a singleton, which needs no MPI and may print warnings.
bool LaunchedByMpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"}) {
    if (std::getenv(name) != nullptr) return true;
  }
  return false;
}

void Check(int code, const char* what) {
  if (code != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}

int CountOf(const std::string& bytes) {
  if (bytes.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw std::runtime_error("MPI: a message of " + std::to_string(bytes.size()) +
                             " bytes is over the 2 GiB one message can carry");
  }
  return static_cast<int>(bytes.size());
}
#endif

}  // namespace

Session::Session(int* argc, char*** argv) {
#ifdef TRIAXCAL_HAVE_MPI
  if (!LaunchedByMpi()) return;
  int provided = 0;
  Check(MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  g_started = true;
  if (provided < MPI_THREAD_FUNNELED) {
    throw std::runtime_error("MPI: this MPI library does not allow threads beside MPI calls");
  }
  Check(MPI_Comm_dup(MPI_COMM_WORLD, &g_comm), "MPI_Comm_dup");
  // Errors come back as codes (and Check throws) rather than killing the process unseen.
  MPI_Comm_set_errhandler(g_comm, MPI_ERRORS_RETURN);
  Check(MPI_Comm_rank(g_comm, &g_rank), "MPI_Comm_rank");
  Check(MPI_Comm_size(g_comm, &g_size), "MPI_Comm_size");
  MPI_Comm node;
  Check(MPI_Comm_split_type(g_comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node),
        "MPI_Comm_split_type");
  Check(MPI_Comm_size(node, &g_node_size), "MPI_Comm_size");
  MPI_Comm_free(&node);
#else
  (void)argc;
  (void)argv;
#endif
}

Session::~Session() {
#ifdef TRIAXCAL_HAVE_MPI
  if (!g_started) return;
  MPI_Comm_free(&g_comm);
  MPI_Finalize();
#endif
}

bool BuiltWithMpi() {
#ifdef TRIAXCAL_HAVE_MPI
  return true;
#else
  return false;
#endif
}

int Rank() { return g_rank; }
int Size() { return g_size; }
int RanksOnThisMachine() { return g_node_size; }

void Barrier() {
#ifdef TRIAXCAL_HAVE_MPI
  if (g_size > 1) Check(MPI_Barrier(g_comm), "MPI_Barrier");
#endif
}

std::string BroadcastFromRoot(std::string bytes) {
#ifdef TRIAXCAL_HAVE_MPI
  if (g_size == 1) return bytes;
  unsigned long long size = bytes.size();
  Check(MPI_Bcast(&size, 1, MPI_UNSIGNED_LONG_LONG, 0, g_comm), "MPI_Bcast");
  bytes.resize(size);
  // In pieces under 2 GiB: a calibration's evaluation carries a few MB, a sweep's more.
  constexpr std::size_t kPiece = std::size_t{1} << 30;
  for (std::size_t at = 0; at < bytes.size(); at += kPiece) {
    const int n = static_cast<int>(std::min(kPiece, bytes.size() - at));
    Check(MPI_Bcast(&bytes[at], n, MPI_BYTE, 0, g_comm), "MPI_Bcast");
  }
#endif
  return bytes;
}

void Send(int to_rank, int tag, const std::string& bytes) {
#ifdef TRIAXCAL_HAVE_MPI
  Check(MPI_Send(bytes.data(), CountOf(bytes), MPI_BYTE, to_rank, tag, g_comm), "MPI_Send");
#else
  (void)to_rank;
  (void)tag;
  (void)bytes;
  throw std::logic_error("distributed::Send without MPI");
#endif
}

std::string Receive(int from_rank, int tag) {
#ifdef TRIAXCAL_HAVE_MPI
  MPI_Status status;
  Check(MPI_Probe(from_rank, tag, g_comm, &status), "MPI_Probe");
  int count = 0;
  MPI_Get_count(&status, MPI_BYTE, &count);
  std::string bytes(static_cast<std::size_t>(count), '\0');
  Check(MPI_Recv(bytes.data(), count, MPI_BYTE, from_rank, tag, g_comm, MPI_STATUS_IGNORE),
        "MPI_Recv");
  return bytes;
#else
  (void)from_rank;
  (void)tag;
  throw std::logic_error("distributed::Receive without MPI");
#endif
}

bool ReceiveAny(Message* message) {
#ifdef TRIAXCAL_HAVE_MPI
  int waiting = 0;
  MPI_Status status;
  Check(MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, g_comm, &waiting, &status), "MPI_Iprobe");
  if (!waiting) return false;
  message->from_rank = status.MPI_SOURCE;
  message->tag = status.MPI_TAG;
  message->bytes = Receive(status.MPI_SOURCE, status.MPI_TAG);
  return true;
#else
  (void)message;
  return false;
#endif
}

void LeaveJobInChild() {
  g_rank = 0;
  g_size = 1;
  g_node_size = 1;
#ifdef TRIAXCAL_HAVE_MPI
  g_started = false;  // never finalised here: the parent rank owns the MPI state
#endif
}

void AbortJob(int exit_code) {
#ifdef TRIAXCAL_HAVE_MPI
  if (g_started && g_size > 1) MPI_Abort(MPI_COMM_WORLD, exit_code);
#endif
  std::exit(exit_code);
}

}  // namespace triaxcal::calibrate::distributed
