#include "core/adaptive.hpp"

#include <stdexcept>

#include "core/cvode.hpp"
#include "core/dopri5.hpp"

namespace ppsim {

bool isAdaptiveIntegrator(const std::string& name) { return name == "dopri5" || name == "cvode"; }

std::unique_ptr<Integrator> makeAdaptiveIntegrator(const SimulationSettings& settings, int dim) {
  if (settings.integrator == "dopri5") {
    Dopri5Options o;
    o.rtol = settings.rtol;
    o.atol = settings.atol;
    o.h_max = settings.max_step;
    return std::make_unique<Dopri5>(dim, o);
  }
  if (settings.integrator == "cvode") {
    CvodeOptions o;
    o.rtol = settings.rtol;
    o.atol = settings.atol;
    o.h_max = settings.max_step;
    return std::make_unique<Cvode>(dim, o);
  }
  throw std::invalid_argument("unknown adaptive integrator '" + settings.integrator + "' (known: dopri5, cvode)");
}

}  // namespace ppsim
