// The Ceres loss for a RobustLoss (nullptr for none): shared by the sqrt(J) and correlation fits. Private.
#pragma once

#include <ceres/ceres.h>

#include "rheobed/fits/sqrt_j.hpp"

namespace rheobed::fits {

inline ceres::LossFunction* make_loss(const RobustLoss& loss) {
  switch (loss.kind) {
    case LossKind::kHuber:
      return new ceres::HuberLoss(loss.scale);
    case LossKind::kCauchy:
      return new ceres::CauchyLoss(loss.scale);
    case LossKind::kSoftL1:
      return new ceres::SoftLOneLoss(loss.scale);
    case LossKind::kNone:
      break;
  }
  return nullptr;
}

}  // namespace rheobed::fits
