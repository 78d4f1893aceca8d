#include "propdune/high/high.hpp"
#include "propdune/low/low.hpp"
int high_twice() { return 2 * high_value(); }
