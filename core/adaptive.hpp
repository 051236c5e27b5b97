// The Simulator's adaptive integrators, made from the [simulation] settings (docs/config.md): "dopri5"
// (Dormand–Prince 5(4), explicit, dopri5.hpp) and "cvode" (SUNDIALS CVODE BDF, implicit, cvode.hpp).
#pragma once
#include <memory>

#include "core/integrator.hpp"
#include "core/simulator.hpp"

namespace ppsim {

// settings.integrator names the method; rtol, atol and max_step apply to both. Throws std::invalid_argument
// for a name that is not an adaptive integrator.
std::unique_ptr<Integrator> makeAdaptiveIntegrator(const SimulationSettings& settings, int dim);

// True for the integrators makeAdaptiveIntegrator makes (they sample their interpolant, not a grid).
bool isAdaptiveIntegrator(const std::string& name);

}  // namespace ppsim
