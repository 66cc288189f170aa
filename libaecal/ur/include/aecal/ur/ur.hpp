#pragma once
/// \file
/// aecal::ur umbrella header: the Universal Robots adapter.

#include "aecal/ur/dashboard.hpp"
#include "aecal/ur/errors.hpp"
#include "aecal/ur/rtde_client.hpp"
#include "aecal/ur/rtde_protocol.hpp"
#include "aecal/ur/ur_robot.hpp"
#include "aecal/ur/urscript.hpp"
