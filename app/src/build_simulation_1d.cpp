// build_simulation<1>: see build_simulation.hpp.
#include "build_simulation.hpp"

namespace spam::app {

template Simulation<1> build_simulation<1>(const ConfigTable&);

}  // namespace spam::app
