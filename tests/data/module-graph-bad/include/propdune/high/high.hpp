#pragma once
#include "propdune/low/low.hpp"
inline int high_value() { return low_value() + 1; }
