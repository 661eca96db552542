# lyapac::testing's matchers, each made to fail on purpose with its message checked.
lyapac_add_test(testing_matchers_test SOURCES matchers_test.cc LIBS lyapac::testing lyapac::scenarios)
# lyapac::bounds with `using namespace lyapac;` (no ambiguity with GoogleTest's testing::), and
# the deprecated lyapac::testing alias, each in its own translation unit.
lyapac_add_test(testing_namespace_test SOURCES namespace_test.cc deprecated_namespace_test.cc
                LIBS lyapac::testing)
