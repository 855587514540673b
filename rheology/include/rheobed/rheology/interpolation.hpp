// Piecewise-linear interpolation and its exact integral over tabulated data (GSL gsl_interp_linear).
// Used for the interface values u_p,in and phi_in and for the particle-pressure integral.
// Construction validates the table (>= 2 points, equal lengths, strictly increasing, finite abscissae) and
// throws std::invalid_argument naming the problem, so GSL's error handler is never reached.
#pragma once

#include <memory>
#include <span>
#include <vector>

namespace rheobed::rheology {

class LinearInterpolant {
 public:
  LinearInterpolant(std::span<const double> x, std::span<const double> f);
  ~LinearInterpolant();
  LinearInterpolant(LinearInterpolant&&) noexcept;
  LinearInterpolant& operator=(LinearInterpolant&&) noexcept;

  // f at x; x must lie in [front, back] (std::out_of_range otherwise).
  double operator()(double x) const;
  // The exact integral of the interpolant over [a, b] (a <= b, both within the table).
  double integral(double a, double b) const;

  double front() const { return x_.front(); }
  double back() const { return x_.back(); }

 private:
  std::vector<double> x_, f_;
  struct Gsl;
  std::unique_ptr<Gsl> gsl_;
};

// Throws std::invalid_argument unless x is finite and strictly increasing; `what` names the array.
void require_strictly_increasing(std::span<const double> x, const char* what);

}  // namespace rheobed::rheology
