#include "twintex/pipeline/plane_queue.h"

#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <string>

#ifdef TWINTEX_HAVE_MPI
#include <mpi.h>
#endif

namespace twintex {
namespace {

int EnvInt(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : 0;
}

}  // namespace

struct PlaneQueue::Mpi {
  std::mutex mutex;  // MPI_THREAD_SERIALIZED: one thread at a time in MPI
#ifdef TWINTEX_HAVE_MPI
  MPI_Win window = MPI_WIN_NULL;
  long counter = 0;  // rank 0's, exposed through the window
#endif
};

bool PlaneQueue::LaunchedByMpi() {
#ifdef TWINTEX_HAVE_MPI
  return EnvInt("OMPI_COMM_WORLD_SIZE") > 1 || EnvInt("PMI_SIZE") > 1 ||
         (std::getenv("PMIX_RANK") && EnvInt("SLURM_NTASKS") > 1);
#else
  return false;
#endif
}

PlaneQueue::PlaneQueue() : mpi_(std::make_unique<Mpi>()) {
#ifdef TWINTEX_HAVE_MPI
  if (!LaunchedByMpi()) return;
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
  if (provided < MPI_THREAD_SERIALIZED)
    throw std::runtime_error("MPI: the library does not support MPI_THREAD_SERIALIZED");
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  // The job's next plane: a counter on rank 0 that every rank increments atomically (MPI-3
  // one-sided fetch-and-add), so that a rank that finishes early takes the next plane.
  MPI_Win_create(&mpi_->counter, rank_ == 0 ? sizeof(long) : 0, sizeof(long), MPI_INFO_NULL,
                 MPI_COMM_WORLD, &mpi_->window);
#endif
}

PlaneQueue::~PlaneQueue() {
#ifdef TWINTEX_HAVE_MPI
  if (mpi_->window != MPI_WIN_NULL) {
    MPI_Win_free(&mpi_->window);
    MPI_Finalize();
  }
#endif
}

void PlaneQueue::Start(size_t count) {
  std::lock_guard<std::mutex> lock(mpi_->mutex);
  count_ = count;
  local_next_ = 0;
}

std::optional<size_t> PlaneQueue::Next() {
  std::lock_guard<std::mutex> lock(mpi_->mutex);
  size_t next = local_next_++;
#ifdef TWINTEX_HAVE_MPI
  if (mpi_->window != MPI_WIN_NULL) {
    const long one = 1;
    long got = 0;
    MPI_Win_lock(MPI_LOCK_SHARED, 0, 0, mpi_->window);
    MPI_Fetch_and_op(&one, &got, MPI_LONG, 0, 0, MPI_SUM, mpi_->window);
    MPI_Win_unlock(0, mpi_->window);
    next = static_cast<size_t>(got);
  }
#endif
  if (next >= count_) return std::nullopt;
  return next;
}

void PlaneQueue::Barrier() {
#ifdef TWINTEX_HAVE_MPI
  if (size_ > 1) MPI_Barrier(MPI_COMM_WORLD);
#endif
}

void PlaneQueue::BroadcastPoses(Scene* scene, std::vector<bool>* refined,
                                std::vector<double>* boundary_agreement) {
#ifdef TWINTEX_HAVE_MPI
  if (size_ <= 1) return;
  std::vector<double> poses;
  for (const View& v : scene->views) {
    for (int i = 0; i < 9; ++i) poses.push_back(v.R(i / 3, i % 3));
    for (int i = 0; i < 3; ++i) poses.push_back(v.t(i));
  }
  std::vector<int> flags(refined->begin(), refined->end());
  MPI_Bcast(poses.data(), static_cast<int>(poses.size()), MPI_DOUBLE, 0, MPI_COMM_WORLD);
  MPI_Bcast(flags.data(), static_cast<int>(flags.size()), MPI_INT, 0, MPI_COMM_WORLD);
  // Every rank prepared the same planes, so the sizes agree.
  MPI_Bcast(boundary_agreement->data(), static_cast<int>(boundary_agreement->size()), MPI_DOUBLE, 0,
            MPI_COMM_WORLD);
  for (size_t k = 0; k < scene->views.size(); ++k) {
    View& v = scene->views[k];
    for (int i = 0; i < 9; ++i) v.R(i / 3, i % 3) = poses[12 * k + i];
    for (int i = 0; i < 3; ++i) v.t(i) = poses[12 * k + 9 + i];
    (*refined)[k] = flags[k] != 0;
  }
#else
  (void)scene, (void)refined, (void)boundary_agreement;
#endif
}

std::vector<double> PlaneQueue::Gather(double value) {
#ifdef TWINTEX_HAVE_MPI
  if (size_ > 1) {
    std::vector<double> all(rank_ == 0 ? size_ : 0);
    MPI_Gather(&value, 1, MPI_DOUBLE, all.data(), 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    return all;
  }
#endif
  return {value};
}

}  // namespace twintex
