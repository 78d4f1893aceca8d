#include "propdune/low/low.hpp"
#include "propdune/high/high.hpp" // the wrong way
int low_twice() { return 2 * high_value(); }
