#include "rheobed/rheology/interpolation.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_interp.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace rheobed::rheology {

struct LinearInterpolant::Gsl {
  gsl_interp* interp = nullptr;
  gsl_interp_accel* accel = nullptr;
  ~Gsl() {
    if (interp) gsl_interp_free(interp);
    if (accel) gsl_interp_accel_free(accel);
  }
};

void require_strictly_increasing(std::span<const double> x, const char* what) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]))
      throw std::invalid_argument(std::string(what) + ": value " + std::to_string(i) + " is not finite");
    if (i > 0 && !(x[i] > x[i - 1]))
      throw std::invalid_argument(std::string(what) + ": not strictly increasing at index " +
                                  std::to_string(i));
  }
}

LinearInterpolant::LinearInterpolant(std::span<const double> x, std::span<const double> f)
    : x_(x.begin(), x.end()), f_(f.begin(), f.end()), gsl_(std::make_unique<Gsl>()) {
  if (x.size() != f.size()) throw std::invalid_argument("LinearInterpolant: x and f differ in length");
  if (x.size() < 2) throw std::invalid_argument("LinearInterpolant: needs at least 2 points");
  require_strictly_increasing(x, "LinearInterpolant abscissa");
  gsl_->interp = gsl_interp_alloc(gsl_interp_linear, x_.size());
  gsl_->accel = gsl_interp_accel_alloc();
  if (!gsl_->interp || !gsl_->accel) throw std::bad_alloc();
  gsl_interp_init(gsl_->interp, x_.data(), f_.data(), x_.size());
}

LinearInterpolant::~LinearInterpolant() = default;
LinearInterpolant::LinearInterpolant(LinearInterpolant&&) noexcept = default;
LinearInterpolant& LinearInterpolant::operator=(LinearInterpolant&&) noexcept = default;

double LinearInterpolant::operator()(double x) const {
  if (!(x >= x_.front() && x <= x_.back()))
    throw std::out_of_range("LinearInterpolant: " + std::to_string(x) + " outside the table");
  return gsl_interp_eval(gsl_->interp, x_.data(), f_.data(), x, gsl_->accel);
}

double LinearInterpolant::integral(double a, double b) const {
  if (!(a >= x_.front() && b <= x_.back() && a <= b))
    throw std::out_of_range("LinearInterpolant: integral bounds outside the table or reversed");
  if (a == b) return 0.0;
  return gsl_interp_eval_integ(gsl_->interp, x_.data(), f_.data(), a, b, gsl_->accel);
}

}  // namespace rheobed::rheology
