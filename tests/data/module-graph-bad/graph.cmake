# A two-module graph for the test of tests/check_module_dependencies.cmake: high may use low,
# low may use nothing; src/low/low.cpp includes high's header, the violation the check must name.
set(PROPDUNE_MODULES low high)
set(PROPDUNE_MODULE_DEPS_low)
set(PROPDUNE_MODULE_DEPS_high low)
set(PROPDUNE_MODULE_CLOSURE_low low)
set(PROPDUNE_MODULE_CLOSURE_high high low)
