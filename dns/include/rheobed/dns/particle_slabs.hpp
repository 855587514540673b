// The DEM's decomposition (dem.hpp): the box cut into equal slabs along one periodic axis (z, the fluid's,
// or x), one per rank of a communicator of its own (a duplicate: the DEM's messages never meet the
// fluid's); which rank owns a position, the neighbour ranks (periodic), and the messages between ranks.
// Records travel as plain bytes: every rank runs the same binary. With one rank no MPI call is made (MPI
// need not even be initialised).
#pragma once

#include <mpi.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "rheobed/dns/contact.hpp"

namespace rheobed::dns {

class ParticleSlabs {
 public:
  // Slabs of `length` along `axis` (0 or 2: std::invalid_argument otherwise) over `comm`.
  ParticleSlabs(MPI_Comm comm, int axis, double length);
  ~ParticleSlabs();
  ParticleSlabs(const ParticleSlabs&) = delete;
  ParticleSlabs& operator=(const ParticleSlabs&) = delete;

  int rank() const { return rank_; }
  int ranks() const { return ranks_; }
  int lower() const { return lower_; }  // the neighbour ranks below and above (the same rank on 2)
  int upper() const { return upper_; }
  int axis() const { return axis_; }
  double lo() const { return lo_; }  // this rank's slab [lo, hi) along the axis [m]
  double hi() const { return hi_; }
  MPI_Comm comm() const { return comm_; }
  double along(const Vec3& x) const { return axis_ == 0 ? x.x : x.z; }
  // The rank whose slab holds x (wrapped periodically).
  int owner_of(const Vec3& x) const {
    if (ranks_ == 1) return 0;
    const double f = along(x) / length_;
    return std::clamp(static_cast<int>((f - std::floor(f)) * ranks_), 0, ranks_ - 1);
  }

  // Collective: the message of the lowest rank that has one ("" when none has), on every rank.
  std::string first_error(const std::string& local) const;
  // Sends `out` to `dest` and receives from `source` (sizes exchanged first).
  template <typename T>
  std::vector<T> sendrecv(const std::vector<T>& out, int dest, int source, int tag) const {
    long long n = static_cast<long long>(out.size()), m = 0;
    MPI_Sendrecv(&n, 1, MPI_LONG_LONG, dest, tag, &m, 1, MPI_LONG_LONG, source, tag, comm_,
                 MPI_STATUS_IGNORE);
    std::vector<T> in(static_cast<std::size_t>(m));
    exchange(out, dest, in, source, tag + 1);
    return in;
  }
  // The same when the receiver knows the count: `in` holds it.
  template <typename T>
  void exchange(const std::vector<T>& out, int dest, std::vector<T>& in, int source, int tag) const {
    MPI_Sendrecv(out.data(), bytes<T>(out.size()), MPI_BYTE, dest, tag, in.data(), bytes<T>(in.size()),
                 MPI_BYTE, source, tag, comm_, MPI_STATUS_IGNORE);
  }
  // Every rank's `mine`, concatenated in rank order, on every rank.
  template <typename T>
  std::vector<T> allgather(const std::vector<T>& mine) const {
    if (ranks_ == 1) return mine;
    int n = bytes<T>(mine.size());
    std::vector<int> counts(static_cast<std::size_t>(ranks_)), offsets(static_cast<std::size_t>(ranks_));
    MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_);
    long long total = 0;
    for (int r = 0; r < ranks_; ++r) {
      offsets[static_cast<std::size_t>(r)] = static_cast<int>(total);
      total += counts[static_cast<std::size_t>(r)];
    }
    if (total > INT_MAX) throw std::runtime_error("dem: MPI gather too large");
    std::vector<T> all(static_cast<std::size_t>(total) / sizeof(T));
    MPI_Allgatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), offsets.data(), MPI_BYTE, comm_);
    return all;
  }

 private:
  template <typename T>
  static int bytes(std::size_t n) {
    const std::size_t b = n * sizeof(T);
    if (b > static_cast<std::size_t>(INT_MAX)) throw std::runtime_error("dem: MPI message too large");
    return static_cast<int>(b);
  }

  MPI_Comm comm_ = MPI_COMM_SELF;
  bool owns_comm_ = false;  // comm_ is this object's duplicate
  int rank_ = 0, ranks_ = 1, lower_ = 0, upper_ = 0, axis_ = 2;
  double length_ = 1, lo_ = 0, hi_ = 1;
};

}  // namespace rheobed::dns
