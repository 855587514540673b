#include "rheobed/dns/particle_slabs.hpp"

namespace rheobed::dns {

ParticleSlabs::ParticleSlabs(MPI_Comm comm, int axis, double length)
    : comm_(comm), axis_(axis), length_(length) {
  if (axis != 0 && axis != 2)
    throw std::invalid_argument("dem: split_axis must be 0 (x) or 2 (z), the periodic axes");
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised) {
    MPI_Comm_rank(comm, &rank_);
    MPI_Comm_size(comm, &ranks_);
  }
  lower_ = (rank_ + ranks_ - 1) % ranks_;
  upper_ = (rank_ + 1) % ranks_;
  lo_ = length * rank_ / ranks_;
  hi_ = length * (rank_ + 1) / ranks_;
  if (ranks_ > 1) {
    MPI_Comm_dup(comm, &comm_);
    owns_comm_ = true;
  }
}

ParticleSlabs::~ParticleSlabs() {
  if (owns_comm_) {
    int finalised = 0;
    MPI_Finalized(&finalised);
    if (!finalised) MPI_Comm_free(&comm_);
  }
}

std::string ParticleSlabs::first_error(const std::string& local) const {
  if (ranks_ == 1) return local;
  int mine = local.empty() ? ranks_ : rank_, first = ranks_;
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm_);
  if (first == ranks_) return {};
  int length = rank_ == first ? static_cast<int>(local.size()) : 0;
  MPI_Bcast(&length, 1, MPI_INT, first, comm_);
  std::string message = rank_ == first ? local : std::string(static_cast<std::size_t>(length), ' ');
  MPI_Bcast(message.data(), length, MPI_CHAR, first, comm_);
  return message;
}

}  // namespace rheobed::dns
