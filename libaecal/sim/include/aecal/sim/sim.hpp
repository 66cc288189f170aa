#pragma once
/// \file
/// aecal::sim umbrella header: the simulated world and its in-process devices.

#include "aecal/sim/config.hpp"
#include "aecal/sim/faults.hpp"
#include "aecal/sim/physics.hpp"
#include "aecal/sim/simulate.hpp"
#include "aecal/sim/world.hpp"
