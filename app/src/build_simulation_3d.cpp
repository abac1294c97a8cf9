// build_simulation<3>: see build_simulation.hpp.
#include "build_simulation.hpp"

namespace spam::app {

template Simulation<3> build_simulation<3>(const ConfigTable&);

}  // namespace spam::app
