#pragma once
/// \file
/// aecal::io umbrella header: data sets (CSV + sidecar, JSON), results, protocols, SHA-256.
/// The formats are specified in docs/formats.md.

#include "aecal/io/dataset_io.hpp"
#include "aecal/io/export.hpp"
#include "aecal/io/protocol_io.hpp"
#include "aecal/io/result_io.hpp"
#include "aecal/io/sha256.hpp"
