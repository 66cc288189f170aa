#pragma once
/// \file
/// aecal::io umbrella header: data sets (CSV + sidecar, JSON), results, protocols, SHA-256, the
/// output policy. The formats are specified in docs/formats.md.

#include "aecal/io/dataset_io.hpp"
#include "aecal/io/export.hpp"
#include "aecal/io/output.hpp"
#include "aecal/io/protocol_io.hpp"
#include "aecal/io/result_io.hpp"
#include "aecal/io/sha256.hpp"
