#include "solver/optim/adjoint.h"

namespace motif::opt {

RolloutAdjoint RolloutAdjointFunction() { return {}; }

}  // namespace motif::opt
