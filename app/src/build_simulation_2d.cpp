// build_simulation<2>: see build_simulation.hpp.
#include "build_simulation.hpp"

namespace spam::app {

template Simulation<2> build_simulation<2>(const ConfigTable&);

}  // namespace spam::app
