// The simulated site's conventions shared by the soil and mission commands.
#pragma once

#include <array>

#include "autodig/soil/params.h"

namespace autodig::apps {

// Where the bucket pivot goes to dump into the truck: `offset_m` beyond the bed centre, radially
// from the swing axis (the load pours over the teeth, on the machine side of the pivot), and
// `height_m` above the rim, low enough that the curl holds the carrying pitch.
std::array<double, 3> DumpPivotOverTruck(const soil::SoilParams& soil, double offset_m = 0.05,
                                         double height_m = 0.17);

}  // namespace autodig::apps
