#pragma once
// Measured data checked against what an AERO can produce before any tool uses it: voltages
// within the amplifier's range, pitch within what the encoder reads past the stops, rates
// and rotor speeds the rig can reach, and a time column in seconds at a rate the rig samples
// at. Every refusal names the file, the row and the column.
#include "aero/util/csv.h"

namespace aero {

struct RigDataRules {
  bool time_increasing = true;  // false: out-of-order rows are the reader's to count (estimate)
};

// Throws CsvError "file:row: ..." for the first value a rig cannot produce.
void check_rig_data(const CsvTable& table, const RigDataRules& rules = {});

}  // namespace aero
