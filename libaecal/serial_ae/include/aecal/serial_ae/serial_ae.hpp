#pragma once
/// \file
/// Umbrella header of aecal::serial_ae: the AE board's line protocol and serial adapter.

#include "aecal/serial_ae/line_parser.hpp"       // IWYU pragma: export
#include "aecal/serial_ae/serial_ae_sensor.hpp"  // IWYU pragma: export
