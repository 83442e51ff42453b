// Who textures which plane: one process (every plane, each claimed once by the next free
// thread), or the ranks of an MPI job (`mpirun -np N twintex texture ...`) sharing one dynamic
// queue, each rank's threads claiming the next plane of the whole job. Built with MPI when CMake
// finds it (TWINTEX_HAVE_MPI); an MPI job is recognised by its launcher's environment
// (OMPI_COMM_WORLD_SIZE, PMI_SIZE, PMIX_RANK with PMI_SIZE / SLURM_NTASKS), else one process.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "twintex/scene/scene.h"

namespace twintex {

class PlaneQueue {
 public:
  // Joins the MPI job when launched by one. Start() sets what is handed out.
  PlaneQueue();
  ~PlaneQueue();
  PlaneQueue(const PlaneQueue&) = delete;
  PlaneQueue& operator=(const PlaneQueue&) = delete;

  // Whether this process is one rank of an MPI job of more than one (MPI is initialised on
  // construction then, and finalised on destruction).
  static bool LaunchedByMpi();
  bool distributed() const { return size_ > 1; }
  int rank() const { return rank_; }
  int size() const { return size_; }

  // `count` planes, handed out in index order (callers order them largest first); once per job,
  // on every rank.
  void Start(size_t count);
  // The next plane of the whole job (thread-safe), none when all are claimed.
  std::optional<size_t> Next();
  // Waits until every rank reached it.
  void Barrier();
  // Rank 0's poses of every view, which were refined, and the planes' boundary agreement
  // (PreparedScene), to every rank.
  void BroadcastPoses(Scene* scene, std::vector<bool>* refined,
                      std::vector<double>* boundary_agreement);
  // Per rank (at rank 0; empty elsewhere): `value` summed over each rank's calls.
  std::vector<double> Gather(double value);

 private:
  struct Mpi;
  size_t count_ = 0;
  int rank_ = 0, size_ = 1;
  std::unique_ptr<Mpi> mpi_;
  std::size_t local_next_ = 0;
};

}  // namespace twintex
