#pragma once
/// Baseline controllers: resolved-rate CLIK u = J⁺(G/T + K e) and damped least squares
/// u = Jᵀ(J Jᵀ + μ² I)⁻¹ (G/T + K e).

#include <string>

#include "controller/controller.h"
#include "controller/options.h"

namespace lyapac::controller {

struct ClikOptions {
  double gain_1_s = 5.0;  ///< K [1/s], error feedback gain
  bool IsValid(std::string* why) const;
  /// The scenario section `clik:` (controller/options.h).
  void Visit(OptionsArchive* archive);
};

struct DlsOptions {
  double gain_1_s = 5.0;    ///< K [1/s]
  double damping_m = 0.05;  ///< μ [m]
  bool IsValid(std::string* why) const;
  /// The scenario section `dls:` (controller/options.h).
  void Visit(OptionsArchive* archive);
};

class ClikController final : public KinematicController {
 public:
  ClikController(const ur::UrModel& model, const CommonOptions& common, FeedForward feedforward,
                 const ClikOptions& options);
  std::string_view name() const override { return "clik"; }

 protected:
  void ComputeCommand(int k, StepOutput* out) override;

 private:
  ClikOptions options_;
};

class DlsController final : public KinematicController {
 public:
  DlsController(const ur::UrModel& model, const CommonOptions& common, FeedForward feedforward,
                const DlsOptions& options);
  std::string_view name() const override { return "dls"; }

 protected:
  void ComputeCommand(int k, StepOutput* out) override;

 private:
  DlsOptions options_;
};

}  // namespace lyapac::controller
